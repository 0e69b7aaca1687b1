"""Time the public kinematics entry points; prints medians next to the project's targets.

Run as ``PYTHONPATH=src python benchmarks/bench_kinematics.py``.  A script, not a test:
it never asserts on a time.  Every function is called once before timing (numba compiles
on first call, or loads its on-disk cache).
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np

import etzd

TAU = 5e-4  # s, the default control period: spacing of the FK tracking path


def median_per_call(func: Callable[[], object], number: int, repeats: int) -> float:
    """Median over ``repeats`` blocks of the mean time of ``number`` calls, s."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            func()
        times.append((time.perf_counter() - start) / number)
    return statistics.median(times)


def ellipse_path(n: int) -> np.ndarray:
    """Poses (n, 6) along the docs/design.md ellipse task sampled every TAU seconds."""
    t = np.arange(n) * TAU
    s = 2 * np.pi * t / 4.0
    return np.column_stack(
        [
            0.12 * (np.cos(s) - 1),
            0.08 * np.sin(s),
            0.02 * np.sin(s),
            0.05 * np.sin(s),
            0.03 * (1 - np.cos(s)),
            0.08 * np.sin(s),
        ]
    )


def bench_fk_tracking(platform: etzd.StewartPlatform, steps: int, repeats: int) -> tuple[float, float]:
    """Median and 90th percentile of one warm-started FK step (guess = previous pose), s."""
    path = ellipse_path(steps + 1)
    lengths = platform.leg_lengths(path)
    times = []
    for _ in range(repeats):
        for k in range(1, steps + 1):
            guess, target = path[k - 1], lengths[k]
            start = time.perf_counter()
            platform.forward_kinematics(target, guess=guess)
            times.append(time.perf_counter() - start)
    return float(np.median(times)), float(np.percentile(times, 90))


def bench_task_check(platform: etzd.StewartPlatform, task, repeats: int) -> list[tuple[str, str, str, bool | None]]:
    """``check_path`` (poses and twists) and ``check_pose`` over one 8 s task."""
    t = np.arange(16_000) * TAU
    pose, twist = task.sample(t)
    platform.check_path(pose, twist, t)  # compile / load
    full = median_per_call(lambda: platform.check_path(pose, twist, t), number=5, repeats=repeats)
    bare = median_per_call(lambda: platform.check_pose(pose), number=5, repeats=repeats)
    return [
        (f"check_path {task.name}, 16 000", f"{full * 1e3:8.3f} ms (poses and twists)", "<= 3 ms", full <= 3e-3),
        (f"check_pose {task.name}, 16 000", f"{bare * 1e3:8.3f} ms", "(no target)", None),
    ]


def bench_workspace(platform: etzd.StewartPlatform, repeats: int) -> list[tuple[str, str, str, bool | None]]:
    """The workspace check on both tasks and the leg clearance, 16 000 samples each."""
    rows = bench_task_check(platform, etzd.tasks.rhomboid(), repeats)
    rows += bench_task_check(platform, etzd.tasks.ellipse(), repeats)
    pose, _ = etzd.tasks.rhomboid().sample(np.arange(16_000) * TAU)
    platform.leg_clearance(pose)
    clear = median_per_call(lambda: platform.leg_clearance(pose), number=3, repeats=repeats)
    rows.append(("leg_clearance, 16 000 poses", f"{clear * 1e3:8.3f} ms", "(no target)", None))
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=31, help="timed blocks per measurement")
    args = parser.parse_args(argv)

    platform = etzd.StewartPlatform.default()
    rng = np.random.default_rng(0)
    pose = np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.1])
    batch = np.concatenate([rng.uniform(-0.05, 0.05, (10_000, 3)), rng.uniform(-0.15, 0.15, (10_000, 3))], 1)
    guess = pose + 1e-4
    lengths = platform.leg_lengths(pose)
    for kind in ("exact", "paper"):  # compile / load every kernel used below
        platform.jacobian(pose, kind)
        platform.jacobian(batch[:2], kind)
    platform.forward_kinematics(lengths, guess=guess)

    rows = []
    one = median_per_call(lambda: platform.jacobian(pose), number=1000, repeats=args.repeats)
    rows.append(("jacobian, one pose", f"{one * 1e6:8.2f} us", "<= 20 us", one <= 20e-6))
    many = median_per_call(lambda: platform.jacobian(batch), number=5, repeats=args.repeats)
    rows.append(
        (
            "jacobian, 10 000 poses",
            f"{many / 1e4 * 1e6:8.3f} us/pose ({many * 1e3:.2f} ms total)",
            "<= 0.5 us/pose",
            many / 1e4 <= 0.5e-6,
        )
    )
    ll = median_per_call(lambda: platform.leg_lengths(pose), number=1000, repeats=args.repeats)
    rows.append(("leg_lengths, one pose", f"{ll * 1e6:8.2f} us", "(no target)", None))
    fk, fk90 = bench_fk_tracking(platform, steps=2000, repeats=max(1, args.repeats // 10))
    rows.append(
        ("forward_kinematics, warm start", f"{fk * 1e6:8.2f} us (p90 {fk90 * 1e6:.2f} us)", "<= 50 us", fk <= 50e-6)
    )

    rows.extend(bench_workspace(platform, args.repeats))

    print(f"etzd {etzd.__version__}, numpy {np.__version__}, medians of {args.repeats} blocks")
    for name, measured, target, ok in rows:
        verdict = "" if ok is None else ("ok" if ok else "MISSED")
        print(f"  {name:<32} {measured:<40} target {target:<16} {verdict}")


if __name__ == "__main__":
    main()
