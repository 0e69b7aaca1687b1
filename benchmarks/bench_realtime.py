"""The real-time loop over UDP on 127.0.0.1 against its targets; prints figures, asserts nothing.

Run: ``python benchmarks/bench_realtime.py [--duration 8] [--rt-priority N]`` (after ``pip install .``).
``--rt-priority N`` runs both sides under SCHED_FIFO (needs the privilege); wall-clock figures
depend on the machine's load, printed first.  The cases (tau = 0.5 ms, the rhomboid, plant legs):

1. ZD over UDP (the controller in this process, ``etzd serve`` in a child): deadline misses, p99
   wake-up jitter, compute time, update packets sent and received, tracking against
   :func:`etzd.simulate` of the same configuration;
2. threshold (epsilon 5e-6) + feed-forward: its packets against ZD's;
3. the fuzzing client (24 kinds of bad packet, one per period) and a flood of 1e5 packets/s from
   another socket for 2 s, during a ZD run: both loops' misses and jitter, bad packets counted;
4. ``kill -9`` of ``etzd control`` mid-run: the time from the last valid packet to legs at rest
   (watchdog 50 ms), the legs within their stroke;
5. ``kill -9`` of ``etzd serve`` mid-run: the controller's exit, its one line, the samples kept;
6. ZD under the controller's stalls (1, 3, 9 ms, every second), with the zero-order, first-order and
   feed-forward holds: in process on a stalled ``SimulatedClock``, and over UDP;
7. SIGTERM to ``etzd serve`` mid-run: the legs' ramp to rest, the server's exit.

``--cases`` picks some; ``--flood-rate`` and ``--flood-processes`` set the flood, ``--fuzz-hold`` the fuzz
case's hold; ``--keep DIR`` saves each run's arrays (its error and its offline twin's, the commands, the
timing) as ``DIR/<case>.npz``, to find out where a run's error came from.
"""

from __future__ import annotations

import argparse
import os
import resource
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import etzd
from etzd.realtime import (
    HardwareError,
    RealtimeError,
    SimulatedClock,
    SimulatedHexapod,
    UdpHexapod,
    WallClock,
    read_key,
    run_realtime,
)
from etzd.realtime._fuzz import BAD_KINDS, FuzzingHexapod
from etzd.realtime._procs import drive_process, read_line, session_summary
from etzd.realtime.keys import new_key

PLATFORM = etzd.StewartPlatform.default()


