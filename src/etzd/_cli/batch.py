"""The handlers of the batch commands ``sweep``, ``pareto`` and ``reproduce``."""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import astuple
from pathlib import Path

from ..errors import EtzdError
from .build import run_config, start_warning, sweep_grid
from .commands import warn
from .fields import canonical, split_fields
from .options import given
from .runner import batch_runner

__all__ = ["sweep", "pareto", "reproduce", "batch_runner", "report_rejected", "interrupted_note"]


def report_rejected(args: argparse.Namespace, rejected: Sequence[str]) -> None:
    """One summary line on stderr (even with --quiet) when stored runs failed verification."""
    if rejected:
        more = f" (and {len(rejected) - 1} more)" if len(rejected) > 1 else ""
        warn(args, f"{len(rejected)} stored run(s) did not verify and were recomputed: {rejected[0]}{more}")


def _summary_lines(rows: Sequence[dict]) -> list[str]:
    """The Monte Carlo summary of one point: mean and 95% interval of the main metrics."""
    lines = []
    for row in rows:
        head = f"{row['label']} ({row['runs']} runs, seeds {row['seeds']}):"
        parts = []
        for metric in ("update_count", "MAPE", "MAOE"):
            mean, low, high = (row.get(f"{metric}_{s}") for s in ("mean", "ci_low", "ci_high"))
            if mean is None:
                continue
            band = "" if low is None else f" [{low:.4g}, {high:.4g}]"
            parts.append(f"{metric} {mean:.4g}{band}")
        lines.append(f"{head} " + ", ".join(parts) + " (mean [95% interval])")
    return lines


def sweep(args: argparse.Namespace) -> int:
    from ..batch import batch_executor, parse_seeds, parse_values, run_sweep

    seeds = None if args.seeds is None else parse_seeds(args.seeds)
    if (args.param is None) != (args.values is None):
        raise EtzdError("--param and --values go together (leave both out for one point, e.g. a Monte Carlo)")
    param = None if args.param is None else args.param.strip().replace("-", "_")
    param = None if param is None else canonical(param, f"--param {param}")
    base = {"lam": 50.0}
    if param is None:
        names = [c.strip() for c in str(args.controller).split(",") if c.strip()]
        configs = [run_config(args, base, name, lenient=len(names) > 1) for name in names]
    else:
        configs = sweep_grid(args, param, parse_values(args.values), base)
    if seeds is not None and configs[0].sensor is None:
        raise EtzdError(
            "--seeds: Monte Carlo needs a noisy sensor (--position-std, --orientation-std or --leg-length-std)"
        )
    warn(args, start_warning(configs[0]))
    start = time.perf_counter()
    with batch_executor(args.scheduler, args.cluster) as executor:
        out = run_sweep(
            configs,
            param,
            args.out,
            name=args.name,
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            formats=args.formats,
            seeds=seeds,
            executor=executor,
        )
    report_rejected(args, out.rejected)
    if not args.quiet:
        if param is None and out.summary_rows:
            print("\n".join(_summary_lines(out.summary_rows)))
        wrote = ", ".join(str(p) for p in (out.csv, out.summary, *out.figures) if p is not None)
        print(
            f"{len(out.rows)} runs ({out.simulated} simulated, {out.recalled} resumed) in "
            f"{time.perf_counter() - start:.1f} s; wrote {wrote}"
        )
    return 0


def pareto(args: argparse.Namespace) -> int:
    from ..batch import batch_executor
    from ..studies.pareto import LAM, PARETO_MODEL, describe, pareto_study

    if args.condition is not None:
        from ..realistic_cli import cmd_pareto

        return cmd_pareto(args)
    if args.task is None:
        raise EtzdError("--task is required (without --condition, which runs both tasks by default)")
    fields = given(args)
    noisy = any(k in fields for k in ("position_std", "orientation_std", "leg_length_std"))
    if noisy and "twist" not in fields:  # the noisy variant differences the measured poses
        args.fields = {**fields, "twist": ("difference", "--twist")}
    config, sensor, options, flags = split_fields(given(args))
    own = [n for n in flags if n in options or n in ("gamma", "actuator", "lambda_", "controller")]
    if own:
        raise EtzdError(f"{flags[own[0]]}: the Pareto study sets every trigger's parameters and hold itself")
    model = {**PARETO_MODEL, **config}
    lam = model.pop("lam", LAM)
    probe = run_config(args, {**model, "lam": lam}, "zd")  # every field checked once, up front
    start = time.perf_counter()
    with batch_executor(args.scheduler, args.cluster) as executor:
        runner = batch_runner(args, executor)
        out = pareto_study(
            args.task,
            args.out,
            runner,
            sensor=probe.sensor,
            points=args.points,
            formats=args.formats,
            stem=args.name,
            lam=lam,
            platform=args.platform,
            **model,
        )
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


def reproduce(args: argparse.Namespace) -> int:
    from .. import defaults, paper
    from ..batch import batch_executor

    if args.list:
        for name in paper.names():
            exp = paper.get(name)
            print(f"{name:<16} {exp.section:<17} {exp.description}")
        return 0
    if args.out is None:
        raise EtzdError("--out is required (the folder to write the figures, CSVs and report.md into)")
    only = None if args.only is None else [n.strip() for n in args.only.split(",") if n.strip()]
    if only is not None and not only:
        raise EtzdError("--only: expected a comma list of experiment names (see 'etzd reproduce --list')")
    config = split_fields(given(args))[0]  # the model, tau and duration: the flags reproduce has
    model = {**defaults.PAPER_MODEL, **config}
    probe = run_config(args, model, "zd")  # every field checked once, up front
    start = time.perf_counter()
    with batch_executor(args.scheduler, args.cluster) as executor:
        result = paper.reproduce(
            args.out,
            only=only,
            workers=args.workers,
            resume=args.resume,
            progress=not args.quiet,
            executor=executor,
            points=args.points,
            sensor=None if probe.sensor is None else astuple(probe.sensor),
            formats=args.formats,
            platform=args.platform,
            **model,
        )
    report_rejected(args, result.rejected)
    if not args.quiet:
        print(
            f"{len(result.summaries)} experiments, {result.distinct_runs} runs ({result.simulated} simulated, "
            f"{result.recalled} resumed) in {time.perf_counter() - start:.1f} s; report: {result.report}"
        )
    return 0


def interrupted_note(args: argparse.Namespace) -> str:
    """What an interrupted batch command leaves behind, for the message on stderr."""
    out = getattr(args, "out", None)
    if args.command in ("sweep", "reproduce", "pareto") and out is not None:
        return f"; finished runs are kept in {Path(out) / 'runs'} (run again with --resume to continue)"
    return ""
