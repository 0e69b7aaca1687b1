"""Run configurations from the command line's fields: one builder for ``run``, ``sweep`` and ``pareto``."""

from __future__ import annotations

import argparse
import re
from typing import Any

from ..errors import EtzdError
from .fields import SENSOR_FIELDS, convert, run_fields, split_fields
from .options import given

__all__ = ["run_config", "sweep_grid", "flag_of", "start_warning"]


def flag_of(name: str, flags: dict[str, str]) -> str:
    """The flag a field was given by, else its own flag (``lambda`` -> ``--lambda``)."""
    return flags.get(name, f"--{name.replace('_', '-')}")


def _sensor(values: dict):
    from ..sensors import Sensor

    noisy = any(values.get(k) for k in ("position_std", "orientation_std", "leg_length_std"))
    if not noisy and values.get("twist", "ideal") == "ideal":
        return None
    return Sensor(**{"seed": 0, **values})


def _required(exc: EtzdError, flags: dict[str, str]) -> EtzdError:
    """``epsilon is required ...`` as ``--epsilon is required ...`` (the flag the user can give)."""
    text = str(exc)
    for name, (key, _) in SENSOR_FIELDS.items():
        if text.startswith(f"sensor {key}:"):
            return EtzdError(f"{flag_of(name, flags)}{text[len(f'sensor {key}') :]}")
    for name, flag in flags.items():  # an option's error names the flag it was given by
        if text.startswith(f"{name}:") and name not in run_fields():
            return EtzdError(f"{flag}{text[len(name) :]}")
    for field in run_fields().values():
        if text.startswith(f"{field.field}:"):
            return EtzdError(f"{flag_of(field.name, flags)}{text[len(field.field) :]}")
    match = re.match(r"(\w+) is required", text)
    if match is None:
        return exc
    name = match.group(1)
    return EtzdError(f"{flag_of(name, flags)}{str(exc)[len(name) :]}")


def run_config(
    args: argparse.Namespace,
    base: dict[str, Any] | None = None,
    controller: str | None = None,
    lenient: bool = False,
):
    """The :class:`etzd.RunConfig` of the given fields over ``base`` (field-name keyed defaults).

    ``lenient``: options the controller does not take are dropped (one of several controllers).
    """
    from ..config import CONTROLLERS, RunConfig, factory_parameters, takes_gamma

    config, sensor, options, flags = split_fields(given(args))
    values = {**(base or {}), **config}
    name = controller if controller is not None else getattr(args, "controller", "etzd")
    if lenient:
        accepted = factory_parameters(CONTROLLERS.get(CONTROLLERS.canonical(name.strip())))
        if accepted is not None:
            options = {k: v for k, v in options.items() if k in accepted}
        if not takes_gamma(name.strip()):  # a comma list: --gamma is for the controllers that take one
            values.pop("gamma", None)
    try:
        return RunConfig(
            getattr(args, "task", None) or "rhomboid",
            name.strip(),
            sensor=_sensor(sensor),
            options=tuple(options.items()),
            platform=getattr(args, "platform", None),
            **values,
        )
    except EtzdError as exc:
        raise _required(exc, flags) from None


def sweep_grid(args: argparse.Namespace, param: str, values: list[float], base: dict[str, Any]) -> list:
    """Every controller of ``--controller`` (a comma list) at each value of ``param``."""
    from dataclasses import replace

    fields = run_fields()
    controllers = [c.strip() for c in str(args.controller).split(",") if c.strip()]
    if not controllers:
        raise EtzdError("--controller: expected one or a comma list of controller names")
    flag = f"--param {param}"
    fields_given = given(args)
    if param not in fields and param not in SENSOR_FIELDS and param not in fields_given:
        # a controller parameter: a stand-in value while the other fields are checked
        args = argparse.Namespace(**{**vars(args), "fields": {**fields_given, param: ("1", flag)}})
    configs = []
    for name in controllers:
        probe = run_config(args, {**base, **_placeholder(param)}, name, lenient=len(controllers) > 1)
        for value in values:
            configs.append(_at(probe, param, value, fields, flag, replace))
    return configs


def _placeholder(param: str) -> dict:
    """A valid value of the swept field while the others are checked (gamma must be given to be swept)."""
    return {"gamma": 1.0} if param == "gamma" else {}


def _at(probe, param: str, value: float, fields, flag: str, replace):
    text = repr(value)
    try:
        if param in fields:
            field = fields[param]
            if field.field == "gamma" and probe.gamma is None:
                raise EtzdError(f"{probe.controller} has no gamma; sweep gamma with --controller etzd or etzd-floor")
            return replace(probe, **{field.field: convert(text, field.annotation, param)})
        if param in SENSOR_FIELDS:
            from dataclasses import replace as replace_sensor

            from ..sensors import Sensor

            key, annotation = SENSOR_FIELDS[param]
            sensor = probe.sensor or Sensor()
            return replace(probe, sensor=replace_sensor(sensor, **{key: convert(text, annotation, param)}))
        options = dict(probe.options)
        if param not in probe.parameters:
            raise EtzdError(f"the {probe.controller} controller has no parameter {param!r} (see etzd list fields)")
        options[param] = value
        return replace(probe, options=tuple(options.items()))
    except EtzdError as exc:
        raise EtzdError(f"{flag} = {value:g}: {exc}") from None


def start_warning(config) -> str | None:
    """A warning when the task's first pose is not where the run starts (the initial pose, or home)."""
    import numpy as np

    from ..config import load_task

    task = load_task(config.task)
    start = np.zeros(6) if config.initial_pose is None else np.asarray(config.initial_pose, dtype=float)
    first = np.asarray(task.pose(np.array([0.0])), dtype=float).reshape(-1)[:6]
    offset = first - start
    position, orientation = float(np.max(np.abs(offset[:3]))), float(np.max(np.abs(offset[3:])))
    if max(position, orientation) <= 1e-9:
        return None
    where = "home" if config.initial_pose is None else "the initial pose"
    pose = ",".join(f"{v:.9g}" for v in first)
    return (
        f"the task starts {position:.3g} m / {orientation:.3g} rad away from {where}: the run starts with that "
        f"error (--initial-pose {pose} starts on the path)"
    )
