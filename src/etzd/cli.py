"""The ``etzd`` command line: the subcommands are assembled in :func:`build_parser`.

The shared flags live in :mod:`etzd._cli.options`, the run fields (every :class:`etzd.RunConfig`
field by flag or ``--set``) in :mod:`etzd._cli.fields`, the handlers in :mod:`etzd._cli.commands`
and :mod:`etzd._cli.batch`; a handler imports the numerical modules it needs when it runs.

Errors are one line on stderr, ``etzd <command>: error: ...``; exit codes: 0 success, 1 a file
that cannot be read or written, 2 bad input (arguments, values, file contents), 130 interrupted
(SIGINT), 143 terminated (SIGTERM).
"""

from __future__ import annotations

import signal
import sys
import textwrap
import threading
from argparse import RawDescriptionHelpFormatter
from collections.abc import Sequence

from . import __version__
from ._cli import batch, commands
from ._cli import options as opt
from .errors import EtzdError

__all__ = ["main", "build_parser"]

_RUN_MODEL = {"plant": "legs", "jacobian": "exact", "actuator": "zoh"}
_PAPER_MODEL = {"plant": "pose", "jacobian": "paper", "actuator": "ideal"}

#: The examples closing each command's --help (tests/test_commands.py runs them and checks "# N updates").
EXAMPLES = {
    "run": [
        "etzd run --task rhomboid --gamma 15 --json   # 15907 updates",
        "etzd run --task rhomboid --controller etzd-floor --gamma 15 --epsilon 3e-6 --actuator foh --json "
        "# 563 updates",
        "etzd run --task ellipse --controller zd --lambda 100 --delay 2 --set loss=0.1 --out runs/ --name lossy",
    ],
    "sweep": [
        "etzd sweep --task rhomboid --param gamma --values 5:50:5 --out sweeps/g",
        "etzd sweep --task rhomboid --controller threshold --actuator feedforward --param epsilon "
        "--values 1e-6,2e-6,4e-6 --out sweeps/eps",
        "etzd sweep --task ellipse --gamma 25 --position-std 1e-6 --orientation-std 1e-6 --seeds 0:10 --out mc/",
    ],
    "pareto": ["etzd pareto --task rhomboid --points 3 --out pareto/"],
    "reproduce": ["etzd reproduce --list", "etzd reproduce --out results/ --only fig5,table2"],
}


def _help(name: str, text: str) -> dict:
    """The parser keywords of a command: its help, and its examples as the --help epilog."""
    epilog = None if name not in EXAMPLES else "examples:\n" + "\n".join(f"  {e}" for e in EXAMPLES[name])
    description = textwrap.fill(text, 79)
    return {"help": text, "description": description, "epilog": epilog, "formatter_class": RawDescriptionHelpFormatter}


def _run_flags(parser, controller_help: str) -> None:
    """The run fields of ``run`` and ``sweep``: task, controller and trigger, model, timing, sensor, loop."""
    opt.add_task(parser)
    parser.add_argument("--controller", default="etzd", help=controller_help)
    opt.add_trigger(parser)
    opt.add_model(parser, _RUN_MODEL)
    opt.add_timing(parser)
    opt.add_sensor(parser)
    opt.add_loop(parser)


def _add_run(sub) -> None:
    run = sub.add_parser(
        "run", **_help("run", "simulate one run and print its metrics (plant legs, Jacobian exact, hold zoh)")
    )
    _run_flags(run, "a controller name (etzd list controllers; default: etzd)")
    run.add_argument("--out", metavar="DIR", help="write the run's CSV, JSON and figures here")
    opt.add_output(run, "<task>_<controller>")
    run.add_argument("--overwrite", action="store_true", help="replace another run's files of the same --name")
    run.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    run.set_defaults(func=commands.run)


def _add_sweep(sub) -> None:
    sweep = sub.add_parser(
        "sweep",
        **_help(
            "sweep",
            "one run field over a grid, per controller (or one point under many seeds); one tidy CSV and "
            "one figure of the update count and the errors",
        ),
    )
    _run_flags(sweep, "one or a comma list of controller names (etzd list controllers; default: etzd)")
    sweep.add_argument(
        "--param",
        metavar="NAME",
        help="the swept field: lambda, gamma, epsilon, delay, ... (etzd list fields)",
    )
    sweep.add_argument(
        "--values",
        metavar="START:STOP:STEP|A,B,C",
        help="values of the swept field (a range includes STOP when it lands on the grid); leave --param and "
        "--values out for one point",
    )
    sweep.add_argument(
        "--seeds",
        metavar="A:B|A,B,C",
        default=None,
        help="Monte Carlo: every run once per sensor seed A..B-1 (replaces --seed; needs sensor noise); "
        "adds <name>_summary.csv with the mean, std and 95%% interval of every metric",
    )
    sweep.add_argument("--out", required=True, metavar="DIR", help="output folder (CSV, figure, runs/)")
    opt.add_output(sweep, "sweep_<task>_<param>")
    opt.add_batch(sweep)
    sweep.set_defaults(func=batch.sweep)


