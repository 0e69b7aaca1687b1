"""Wall time of one 8-s run (16 000 samples): compiled loop vs the simplest per-sample numpy loop.

Run: ``python benchmarks/bench_simulate.py`` (after ``pip install .``).  Prints medians; asserts nothing.
Also: the first call in a fresh process (numba cache load or compilation) and ``etzd run`` end to end.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import etzd  # noqa: E402
from _reference import reference_simulate  # noqa: E402

TARGETS = {"legs": 30.0, "pose": 15.0}


def median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def first_call_seconds(cold: bool) -> float:
    """Import + first run in a fresh process; ``cold`` compiles everything into an empty numba cache."""
    env = dict(os.environ)
    if cold:
        env["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="etzd-numba-")
    code = (
        "import time; t = time.perf_counter(); import etzd; "
        "etzd.simulate(etzd.StewartPlatform.default(), 'rhomboid', etzd.ETZD(50, 15)); "
        "print(time.perf_counter() - t)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return float(proc.stdout)


def cli_seconds() -> float:
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "etzd", "run", "--task", "rhomboid", "--gamma", "15", "--lambda", "50", "--json"],
        capture_output=True,
        check=True,
    )
    return time.perf_counter() - start


def main() -> None:
    platform = etzd.StewartPlatform.default()
    task = etzd.tasks.get("rhomboid")
    print(f"etzd {etzd.__version__}: one 8 s run, 16 000 samples, rhomboid; medians")
    print(f"  first call, empty numba cache (compiles):  {first_call_seconds(True):.2f} s  (target <= 10 s)")
    print(f"  first call, warm numba cache (loads):      {first_call_seconds(False):.2f} s")
    for plant in ("pose", "legs"):
        for make in (lambda: etzd.ZD(50), lambda: etzd.ETZD(50, 15)):
            controller = make()
            etzd.simulate(platform, task, controller, plant=plant)
            fast = median_ms(lambda c=controller, p=plant: etzd.simulate(platform, task, c, plant=p), 15)
            print(
                f"  {controller.name:<4} plant {plant:<4} compiled       {fast:8.1f} ms   (target <= "
                f"{TARGETS[plant]:.0f} ms)"
            )
    for plant in ("pose", "legs"):
        controller = etzd.ETZD(50, 15)
        compiled = median_ms(lambda c=controller, p=plant: etzd.simulate(platform, task, c, plant=p), 15)
        slow = median_ms(lambda p=plant: reference_simulate(platform, task, etzd.ETZD(50, 15), plant=p), 1)
        print(f"  ETZD plant {plant:<4} per-sample numpy loop {slow:8.0f} ms   ratio {slow / compiled:6.0f}x")
    print(f"  etzd run end to end (warm cache): {cli_seconds():.2f} s  (target <= 3 s)")


if __name__ == "__main__":
    main()
