"""``etzd serve`` (the drive side) and ``etzd control`` (the controller side) of the UDP link.

:func:`add_parsers` adds both to the ``etzd`` command line; the handlers import the real-time
package only when they run.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import threading
from pathlib import Path

__all__ = ["add_parsers"]


def _rt_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--key", required=True, metavar="FILE", help="the shared key file (hex, mode 600)")
    parser.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in default)")
    parser.add_argument(
        "--rt-priority",
        type=int,
        default=0,
        metavar="N",
        help="run under SCHED_FIFO at priority N (1-99; needs the privilege; default: 0, normal scheduling)",
    )
    parser.add_argument(
        "--spin",
        type=float,
        default=None,
        metavar="US",
        help="spin this long before each period, us (default: 50 under --rt-priority, else 0: sleep only)",
    )


def add_parsers(sub) -> None:
    """Add ``serve`` and ``control`` to the ``etzd`` subcommands (no numerical module imported: names are
    checked when the command runs, against the registries)."""
    serve = sub.add_parser("serve", help="serve a drive (the hexapod side) over UDP, signed packets, a watchdog")
    serve.add_argument("--plant", default="legs", choices=("legs", "mujoco"), help="the drive's plant (default: legs)")
    serve.add_argument("--bind", required=True, metavar="HOST:PORT", help="address to listen on (port 0: any free)")
    serve.add_argument(
        "--watchdog", type=float, default=50.0, metavar="MS", help="legs still this long after the last valid packet"
    )
    serve.add_argument("--sessions", type=int, default=0, metavar="N", help="exit after N sessions (default: serve on)")
    serve.add_argument("--new-key", action="store_true", help="write a fresh random key to --key FILE and exit")
    _rt_options(serve)
    serve.set_defaults(func=_cmd_serve)

    control = sub.add_parser("control", help="run the controller against a drive served by 'etzd serve'")
    control.add_argument("--connect", required=True, metavar="HOST:PORT", help="the drive's address")
    control.add_argument("--task", required=True, help="task name (see 'etzd tasks') or a CSV file")
    control.add_argument("--controller", default="etzd", help="a registered controller (etzd list; default: etzd)")
    control.add_argument("--lambda", dest="lam", type=float, default=50.0, help="ZD rate lambda, 1/s (default: 50)")
    control.add_argument("--gamma", type=float, default=None, help="ETZD trigger gamma, 1/s (required for etzd)")
    control.add_argument(
        "--epsilon", type=float, default=None, help="the error floor of threshold and etzd-floor, m or rad"
    )
    control.add_argument(
        "--actuator",
        default="zoh",
        help="the drive's hold: zoh, ideal, foh, feedforward, feedforward-mean or feedforward-decay (default: zoh)",
    )
    control.add_argument("--jacobian", default="exact", choices=["exact", "paper"], help="the law's Jacobian")
    control.add_argument("--tau", type=float, default=5e-4, help="control period, s (default: %(default)s)")
    control.add_argument("--duration", type=float, default=None, help="run time, s (default: the task's, 8)")
    control.add_argument(
        "--estimator", default="none", help="none or kalman: what the law and trigger see (default: none)"
    )
    control.add_argument("--estimator-gain", type=float, default=0.02, metavar="G", help="kalman: gain on the pose")
    control.add_argument(
        "--estimator-bias-gain", type=float, default=0.0, metavar="GD", help="kalman: gain on the bias"
    )
    control.add_argument("--integral-gain", type=float, default=0.0, metavar="LI", help="lambda_I, 1/s^2 (default: 0)")
    control.add_argument(
        "--max-lag", type=float, default=None, metavar="MS",
        help="stop (and stop the drive) when this side falls MS ms behind the drive (default: the drive's watchdog)",
    )  # fmt: skip
    control.add_argument("--out", metavar="DIR", help="write the CSV, JSON, figures and the timing figure here")
    control.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    _rt_options(control)
    control.set_defaults(func=_cmd_control)


def _scheduling(args: argparse.Namespace):
    from ..errors import EtzdError
    from .clock import WallClock

    if args.rt_priority:
        if not 1 <= args.rt_priority <= 99:
            raise EtzdError(f"--rt-priority: expected 1 to 99, got {args.rt_priority}")
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.rt_priority))
        except (OSError, AttributeError) as exc:
            raise EtzdError(f"--rt-priority {args.rt_priority}: SCHED_FIFO refused ({exc}); without root it needs an "
                            f"RLIMIT_RTPRIO of {args.rt_priority} or more (limits.conf rtprio, systemd LimitRTPRIO=)"
                            ) from None  # fmt: skip
    if args.spin is None:
        return WallClock()
    if not 0.0 <= args.spin <= 1e6:
        raise EtzdError(f"--spin: expected 0 to 1e6 us, got {args.spin:g}")
    return WallClock(round(args.spin * 1e3))


def _cmd_serve(args: argparse.Namespace) -> int:
    from ..config import load_platform
    from ..errors import EtzdError
    from .client import parse_address
    from .keys import new_key, read_key
    from .server import DriveServer

    if args.new_key:
        print(f"wrote a new key to {new_key(args.key)}")
        return 0
    if not args.watchdog > 0:
        raise EtzdError(f"--watchdog: expected a positive number of ms, got {args.watchdog:g}")
    if args.sessions < 0:
        raise EtzdError(f"--sessions: expected 0 or more, got {args.sessions}")
    key = read_key(args.key)
    bind = parse_address(args.bind, "--bind")
    clock = _scheduling(args)
    try:
        server = DriveServer(load_platform(args.platform), key, bind, args.plant, args.watchdog * 1e-3, clock,
                             log=lambda line: print(f"etzd serve: {line}", flush=True))  # fmt: skip
    except OSError as exc:
        raise EtzdError(f"--bind {args.bind}: {exc.strerror or exc}") from None
    host, port = server.address
    print(f"etzd serve: listening on {host}:{port} (plant {args.plant}, watchdog {args.watchdog:g} ms)", flush=True)
    try:
        with _shut_down_on_signals(server):
            server.serve(args.sessions)
    finally:
        server.close()
    if server.shutdown is not None:
        print(f"etzd serve: {server.shutdown}", file=sys.stderr)
        return 143 if server.shutdown == _SIGNALS[signal.SIGTERM] else 130
    return 0


_SIGNALS = {signal.SIGTERM: "terminated", signal.SIGINT: "interrupted"}


@contextlib.contextmanager
def _shut_down_on_signals(server):
    """SIGTERM and SIGINT end the server once its legs are at rest (not at once, mid-session)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {number: signal.signal(number, lambda n, frame: server.shut_down(_SIGNALS[n])) for number in _SIGNALS}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _cmd_control(args: argparse.Namespace) -> int:
    from ..config import RunConfig, load_platform, load_task
    from ..errors import EtzdError
    from .client import UdpHexapod
    from .keys import read_key
    from .runner import RealtimeError, run_realtime

    if args.max_lag is not None and not 0.0 < args.max_lag <= 1e4:
        raise EtzdError(f"--max-lag: expected more than 0 and at most 10000 ms, got {args.max_lag:g}")
    key = read_key(args.key)
    hardware = UdpHexapod(args.connect, key)
    config = RunConfig(
        args.task,
        controller=args.controller,
        lam=args.lam,
        gamma=args.gamma,
        actuator=args.actuator,
        jacobian=args.jacobian,
        tau=args.tau,
        duration=args.duration,
        platform=args.platform,
        options=() if args.epsilon is None else (("epsilon", args.epsilon),),
        estimator=args.estimator,
        estimator_gain=args.estimator_gain,
        estimator_bias_gain=args.estimator_bias_gain,
        integral_gain=args.integral_gain,
    )
    clock = _scheduling(args)
    max_lag = None if args.max_lag is None else args.max_lag * 1e-3
    failure = None
    try:
        result = run_realtime(load_platform(args.platform), load_task(config.task), config.build_controller(),
                              hardware, tau=config.tau, duration=config.duration, actuator=config.actuator,
                              jacobian=config.jacobian, clock=clock, estimator=config.build_estimator(),
                              integral_gain=config.integral_gain, max_lag=max_lag)  # fmt: skip
    except RealtimeError as exc:
        failure, result = exc, exc.result
    finally:
        hardware.close()
    result.config = _offline_config(config, hardware.plant_name)
    written = _write(result, config, args.out) if args.out is not None and len(result) else None
    if failure is not None:
        kept = f"; written to {written}" if written else ""
        print(f"etzd: error: {failure}{kept}", file=sys.stderr)
        return 1
    _report(result, config, args, written)
    return 0


