"""Deadline misses of the real-time loop under normal scheduling: what helps without SCHED_FIFO.

Run: ``python benchmarks/bench_realtime_sched.py [--duration 4] [--rounds 2]``.  Each variant runs
ZD (lambda 50) on the rhomboid against the in-process hexapod on the wall clock, tau = 0.5 ms, in a
child process of its own (so that its scheduling does not leak), the variants in turn, ``--rounds``
times, so that the machine's changing load falls on all of them alike.  It prints per run the
deadline misses, the wake-up jitter p99, the compute time p99 and the child's CPU time (user +
system); the load average first.  Asserts nothing.

The variants: the default (sleep, then spin the last 200 us); sleep only (spin 0); spin 450 us of
the 500; pinned to one core (``os.sched_setaffinity``); ``nice -10`` (a larger share of the CPU
under the normal scheduler; needs the privilege, or an RLIMIT_NICE); SCHED_FIFO priority 10 (the
reference; needs the privilege, or an RLIMIT_RTPRIO of 10 or more); SCHED_RR (the same limit);
SCHED_BATCH (no privilege: the scheduler treats the loop as a batch job).  Every variant runs with
the garbage collector paused and the timer slack at 1 ns, as every real-time run does.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import resource
import subprocess
import sys

VARIANTS = {
    "default (spin 200 us)": {"spin_us": 200},
    "sleep only (spin 0)": {"spin_us": 0},
    "spin 50 us": {"spin_us": 50},
    "spin 450 us": {"spin_us": 450},
    "pinned to one core": {"spin_us": 200, "cpu": -1},
    "nice -10": {"spin_us": 200, "nice": -10},
    "SCHED_FIFO 10": {"spin_us": 200, "fifo": 10},
    "SCHED_FIFO 10 + spin 50 us": {"spin_us": 50, "fifo": 10},
    "SCHED_FIFO 10 + sleep only": {"spin_us": 0, "fifo": 10},
    "nice -10 + sleep only": {"spin_us": 0, "nice": -10},
    "slice 0.1 ms + sleep only": {"spin_us": 0, "slice_us": 100},
    "slice 0.1 ms + spin 50 us": {"spin_us": 50, "slice_us": 100},
    "SCHED_RR 10 + spin 50 us": {"spin_us": 50, "rr": 10},
    "SCHED_BATCH + sleep only": {"spin_us": 0, "batch": True},
}


class _SchedAttr(ctypes.Structure):
    _fields_ = [("size", ctypes.c_uint32), ("sched_policy", ctypes.c_uint32), ("sched_flags", ctypes.c_uint64),
                ("sched_nice", ctypes.c_int32), ("sched_priority", ctypes.c_uint32),
                ("sched_runtime", ctypes.c_uint64), ("sched_deadline", ctypes.c_uint64),
                ("sched_period", ctypes.c_uint64), ("sched_util_min", ctypes.c_uint32),
                ("sched_util_max", ctypes.c_uint32)]  # fmt: skip


_SYS_SCHED_SETATTR = {"x86_64": 314, "aarch64": 274}


def set_slice(runtime_ns: int) -> None:
    """Ask the normal scheduler (EEVDF, Linux >= 6.12) for a slice of ``runtime_ns`` (sched_setattr's
    ``sched_runtime`` under SCHED_OTHER; no privilege needed): a shorter slice, an earlier deadline."""
    attr = _SchedAttr(size=ctypes.sizeof(_SchedAttr), sched_policy=os.SCHED_OTHER, sched_runtime=runtime_ns)
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.syscall(_SYS_SCHED_SETATTR[os.uname().machine], 0, ctypes.byref(attr), 0) != 0:
        raise OSError(ctypes.get_errno(), "sched_setattr refused")


def child(variant: dict, duration: float) -> None:
    """One run under ``variant``; prints one JSON line."""
    if "cpu" in variant:
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[variant["cpu"]]})
    if "nice" in variant:
        os.nice(variant["nice"])
    if "slice_us" in variant:
        set_slice(variant["slice_us"] * 1000)
    if "fifo" in variant:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(variant["fifo"]))
    if "rr" in variant:
        os.sched_setscheduler(0, os.SCHED_RR, os.sched_param(variant["rr"]))
    if "batch" in variant:
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
    import etzd
    from etzd.realtime import SimulatedHexapod, WallClock, run_realtime

    clock = WallClock(variant["spin_us"] * 1000)
    result = run_realtime(etzd.StewartPlatform.default(), "rhomboid", etzd.ZD(50), SimulatedHexapod(clock),
                          duration=duration, clock=clock)  # fmt: skip
    t = result.timing.summary()
    usage = resource.getrusage(resource.RUSAGE_SELF)
    print(json.dumps({"misses": t["deadline_misses"], "periods": t["periods"], "jitter_p99_us": t["jitter_p99_us"],
                      "compute_p99_us": t["compute_p99_us"], "cpu_s": usage.ru_utime + usage.ru_stime}))  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=4.0, help="s per run (default 4)")
    parser.add_argument("--rounds", type=int, default=2, help="runs of each variant (default 2)")
    parser.add_argument("--variants", help=f"comma-separated, of: {'; '.join(VARIANTS)} (default all)")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(VARIANTS[args.child], args.duration)
        return
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores")
    names = list(VARIANTS) if not args.variants else args.variants.split(",")
    for round_ in range(args.rounds):
        for name in names:
            done = subprocess.run([sys.executable, __file__, "--child", name, "--duration", str(args.duration)],
                                  capture_output=True, text=True, timeout=600)  # fmt: skip
            if done.returncode != 0:
                print(f"round {round_ + 1} {name:27s} failed: {done.stderr.strip().splitlines()[-1:]}")
                continue
            r = json.loads(done.stdout.strip().splitlines()[-1])
            print(f"round {round_ + 1} {name:27s} misses {100 * r['misses'] / r['periods']:6.2f}%  jitter p99 "
                  f"{r['jitter_p99_us']:8.1f} us  compute p99 {r['compute_p99_us']:7.1f} us  CPU {r['cpu_s']:.2f} s "
                  f"(load {os.getloadavg()[0]:.1f})")  # fmt: skip


if __name__ == "__main__":
    main()
