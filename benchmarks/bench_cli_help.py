"""Time ``etzd --help`` and every ``etzd <command> --help`` (target: each at most 0.3 s).

Each is run ``--repeat`` times as a fresh process (``python -m etzd``, as the console script
does); prints the median wall time and the median CPU time (user + sys of the child), since wall
times on a shared machine are inflated by the other processes.

    python benchmarks/bench_cli_help.py [--repeat 7]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import time

COMMANDS = ["", "describe", "tasks", "list", "run", "sweep", "reproduce", "pareto", "animate", "mujoco-model"]
TARGET = 0.3


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def measure(command: str, repeat: int, argv: list[str] | None = None) -> tuple[float, float]:
    argv = argv or [sys.executable, "-m", "etzd", *([command] if command else []), "--help"]
    walls, cpus = [], []
    for _ in range(repeat):
        cpu, start = _child_cpu(), time.perf_counter()
        subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
        walls.append(time.perf_counter() - start)
        cpus.append(_child_cpu() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    print(f"{'command':<28} {'wall (median)':>14} {'CPU (median)':>13}  target {TARGET} s")
    wall, cpu = measure("", args.repeat, [sys.executable, "-c", "pass"])
    print(f"{'python -c pass (baseline)':<28} {wall:>12.3f} s {cpu:>11.3f} s")
    for command in COMMANDS:
        wall, cpu = measure(command, args.repeat)
        flag = "" if wall <= TARGET else "  (over the target)"
        print(f"{('etzd ' + command).strip() + ' --help':<28} {wall:>12.3f} s {cpu:>11.3f} s{flag}")


if __name__ == "__main__":
    main()
