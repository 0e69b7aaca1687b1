"""The flags the commands share, defined once: the same name, meaning and help wherever they appear.

No registry is read here (``choices`` would import the numerical modules at parse time): a
controller, plant, actuator, task or Jacobian is checked when the run is built, in one line listing
the known names (``etzd list`` prints them all).
"""

from __future__ import annotations

import argparse
import re
from typing import Any

from .. import defaults
from ..errors import EtzdError
from .fields import RENAMED, FieldAction, SetAction, run_fields

__all__ = [
    "Parser",
    "TRIGGER_FLAGS",
    "add_task",
    "add_model",
    "add_timing",
    "add_sensor",
    "add_trigger",
    "add_loop",
    "add_output",
    "add_batch",
    "add_plugin",
    "add_field_flags",
    "positive_int",
    "formats",
]

#: Controller parameters with a flag of their own (any other: ``--set NAME=VALUE``).
TRIGGER_FLAGS = {
    "epsilon": "error floor or threshold on |e|_inf (etzd-floor: required; threshold: default 2e-6)",
    "sigma": "relative threshold of relative, mixed, dynamic (default 0.05)",
    "delta": "absolute term of mixed and dynamic, m/s (default 1e-4)",
    "beta": "filter rate of dynamic, 1/s (default 100)",
    "theta": "weight of the rule in dynamic (default 1)",
    "eta0": "initial filter state of dynamic (default 0)",
    "min_interval": "fewest samples between two updates, every trigger (default 1)",
    "max_interval": "most samples between two updates, 0 = none, every trigger (default 0)",
}


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line ``etzd <command>: error: ...`` (exit code 2).

    Values that start with a minus sign and a digit or a dot (``-1e-6``, ``-50,50``) are values,
    never options.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d|\.\d)")

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _field(parser: argparse.ArgumentParser, name: str, help: str, **kwargs) -> None:
    """A flag ``--name-with-dashes`` that stores the field ``name`` (only when given)."""
    kwargs.setdefault("metavar", name.upper())
    parser.add_argument(f"--{name.replace('_', '-')}", action=FieldAction, field=name, help=help, **kwargs)


def add_task(parser: argparse.ArgumentParser, required: bool = True) -> None:
    parser.add_argument(
        "--task", required=required, help="a task name (etzd list tasks) or a CSV file t,x,y,z,phi,theta,psi"
    )
    parser.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in platform)")


def add_model(parser: argparse.ArgumentParser, model: dict, lam: bool = True) -> None:
    """--plant, --jacobian, --actuator (unless ``model`` has none) and --lambda, with the command's defaults."""
    _field(parser, "plant", f"plant: legs, pose, pose-rk45, mujoco or a plug-in's (default: {model['plant']})")
    _field(parser, "jacobian", f"Jacobian: exact or paper (default: {model['jacobian']})")
    if "actuator" in model:
        _field(
            parser,
            "actuator",
            f"what the legs do with the command: zoh (speed and stroke limits), ideal (none), foh, "
            f"feedforward or a plug-in's (default: {model['actuator']})",
        )
    if lam:
        _field(parser, "lambda", f"ZD rate lambda, 1/s (default: {model.get('lambda', 50.0):g})", metavar="L")


def add_timing(parser: argparse.ArgumentParser, duration: str = "the task's, 8 s") -> None:
    _field(parser, "tau", f"control period, s (default: {defaults.TAU:g})", metavar="S")
    _field(parser, "duration", f"simulated time, s (default: {duration})", metavar="S")


def add_sensor(parser: argparse.ArgumentParser) -> None:
    """The sensor's fields (a noisy sensor whenever a noise or a twist other than ideal is given)."""
    group = parser.add_argument_group("sensor")
    _field(group, "position_std", "pose noise std, m (default: 0)", metavar="STD")
    _field(group, "orientation_std", "angle noise std, rad (default: 0)", metavar="STD")
    _field(group, "leg_length_std", "leg-length noise std, m (default: 0)", metavar="STD")
    for old in RENAMED:  # the former flags, accepted with a warning, not shown
        _field(group, old, argparse.SUPPRESS, metavar="STD")
    _field(group, "twist", "measured twist: ideal, difference or filtered (default: ideal)")
    _field(group, "twist_filter", "time constant of the filtered twist, s (default: 0.005)", metavar="S")
    _field(group, "seed", "seed of the sensor noise (default: 0)", metavar="N")


