"""Cost of the Kalman estimator: one 8-s run (16 000 samples) with it against the same run without it.

Run: ``python benchmarks/bench_estimator.py``.  Prints medians of CPU time (process time, which
the other processes on the machine inflate less than wall time) and the ratio; asserts nothing.
The target: a run with the estimator costs at most 1.3x the same run without it.

Runs: plant ``legs``, Jacobian ``exact``, the report's noisy sensor; the threshold trigger with the
feed-forward hold (a sparse run, where the estimator's per-sample work shows most) and ZD; each with
``kalman``, ``kalman-startup`` (its gains computed per sample) and ``kalman`` with the exact prediction.
"""

from __future__ import annotations

import statistics
import sys
import time

import etzd
from etzd.paper.models import NOISE_SENSOR

REPEATS = 7


def cpu_ms(config: etzd.RunConfig) -> float:
    config.run()  # compile / warm the caches
    times = []
    for _ in range(REPEATS):
        start = time.process_time()
        config.run()
        times.append(time.process_time() - start)
    return 1e3 * statistics.median(times)


def main() -> int:
    common = dict(plant="legs", jacobian="exact", sensor=NOISE_SENSOR)
    cases = {
        "threshold (eps 2.5e-6) + feedforward": dict(
            controller="threshold", options=(("epsilon", 2.5e-6),), actuator="feedforward"
        ),
        "ZD + zoh": dict(controller="zd"),
    }
    print(f"median CPU time of one 8-s run over {REPEATS} runs (rhomboid, lambda 50, noisy sensor)")
    for label, fields in cases.items():
        plain = cpu_ms(etzd.RunConfig("rhomboid", lam=50.0, **fields, **common))
        kalman = etzd.RunConfig("rhomboid", lam=50.0, estimator="kalman", **fields, **common)
        with_it = cpu_ms(kalman)
        startup = cpu_ms(etzd.RunConfig("rhomboid", lam=50.0, estimator="kalman-startup", **fields, **common))
        every = cpu_ms_refresh(kalman)
        print(
            f"  {label:<40} without {plain:7.2f} ms   kalman {with_it:7.2f} ms ({with_it / plain:.2f}x, "
            f"target <= 1.3x)   kalman-startup {startup:7.2f} ms ({startup / plain:.2f}x)   "
            f"exact A^-1(r_hat) v (refresh 0) {every:7.2f} ms ({every / plain:.2f}x)"
        )
    return 0


def cpu_ms_refresh(config: etzd.RunConfig) -> float:
    """The same run with ``refresh = 0``: ``A(r_hat)`` factored at every sample."""
    estimator = etzd.Estimator("kalman", config.estimator_gain, config.estimator_bias_gain, refresh=0.0)
    platform = etzd.StewartPlatform.default()

    def run():
        etzd.simulate(
            platform,
            config.task,
            config.build_controller(),
            plant=config.plant,
            jacobian=config.jacobian,
            sensor=config.sensor,
            actuator=config.build_actuator(),
            estimator=estimator,
        )

    run()
    times = []
    for _ in range(REPEATS):
        start = time.process_time()
        run()
        times.append(time.process_time() - start)
    return 1e3 * statistics.median(times)


if __name__ == "__main__":
    sys.exit(main())