def _offline_config(config, plant: str):
    """The same run simulated offline (``etzd animate`` re-runs it), or None for an unknown plant."""
    from dataclasses import replace

    from ..errors import EtzdError

    try:
        return replace(config, plant=plant)
    except EtzdError:
        return None


def _write(result, config, out: str) -> Path:
    from ..config import load_task

    stem = Path(out) / f"{load_task(config.task).name}_{config.controller}"
    result.to_csv(f"{stem}.csv")
    result.to_json(f"{stem}.json")
    result.plot(str(stem))
    result.timing.to_csv(f"{stem}_timing.csv")
    result.timing.plot(f"{stem}_timing.png", result.tau)
    return Path(out)


def _report(result, config, args, written) -> None:
    timing = result.timing.summary()
    if args.json:
        print(json.dumps({**result.metrics, "timing": timing, "params": result.params}, allow_nan=False))
        return
    print(f"{result.label} on {result.task_name!r} over UDP to {args.connect}: {len(result)} samples of "
          f"{config.tau:g} s, hold {config.actuator!r}, drive plant {result.params['plant']!r}")  # fmt: skip
    print(f"  updates {result.update_count} (packets sent {timing['packets_sent']}, drive received "
          f"{timing['drive'].get('updates_received', '?')}), MAPE {result.metrics['MAPE']:.3e} m, "
          f"MAOE {result.metrics['MAOE']:.3e} rad")  # fmt: skip
    print(f"  deadline misses {timing['deadline_misses']} ({100 * timing['miss_fraction']:.2f}%), wake-up jitter "
          f"p99 {timing['jitter_p99_us']:.1f} us, compute p99 {timing['compute_p99_us']:.1f} us")  # fmt: skip
    if written is not None:
        print(f"wrote {written}: CSV, JSON, figures and the timing figure")