def add_trigger(parser: argparse.ArgumentParser) -> None:
    """--controller, --gamma and the named trigger parameters."""
    group = parser.add_argument_group("controller and trigger")
    _field(group, "gamma", "ETZD trigger gamma, 1/s (required by etzd and etzd-floor)", metavar="G")
    for name, text in TRIGGER_FLAGS.items():
        _field(group, name, text, metavar="X")


def add_loop(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("loop")
    _field(group, "trigger_input", "the trigger's e_dot from the held input or the new command: held or new")
    _field(group, "discretisation", "sampled, continuous or continuous-dwell (default: sampled)")
    _field(group, "initial_pose", "true pose at t = 0, m and rad (default: home)", metavar="X,Y,Z,PHI,THETA,PSI")


def add_field_flags(parser: argparse.ArgumentParser, own: tuple[str, ...] = ()) -> None:
    """A flag for every RunConfig field that has none yet (but the command's ``own``, which it sets
    itself), and ``--set NAME=VALUE`` for any field."""
    taken = set(parser._option_string_actions)  # noqa: SLF001 (argparse keeps no public index)
    group = parser.add_argument_group("further run fields (every RunConfig field; see docs/guide/cli.md)")
    for field in run_fields().values():
        flag = f"--{field.name.replace('_', '-')}"
        if field.name in ("task", "controller", "platform", *own) or flag in taken:
            continue
        default = "none" if field.default is None else field.default
        what = f"{field.doc} (RunConfig.{field.field})" if field.doc else f"RunConfig.{field.field}"
        _field(group, field.name, f"{what}; default: {default}", metavar="X")
    group.add_argument(
        "--set",
        action=SetAction,
        metavar="NAME=VALUE",
        help="any run field, sensor field or controller parameter by name (repeatable), e.g. --set epsilon=2e-6; "
        "task.NAME=VALUE for a parameter of the task's factory, e.g. --set task.period=2",
    )


def add_output(parser: argparse.ArgumentParser, stem: str, formats_default: tuple[str, ...] = ("png",)) -> None:
    parser.add_argument("--name", default=None, metavar="STEM", help=f"file stem of the outputs (default: {stem})")
    parser.add_argument(
        "--formats",
        type=formats,
        default=formats_default,
        help=f"figure formats, a comma list of png, svg, pdf (default: {','.join(formats_default)})",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")


def add_batch(parser: argparse.ArgumentParser) -> None:
    """Where runs are computed and resuming: ``sweep``, ``pareto``, ``reproduce``."""
    group = parser.add_argument_group("batch")
    group.add_argument("--workers", type=positive_int, default=None, help="local worker processes (default: all cores)")
    where = group.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="compute on the Dask scheduler at ADDRESS, e.g. tcp://host:8786 (default: $ETZD_SCHEDULER if set)",
    )
    where.add_argument(
        "--cluster", metavar="local:N", default=None, help="compute on a local Dask cluster of N worker processes"
    )
    group.add_argument("--resume", action="store_true", help="reuse the finished runs in OUT/runs/")


def add_plugin(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--plugin",
        action="append",
        default=argparse.SUPPRESS,
        metavar="MODULE",
        help="import a module that registers controllers, holds, plants or tasks (repeatable; also $ETZD_PLUGINS)",
    )


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def formats(text: str) -> tuple[str, ...]:
    chosen = tuple(f.strip().lower() for f in text.split(",") if f.strip())
    bad = [f for f in chosen if f not in ("png", "svg", "pdf")]
    if not chosen or bad:
        raise argparse.ArgumentTypeError(f"expected a comma list of png, svg, pdf, got {text!r}")
    return chosen


def given(args: argparse.Namespace) -> dict[str, Any]:
    """The fields given on the command line, ``{name: (text, flag)}``."""
    return dict(getattr(args, "fields", None) or {})


def require(condition: bool, message: str) -> None:
    if not condition:
        raise EtzdError(message)
