"""§3.1, the rhomboid-shaped path: Figures 3-7 and Table 2."""

from __future__ import annotations

from typing import Any

from ..batch.table import rows_to_csv
from ..config import RunConfig
from .context import Context
from .lag import lag_analysis
from .markdown import fmt, section, table
from .published import PAPER, RHOMBOID
from .registry import experiment
from .runs import error_experiment, pose_experiment, render_run, run_metrics
from .sweeps import COUNT_PANELS, ERROR_PANELS, gamma_figure, lambda_figure, render_sweep

__all__ = ["fig3", "fig4", "fig5", "fig6", "fig7", "table2"]

TABLE_METRICS = ("update_count", "MAPE", "AAPE", "MAOE", "AAOE")


def _etzd(ctx: Context) -> list[RunConfig]:
    return [ctx.spec("rhomboid", "ETZD", RHOMBOID["lam"], RHOMBOID["gamma"])]


def _both(ctx: Context) -> list[RunConfig]:
    return [ctx.spec("rhomboid", "ZD", RHOMBOID["lam"]), *_etzd(ctx)]


@experiment(
    "fig3",
    "§3.1",
    "rhomboid, ETZD γ=15 λ=50: desired positions, orientations; desired vs actual path",
    render_run,
    traces=_etzd,
)
def fig3(ctx: Context) -> dict:
    return pose_experiment(ctx, "rhomboid", RHOMBOID, 3)


@experiment(
    "fig4",
    "§3.1",
    "rhomboid, ETZD γ=15 λ=50: position and orientation errors; update counts vs ZD",
    render_run,
    traces=_etzd,
)
def fig4(ctx: Context) -> dict:
    return error_experiment(ctx, "rhomboid", RHOMBOID, 4)


@experiment("fig5", "§3.1", "rhomboid, ETZD λ=50: update count, MAPE/AAPE, MAOE/AAOE over γ ∈ (0, 100]", render_sweep)
def fig5(ctx: Context) -> dict:
    return gamma_figure(ctx, "rhomboid", 5, "fig5")


@experiment("fig6", "§3.1", "rhomboid, ZD vs ETZD γ=15: MAPE, MAOE, AAPE, AAOE over λ ∈ (0, 2000]", render_sweep)
def fig6(ctx: Context) -> dict:
    return lambda_figure(ctx, "rhomboid", 6, 15.0, "fig6", ERROR_PANELS)


@experiment("fig7", "§3.1", "rhomboid, ZD vs ETZD γ=15: control update count over λ ∈ (0, 2000]", render_sweep)
def fig7(ctx: Context) -> dict:
    return lambda_figure(ctx, "rhomboid", 7, 15.0, "fig6", COUNT_PANELS)


def _table_rows(paper: dict, ours: dict) -> list[dict]:
    rows = []
    for metric in TABLE_METRICS:
        row = {"metric": metric}
        for name in ("ZD", "ETZD"):
            row[f"paper_{name}"] = paper[name][metric]
            row[f"ours_{name}"] = ours[name][metric]
        rows.append(row)
    return rows


def render_table2(summary: dict) -> str:
    """Table 2's section: the paper's numbers and ours, side by side."""
    rows = [
        [f"{c} {metric}", fmt(summary["paper"][c][metric]), fmt(summary["ours"][c][metric])]
        for c in ("ZD", "ETZD")
        for metric in TABLE_METRICS
    ]
    ours = summary["ours"]
    share = ours["ETZD"]["update_count"] / ours["ZD"]["update_count"]
    why = (
        f"ETZD updates at {100 * share:.1f}% of ZD's samples (the table below). Noise-free, the sampled loop "
        "lags the path by e ≈ τ r̈_d / (2λ), so the measured ė ≈ λ e and J = V̇ + γV ≈ (λ + γ/2)|e|² > 0 "
        "wherever the path accelerates: the trigger fires at almost every sample. The `models` section "
        "gives these numbers under the other models and with a noisy sensor; `paper-mechanism` ranks the "
        "implementations that come near the paper's count."
    )
    return section(summary, why + "\n\n" + table(["quantity", "paper", "ours"], rows))


@experiment(
    "table2",
    "§3.1",
    "rhomboid γ=15 λ=50: update count, MAPE, AAPE, MAOE, AAOE of ZD and ETZD (Table 2)",
    render_table2,
    traces=_both,
)
def table2(ctx: Context) -> dict:
    zd = ctx.runner.trace(ctx.spec("rhomboid", "ZD", RHOMBOID["lam"]))
    etzd = ctx.runner.trace(ctx.spec("rhomboid", "ETZD", RHOMBOID["lam"], RHOMBOID["gamma"]))
    ours = {"ZD": run_metrics(zd), "ETZD": run_metrics(etzd)}
    rows = _table_rows(PAPER["table2"], ours)
    rows_to_csv(rows, ctx.path("table2.csv"), list(rows[0]))
    summary: dict[str, Any] = {"params": RHOMBOID, "ours": ours, "paper": PAPER["table2"]}
    if ctx.sensor is None:
        summary["lag"] = lag_analysis(zd, RHOMBOID["gamma"])
    return summary
