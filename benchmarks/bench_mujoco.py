"""Speed of the MuJoCo hexapod: the raw engine and the end-to-end ``etzd.simulate(..., plant="mujoco")``.

Raw engine: ``HexapodSim.step`` + ``output`` for 8 s of simulated time at ``tau = 5e-4`` s
(16000 control periods) with a constant command, and ``mj_step`` alone (``nstep=16000`` in one
call).  End to end: one 8 s ``etzd.simulate`` run on the ellipse with ZD (lambda 100) and ETZD
(lambda 100, gamma 25) on the ``"mujoco"`` plant: the compiled loop calling ``mj_step`` from the
plant's compiled kernel (the default), and ``compiled=False``, the loop's Python definition
(``run_loop.py_func``) stepping the simulator from Python.  Medians of several repeats, after one
warm-up run; the real-time factor is simulated over wall time (target >= 10).  ``--profile`` adds
where the time of one run of the Python path goes (cProfile, which itself slows the run down; the
compiled run is one call).  A script that prints figures; it asserts nothing.

    PYTHONPATH=src python benchmarks/bench_mujoco.py [--repeats 5] [--substeps 1] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import time

import mujoco
import numpy as np

import etzd
from etzd import StewartPlatform
from etzd.mujoco import STATUS_OK, HexapodSim
from etzd.plants import kinematic_init

TAU, DURATION = 5e-4, 8.0
# A Python plant that does nothing: what the loop's Python definition costs around the plant.
NOOP = etzd.Plant("no-op", "a Python plant that stands still", lambda *args: 0, kinematic_init)
CONTROLLERS = {"ZD": lambda: etzd.ZD(lam=100.0), "ETZD": lambda: etzd.ETZD(lam=100.0, gamma=25.0)}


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


def simulate_once(platform: StewartPlatform, controller: str, plant, compiled: bool | None = None) -> float:
    start = time.perf_counter()
    etzd.simulate(
        platform, "ellipse", CONTROLLERS[controller](), tau=TAU, duration=DURATION, plant=plant, compiled=compiled
    )
    return time.perf_counter() - start


def _line(label: str, wall: float, periods: int) -> str:
    return (
        f"  {label:<22}: {wall:.3f} s per run, {periods / wall:,.0f} periods/s, real-time factor {DURATION / wall:.1f}"
    )


def raw_engine(platform: StewartPlatform, repeats: int, substeps: int, periods: int) -> None:
    sim = HexapodSim(platform, tau=TAU, substeps=substeps)
    u = np.full(6, 0.01)  # m/s: the platform rises 8 cm in 8 s, well inside the stroke
    loops, steps = zip(*(run_once(sim, u, periods) for _ in range(repeats)), strict=True)
    loop, step = statistics.median(loops), statistics.median(steps)
    print(f"MuJoCo hexapod, tau = {TAU:g} s, {substeps} substep(s), {periods} periods, {repeats} repeats")
    print(_line("raw step + output", loop, periods))
    print(_line("raw step only", step, periods))
    print(f"  {'mj_step rate':<22}: {periods * substeps / step:,.0f} MuJoCo steps/s")
    times = []
    for _ in range(repeats):
        sim.reset()
        sim.data.ctrl[:] = u
        start = time.perf_counter()
        mujoco.mj_step(sim.model, sim.data, periods * substeps)
        times.append(time.perf_counter() - start)
    print(_line("mj_step alone (in C)", statistics.median(times), periods))


def end_to_end(platform: StewartPlatform, repeats: int, plant) -> None:
    periods = round(DURATION / TAU)
    for compiled, note in ((None, "compiled loop"), (False, "Python path")):
        for controller in CONTROLLERS:
            simulate_once(platform, controller, plant, compiled)  # warm-up: numba caches, first MuJoCo compile
            wall = statistics.median(simulate_once(platform, controller, plant, compiled) for _ in range(repeats))
            print(_line(f"simulate ellipse {controller}", wall, periods) + f"  ({note})")
    for label, other, note in (("legs", "legs", "compiled loop"), ("no-op", NOOP, "the loop's Python path alone")):
        simulate_once(platform, "ZD", other)
        wall = statistics.median(simulate_once(platform, "ZD", other) for _ in range(repeats))
        print(_line(f"simulate ZD {label}", wall, periods) + f"  ({note}, for scale)")


# Where a profiled run's own time (tottime) is spent, by the function's file or name.
_BUCKETS = (
    ("mj_step (MuJoCo itself)", lambda file, name: "mj_step" in name),
    ("etzd.mujoco glue (step checks, output, run lookup)", lambda file, name: "etzd/mujoco/" in file),
    (
        "loop body, Python (run_loop.py_func incl. calls into compiled helpers/stages)",
        lambda file, name: "loop.py" in file,
    ),
    ("plants.py lazy wrapper (import + call)", lambda file, name: "etzd/plants.py" in file or "importlib" in file),
)


def profile(platform: StewartPlatform, plant) -> None:
    profiler = cProfile.Profile()
    profiler.enable()
    simulate_once(platform, "ZD", plant, compiled=False)
    profiler.disable()
    stats = pstats.Stats(profiler).stats
    totals = dict.fromkeys([label for label, _ in _BUCKETS] + ["other (numpy, setup, result)"], 0.0)
    for (file, _, name), (_, _, tottime, _, _) in stats.items():
        label = next((label for label, match in _BUCKETS if match(file, name)), "other (numpy, setup, result)")
        totals[label] += tottime
    whole = sum(totals.values())
    name = plant if isinstance(plant, str) else plant.name
    print(f"Profile of one 8 s ZD run on {name}, compiled=False (cProfile, {whole:.3f} s):")
    for label, seconds in totals.items():
        print(f"  {seconds:6.3f} s {100 * seconds / whole:5.1f} %  {1e6 * seconds / 16000:5.1f} us/period  {label}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--substeps", type=int, default=1)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args()
    platform = StewartPlatform.default()
    plant = "mujoco" if args.substeps == 1 else etzd.mujoco.plant(substeps=args.substeps)
    raw_engine(platform, args.repeats, args.substeps, round(DURATION / TAU))
    end_to_end(platform, args.repeats, plant)
    if args.profile:
        profile(platform, plant)


if __name__ == "__main__":
    main()
