"""Command-line options of the realistic conditions: the estimator, the integral action, the
calibration error (``etzd run`` / ``etzd sweep``), and ``etzd pareto --condition``."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from .estimators import ESTIMATORS

__all__ = ["add_run_flags", "run_fields", "add_pareto_flags", "cmd_pareto"]


def add_run_flags(parser: argparse.ArgumentParser) -> None:
    """``--estimator``, its gains, ``--integral-gain``, ``--plant-platform``, ``--calibration-error/-seed``."""
    group = parser.add_argument_group("realistic conditions")
    group.add_argument(
        "--estimator", default="none", choices=ESTIMATORS.names(), help="pose estimator (default: %(default)s)"
    )
    group.add_argument(
        "--estimator-gain", type=float, default=0.02, metavar="G", help="kalman: gain on the pose (default: 0.02)"
    )
    group.add_argument(
        "--estimator-bias-gain", type=float, default=0.0, metavar="GD", help="kalman: gain on the bias (default: 0)"
    )
    group.add_argument(
        "--integral-gain", type=float, default=0.0, metavar="LI", help="integral gain lambda_I, 1/s^2 (default: 0)"
    )
    group.add_argument("--plant-platform", metavar="TOML", help="the geometry the plant moves (default: --platform)")
    group.add_argument(
        "--calibration-error", type=float, default=0.0, metavar="STD", help="error on every joint of the plant, m"
    )
    group.add_argument("--calibration-seed", type=int, default=0, help="seed of the calibration error (default: 0)")


def run_fields(args: argparse.Namespace) -> dict:
    """The :class:`etzd.RunConfig` fields of :func:`add_run_flags`'s options."""
    return {
        "estimator": args.estimator,
        "estimator_gain": args.estimator_gain,
        "estimator_bias_gain": args.estimator_bias_gain,
        "integral_gain": args.integral_gain,
        "plant_platform": args.plant_platform,
        "calibration_error": args.calibration_error,
        "calibration_seed": args.calibration_seed,
    }


def _conditions(text: str) -> list[str]:
    from .paper.realistic import CONDITIONS

    names = [c.strip() for c in text.split(",") if c.strip()]
    bad = [c for c in names if c not in CONDITIONS]
    if not names or bad:
        raise argparse.ArgumentTypeError(f"expected a comma list of {', '.join(CONDITIONS)}, got {text!r}")
    return list(dict.fromkeys(names))


def add_pareto_flags(parser: argparse.ArgumentParser) -> None:
    """``--condition`` of ``etzd pareto``: the realistic-conditions study instead of the ideal grid."""
    parser.add_argument(
        "--condition",
        type=_conditions,
        default=None,
        metavar="LIST",
        help="the realistic-conditions study: a comma list of noisy, mujoco, calibration, channel, all "
        "(all: everything at once), on --task or both tasks, over its full grid",
    )


def cmd_pareto(args: argparse.Namespace) -> int:
    """``etzd pareto --condition``: every study, its CSV and JSON, one figure; the best per study."""
    from .batch import Runner, batch_executor
    from .errors import EtzdError
    from .paper.realistic import FULL_GRIDS, LAMBDAS, realistic_study, study_configs
    from .paper.realistic_report import plot_realistic

    ignored = [
        flag
        for flag, value in (
            ("--points", args.points),
            ("--noise-position", args.noise_position),
            ("--noise-orientation", args.noise_orientation),
        )
        if value
    ]
    if ignored:
        raise EtzdError(f"pareto --condition: {ignored[0]} does not apply (each condition has its own grid and sensor)")
    tasks = [args.task] if args.task is not None else list(LAMBDAS)
    plan = [(task, condition) for condition in args.condition for task in tasks]
    start = time.perf_counter()
    cpu = time.process_time()
    with batch_executor(args.scheduler, args.cluster) as executor:
        runner = Runner(
            Path(args.out) / "runs",
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            executor=executor,
        )
        configs = []
        for task, condition in plan:
            zd, triggered = study_configs(task, condition, FULL_GRIDS[condition], args.tau, args.duration)
            configs += [*zd, *triggered]
        runner.metrics(configs, label="realistic")
        studies = [realistic_study(t, c, args.out, runner, None, args.tau, args.duration) for t, c in plan]
    figures = plot_realistic(studies, Path(args.out) / "realistic.png", args.formats)
    if not args.quiet:
        for study in studies:
            best, target = study["best"], study["target"]
            goal = f"<= {100 * target['max_update_ratio']:g}% at <= {target['max_MAPE_ratio']:g}x"
            ref = study["reference"]
            text = (
                "none within the MAPE bound (NOT met)"
                if best is None
                else (
                    f"{best['label']}: {best['update_count']} updates ({100 * best['update_ratio']:.2f}%), "
                    f"{best['MAPE_ratio']:.2f}x" + ("" if best["met"] else " (NOT met)")
                )
            )
            print(
                f"{study['condition']} {study['task']} ({goal}; reference {ref['label']}, "
                f"MAPE {ref['MAPE']:.3g}): {text}"
            )
        print(
            f"{len(configs)} runs ({runner.simulated} simulated, {runner.recalled} resumed) in "
            f"{time.perf_counter() - start:.1f} s ({time.process_time() - cpu:.1f} s CPU in this process); "
            f"wrote {', '.join(p.name for p in figures)} and realistic-<condition>-<task>.csv/.json in {args.out}"
        )
    return 0
