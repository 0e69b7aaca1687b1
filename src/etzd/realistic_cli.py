"""Command-line options of the realistic conditions: the estimator, the integral action, the
calibration error (``etzd run`` / ``etzd sweep``), and ``etzd pareto --condition``."""

from __future__ import annotations

import argparse

from .estimators import ESTIMATORS

__all__ = ["add_run_flags", "run_fields", "add_pareto_flags"]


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


def add_pareto_flags(parser: argparse.ArgumentParser) -> None:
    """``--condition`` of ``etzd pareto``: the realistic-conditions study instead of the ideal grid."""
    from .paper.realistic import CONDITIONS

    parser.add_argument(
        "--condition",
        choices=[*CONDITIONS, "all-conditions"],
        default=None,
        help="the realistic-conditions study under one condition ('all': everything at once; "
        "'all-conditions': each in turn) instead of the ideal grid",
    )
