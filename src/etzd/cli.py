"""The ``etzd`` command line: ``describe``, ``tasks``, ``run``, ``sweep``, ``reproduce``."""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import astuple
from pathlib import Path

from . import __version__, defaults, paper, realistic_cli, tasks
from ._io import atomic_write_text
from ._validate import read_bounded
from .actuators import ACTUATORS
from .batch import SCHEDULER_ENV, Runner, batch_executor, parse_seeds, parse_values, run_sweep, sweep_configs
from .config import RunConfig, load_platform, load_task
from .continuous import DISCRETISATIONS
from .controllers import CONTROLLERS
from .errors import ConfigError, EtzdError
from .kinematics import JACOBIAN_KINDS
from .paper.pareto import describe, pareto_study
from .plants import PLANTS
from .sensors import TWIST_FILTER, TWIST_MODES, Sensor
from .simulate import TRIGGER_INPUTS

__all__ = ["main", "build_parser"]


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr (exit code 2)."""

    def error(self, message: str):  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def _floats(text: str, count: int, name: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise EtzdError(f"{name}: expected {count} comma-separated numbers, got {text!r}") from None
    if len(values) != count:
        raise EtzdError(f"{name}: expected {count} comma-separated numbers, got {len(values)}")
    return values


def make_sensor(args: argparse.Namespace) -> Sensor | None:
    if not (args.noise_position or args.noise_orientation or args.noise_legs or args.twist != "ideal"):
        return None
    return Sensor(
        args.noise_position, args.noise_orientation, args.twist, args.seed, args.noise_legs, args.twist_filter
    )


def _model_options(parser: argparse.ArgumentParser, model: dict) -> None:
    """--plant, --jacobian, --actuator with their choices from the registries."""
    parser.add_argument("--plant", default=model["plant"], choices=PLANTS.names(), help="plant (default: %(default)s)")
    parser.add_argument(
        "--jacobian", default=model["jacobian"], choices=sorted(JACOBIAN_KINDS), help="Jacobian (default: %(default)s)"
    )
    parser.add_argument(
        "--actuator",
        default=model["actuator"],
        choices=ACTUATORS.names(),
        help="what the legs do with the command: zoh (speed and stroke limits) or ideal (default: %(default)s)",
    )


def _sensor_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--noise-position", type=float, default=0.0, metavar="STD", help="pose noise std, m")
    parser.add_argument("--noise-orientation", type=float, default=0.0, metavar="STD", help="angle noise std, rad")
    parser.add_argument("--noise-legs", type=float, default=0.0, metavar="STD", help="leg-length noise std, m")
    parser.add_argument("--twist", default="ideal", choices=list(TWIST_MODES), help="measured twist")
    parser.add_argument(
        "--twist-filter",
        type=float,
        default=TWIST_FILTER,
        metavar="S",
        help="time constant of the filtered twist, s (default: %(default)s)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise (default: 0)")


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """The options shared by ``run`` and ``sweep``: platform, model, timing, sensor."""
    parser.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in default)")
    _model_options(parser, {"plant": defaults.PLANT, "jacobian": defaults.JACOBIAN, "actuator": defaults.ACTUATOR})
    parser.add_argument("--tau", type=float, default=defaults.TAU, help="control period, s (default: %(default)s)")
    parser.add_argument("--duration", type=float, default=None, help="simulated time, s (default: the task's, 8)")
    _sensor_options(parser)
    parser.add_argument(
        "--trigger-input",
        default="held",
        choices=list(TRIGGER_INPUTS),
        help="the trigger's e_dot from the held input or the command just computed (default: %(default)s)",
    )
    parser.add_argument(
        "--discretisation",
        default="sampled",
        choices=list(DISCRETISATIONS),
        help="the sampled loop, or continuous time with the trigger an event function (default: %(default)s)",
    )
    realistic_cli.add_run_flags(parser)


def _config(args: argparse.Namespace, **fields) -> RunConfig:
    """The run configuration of ``etzd run`` / ``etzd sweep`` from the shared options."""
    return RunConfig(
        args.task,
        controller=args.controller,
        plant=args.plant,
        jacobian=args.jacobian,
        actuator=args.actuator,
        tau=args.tau,
        duration=args.duration,
        sensor=make_sensor(args),
        platform=args.platform,
        trigger_input=args.trigger_input,
        discretisation=args.discretisation,
        **realistic_cli.run_fields(args),
        **fields,
    )


def _cmd_describe(args: argparse.Namespace) -> int:
    platform = load_platform(args.platform)
    print(platform.describe())
    print("home leg lengths (m): " + ", ".join(f"{x:.9f}" for x in platform.home_leg_lengths))
    return 0


def _cmd_tasks(args: argparse.Namespace) -> int:
    for name in tasks.names():
        print(f"{name:<10} {tasks.get(name).description}")
    return 0


def _metrics_table(metrics: dict) -> str:
    rows = []
    for key, value in metrics.items():
        text = "-" if value is None else (f"{value}" if isinstance(value, int) else f"{value:.6e}")
        rows.append(f"  {key:<24} {text}")
    return "\n".join(rows)


def _cmd_run(args: argparse.Namespace) -> int:
    initial = None if args.initial_pose is None else _floats(args.initial_pose, 6, "--initial-pose")
    try:
        config = _config(args, lam=args.lam, gamma=args.gamma, initial_pose=initial)
    except EtzdError as exc:
        if args.gamma is None and "gamma is required" in str(exc):
            raise EtzdError(f"--{exc}") from None
        raise
    result = config.run()
    if args.out is not None:
        out = Path(args.out)
        stem = out / f"{load_task(config.task).name}_{config.controller}"
        result.to_csv(f"{stem}.csv")
        result.to_json(f"{stem}.json")
        result.plot(str(stem), formats=("png", "svg") if args.svg else ("png",))
    if args.json:
        print(json.dumps({**result.metrics, "params": result.params, "config": config.to_dict()}, allow_nan=False))
    else:
        print(
            f"{result.label} on {result.task_name!r}, actuator {config.actuator!r}, plant {config.plant!r}, "
            f"Jacobian {config.jacobian!r}, {len(result)} samples of {config.tau:g} s"
        )
        print(_metrics_table(result.metrics))
        if args.out is not None:
            print(f"wrote {stem}.csv, .json and figures")
    return 0


def _sensor_tuple(args: argparse.Namespace):
    sensor = make_sensor(args)
    return None if sensor is None else astuple(sensor)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _formats(text: str) -> tuple[str, ...]:
    formats = tuple(f.strip().lower() for f in text.split(",") if f.strip())
    bad = [f for f in formats if f not in ("png", "svg", "pdf")]
    if not formats or bad:
        raise argparse.ArgumentTypeError(f"expected a comma list of png, svg, pdf, got {text!r}")
    return formats


def _cmd_sweep(args: argparse.Namespace) -> int:
    values = parse_values(args.values)
    seeds = None if args.seeds is None else parse_seeds(args.seeds)
    base = _config(args, lam=1.0 if args.lam is None else args.lam, gamma=1.0 if args.gamma is None else args.gamma)
    if seeds is not None and base.sensor is None:
        raise EtzdError("--seeds: Monte Carlo needs a noisy sensor (--noise-position or --noise-orientation > 0)")
    common = {k: v for k, v in base.to_dict().items() if k not in ("task", "controller", "lam", "gamma", "options")}
    configs = sweep_configs(base.task, args.controller.split(","), args.param, values, args.lam, args.gamma, **common)
    start = time.perf_counter()
    with batch_executor(args.scheduler, args.cluster) as executor:
        out = run_sweep(
            configs,
            args.param,
            args.out,
            name=args.name,
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            formats=args.formats,
            seeds=seeds,
            executor=executor,
        )
    _report_rejected(out.rejected)
    if not args.quiet:
        wrote = ", ".join(str(p) for p in (out.csv, out.summary) if p is not None)
        print(
            f"{len(out.rows)} runs ({out.simulated} simulated, {out.recalled} resumed) in "
            f"{time.perf_counter() - start:.1f} s; wrote {wrote} and {', '.join(p.name for p in out.figures)}"
        )
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    if args.list:
        for name in paper.names():
            exp = paper.get(name)
            print(f"{name:<14} {exp.section:<17} {exp.description}")
        return 0
    if args.out is None:
        raise EtzdError("--out is required (the folder to write the figures, CSVs and report.md into)")
    only = None if args.only is None else [n.strip() for n in args.only.split(",") if n.strip()]
    if only is not None and not only:
        raise EtzdError("--only: expected a comma list of experiment names (see 'etzd reproduce --list')")
    start = time.perf_counter()
    with batch_executor(args.scheduler, args.cluster) as executor:
        result = paper.reproduce(
            args.out,
            only=only,
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            executor=executor,
            duration=args.duration,
            points=args.points,
            plant=args.plant,
            jacobian=args.jacobian,
            actuator=args.actuator,
            sensor=_sensor_tuple(args),
            tau=args.tau,
            formats=args.formats,
        )
    _report_rejected(result.rejected)
    if not args.quiet:
        print(
            f"{len(result.summaries)} experiments, {result.distinct_runs} runs ({result.simulated} simulated, "
            f"{result.recalled} resumed) in {time.perf_counter() - start:.1f} s; report: {result.report}"
        )
    return 0


def _add_batch_options(parser: argparse.ArgumentParser) -> None:
    """Where runs are computed, resuming, quiet: shared by ``sweep`` and ``reproduce``."""
    parser.add_argument(
        "--workers", type=_positive_int, default=None, help="local worker processes (default: all cores)"
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help=f"compute on the Dask scheduler at ADDRESS, e.g. tcp://host:8786 (default: ${SCHEDULER_ENV} if set)",
    )
    where.add_argument(
        "--cluster", metavar="local:N", default=None, help="compute on a local Dask cluster of N worker processes"
    )
    parser.add_argument("--resume", action="store_true", help="reuse the finished runs in OUT/runs/")
    parser.add_argument("--quiet", action="store_true", help="no progress bar, no summary line")


def _add_sweep_parser(sub) -> None:
    sweep = sub.add_parser("sweep", help="simulate a parameter sweep; write one tidy CSV and a plot per metric")
    sweep.add_argument("--task", required=True, help="task name (see 'etzd tasks') or a CSV file t,x,y,z,phi,theta,psi")
    sweep.add_argument(
        "--controller", default="etzd", help=f"one or a comma list of {', '.join(CONTROLLERS.names())} (default: etzd)"
    )
    sweep.add_argument("--param", required=True, choices=["gamma", "lambda"], help="the swept parameter")
    sweep.add_argument(
        "--values",
        required=True,
        metavar="START:STOP:STEP|A,B,C",
        help="values of the swept parameter (a range includes STOP when it lands on the grid)",
    )
    sweep.add_argument("--lambda", dest="lam", type=float, default=50.0, help="lambda when sweeping gamma (default 50)")
    sweep.add_argument("--gamma", type=float, default=None, help="gamma of ETZD when sweeping lambda")
    add_run_options(sweep)
    sweep.add_argument(
        "--seeds",
        metavar="A:B|A,B,C",
        default=None,
        help="Monte Carlo: every run once per sensor seed A..B-1 (replaces --seed; needs sensor noise); "
        "adds <name>_summary.csv with the mean, std and 95%% interval of every metric",
    )
    sweep.add_argument("--out", required=True, metavar="DIR", help="output folder")
    sweep.add_argument("--name", default=None, help="file stem (default: sweep_<task>_<param>)")
    sweep.add_argument("--formats", type=_formats, default=("png",), help="figure formats (default: png)")
    _add_batch_options(sweep)
    sweep.set_defaults(func=_cmd_sweep)


def _add_reproduce_parser(sub) -> None:
    rep = sub.add_parser("reproduce", help="reproduce the paper's figures and tables, and write report.md")
    rep.add_argument("--out", metavar="DIR", help="output folder (figures, CSVs, report.md, runs/)")
    rep.add_argument("--only", metavar="NAMES", help="comma list of experiments (see --list)")
    rep.add_argument("--list", action="store_true", help="list the experiments and exit")
    rep.add_argument("--duration", type=float, default=None, help="simulated time, s (default: the paper's 8)")
    rep.add_argument(
        "--points", type=_positive_int, default=None, help="points of every sweep grid (default: full resolution)"
    )
    _model_options(rep, defaults.PAPER_MODEL)
    rep.add_argument("--tau", type=float, default=defaults.TAU, help="control period, s (default: %(default)s)")
    _sensor_options(rep)
    rep.add_argument("--formats", type=_formats, default=("png", "svg"), help="figure formats (default: png,svg)")
    _add_batch_options(rep)
    rep.set_defaults(func=_cmd_reproduce)


def _cmd_pareto(args: argparse.Namespace) -> int:
    if args.condition is not None:
        return realistic_cli.cmd_pareto(args)
    if args.task is None:
        raise EtzdError("pareto: --task is required (without --condition)")
    noisy = args.noise_position or args.noise_orientation
    sensor = (args.noise_position, args.noise_orientation, "difference", args.seed) if noisy else None
    start = time.perf_counter()
    with batch_executor(args.scheduler, args.cluster) as executor:
        runner = Runner(
            Path(args.out) / "runs",
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            executor=executor,
        )
        out = pareto_study(args.task, args.out, runner, sensor, args.points, args.duration, args.tau, args.formats)
    if not args.quiet:
        for target in out.summary["targets"].values():
            best = target["best"]
            text = "none within the MAPE bound" if best is None else (
                f"{describe(best)}: {best['update_count']} updates ({100 * best['update_ratio']:.2f}%), "
                f"{best['MAPE_ratio']:.2f}x ZD's MAPE, {best['bytes_sent']} B" + ("" if best["met"] else " (NOT met)")
            )  # fmt: skip
            print(f"{target['label']}: {text}")
        print(
            f"{len(out.rows) + 1} runs ({out.simulated} simulated, {out.recalled} resumed) in "
            f"{time.perf_counter() - start:.1f} s; wrote {out.csv}, {out.json.name}, "
            f"{', '.join(p.name for p in out.figures)}"
        )
    return 0


def _add_pareto_parser(sub) -> None:
    par = sub.add_parser(
        "pareto", help="every trigger x hold at lambda = 50: updates and bytes vs MAPE, the Pareto fronts (issue 8)"
    )
    par.add_argument("--task", choices=tasks.names(), help="task (see 'etzd tasks'; with --condition: both by default)")
    par.add_argument("--out", required=True, metavar="DIR", help="output folder (CSV, JSON, figure, runs/)")
    par.add_argument(
        "--points", type=_positive_int, default=None, help="values of each swept parameter range (default: 10)"
    )
    par.add_argument("--duration", type=float, default=None, help="simulated time, s (default: the task's, 8)")
    par.add_argument("--tau", type=float, default=defaults.TAU, help="control period, s (default: %(default)s)")
    par.add_argument("--noise-position", type=float, default=0.0, metavar="STD", help="pose noise std, m")
    par.add_argument("--noise-orientation", type=float, default=0.0, metavar="STD", help="angle noise std, rad")
    par.add_argument("--seed", type=int, default=0, help="seed of the sensor noise (twist: differenced; default: 0)")
    par.add_argument("--formats", type=_formats, default=("png",), help="figure formats (default: png)")
    realistic_cli.add_pareto_flags(par)
    _add_batch_options(par)
    par.set_defaults(func=_cmd_pareto)


def _run_from_file(path: str) -> RunConfig:
    """The configuration saved in a run's JSON (``etzd run --out`` or a sweep's ``runs/<key>.json``)."""
    try:
        record = json.loads(read_bounded(path, "a run's JSON file", ConfigError))
    except ValueError as exc:
        if isinstance(exc, EtzdError):
            raise
        raise ConfigError(f"{path}: not valid JSON: {exc}") from None
    if not isinstance(record, dict) or not isinstance(record.get("config"), dict):
        raise ConfigError(
            f"{path}: holds no run configuration ('config'); write runs with etzd run --out or etzd sweep"
        )
    return RunConfig.from_dict(record["config"], source=path)


def _cmd_animate(args: argparse.Namespace) -> int:
    config = _run_from_file(args.run)
    result = config.run()
    path = result.animate(args.out, platform=load_platform(config.platform), fps=args.fps, speed=args.speed)
    print(f"wrote {path} ({result.label} on {result.task_name!r}, {len(result)} samples)")
    return 0


def _cmd_mujoco_model(args: argparse.Namespace) -> int:
    try:  # the optional extra, imported only by the command that needs it
        from . import mujoco as mj
    except ModuleNotFoundError as exc:
        raise EtzdError(f"etzd mujoco-model needs MuJoCo: pip install 'etzd[mujoco]' ({exc})") from None
    xml = mj.model_xml(load_platform(args.platform), payload_mass=args.payload_mass)
    out = atomic_write_text(args.out, xml)
    print(f"wrote {out} (MJCF, {len(xml.splitlines())} lines)")
    return 0


def _add_model_parsers(sub) -> None:
    anim = sub.add_parser("animate", help="re-run a saved run and write a GIF (or MP4 with ffmpeg) of the platform")
    anim.add_argument("run", metavar="RUN.json", help="a run's JSON: etzd run --out, or a sweep's runs/<key>.json")
    anim.add_argument("--out", required=True, metavar="FILE", help="the .gif (or .mp4) to write")
    anim.add_argument("--fps", type=float, default=30.0, help="frames per second (default: 30)")
    anim.add_argument("--speed", type=float, default=1.0, help="playback speed, 2 = twice real time (default: 1)")
    anim.set_defaults(func=_cmd_animate)
    model = sub.add_parser("mujoco-model", help="write the MuJoCo (MJCF) model of a platform")
    model.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in default)")
    model.add_argument("--payload-mass", type=float, default=2.0, help="mass of the platform and payload, kg")
    model.add_argument("--out", required=True, metavar="FILE", help="the .xml to write")
    model.set_defaults(func=_cmd_mujoco_model)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="etzd",
        description="ZD and ETZD motion control of Stewart platforms (reproduction and extension of the ETZD paper).",
    )
    parser.add_argument("--version", action="version", version=f"etzd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    describe = sub.add_parser("describe", help="print a platform's geometry and home leg lengths")
    describe.add_argument("--platform", metavar="TOML", help="platform file (default: the built-in default)")
    describe.set_defaults(func=_cmd_describe)

    sub.add_parser("tasks", help="list the built-in tasks").set_defaults(func=_cmd_tasks)

    run = sub.add_parser("run", help="simulate one run and print its metrics")
    run.add_argument("--task", required=True, help="task name (see 'etzd tasks') or a CSV file t,x,y,z,phi,theta,psi")
    run.add_argument("--controller", default="etzd", help=f"{', '.join(CONTROLLERS.names())} (default: etzd)")
    run.add_argument("--lambda", dest="lam", type=float, default=50.0, help="ZD rate lambda, 1/s (default: 50)")
    run.add_argument("--gamma", type=float, default=None, help="ETZD trigger gamma, 1/s (required for etzd)")
    run.add_argument("--initial-pose", metavar="X,Y,Z,PHI,THETA,PSI", help="start away from the path")
    add_run_options(run)
    run.add_argument("--out", metavar="DIR", help="write the CSV, JSON and figures of the run here")
    run.add_argument("--svg", action="store_true", help="also write SVG figures")
    run.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    run.set_defaults(func=_cmd_run)
    _add_sweep_parser(sub)
    _add_reproduce_parser(sub)
    _add_pareto_parser(sub)
    _add_model_parsers(sub)
    return parser


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised where SIGINT raises KeyboardInterrupt, so that both keep what is finished."""


def _raise_terminated(signum, frame) -> None:
    raise _Terminated


def _kept(args: argparse.Namespace) -> str:
    """What an interrupted command leaves behind, for the message on stderr."""
    out = getattr(args, "out", None)
    if args.func in (_cmd_sweep, _cmd_reproduce) and out is not None:
        return f"; finished runs are kept in {Path(out) / 'runs'} (run again with --resume to continue)"
    return ""


def _report_rejected(rejected: Sequence[str]) -> None:
    """One summary line on stderr (even with --quiet) when stored runs failed verification."""
    if rejected:
        more = f" (and {len(rejected) - 1} more)" if len(rejected) > 1 else ""
        print(
            f"etzd: warning: {len(rejected)} stored run(s) did not verify and were recomputed: {rejected[0]}{more}",
            file=sys.stderr,
        )


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 0
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        return args.func(args)
    except _Terminated:
        print(f"etzd: terminated{_kept(args)}", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"etzd: interrupted{_kept(args)}", file=sys.stderr)
        return 130
    except EtzdError as exc:
        print(f"etzd: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # an output folder that cannot be created or written, a full disk, ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"etzd: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