def _add_pareto(sub) -> None:
    par = sub.add_parser(
        "pareto",
        **_help(
            "pareto",
            "every trigger x hold over its parameter range: updates and bytes vs MAPE, the Pareto fronts "
            "(plant legs, Jacobian exact, lambda 50)",
        ),
    )
    opt.add_task(par, required=False)  # --condition runs both tasks by default
    opt.add_model(par, {"plant": "legs", "jacobian": "exact"})  # every hold of the grid
    opt.add_timing(par)
    opt.add_sensor(par)
    par.add_argument("--points", type=opt.positive_int, default=None, help="values of each swept range (default: 10)")
    par.add_argument("--out", required=True, metavar="DIR", help="output folder (CSV, JSON, figure, runs/)")
    opt.add_output(par, "pareto-<task>[-noisy]")
    opt.add_batch(par)
    from .realistic_cli import add_pareto_flags

    add_pareto_flags(par)
    par.set_defaults(func=batch.pareto)


def _add_reproduce(sub) -> None:
    rep = sub.add_parser(
        "reproduce",
        **_help(
            "reproduce",
            "reproduce the paper's figures and tables and write report.md (plant pose, Jacobian paper, hold ideal)",
        ),
    )
    rep.add_argument("--out", metavar="DIR", help="output folder (figures, CSVs, report.md, runs/)")
    rep.add_argument("--only", metavar="NAMES", help="comma list of experiments (see --list)")
    rep.add_argument("--list", action="store_true", help="list the experiments and exit")
    rep.add_argument("--points", type=opt.positive_int, default=None, help="points of every sweep grid (default: full)")
    rep.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in platform)")
    opt.add_model(rep, _PAPER_MODEL, lam=False)
    opt.add_timing(rep, duration="the paper's 8 s")
    opt.add_sensor(rep)
    rep.add_argument(
        "--formats", type=opt.formats, default=("png", "svg"), help="figure formats, a comma list (default: png,svg)"
    )
    rep.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")
    opt.add_batch(rep)
    rep.set_defaults(func=batch.reproduce)


def _add_small(sub) -> None:
    describe = sub.add_parser("describe", help="print a platform's geometry and home leg lengths")
    describe.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in platform)")
    describe.set_defaults(func=commands.describe)
    sub.add_parser("tasks", help="list the registered tasks").set_defaults(func=commands.list_tasks)
    listing = sub.add_parser("list", help="list every registered name by kind (plug-ins' too) and the run fields")
    listing.add_argument(
        "kind",
        nargs="?",
        choices=["tasks", "controllers", "actuators", "plants", "jacobians", "discretisations", "fields"],
        help="one kind (default: all)",
    )
    listing.set_defaults(func=commands.list_registries)
    anim = sub.add_parser("animate", help="re-run a saved run and write a GIF (or MP4 with ffmpeg) of the platform")
    anim.add_argument("run", metavar="RUN.json", help="a run's JSON: etzd run --out, or a sweep's runs/<key>.json")
    anim.add_argument("--out", required=True, metavar="FILE", help="the .gif (or .mp4) to write")
    anim.add_argument("--fps", type=float, default=30.0, help="frames per second (default: 30)")
    anim.add_argument("--speed", type=float, default=1.0, help="playback speed, 2 = twice real time (default: 1)")
    anim.add_argument("--quiet", action="store_true", help="no summary line")
    anim.set_defaults(func=commands.animate)
    model = sub.add_parser("mujoco-model", help="write the MuJoCo (MJCF) model of a platform")
    model.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in platform)")
    model.add_argument(
        "--payload-mass",
        type=float,
        default=2.0,
        help="mass of the platform and payload, kg (default: 2)",
    )
    model.add_argument("--out", required=True, metavar="FILE", help="the .xml to write")
    model.set_defaults(func=commands.mujoco_model)


def build_parser() -> opt.Parser:
    parser = opt.Parser(
        prog="etzd",
        description="ZD and ETZD motion control of Stewart platforms (reproduction and extension of the ETZD paper). "
        "Errors: one line 'etzd <command>: error: ...'; exit 1 for a file that cannot be read or written, "
        "2 for bad input.",
    )
    parser.add_argument("--version", action="version", version=f"etzd {__version__}")
    opt.add_plugin(parser)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=opt.Parser)
    _add_small(sub)
    _add_run(sub)
    _add_sweep(sub)
    _add_reproduce(sub)
    _add_pareto(sub)
    from .realtime.cli import add_parsers as add_realtime_parsers  # serve, control

    add_realtime_parsers(sub)
    for name in ("run", "sweep"):  # after every command's own flags: a flag for each further field
        opt.add_field_flags(sub.choices[name])
    opt.add_field_flags(sub.choices["pareto"], own=("gamma", "actuator"))  # the grid sets them
    for command in sub.choices.values():
        opt.add_plugin(command)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where SIGINT raises KeyboardInterrupt, so that both keep what is finished."""


def _raise_terminated(signum, frame) -> None:
    raise _Terminated


def _file_error(exc: BaseException) -> bool:
    """An error of the file system: a file that cannot be opened, read or written."""
    return isinstance(exc, OSError) or isinstance(exc.__cause__, OSError)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if extra:  # named by the command that did not know them
        command = parser._subparsers._group_actions[0].choices.get(getattr(args, "command", None), parser)
        command.error(f"unrecognized arguments: {' '.join(extra)}")
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 0
    prog = f"etzd {args.command}"
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        from .plugins import load_plugins

        load_plugins(getattr(args, "plugin", None) or ())
        return args.func(args)
    except _Terminated:
        print(f"{prog}: terminated{batch.interrupted_note(args)}", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"{prog}: interrupted{batch.interrupted_note(args)}", file=sys.stderr)
        return 130
    except EtzdError as exc:
        print(f"{prog}: error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}", file=sys.stderr)
        return 1 if _file_error(exc) else 2
    except OSError as exc:  # an output folder that cannot be created or written, a full disk, ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
