"""Running the registry: one experiment (:func:`run`), or the whole reproduction (:func:`reproduce`)
with ``report.md`` and ``timings.log``; every experiment of one reproduction shares one runner, so
nothing is simulated twice."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

from .._io import atomic_write_text, check_output_folder
from ..batch.runner import Runner
from ._figures import DeferredFigures
from .context import Context, make_context
from .registry import get, names
from .report import build_report

__all__ = ["Reproduction", "run_one", "run", "reproduce"]


@dataclass
class Reproduction:
    """What :func:`reproduce` did.

    Parameters
    ----------
    out : Path
        The output folder.
    summaries : dict of str to dict
        Each experiment's summary (its ``<name>.json``).
    simulated, recalled : int
        Runs computed and runs read back from the store.
    distinct_runs : int
        Different runs the experiments asked for.
    seconds : dict of str to float
        Wall time per experiment (and of the traces and the report), s.
    report : Path or None
        ``report.md``, when written.
    rejected : list of str
        Stored runs that did not verify and were recomputed.
    """

    out: Path
    summaries: dict[str, dict]
    simulated: int
    recalled: int
    distinct_runs: int
    seconds: dict[str, float]
    report: Path | None
    rejected: list[str] = field(default_factory=list)  # stored runs that did not verify, recomputed


def run_one(name: str, ctx: Context) -> dict:
    """Run the experiment ``name`` in ``ctx``; write its summary to ``<out>/<name>.json``.

    Inside a reproduction, whose figures are saved by forked processes, the summary is written once
    the experiment's figures are (it names them).

    Parameters
    ----------
    name : str
        A registered experiment.
    ctx : Context
        Where and how to run it.

    Returns
    -------
    dict
        The summary.
    """
    exp = get(name)
    check_output_folder(ctx.out)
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
    text = json.dumps(summary, indent=1, allow_nan=False) + "\n"
    deferred = DeferredFigures.active()
    if deferred is None:
        atomic_write_text(ctx.out / f"{name}.json", text)
    else:
        deferred.then(lambda: atomic_write_text(ctx.out / f"{name}.json", text))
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
    """Run one registered experiment into ``out``.

    Parameters
    ----------
    name : str
        A registered experiment.
    out : path-like
        The output folder; runs are stored in ``out/runs/``.
    workers : int, optional
        Local worker processes (default all cores).
    resume : bool
        Reuse the finished runs in ``out/runs/``.
    progress : bool
        A progress bar on stderr when it is a terminal.
    executor : concurrent.futures.Executor, optional
        Computes the runs; None: a local process pool.
    **options
        :class:`Context` fields: ``duration``, ``points``, ``plant``, ``jacobian``, ``sensor``,
        ``tau``, ``formats``.

    Returns
    -------
    dict
        The experiment's summary.
    """
    with (
        Runner(Path(out) / "runs", workers=workers, resume=resume, progress=progress, executor=executor) as runner,
        _figures(),  # every figure saved (and the summary written) before this returns
    ):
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
    """Run the registered experiments (all, or ``only``) into ``out``, then write ``report.md`` and ``timings.log``.

    Parameters
    ----------
    out : path-like
        The output folder; runs are stored in ``out/runs/``.
    only : sequence of str, optional
        The experiments to run; all when omitted.
    workers : int, optional
        Local worker processes (default all cores).
    resume : bool
        Reuse the finished runs in ``out/runs/``.
    progress : bool
        A progress bar on stderr when it is a terminal.
    report : bool
        Write ``report.md``.
    runner : etzd.batch.Runner, optional
        Computes the runs (shared with the caller); when omitted, one on ``out/runs/`` that keeps
        one local pool for the whole reproduction.
    executor : concurrent.futures.Executor, optional
        Computes the runs; None: a local pool of ``workers`` processes.
    **options
        :class:`Context` fields (``duration``, ``points``, the model, ...).

    Returns
    -------
    Reproduction

    Raises
    ------
    EtzdError
        For an unknown experiment, before any run.
    """
    chosen = names() if not only else list(dict.fromkeys(only))
    for name in chosen:
        get(name)
    out = Path(out)
    if runner is None:  # one runner, and one local pool, for every experiment
        with Runner(out / "runs", workers=workers, resume=resume, progress=progress, executor=executor) as own:
            return reproduce(out, chosen, report=report, runner=own, **options)
    summaries, seconds = {}, {}
    with _figures() as figures:  # each figure saved while the next experiment runs; all before the report
        ctx = make_context(out, runner, options)
        start = time.perf_counter()
        # The plotted runs first, together: a sweep that contains one then recalls it.
        runner.traces(_declared(chosen, "traces", ctx), label="traces")
        # The slow-compiling kinds of the later experiments compile now, beside the first experiments.
        runner.compile_ahead(_declared(chosen, "kinds", ctx))
        seconds["traces"] = time.perf_counter() - start
        for name in chosen:
            start = time.perf_counter()
            summaries[name] = run_one(name, ctx)
            seconds[name] = time.perf_counter() - start
        start = time.perf_counter()
        if figures is not None:
            figures.join()
        seconds["figures"] = time.perf_counter() - start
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


def _declared(chosen: Sequence[str], hook: str, ctx: Context) -> list:
    """The runs the experiments ``chosen`` declare through ``hook`` (``traces`` or ``kinds``), in order."""
    return [spec for name in chosen for spec in (getattr(get(name), hook) or (lambda _: []))(ctx)]


def _figures() -> contextlib.AbstractContextManager[DeferredFigures | None]:
    """Forked processes that save the figures, or None where none can fork."""
    return DeferredFigures() if DeferredFigures.available() else contextlib.nullcontext()


def _write_timings(result: Reproduction, runner: Runner) -> None:
    lines = [f"{name:<14} {sec:8.2f} s" for name, sec in result.seconds.items()]
    lines.append(f"{'total':<14} {sum(result.seconds.values()):8.2f} s")
    lines.append(
        f"runs: {result.distinct_runs} distinct, {result.simulated} simulated, {result.recalled} recalled; "
        f"{runner.seconds:.2f} s simulating on {runner.workers} workers"
    )
    atomic_write_text(result.out / "timings.log", "\n".join(lines) + "\n")
