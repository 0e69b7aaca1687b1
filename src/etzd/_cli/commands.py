"""The handlers of ``describe``, ``tasks``, ``list``, ``run``, ``animate`` and ``mujoco-model``.

Each imports what it needs when it runs, so that parsing and ``--help`` stay light.
"""

from __future__ import annotations

import argparse
import inspect
import json
import sys
from pathlib import Path

from ..errors import ConfigError, EtzdError
from .build import run_config, start_warning

__all__ = ["describe", "list_tasks", "list_registries", "run", "animate", "mujoco_model", "warn"]


def warn(args: argparse.Namespace, message: str | None) -> None:
    """One line ``etzd <command>: warning: ...`` on stderr (also with ``--quiet``)."""
    if message:
        print(f"etzd {args.command}: warning: {message}", file=sys.stderr)


def describe(args: argparse.Namespace) -> int:
    from ..config import load_platform

    platform = load_platform(args.platform)
    print(platform.describe())
    print("home leg lengths (m): " + ", ".join(f"{x:.9f}" for x in platform.home_leg_lengths))
    return 0


def list_tasks(args: argparse.Namespace) -> int:
    from .. import tasks

    for name in tasks.names():
        print(f"{name:<10} {tasks.get(name).description}")
    return 0


def list_registries(args: argparse.Namespace) -> int:
    """Every registered name a run can use, by kind, with its description (plug-ins' too)."""
    from .. import tasks
    from ..actuators import ACTUATORS
    from ..config import factory_parameters
    from ..continuous import DISCRETISATIONS
    from ..controllers import CONTROLLERS
    from ..kinematics import JACOBIAN_KINDS
    from ..plants import PLANTS
    from .fields import SENSOR_FIELDS, run_fields

    def params(name: str) -> str:
        accepted = factory_parameters(CONTROLLERS.get(name)) or {}
        shown = [n if d is not inspect.Parameter.empty else f"{n} (required)" for n, d in accepted.items()]
        return f" [{', '.join(shown)}]" if shown else ""

    kinds = {
        "tasks": [(n, tasks.get(n).description) for n in tasks.names()],
        "controllers": [(n, CONTROLLERS.description(n) + params(n)) for n in CONTROLLERS.names()],
        "actuators": [(n, ACTUATORS.description(n)) for n in ACTUATORS.names()],
        "plants": [(n, PLANTS.description(n)) for n in PLANTS.names()],
        "jacobians": [(n, "") for n in JACOBIAN_KINDS],
        "discretisations": [(n, "") for n in DISCRETISATIONS],
        "fields": [
            (f.name, f"{f.annotation} ({'required' if f.required else f'default: {f.default}'})")
            for f in run_fields().values()
        ]
        + [(n, f"sensor {a}") for n, (_, a) in SENSOR_FIELDS.items()],
    }
    chosen = list(kinds) if args.kind is None else [args.kind]
    for kind in chosen:
        if len(chosen) > 1:
            print(f"{kind}:")
        for name, text in kinds[kind]:
            print(f"  {name:<18} {text}".rstrip() if len(chosen) > 1 else f"{name:<18} {text}".rstrip())
    return 0


def _metrics_table(metrics: dict) -> str:
    rows = []
    for key, value in metrics.items():
        text = "-" if value is None else (f"{value}" if isinstance(value, int) else f"{value:.6e}")
        rows.append(f"  {key:<24} {text}")
    return "\n".join(rows)


def _stem(args: argparse.Namespace, config) -> Path:
    """``OUT/<name>``: ``--name``, else ``<task>_<controller>``; refuses to replace another run's files."""
    from .._io import check_output_folder, file_stem, safe_stem
    from ..config import load_task

    out = check_output_folder(args.out)  # before the run: a bad --out is refused first
    name = (
        file_stem(args.name, "--name") if args.name else safe_stem(f"{load_task(config.task).name}_{config.controller}")
    )
    stem = out / name
    existing = Path(f"{stem}.json")
    if existing.exists() and not args.overwrite:
        try:
            saved = json.loads(existing.read_text(encoding="utf-8")).get("config")
        except (OSError, ValueError, AttributeError):
            saved = None
        if saved != json.loads(json.dumps(config.resolved().to_dict())):  # summary() saves it resolved
            raise EtzdError(
                f"--out: {existing} holds another run; give this one its own --name STEM (or --overwrite to replace it)"
            )
    return stem


def run(args: argparse.Namespace) -> int:
    config = run_config(args, {"lam": 50.0})
    warn(args, start_warning(config))
    stem = None if args.out is None else _stem(args, config)
    result = config.run()
    if stem is not None:
        result.to_csv(f"{stem}.csv")
        result.to_json(f"{stem}.json")
        result.plot(str(stem), formats=args.formats)
    if args.json:
        print(json.dumps({**result.metrics, "params": result.params, "config": config.to_dict()}, allow_nan=False))
        return 0
    if args.quiet:
        return 0
    print(
        f"{result.label} on {result.task_name!r}, actuator {config.actuator!r}, plant {config.plant!r}, "
        f"Jacobian {config.jacobian!r}, {len(result)} samples of {config.tau:g} s"
    )
    parameters = ", ".join(f"{k}={v:g}" for k, v in config.parameters.items())
    print(f"  controller {config.controller!r}" + (f": {parameters}" if parameters else ""))
    print(_metrics_table(result.metrics))
    if stem is not None:
        print(f"wrote {stem}.csv, .json and figures")
    return 0


def _run_from_file(path: str):
    """The configuration saved in a run's JSON (``etzd run --out`` or a sweep's ``runs/<key>.json``)."""
    from .._validate import read_bounded
    from ..config import RunConfig

    try:
        record = json.loads(read_bounded(path, "a run's JSON file", ConfigError))
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a run's JSON") from None
    except ValueError as exc:
        if isinstance(exc, EtzdError):
            raise
        raise ConfigError(f"{path}: not valid JSON: {exc}") from None
    if not isinstance(record, dict) or not isinstance(record.get("config"), dict):
        raise ConfigError(
            f"{path}: holds no run configuration ('config'); write runs with etzd run --out or etzd sweep"
        )
    config = RunConfig.from_dict(record["config"], source=path)
    inputs = record.get("inputs")
    if isinstance(inputs, dict):  # the run's files by content, when saved: an edited file is another run
        now = config.identity()
        for name in sorted(inputs):
            if now.get(name) != inputs[name]:
                raise ConfigError(
                    f"{path}: its {name} file {record['config'].get(name)} has changed since the run was "
                    f"saved (content {str(inputs[name])[:24]} then, {str(now.get(name))[:24]} now)"
                )
    return config


def animate(args: argparse.Namespace) -> int:
    from ..config import load_platform

    config = _run_from_file(args.run)
    result = config.run()
    path = result.animate(args.out, platform=load_platform(config.platform), fps=args.fps, speed=args.speed)
    if not args.quiet:
        print(f"wrote {path} ({result.label} on {result.task_name!r}, {len(result)} samples)")
    return 0


def mujoco_model(args: argparse.Namespace) -> int:
    from .._io import atomic_write_text
    from ..config import load_platform

    try:  # the optional extra, imported only by the command that needs it
        from .. import mujoco as mj
    except ModuleNotFoundError as exc:
        raise EtzdError(f"mujoco-model needs MuJoCo: pip install 'etzd[mujoco]' ({exc})") from None
    xml = mj.model_xml(load_platform(args.platform), payload_mass=args.payload_mass)
    out = atomic_write_text(args.out, xml)
    print(f"wrote {out} (MJCF, {len(xml.splitlines())} lines)")
    return 0
