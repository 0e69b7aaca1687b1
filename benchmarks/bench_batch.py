"""Runs per second of a 2000-run sweep on the local process pool and on a local Dask cluster, and the
overhead of each against the sum of the single runs' times.

Run as ``PYTHONPATH=src python benchmarks/bench_batch.py [--runs 2000] [--duration 8,1] [--workers 2]
[--repeat 3]``.  A script, not a test: it prints and asserts nothing.  Two cases by default: the
paper's 8 s runs (16 000 samples, ~10 ms each on plant "pose"), and 1 s runs (~1.3 ms each), the
hardest case for scheduling overhead, where a fixed cost per sweep weighs most.  Overhead is
``wall * workers / sum(single-run times) - 1``: the share of the workers' time not spent simulating
(process start, scheduling, transfer, imbalance at the end, and CPU contention: two processes on this
machine's two logical cores each run slower than one alone, which this measure counts as
overhead).  "vs worker time" divides by the runs' times as the workers measured them instead, which
leaves contention out.  Target: Dask within 10% of the local pool.
Both executors are warmed up first (worker processes started, numba's cache loaded); the pool and
Dask alternate, ``--repeat`` sweeps each, and the medians are compared.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import time

from etzd.batch import Runner, Study, dask_executor, sweep_configs


def configs(runs: int, duration: float) -> list:
    lambdas = [float(v) for v in range(1, runs // 2 + 1)]
    common = {"duration": duration, "plant": "pose", "jacobian": "paper"}
    return sweep_configs("rhomboid", ["zd", "etzd"], "lambda", lambdas, None, 15.0, **common)


def single_times(specs: list) -> list[float]:
    specs[0].run()  # compile / load the kernels
    times = []
    for spec in specs:
        start = time.perf_counter()
        spec.run()
        times.append(time.perf_counter() - start)
    return times


def cpu_seconds() -> float:
    """Processor seconds of this process, its finished children and its live descendants (psutil)."""
    import psutil  # a dependency of distributed

    used = sum(sum(resource.getrusage(who)[:2]) for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    for child in psutil.Process().children(recursive=True):
        try:
            times = child.cpu_times()
        except psutil.Error:
            continue
        used += times.user + times.system
    return used


def timed(specs: list, **run) -> tuple[float, float, Runner]:
    """Wall and CPU seconds of one sweep, and its runner."""
    runner = Runner(progress=False, **run)
    start, cpu = time.perf_counter(), cpu_seconds()
    Study(specs).run_on(runner)
    return time.perf_counter() - start, cpu_seconds() - cpu, runner


def report(name: str, wall: float, cpu: float, runner: Runner, total: float, workers: int, count: int) -> None:
    sizes = runner.chunks.sizes
    overhead = wall * workers / total - 1.0
    own = wall * workers / runner.chunks.run_seconds - 1.0
    print(
        f"{name:<22} {wall:7.2f} s  {count / wall:8.1f} runs/s  CPU {cpu:6.2f} s  overhead {100 * overhead:6.1f}% "
        f"(vs worker time {100 * own:5.1f}%)  "
        f"chunks {len(sizes)} (median {statistics.median(sizes):.0f} runs, max {max(sizes)}), "
        f"retries {runner.chunks.retries}"
    )


def measure(duration: float, args: argparse.Namespace) -> None:
    """The pool and Dask in turn, ``args.repeat`` sweeps each, of ``args.runs`` runs of ``duration``."""
    specs = configs(args.runs, duration)
    times = single_times(specs)
    total = sum(times)
    print(
        f"{len(specs)} runs of {duration:g} s: single runs sum {total:.2f} s "
        f"(median {1e3 * statistics.median(times):.2f} ms), serial {len(specs) / total:.1f} runs/s"
    )
    walls: dict[str, list[float]] = {"pool": [], "dask": []}
    cpus: dict[str, list[float]] = {"pool": [], "dask": []}
    timed(specs[:40], workers=args.workers)  # warm-up: fork, kernels
    for _ in range(args.repeat):
        wall, cpu, runner = timed(specs, workers=args.workers)
        report(f"local pool ({args.workers})", wall, cpu, runner, total, args.workers, len(specs))
        walls["pool"].append(wall)
        cpus["pool"].append(cpu)
        # A fresh cluster each time, closed before the pool's next sweep (an idle cluster costs CPU).
        with dask_executor(cluster=f"local:{args.workers}") as executor:
            timed(specs[:40], executor=executor)  # warm-up: worker imports, numba's cache
            wall, cpu, runner = timed(specs, executor=executor)
        report(f"Dask local:{args.workers}", wall, cpu, runner, total, args.workers, len(specs))
        walls["dask"].append(wall)
        cpus["dask"].append(cpu)
    wall = {k: statistics.median(v) for k, v in walls.items()}
    cpu = {k: statistics.median(v) for k, v in cpus.items()}
    print(
        f"medians of {args.repeat}: local pool {wall['pool']:.2f} s ({len(specs) / wall['pool']:.1f} runs/s, "
        f"CPU {cpu['pool']:.2f} s), Dask {wall['dask']:.2f} s ({len(specs) / wall['dask']:.1f} runs/s, "
        f"CPU {cpu['dask']:.2f} s)"
    )
    print(
        f"{duration:g} s runs, Dask / local pool: wall time {wall['dask'] / wall['pool']:.3f}, "
        f"CPU time {cpu['dask'] / cpu['pool']:.3f}\n"
    )


def _durations(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a comma list of seconds, got {text!r}") from None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument(
        "--duration", type=_durations, default=[8.0, 1.0], help="simulated time per run, s; a comma list (8,1)"
    )
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--repeat", type=int, default=3, help="sweeps per executor, taken in turn")
    args = parser.parse_args()
    for duration in args.duration:
        measure(duration, args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
