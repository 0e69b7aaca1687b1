"""Time ``etzd reproduce`` at full resolution in a fresh process; print the wall time and the runs.

Run as ``PYTHONPATH=src python benchmarks/bench_reproduce.py [--workers N] [--out DIR]``.
A script, not a test: it never asserts on a time.  The target on a 2-core machine is <= 60 s.
The fresh process includes loading numba's on-disk cache (about 1 s); ``--warm`` runs one short
reproduction first so that the cache exists.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def reproduce(out: Path, extra: list[str]) -> float:
    """Wall time of ``python -m etzd reproduce --out OUT --quiet EXTRA``, s."""
    command = [sys.executable, "-m", "etzd", "reproduce", "--out", str(out), "--quiet", *extra]
    start = time.perf_counter()
    subprocess.run(command, check=True, env=os.environ.copy())
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    parser.add_argument("--out", default=None, help="output folder (default: a temporary one)")
    parser.add_argument("--warm", action="store_true", help="run a short reproduction first (numba cache)")
    args = parser.parse_args()
    extra = [] if args.workers is None else ["--workers", str(args.workers)]
    with tempfile.TemporaryDirectory(prefix="etzd-bench-") as tmp:
        if args.warm:
            reproduce(Path(tmp) / "warm", [*extra, "--duration", "0.05", "--points", "2", "--formats", "png"])
        out = Path(args.out) if args.out else Path(tmp) / "results"
        seconds = reproduce(out, extra)
        log = (out / "timings.log").read_text(encoding="utf-8")
    runs = re.search(r"runs: (\d+) distinct, (\d+) simulated", log)
    print(
        f"etzd reproduce (full resolution, {os.cpu_count()} cores, workers {args.workers or 'all'}): "
        f"{seconds:.1f} s wall"
    )
    if runs:
        print(f"simulated runs: {runs.group(2)} ({runs.group(1)} distinct)")
    print(log.rstrip())
    return 0


if __name__ == "__main__":
    sys.exit(main())
