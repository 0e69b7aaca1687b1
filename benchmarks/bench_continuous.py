"""The adaptive plant "pose-rk45" and the continuous-time simulation: cost and update counts.

Run: ``python benchmarks/bench_continuous.py`` (after ``pip install .``).  The paper's settings on
its model (plant pose, Jacobian paper, ideal hold, 8 s): rhomboid ETZD lambda 50 gamma 15, ellipse
lambda 100 gamma 25.  Prints, per task: the update counts of the Euler loop, of "pose-rk45" (ode45's
tolerances and tight ones) and of ``simulate_continuous`` (check "sample", and "event" with no dwell
and with a dwell of one period); the RK45 steps per period; and medians of the wall times.
Asserts nothing.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import etzd
from etzd._core import ivp
from etzd._core import layout as L
from etzd._core.jit import ensure_compiled
from etzd.continuous import simulate_continuous
from etzd.plants import rk45_plant

PLATFORM = etzd.StewartPlatform.default()
SETTINGS = {"rhomboid": (50.0, 15.0), "ellipse": (100.0, 25.0)}
TOLERANCES = {"ode45 (1e-3, 1e-6)": (1e-3, 1e-6), "tight (1e-9, 1e-12)": (1e-9, 1e-12)}


def timed(fn, *args, repeats: int = 3, **kwargs):
    """``(fn(*args, **kwargs) or the SimulationError it raised, median wall time in s)``."""
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            out = fn(*args, **kwargs)
        except etzd.SimulationError as exc:
            out = exc
        times.append(time.perf_counter() - start)
    return out, statistics.median(times)


def describe(out) -> str:
    if isinstance(out, etzd.SimulationError):
        return f"stopped: {str(out).split(': ', 1)[1].split(';')[0]} at {str(out).split('t = ')[1].split(' s')[0]} s"
    return f"{out.update_count} updates, MAPE {out.metrics['MAPE']:.4e} m"


def steps_per_period(result, rtol: float, atol: float) -> tuple[float, int, float]:
    """Replay every period of a "pose-rk45" run through the kernel: mean / max accepted steps, mean evaluations."""
    advance = ensure_compiled(ivp.rk45_plant)
    plant = rk45_plant(rtol, atol)
    params, state, out = plant.init(PLATFORM, np.zeros(6), L.KIND_PAPER)
    steps = np.empty(len(result))
    evals = np.empty(len(result))
    for k in range(len(result)):
        state[:] = 0.0
        state[L.PST_POSE : L.PST_POSE + 6] = result.pose_actual[k]
        advance(params, state, k, np.ascontiguousarray(result.u[k]), result.tau, out)
        steps[k], evals[k] = state[L.IVP_STEPS], state[L.IVP_NFEV]
    return float(steps.mean()), int(steps.max()), float(evals.mean())


def main() -> None:
    paper = {"jacobian": "paper", "actuator": "ideal"}
    for task, (lam, gamma) in SETTINGS.items():
        controller = etzd.ETZD(lam, gamma)
        print(f"\n{task}: ETZD lambda {lam:g}, gamma {gamma:g}, plant pose, Jacobian paper, 8 s")
        etzd.simulate(PLATFORM, task, controller, plant="pose", **paper)  # compile, check the path
        out, seconds = timed(etzd.simulate, PLATFORM, task, controller, plant="pose", **paper)
        print(f"  Euler loop (plant pose)        {describe(out):45s} {1e3 * seconds:8.1f} ms")
        for label, (rtol, atol) in TOLERANCES.items():
            plant = rk45_plant(rtol, atol)
            out, seconds = timed(etzd.simulate, PLATFORM, task, controller, plant=plant, **paper)
            mean, most, evals = steps_per_period(out, rtol, atol)
            print(f"  pose-rk45 {label:20s} {describe(out):45s} {1e3 * seconds:8.1f} ms"
                  f"   steps/period {mean:.3f} (max {most}), evaluations {evals:.2f}")  # fmt: skip
        cases = (
            ("sample", {"check": "sample"}, 1),
            ("event", {"check": "event"}, 3),
            ("event, dwell tau", {"check": "event", "min_dwell": 5e-4}, 1),
        )
        for label, (rtol, atol) in TOLERANCES.items():
            for name, options, repeats in cases:
                out, seconds = timed(simulate_continuous, PLATFORM, task, controller, repeats=repeats, plant="pose",
                                     jacobian="paper", rtol=rtol, atol=atol, **options)  # fmt: skip
                print(f"  continuous {name:16s} {label:20s} {describe(out):60s} {seconds:7.2f} s")


if __name__ == "__main__":
    main()
