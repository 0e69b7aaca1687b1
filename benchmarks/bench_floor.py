"""The floor under ``etzd reproduce``: the CPU its runs' loops need, and what the loop is made of.

Run as ``python benchmarks/bench_floor.py [--out DIR] [--no-reproduction]`` after ``pip install .``
(numba's cache warm: run it once first).  A script, not a test: it never asserts on a time.

* *a reproduction in one process* (``etzd reproduce --workers 1``): its CPU time, and the CPU spent in
  :func:`etzd.simulate.run_plan` (the loop, its set-up and its result, not the metrics or the store),
  per plant.  On ``cores`` cores no reproduction can take less wall time than that share over the
  cores, whatever else is made faster: the figure to hold against a target (40 s warm on 2 cores
  leaves 80 CPU seconds for everything).
* *the loop's kernels*, per call (median of 20 passes over the 16 000 poses of an 8 s run): the legs
  and the Jacobian (``legs_into``), the 6x6 LU factorisation and solve, and the forward kinematics of
  a pose 1e-7 away.  A paper-model sample costs the plant one ``legs_into``, one LU and two solves, and
  the law one ``legs_into`` and a 6x6 product; leg-length noise adds a forward kinematics.
"""

from __future__ import annotations

import argparse
import collections
import sys
import tempfile
import time

import numpy as np

import etzd
import etzd._config_run as config_run
from bench_kinematics import median_per_call  # this folder is on the path of a script run from it
from etzd._core import kinematics as K
from etzd._core.jit import njit


def reproduction_floor(out: str) -> None:
    """A whole reproduction in this process; the CPU of its run_plan calls per plant."""
    from etzd.cli import main

    original = config_run.run_plan
    spent, runs = collections.Counter(), collections.Counter()

    def timed(plan, *args, **kwargs):
        start = time.process_time()
        try:
            return original(plan, *args, **kwargs)
        finally:
            spent[plan.plant.name] += time.process_time() - start
            runs[plan.plant.name] += 1

    config_run.run_plan = timed
    try:
        start = time.process_time()
        main(["reproduce", "--out", out, "--workers", "1", "--quiet"])
        total = time.process_time() - start
    finally:
        config_run.run_plan = original
    loops = sum(spent.values())
    print(f"a reproduction in one process: {total:.1f} s CPU; run_plan {loops:.1f} s over {sum(runs.values())} runs")
    for name, seconds in spent.most_common():
        print(f"  {name:<10} {seconds:6.1f} s  {runs[name]:5d} runs  {1e3 * seconds / runs[name]:6.2f} ms a run")
    print(f"  floor of the wall time on 2 cores: {loops / 2:.1f} s (run_plan alone, perfectly shared)")


@njit()
def _lu_pass(A, LU, piv):
    bad = 0
    for m in range(A.shape[0]):
        bad += K.lu6_into(A[m], LU, piv)
    return bad


@njit()
def _solve_pass(LU, piv, b, x):
    for m in range(b.shape[0]):
        K.lu6_solve(LU, piv, b[m], x)


def _ns_per_call(fn, calls: int) -> float:
    """ns per kernel call of ``fn``, a pass of ``calls`` calls: the median of 20 passes after one."""
    fn()
    return 1e9 * median_per_call(fn, 1, 20) / calls


def kernels() -> None:
    """Per-call times of the loop's kinematics kernels over the poses of an 8 s run."""
    result = etzd.RunConfig("rhomboid", "etzd", 50.0, 15.0).run()
    model = np.array(result.platform.model)
    poses = np.ascontiguousarray(result.pose_actual)
    n = poses.shape[0]
    lv, lens, A = np.empty((n, 6, 3)), np.empty((n, 6)), np.empty((n, 6, 6))
    until = time.perf_counter() + 1.0  # a second of work first: the first passes of a process run slower
    while time.perf_counter() < until:
        K.batch_legs(model, poses, np.int64(0), lv, lens, A)
    print(f"the loop's kernels, per call (median of 20 passes over {n} poses):")
    for label, kind in (("legs_into, paper Jacobian", 0), ("legs_into, exact Jacobian", 1), ("legs_into, lengths", -1)):
        ns = _ns_per_call(lambda kind=kind: K.batch_legs(model, poses, np.int64(kind), lv, lens, A), n)
        print(f"  {label:<34} {ns:6.1f} ns")
    K.batch_legs(model, poses, np.int64(1), lv, lens, A)
    LU, piv, x = np.empty((6, 6)), np.empty(6), np.empty(6)
    print(f"  {'6x6 LU with partial pivoting':<34} {_ns_per_call(lambda: _lu_pass(A, LU, piv), n):6.1f} ns")
    print(f"  {'6x6 solve from the factors':<34} {_ns_per_call(lambda: _solve_pass(LU, piv, lens, x), n):6.1f} ns")
    guesses, found, iterations = poses + 1e-7, np.empty_like(poses), np.empty(n)
    ns = _ns_per_call(lambda: K.batch_fk(model, lens, guesses, found, iterations), n)
    print(f"  {'forward kinematics, 1e-7 away':<34} {ns:6.1f} ns ({iterations.mean():.1f} Newton iterations)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="the reproduction's output folder (default: a temporary one)")
    parser.add_argument("--no-reproduction", action="store_true", help="the kernels only")
    args = parser.parse_args(argv)
    kernels()
    if not args.no_reproduction:
        if args.out:
            reproduction_floor(args.out)
        else:
            with tempfile.TemporaryDirectory(prefix="etzd-floor-") as folder:
                reproduction_floor(folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
