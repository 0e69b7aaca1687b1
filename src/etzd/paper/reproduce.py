"""Running the registry: one experiment (:func:`run`), or the whole reproduction (:func:`reproduce`)
with ``report.md`` and ``timings.log``; every experiment of one reproduction shares one runner, so
nothing is simulated twice."""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from .._io import atomic_write_text
from ..batch.runner import Runner
from .context import Context, make_context
from .registry import get, names
from .report import build_report

__all__ = ["Reproduction", "run_one", "run", "reproduce"]


@dataclass
class Reproduction:
    """What :func:`reproduce` did: summaries by experiment, runs simulated / recalled, wall times."""

    out: Path
    summaries: dict[str, dict]
    simulated: int
    recalled: int
    distinct_runs: int
    seconds: dict[str, float]
    report: Path | None
    rejected: list[str] = field(default_factory=list)  # stored runs that did not verify, recomputed


def run_one(name: str, ctx: Context) -> dict:
    """Run the experiment ``name`` in ``ctx``; write and return its summary (``<out>/<name>.json``)."""
    exp = get(name)
    ctx.out.mkdir(parents=True, exist_ok=True)
    local = replace(ctx, files=[])
    body = exp.func(local)
    summary = {
        "name": exp.name,
        "section": exp.section,
        "description": exp.description,
        "model": local.model(),
        "points": local.points,
        "files": local.files,
        **body,
    }
    atomic_write_text(ctx.out / f"{name}.json", json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return summary


def run(
    name: str,
    out: str | os.PathLike,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    executor: cf.Executor | None = None,
    **options,
) -> dict:
    """Run one registered experiment into ``out`` (options: duration, points, plant, jacobian,
    sensor, tau, formats); return its summary.  ``executor`` computes the runs (None: local processes)."""
    runner = Runner(Path(out) / "runs", workers=workers, resume=resume, progress=progress, executor=executor)
    return run_one(name, make_context(out, runner, options))


def reproduce(
    out: str | os.PathLike,
    only: Sequence[str] | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    report: bool = True,
    runner: Runner | None = None,
    executor: cf.Executor | None = None,
    **options,
) -> Reproduction:
    """Run the registered experiments (all, or ``only``) into ``out``, then write ``report.md``
    and ``timings.log``.  Runs go to ``out/runs/``; ``resume=True`` reuses the finished ones;
    ``executor`` computes them (None: a local pool of ``workers`` processes)."""
    chosen = names() if not only else list(dict.fromkeys(only))
    for name in chosen:
        get(name)
    out = Path(out)
    runner = runner or Runner(out / "runs", workers=workers, resume=resume, progress=progress, executor=executor)
    ctx = make_context(out, runner, options)
    summaries, seconds = {}, {}
    start = time.perf_counter()
    # The plotted runs first, together: a sweep that contains one then recalls it.
    runner.traces([spec for name in chosen for spec in (get(name).traces or (lambda _: []))(ctx)], label="traces")
    seconds["traces"] = time.perf_counter() - start
    for name in chosen:
        start = time.perf_counter()
        summaries[name] = run_one(name, ctx)
        seconds[name] = time.perf_counter() - start
    report_path = None
    if report:
        start = time.perf_counter()
        report_path = build_report(out, names())
        seconds["report"] = time.perf_counter() - start
    result = Reproduction(
        out, summaries, runner.simulated, runner.recalled, runner.distinct, seconds, report_path, runner.rejected
    )
    _write_timings(result, runner)
    return result


def _write_timings(result: Reproduction, runner: Runner) -> None:
    lines = [f"{name:<14} {sec:8.2f} s" for name, sec in result.seconds.items()]
    lines.append(f"{'total':<14} {sum(result.seconds.values()):8.2f} s")
    lines.append(
        f"runs: {result.distinct_runs} distinct, {result.simulated} simulated, {result.recalled} recalled; "
        f"{runner.seconds:.2f} s simulating on {runner.workers} workers"
    )
    atomic_write_text(result.out / "timings.log", "\n".join(lines) + "\n")
