"""What the machine itself allows a 2 kHz loop, without etzd: wake-up lateness and stolen time.

Run: ``python benchmarks/bench_realtime_host.py [--seconds 8] [--rt-priority N] [--rounds 2]``.  A loop
like ``cyclictest``'s: sleep until 50 us before each 0.5 ms deadline, spin on ``time.perf_counter_ns``
for the rest, and record how late each period started; nothing else runs in it (no packets, no
kernels, the garbage collector off).  Alongside, the CPU time the hypervisor gave other guests while
this one wanted it (``steal`` of ``/proc/stat``, in ticks of 10 ms; 0 on bare metal).  A period this
loop starts milliseconds late, the real-time runner starts late too, whatever its policy: the figures
bound what :mod:`etzd.realtime` can reach on this machine.  Prints figures, asserts nothing.
"""

from __future__ import annotations

import argparse
import gc
import os
import time

import numpy as np

PERIOD_NS = 500_000
SPIN_NS = 50_000


def steal_ticks() -> int | None:
    """The machine's stolen time so far, ticks (None where /proc/stat does not say)."""
    try:
        with open("/proc/stat") as stat:
            fields = stat.readline().split()
    except OSError:
        return None
    return int(fields[8]) if len(fields) > 8 else None


def one_round(periods: int) -> np.ndarray:
    """How late each of ``periods`` periods started, ns."""
    late = np.zeros(periods, dtype=np.int64)
    t0 = time.perf_counter_ns() + PERIOD_NS
    for k in range(periods):
        due = t0 + k * PERIOD_NS
        remaining = due - time.perf_counter_ns()
        if remaining > SPIN_NS:
            time.sleep((remaining - SPIN_NS) * 1e-9)
        now = time.perf_counter_ns()
        while now < due:
            now = time.perf_counter_ns()
        late[k] = now - due
    return late


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=8.0, help="s a round (default 8)")
    parser.add_argument("--rounds", type=int, default=2, help="rounds (default 2)")
    parser.add_argument("--rt-priority", type=int, default=0, help="SCHED_FIFO priority (0: normal scheduling)")
    args = parser.parse_args()
    if args.rt_priority:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
    periods = round(args.seconds * 1e9 / PERIOD_NS)
    print(
        f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores; SCHED_FIFO "
        f"priority {args.rt_priority or 'none'}; {periods} periods of {PERIOD_NS / 1e6:g} ms a round"
    )
    gc.disable()
    for r in range(args.rounds):
        before, cpu0 = steal_ticks(), time.process_time()
        late = one_round(periods) * 1e-3  # us
        after, cpu = steal_ticks(), time.process_time() - cpu0
        stolen = "unknown" if before is None or after is None else f"{(after - before) * 10} ms"
        over = int((late > 500).sum())
        print(
            f"round {r + 1}: late p50 {np.percentile(late, 50):.1f} / p99 {np.percentile(late, 99):.1f} / max "
            f"{late.max():.0f} us; periods over 0.5 ms late {over} ({100 * over / periods:.2f}%), over 1 ms "
            f"{int((late > 1000).sum())}; stolen from the machine {stolen}; CPU {cpu:.2f} s"
        )
    gc.enable()


if __name__ == "__main__":
    main()
