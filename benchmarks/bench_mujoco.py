"""Speed of the MuJoCo hexapod: steps per second and real-time factor of an 8 s run.

Runs ``HexapodSim.step`` + ``output`` for 8 s of simulated time at ``tau = 5e-4`` s
(16000 control periods) with a constant command, several times, and prints medians.
A script that prints figures; it asserts nothing.

    PYTHONPATH=src python benchmarks/bench_mujoco.py [--repeats 5] [--substeps 1]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from etzd import StewartPlatform
from etzd.mujoco import STATUS_OK, HexapodSim

TAU, DURATION = 5e-4, 8.0


def run_once(sim: HexapodSim, u: np.ndarray, periods: int) -> tuple[float, float]:
    """Wall time of ``periods`` steps with outputs, and of the bare steps alone."""
    out = np.empty(18)
    sim.reset()
    start = time.perf_counter()
    for _ in range(periods):
        if sim.step(u) != STATUS_OK:
            raise RuntimeError(f"status {sim.status} at t = {sim.time:.4f} s")
        sim.output(out)
    loop = time.perf_counter() - start
    sim.reset()
    start = time.perf_counter()
    for _ in range(periods):
        sim.step(u)
    return loop, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--substeps", type=int, default=1)
    args = parser.parse_args()
    periods = round(DURATION / TAU)
    sim = HexapodSim(StewartPlatform.default(), tau=TAU, substeps=args.substeps)
    u = np.full(6, 0.01)  # m/s: the platform rises 8 cm in 8 s, well inside the stroke
    loops, steps = zip(*(run_once(sim, u, periods) for _ in range(args.repeats)), strict=True)
    loop, step = statistics.median(loops), statistics.median(steps)
    print(f"MuJoCo hexapod, tau = {TAU:g} s, {args.substeps} substep(s), {periods} periods, {args.repeats} repeats")
    for label, wall in (("step + output", loop), ("step only    ", step)):
        print(
            f"  {label} : {wall:.3f} s per run, {periods / wall:,.0f} periods/s, real-time factor {DURATION / wall:.1f}"
        )
    print(f"  mj_step rate  : {periods * args.substeps / step:,.0f} MuJoCo steps/s")


if __name__ == "__main__":
    main()