def cpu_seconds() -> tuple[float, float]:
    """(this process, its waited-for children) user + system CPU seconds."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, kids.ru_utime + kids.ru_stime


def rt_args(priority: int) -> list[str]:
    return ["--rt-priority", str(priority)] if priority else []


def over_udp(key_file, priority, controller, actuator, duration, hardware_class=UdpHexapod, flood_seconds=0.0,
             flood_rate=1e5, flood_processes=1):  # fmt: skip
    """One run against a child ``etzd serve``; (result, the drive's summary, flood count, cpu)."""
    cpu0 = cpu_seconds()
    flooded = (0, 1.0)
    with drive_process(key_file, "--sessions", "1", *rt_args(priority)) as (server, port):
        flood = None
        kwargs = {}
        if flood_seconds:
            flood = subprocess.Popen(
                [sys.executable, "-c", f"from etzd.realtime._flood import flood_main; flood_main('127.0.0.1', "
                 f"{port}, {flood_rate}, {int(flood_rate * flood_seconds)}, {flood_seconds}, {flood_processes}, "
                 f"{max(priority - 1, 1) if priority else 0})"],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
            )  # fmt: skip
            read_line(flood, 60, "ready")

            def go():
                flood.stdin.write("go\n")
                flood.stdin.flush()

            # mid-run: half a second after START
            kwargs["on_start"] = lambda: threading.Timer(0.5, go).start()
        hardware = hardware_class(("127.0.0.1", port), read_key(key_file), **kwargs)
        try:
            result = realtime_run(PLATFORM, "rhomboid", controller, hardware, duration=duration, actuator=actuator,
                                  clock=WallClock())  # fmt: skip
            if flood is not None:
                flooded, taken = flood.communicate(timeout=60)[0].split()
                flooded = (int(flooded), float(taken))
        finally:
            hardware.close()
            if flood is not None:
                flood.kill()
                flood.wait(timeout=10)
        summary = session_summary(server, 30)
    cpu1 = cpu_seconds()
    return result, summary, flooded, (cpu1[0] - cpu0[0], cpu1[1] - cpu0[1]), hardware


def realtime_run(*args, **kwargs):
    """:func:`run_realtime`, or the samples kept when it stopped early (said on stdout)."""
    try:
        return run_realtime(*args, **kwargs)
    except RealtimeError as exc:
        print(f"  the run stopped early: {exc}")
        return exc.result
    except HardwareError as exc:  # before the first sample
        print(f"  the run did not start: {exc}")
        return None


#: where --keep DIR saves each run's arrays (None: nowhere)
KEEP: list[Path] = []


def keep(name, result, offline) -> None:
    """The run's arrays, its offline twin's error and its timing, as ``DIR/<name>.npz`` (``--keep``)."""
    if not KEEP:
        return
    stem = "-".join("".join(c if c.isalnum() or c == "." else " " for c in name).split())[:60]
    t = result.timing
    np.savez_compressed(KEEP[0] / f"{stem}.npz", error=result.error, offline_error=offline.error, u=result.u,
                        u_applied=result.u_applied, updated=result.updated, jitter=t.jitter, compute=t.compute,
                        lag=t.lag)  # fmt: skip


def report_run(name, result, summary, offline, cpu):
    if result is None or len(result) < 2:
        print(f"\n{name}: stopped after {0 if result is None else len(result)} periods; no figures")
        return
    t = result.timing.summary()
    m = result.metrics
    # the same configuration simulated offline over the same samples (all of them, unless the run stopped)
    offline = etzd.simulate(PLATFORM, "rhomboid", offline[0], duration=len(result) * result.tau, actuator=offline[1])
    o = offline.metrics
    keep(name, result, offline)
    print(f"\n{name}: {len(result)} periods of {result.tau * 1e3:g} ms")
    print(
        f"  controller: deadline misses {t['deadline_misses']} ({100 * t['miss_fraction']:.2f}%), wake-up jitter "
        f"p50 {t['jitter_p50_us']:.1f} / p99 {t['jitter_p99_us']:.1f} / max {t['jitter_max_us']:.0f} us, compute "
        f"p50 {t['compute_p50_us']:.0f} / p99 {t['compute_p99_us']:.0f} us, stale readings {t['stale_readings']}"
    )
    print(
        f"  drive:      deadline misses {summary['deadline_misses']} "
        f"({100 * summary['deadline_misses'] / max(summary['steps'], 1):.2f}%), wake-up jitter p99 "
        f"{summary['jitter_p99_us']:.1f} / max {summary['jitter_max_us']:.0f} us, late updates "
        f"{summary['late_updates']}"
    )
    print(
        f"  packets: updates {result.update_count}, update packets sent {t['packets_sent']}, received by the drive "
        f"{summary['updates_received']}; other packets {t['other_packets']}, bytes sent {t['bytes_sent']}"
    )
    print(
        f"  tracking: MAPE {m['MAPE']:.3e} m (offline {o['MAPE']:.3e}, x{m['MAPE'] / o['MAPE']:.2f}), "
        f"MAOE {m['MAOE']:.3e} rad (offline {o['MAOE']:.3e}, x{m['MAOE'] / o['MAOE']:.2f}); offline updates "
        f"{offline.update_count}"
    )
    print(f"  CPU: controller {cpu[0]:.2f} s, drive {cpu[1]:.2f} s (user + system)")


def report_windows(result, hold: str, windows: dict) -> None:
    """Tracking against offline, late applications and the worst wake-up in each time window of a ZD run."""
    offline = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=len(result) * result.tau, actuator=hold)
    e, o = np.abs(result.error), np.abs(offline.error)
    # ZD updates every sample: the legs apply its command (to rounding, through a feed-forward hold) unless it
    # came late (or a limit cut it)
    late = np.any(np.abs(result.u_applied - result.u) > 1e-12, axis=1)
    t = result.timing
    for name, (start, end) in windows.items():
        rows = slice(round(start / result.tau), round(end / result.tau))
        print(
            f"  {name} ({start:g}-{end:g} s): MAPE x{e[rows, :3].max() / o[rows, :3].max():.2f}, MAOE "
            f"x{e[rows, 3:].max() / o[rows, 3:].max():.2f} of offline there; updates applied late "
            f"{int(late[rows].sum())}, stale readings {int(np.count_nonzero(t.lag[rows]))}, the controller's "
            f"worst wake-up {t.jitter[rows].max() * 1e3:.2f} ms late"
        )


