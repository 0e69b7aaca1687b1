"""The figures of one run (paper Figures 3-4, 8-9): the poses or the errors of an ETZD run, its
CSV, its summary and its report section."""

from __future__ import annotations

import numpy as np

from .._io import write_csv
from ..plotting import plot_run
from ..results import SimulationResult
from .context import Context
from .markdown import pct, sci, section

__all__ = ["RUN_METRICS", "run_metrics", "pose_experiment", "error_experiment", "render_run"]

AXES = ("x", "y", "z", "phi", "theta", "psi")
RUN_METRICS = ("update_count", "samples", "update_ratio", "MAPE", "AAPE", "MAOE", "AAOE")


def run_metrics(trace: SimulationResult) -> dict:
    return {k: trace.metrics[k] for k in RUN_METRICS}


def _title(ctx: Context, task: str, trace: SimulationResult, number: int) -> str:
    return f"Figure {number}: {task}, {trace.label}, plant {ctx.plant!r}, Jacobian {ctx.jacobian!r}"


def pose_experiment(ctx: Context, task: str, params: dict, number: int) -> dict:
    """Desired positions and orientations, desired vs actual path (Figures 3, 8)."""
    trace = ctx.runner.trace(ctx.spec(task, "ETZD", params["lam"], params["gamma"]))
    ctx.figure(plot_run(trace, None, title=_title(ctx, task, trace, number))["pose"], f"fig{number}")
    columns = {"t": trace.t}
    columns.update({f"rd_{a}": trace.pose_desired[:, i] for i, a in enumerate(AXES)})
    columns.update({f"ra_{a}": trace.pose_actual[:, i] for i, a in enumerate(AXES[:3])})
    write_csv(ctx.path(f"fig{number}.csv"), columns)
    return {"params": params, "metrics": run_metrics(trace)}


def error_experiment(ctx: Context, task: str, params: dict, number: int) -> dict:
    """Position and orientation errors, ETZD's update count against ZD's (Figures 4, 9)."""
    trace = ctx.runner.trace(ctx.spec(task, "ETZD", params["lam"], params["gamma"]))
    ctx.figure(plot_run(trace, None, title=_title(ctx, task, trace, number))["errors"], f"fig{number}")
    columns = {"t": trace.t}
    columns.update({f"e_{a}": trace.error[:, i] for i, a in enumerate(AXES)})
    columns["updated"] = trace.updated.astype(np.int64)
    columns["update_count_etzd"] = np.cumsum(trace.updated)
    columns["update_count_zd"] = np.arange(1, trace.t.size + 1)
    write_csv(ctx.path(f"fig{number}.csv"), columns, ("updated", "update_count_etzd", "update_count_zd"))
    return {
        "params": params,
        "metrics": run_metrics(trace),
        "max_abs_position_error": trace.metrics["MAPE"],
        "max_abs_orientation_error": trace.metrics["MAOE"],
    }


def render_run(summary: dict) -> str:
    """The report section of a one-run figure."""
    m = summary["metrics"]
    ours = (
        f"ETZD {m['update_count']} updates of {m['samples']} ({pct(m['update_ratio'])}); max\\|e_pos\\| "
        f"{sci(m['MAPE'])} m, max\\|e_ori\\| {sci(m['MAOE'])} rad; AAPE {sci(m['AAPE'])} m, "
        f"AAOE {sci(m['AAOE'])} rad."
    )
    return section(summary, ours)
