"""The sweep figures (paper Figures 5-7, 10-12): metrics of ETZD over gamma, of ZD and ETZD over
lambda; their CSV, summary and report section."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..batch.table import CSV_COLUMNS, rows_to_csv
from ..config import RunConfig
from ..plotting import plot_sweep
from .context import GRIDS, Context
from .markdown import sci, section

__all__ = [
    "SWEEP_SUMMARY",
    "GAMMA_PANELS",
    "ERROR_PANELS",
    "COUNT_PANELS",
    "gamma_figure",
    "lambda_figure",
    "render_sweep",
]

SWEEP_SUMMARY = ("update_count", "MAPE", "AAPE", "MAOE", "AAOE")
GAMMA_PANELS = (("update_count",), ("MAPE", "AAPE"), ("MAOE", "AAOE"))
ERROR_PANELS = (("MAPE",), ("MAOE",), ("AAPE",), ("AAOE",))
COUNT_PANELS = (("update_count",),)


def _series_summary(rows: Sequence[dict], param: str) -> dict:
    """Per controller: range of each metric, and where the update count is lowest."""
    out: dict[str, Any] = {}
    for name in sorted({r["label"] for r in rows}):
        mine = [r for r in rows if r["label"] == name]
        counts = [r["update_count"] for r in mine]
        low = min(counts)
        out[name] = {
            "points": len(mine),
            "first": {m: mine[0][m] for m in SWEEP_SUMMARY} | {param: mine[0][param]},
            "last": {m: mine[-1][m] for m in SWEEP_SUMMARY} | {param: mine[-1][param]},
            "min_update_count": low,
            "argmin_update_count": [r[param] for r in mine if r["update_count"] == low],
            "max_update_count": max(counts),
        }
    return out


def _sweep_experiment(
    ctx: Context, number: int, specs: Sequence[RunConfig], param: str, panels, title: str, fixed: dict
) -> dict:
    rows = ctx.sweep_rows(specs, f"fig{number}")
    rows_to_csv(rows, ctx.path(f"fig{number}.csv"), CSV_COLUMNS)
    ctx.figure(plot_sweep(rows, param, None, metrics=panels, title=title), f"fig{number}")
    values = [r[param] for r in rows]
    return {
        "param": param,
        "fixed": fixed,
        "grid": {"min": min(values), "max": max(values), "points": len(set(values))},
        "series": _series_summary(rows, param),
    }


def gamma_figure(ctx: Context, task: str, number: int, grid: str) -> dict:
    """ETZD at lambda = 50 over the gamma grid (Figures 5 and 10)."""
    end = GRIDS[grid][0]
    specs = [ctx.spec(task, "ETZD", 50.0, g) for g in ctx.grid(grid)]
    title = f"Figure {number}: {task}, ETZD, λ = 50, γ ∈ (0, {end:g}] ({ctx.model_title()})"
    return _sweep_experiment(ctx, number, specs, "gamma", GAMMA_PANELS, title, {"lambda": 50.0})


def lambda_figure(ctx: Context, task: str, number: int, gamma: float, grid: str, panels) -> dict:
    """ZD vs ETZD over the lambda grid: errors (Figures 6, 11) or update counts (Figures 7, 12)."""
    end = GRIDS[grid][0]
    if panels is COUNT_PANELS:
        title = f"Figure {number}: {task}, ZD vs ETZD, γ = {gamma:g}\n({ctx.model_title()})"
    else:
        title = f"Figure {number}: {task}, ZD vs ETZD, γ = {gamma:g}, λ ∈ (0, {end:g}] ({ctx.model_title()})"
    specs = [ctx.spec(task, c, lam, gamma if c == "ETZD" else None) for c in ("ZD", "ETZD") for lam in ctx.grid(grid)]
    return _sweep_experiment(ctx, number, specs, "lambda", panels, title, {"gamma": gamma})


def _symbol(param: str) -> str:
    return "γ" if param == "gamma" else "λ"


def render_sweep(summary: dict) -> str:
    """The report section of a sweep figure: its grid and, per controller, the metrics' ends."""
    param, symbol = summary["param"], _symbol(summary["param"])
    parts = []
    for controller, block in summary["series"].items():
        first, last = block["first"], block["last"]
        fewest = f"fewest {block['min_update_count']} at {symbol} = {block['argmin_update_count'][0]:g}"
        parts.append(
            f"{controller}: update count {first['update_count']} at {symbol} = {first[param]:g} → "
            f"{last['update_count']} at {symbol} = {last[param]:g} ({fewest}); "
            f"MAPE {sci(first['MAPE'])} → {sci(last['MAPE'])} m; MAOE {sci(first['MAOE'])} → "
            f"{sci(last['MAOE'])} rad"
        )
    g = summary["grid"]
    fixed = ", ".join(f"{_symbol(k)} = {v:g}" for k, v in summary["fixed"].items())
    grid = f"Grid: {g['points']} values of {symbol} in [{g['min']:g}, {g['max']:g}], {fixed}."
    return section(summary, "; ".join(parts) + ".", grid=grid)