def kill_controller(key_file, priority, tmp: Path) -> None:
    with drive_process(key_file, "--sessions", "1", "--watchdog", "50", *rt_args(priority)) as (server, port):
        control = subprocess.Popen(
            [sys.executable, "-m", "etzd", "control", "--connect", f"127.0.0.1:{port}", "--key", str(key_file),
             "--task", "ellipse", "--controller", "zd", "--lambda", "100", *rt_args(priority)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            read_line(server, 120, "session ")
            time.sleep(2.0)
            control.send_signal(signal.SIGKILL)
            control.wait(timeout=10)
        finally:
            control.kill()
            control.wait(timeout=10)
        summary = session_summary(server, 30)
    print(
        f"\nkill -9 of etzd control (watchdog 50 ms): session end {summary['end']!r}, legs at rest "
        f"{summary['still_ms_after_last_valid']:.1f} ms after the last valid packet, legs still "
        f"{summary['legs_still']}, within stroke {summary['within_stroke']}, after {summary['steps']} steps"
    )


def kill_server(key_file, priority, tmp: Path) -> None:
    out = tmp / "killed"
    with drive_process(key_file, "--sessions", "1", *rt_args(priority)) as (server, port):
        control = subprocess.Popen(
            [sys.executable, "-m", "etzd", "control", "--connect", f"127.0.0.1:{port}", "--key", str(key_file),
             "--task", "rhomboid", "--controller", "zd", "--out", str(out), *rt_args(priority)],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )  # fmt: skip
        try:
            read_line(server, 120, "session ")
            time.sleep(2.0)
            killed = time.monotonic()
            server.send_signal(signal.SIGKILL)
            _, stderr = control.communicate(timeout=120)
            ended = time.monotonic() - killed
        finally:
            control.kill()
            control.wait(timeout=10)
    rows = sum(1 for _ in open(out / "rhomboid_zd.csv")) - 1 if (out / "rhomboid_zd.csv").exists() else 0
    lines = stderr.strip().splitlines()
    print(
        f"\nkill -9 of etzd serve: etzd control exited {control.returncode} {ended * 1e3:.0f} ms later (its "
        f"exit includes writing the figures), {len(lines)} line on stderr, {rows} samples kept in {out.name}/:"
    )
    print(f"  {lines[0] if lines else '(none)'}")


def case_zd(args, key_file, tmp, figures) -> None:
    result, summary, _, cpu, _ = over_udp(key_file, args.rt_priority, etzd.ZD(50), "zoh", args.duration)
    report_run("ZD (lambda 50), zoh", result, summary, (etzd.ZD(50), "zoh"), cpu)
    figures["zd_packets"] = result.timing.counts["packets_sent"] if result is not None else 0


def case_threshold(args, key_file, tmp, figures) -> None:
    threshold = etzd.ThresholdZD(50, epsilon=5e-6)
    zd_offline = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=args.duration)
    offline = etzd.simulate(PLATFORM, "rhomboid", threshold, duration=args.duration, actuator="feedforward")
    result, summary, _, cpu, _ = over_udp(key_file, args.rt_priority, threshold, "feedforward", args.duration)
    report_run("threshold (epsilon 5e-6) + feedforward", result, summary, (threshold, "feedforward"), cpu)
    packets = result.timing.counts["packets_sent"] if result is not None else 0
    zd_packets = figures.get("zd_packets", zd_offline.update_count)
    print(
        f"  packets against ZD's: {packets} / {zd_packets} = {100 * packets / max(zd_packets, 1):.2f}% "
        f"(offline {100 * offline.update_count / zd_offline.update_count:.2f}%)"
    )


def case_fuzz(args, key_file, tmp, figures) -> None:
    hold = args.fuzz_hold
    result, summary, flooded, cpu, hardware = over_udp(
        key_file, args.rt_priority, etzd.ZD(50), hold, args.duration, FuzzingHexapod, flood_seconds=2.0,
        flood_rate=args.flood_rate, flood_processes=args.flood_processes,
    )  # fmt: skip
    report_run(f"ZD ({hold}) with the fuzzing client and a flood", result, summary, (etzd.ZD(50), hold), cpu)
    if result is not None and len(result) > 1:
        report_windows(result, hold, {"before the flood": (0.0, 0.5), "during the flood": (0.5, 2.5),
                                "after it": (2.5, len(result) * result.tau)})  # fmt: skip
    counted = sum(summary["rejected"].values())
    nonzero = {k: v for k, v in summary["rejected"].items() if v}
    expected = hardware.bad_sent + flooded[0]
    print(
        f"  bad packets: {hardware.bad_sent} of {len(BAD_KINDS)} kinds ({len(hardware.expected)} reasons) from the "
        f"controller's socket, {flooded[0]} flooded in {flooded[1]:.2f} s ({flooded[0] / flooded[1]:.0f}/s from "
        f"{args.flood_processes} process(es)); the drive counted {counted} of {expected}; per reason as expected: "
        f"{nonzero == {**hardware.expected, 'sender': flooded[0]}}"
    )
    print(
        f"  the flood at the drive: {summary['sender_read']} read and dropped by their sender "
        f"({summary['sender_read'] / flooded[1]:.0f}/s), {summary['rejected']['sender'] - summary['sender_read']} "
        f"dropped by the kernel (the listening socket's queue full), none applied"
    )


def case_sigterm(args, key_file, tmp, figures) -> None:
    """SIGTERM to ``etzd serve`` 2 s into a ZD run: the ramp, the controller's end, the server's exit."""
    with drive_process(key_file, "--watchdog", "50", *rt_args(args.rt_priority)) as (server, port):
        sent = {}

        class Signalling(UdpHexapod):
            def start(self, t0):
                super().start(t0)

                def send():
                    sent["at"] = time.monotonic()
                    server.send_signal(signal.SIGTERM)

                threading.Timer(2.0, send).start()

        hardware = Signalling(("127.0.0.1", port), read_key(key_file))
        try:
            result = realtime_run(PLATFORM, "rhomboid", etzd.ZD(50), hardware, duration=args.duration,
                                  clock=WallClock())  # fmt: skip
        finally:
            hardware.close()
        summary = session_summary(server, 30)
        server.wait(timeout=30)
        exited = time.monotonic() - sent["at"]
    print(
        f"\nSIGTERM to etzd serve 2 s into a ZD run (watchdog 50 ms): session end {summary['end']!r} after "
        f"{summary['steps']} steps, legs still {summary['legs_still']} {summary['still_steps_after_stopping']} "
        f"steps after the ramp began ({summary['still_steps_after_stopping'] * 0.5:g} ms), within stroke "
        f"{summary['within_stroke']}; the controller kept {0 if result is None else len(result)} samples; "
        f"etzd serve exited {server.returncode} {exited * 1e3:.0f} ms after the signal"
    )


class StallingUdp(UdpHexapod):
    """A :class:`UdpHexapod` whose controller stalls ``STALL`` s at 0.37 s and every second after."""

    STALL = 9e-3

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.reads = 0

    def read(self, measurement) -> None:
        self.reads += 1
        if self.reads % 2000 == 740:  # t = 0.37 s + n s at tau = 0.5 ms
            time.sleep(self.STALL)
        super().read(measurement)


def case_stalls(args, key_file, tmp, figures) -> None:
    """ZD under the controller's stalls: the zero-order hold holds the last velocity, the first-order hold
    extrapolates it, the feed-forward hold plays the path on (same updates; offline, the zoh's result)."""
    duration = args.duration
    stalls = {at: 0.0 for at in np.arange(0.37, duration, 1.0)}
    print(f"\nZD (lambda 50) under stalls of the controller at t = 0.37 s + n s ({len(stalls)} in {duration:g} s):")
    for hold in ("zoh", "foh", "feedforward"):  # every hold, and an earlier ramp: bench_realtime_stalls.py
        offline = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=duration, actuator=hold)
        o = offline.metrics
        cells = []
        for length in (1e-3, 3e-3, 9e-3):
            clock = SimulatedClock(stalls=dict.fromkeys(stalls, length))
            run = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), SimulatedHexapod(clock), duration=duration,
                               actuator=hold, clock=clock)  # fmt: skip
            m = run.metrics
            cells.append(f"{length * 1e3:g} ms: MAPE x{m['MAPE'] / o['MAPE']:.3f} MAOE x{m['MAOE'] / o['MAOE']:.3f}")
        print(f"  in process, simulated clock, {hold:11s} (offline MAPE {o['MAPE']:.3e} m): " + "; ".join(cells))
    for hold in ("zoh", "feedforward"):
        result, summary, _, cpu, _ = over_udp(key_file, args.rt_priority, etzd.ZD(50), hold, duration, StallingUdp)
        report_run(f"ZD over UDP, {hold}, the controller sleeping {StallingUdp.STALL * 1e3:g} ms every second",
                   result, summary, (etzd.ZD(50), hold), cpu)  # fmt: skip


