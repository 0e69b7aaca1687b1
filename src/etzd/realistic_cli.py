"""``etzd pareto --condition``: the realistic-conditions study from the command line.

The run fields of the realistic conditions (``--estimator``, ``--integral-gain``,
``--calibration-error``, ...) need no code here: ``etzd run`` and ``etzd sweep`` make a flag for every
:class:`etzd.RunConfig` field.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from . import defaults

__all__ = ["add_pareto_flags", "cmd_pareto"]


def _conditions(text: str) -> list[str]:
    from .studies.realistic import CONDITIONS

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
        "(all: everything at once), noisy-mujoco, channel-mujoco, on --task or both tasks, over its full grid",
    )


def cmd_pareto(args: argparse.Namespace) -> int:
    """``etzd pareto --condition``: every study, its CSV and JSON, one figure; the best per study."""
    from ._cli.fields import split_fields
    from ._cli.options import given
    from ._cli.runner import batch_runner
    from .batch import batch_executor
    from .errors import EtzdError
    from .studies.realistic import FULL_GRIDS, LAMBDAS, plot_realistic, realistic_study, study_configs

    config, sensor, options, flags = split_fields(given(args))
    ignored = [flag for name, flag in flags.items() if name not in ("tau", "duration")]
    if args.points is not None:
        ignored.insert(0, "--points")
    if ignored:
        raise EtzdError(f"--condition: {ignored[0]} does not apply (each condition has its own grid, model and sensor)")
    tau, duration = config.get("tau", defaults.TAU), config.get("duration")
    tasks = [args.task] if args.task is not None else list(LAMBDAS)
    plan = [(task, condition) for condition in args.condition for task in tasks]
    start = time.perf_counter()
    cpu = time.process_time()
    with batch_executor(args.scheduler, args.cluster) as executor:
        runner = batch_runner(args, executor)
        configs = []
        for task, condition in plan:
            zd, triggered = study_configs(task, condition, FULL_GRIDS[condition], tau, duration)
            configs += [*zd, *triggered]
        runner.metrics(configs, label="realistic")
        studies = [realistic_study(t, c, args.out, runner, None, tau, duration) for t, c in plan]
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
