"""Time ``etzd reproduce`` at full resolution, cold and warm, next to a baseline commit, in one run.

Run as ``python benchmarks/bench_reproduce.py [--baseline REV] [--workers N] [--no-baseline]``
from a clone (the baseline is checked out from its git history into a temporary folder; default
``50924ea``, the commit before the reproduction was made fast).  Each tree reproduces twice into a
fresh output folder, in a fresh process: *cold*, numba compiling into an empty cache
(``NUMBA_CACHE_DIR`` a new folder), then *warm*, with the cache the cold run left.  Printed: per
experiment and in total, the wall time, the CPU time (user + sys of this process and its worker
processes) and the runs simulated.  The row
*parent* is the parent process's share: its wall time outside the runner's batches (the pool
waiting for it) and its own CPU time.  A script, not a test: it never asserts on a time.  The
targets on a 2-core machine: <= 60 s cold, <= 40 s warm.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "50924ea"

# Runs in the measured process: times every experiment of one reproduction (wall, CPU of the process
# and of its waited-for workers, runs simulated) by wrapping etzd.paper.reproduce's run_one and the
# runner's traces; both exist in the baseline too.
DRIVER = r"""
import json, resource, sys, time
import etzd.paper
R = sys.modules["etzd.paper.reproduce"]  # the module (the package's name "reproduce" is its function)

def cpu():
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime

def own_cpu():
    a = resource.getrusage(resource.RUSAGE_SELF)
    return a.ru_utime + a.ru_stime

rows = {}

def timed(name, func):
    def wrapper(*args, **kwargs):
        runner = kwargs.get("runner") or getattr(args[-1], "runner", None) or args[0]
        wall, c, runs = time.perf_counter(), cpu(), runner.simulated
        out = func(*args, **kwargs)
        key = name if isinstance(name, str) else name(args)
        rows.setdefault(key, (time.perf_counter() - wall, cpu() - c, runner.simulated - runs))
        return out
    return wrapper

R.run_one = timed(lambda args: args[0], R.run_one)
R.Runner.traces = timed("traces", R.Runner.traces)
simulating = []
close = R.Runner.close
def closed(self):
    simulating.append(self.seconds)
    return close(self)
R.Runner.close = closed
start, c0, own0 = time.perf_counter(), cpu(), own_cpu()
workers = None if sys.argv[2] == "all" else int(sys.argv[2])
rep = R.reproduce(sys.argv[1], workers=workers, progress=False, **json.loads(sys.argv[3]))
rows["total"] = (time.perf_counter() - start, cpu() - c0, rep.simulated)
# the parent alone: its wall time outside the runner's batches, its own CPU time (workers excluded)
outside = rows["total"][0] - simulating[0] if simulating else float("nan")
rows["parent"] = (outside, own_cpu() - own0, rep.simulated)
print("ETZD-BENCH " + json.dumps(rows))
"""


def measure(src: Path, out: Path, cache: Path, workers: str, options: dict) -> dict:
    """``{experiment: (wall s, CPU s, runs)}`` of one reproduction of the tree ``src`` (fresh process)."""
    env = {**os.environ, "PYTHONPATH": str(src), "NUMBA_CACHE_DIR": str(cache)}
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, str(out), workers, json.dumps(options)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"reproduction of {src} failed:\n{proc.stderr[-2000:]}")
    line = next(x for x in proc.stdout.splitlines() if x.startswith("ETZD-BENCH "))
    rows = json.loads(line.removeprefix("ETZD-BENCH "))
    rows["process"] = (time.perf_counter() - start, rows["total"][1], rows["total"][2])  # with start-up
    return rows


def checkout(rev: str, into: Path) -> Path:
    """The tree of ``rev`` (this clone's history) in ``into``; returns its ``src`` folder."""
    subprocess.run(["git", "clone", "-q", "--no-checkout", str(ROOT), str(into)], check=True)
    subprocess.run(["git", "-C", str(into), "checkout", "-q", rev], check=True)
    return into / "src"


def table(columns: dict[str, dict]) -> str:
    """One line per experiment: wall / CPU / runs of every column."""
    names = list(dict.fromkeys(name for rows in columns.values() for name in rows))
    names = [n for n in names if n not in ("total", "parent", "process")] + ["total", "parent", "process"]
    head = f"{'':<16}" + "".join(f"{label:>30}" for label in columns)
    sub = f"{'experiment':<16}" + "".join(f"{'wall s':>10}{'CPU s':>10}{'runs':>10}" for _ in columns)
    lines = [head, sub]
    for name in names:
        cells = []
        for rows in columns.values():
            wall, cpu, runs = rows.get(name, (None, None, None))
            cells.append("".join(f"{'-':>10}" * 3) if wall is None else f"{wall:10.2f}{cpu:10.2f}{runs:10d}")
        lines.append(f"{name:<16}" + "".join(cells))
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=BASELINE, help=f"the commit to compare with (default {BASELINE})")
    parser.add_argument("--no-baseline", action="store_true", help="measure this tree only")
    parser.add_argument("--workers", default="all", help="worker processes (default: all cores)")
    parser.add_argument("--duration", type=float, default=None, help="simulated time, s (a quick check only)")
    parser.add_argument("--points", type=int, default=None, help="points of every grid (a quick check only)")
    args = parser.parse_args()
    options = {k: v for k, v in (("duration", args.duration), ("points", args.points)) if v is not None}
    trees = {"this tree": ROOT / "src"}
    with tempfile.TemporaryDirectory(prefix="etzd-bench-") as tmp:
        tmp = Path(tmp)
        if not args.no_baseline:
            trees = {args.baseline: checkout(args.baseline, tmp / "baseline"), **trees}
        columns = {}
        for label, src in trees.items():
            cache = tmp / f"numba-{len(columns)}"
            for state in ("cold", "warm"):
                out = tmp / f"out-{len(columns)}"
                columns[f"{label}, {state}"] = measure(src, out, cache, args.workers, options)
                print(f"{label}, {state}: {columns[f'{label}, {state}']['total'][0]:.1f} s", file=sys.stderr)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    scope = f"options {options}" if options else "full resolution"
    print(f"etzd reproduce, {scope}, {os.cpu_count()} cores, workers {args.workers}; load average {load:.1f}")
    print("'process': the whole process, start-up and imports included; CPU: user + sys, workers included")
    print("'parent': wall time outside the runner's batches (the pool idle), CPU of the parent alone")
    print(table(columns))
    return 0


if __name__ == "__main__":
    sys.exit(main())