CASES = {
    "zd": case_zd,
    "threshold": case_threshold,
    "fuzz": case_fuzz,
    "kill-control": lambda args, key_file, tmp, figures: kill_controller(key_file, args.rt_priority, tmp),
    "kill-serve": lambda args, key_file, tmp, figures: kill_server(key_file, args.rt_priority, tmp),
    "stalls": case_stalls,
    "sigterm": case_sigterm,
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=8.0, help="s per run (default 8)")
    parser.add_argument("--rt-priority", type=int, default=0, help="SCHED_FIFO priority of both sides (0: none)")
    parser.add_argument("--flood-rate", type=float, default=1e5, help="bad packets per second (default 1e5)")
    parser.add_argument("--flood-processes", type=int, default=1, help="processes sending the flood (default 1)")
    parser.add_argument("--fuzz-hold", default="zoh", help="the hold of the fuzz case's ZD run (default zoh)")
    parser.add_argument("--cases", default=",".join(CASES), help=f"comma-separated, of {', '.join(CASES)} (all)")
    parser.add_argument("--keep", metavar="DIR", help="save each run's arrays (error, u, timing) as DIR/<case>.npz")
    args = parser.parse_args()
    if args.keep:
        KEEP.append(Path(args.keep))
        KEEP[0].mkdir(parents=True, exist_ok=True)
    cases = args.cases.split(",")
    unknown = sorted(set(cases) - set(CASES))
    if unknown:
        parser.error(f"--cases: unknown {', '.join(unknown)}; expected some of {', '.join(CASES)}")
    if args.rt_priority:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
    print(
        f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())} on {os.cpu_count()} cores; "
        f"SCHED_FIFO priority {args.rt_priority or 'none'}"
    )
    figures: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        key_file = new_key(Path(tmp) / "drive.key")
        for name in cases:
            CASES[name](args, key_file, Path(tmp), figures)


if __name__ == "__main__":
    main()
