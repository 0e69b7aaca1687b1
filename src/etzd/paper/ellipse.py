"""§3.2, the ellipse-shaped path: Figures 8-12 and the ellipse's numbers in the text."""

from __future__ import annotations

from ..batch.table import rows_to_csv
from ..config import RunConfig
from .context import Context
from .markdown import pct, sci, section, table
from .published import ELLIPSE, PAPER
from .registry import experiment
from .runs import error_experiment, pose_experiment, render_run, run_metrics
from .sweeps import COUNT_PANELS, ERROR_PANELS, SWEEP_SUMMARY, gamma_figure, lambda_figure, render_sweep

__all__ = ["fig8", "fig9", "table_ellipse", "fig10", "fig11", "fig12"]


def _etzd(ctx: Context) -> list[RunConfig]:
    return [ctx.spec("ellipse", "ETZD", ELLIPSE["lam"], ELLIPSE["gamma"])]


@experiment(
    "fig8",
    "§3.2",
    "ellipse, ETZD γ=25 λ=100: desired positions, orientations; desired vs actual path",
    render_run,
    traces=_etzd,
)
def fig8(ctx: Context) -> dict:
    return pose_experiment(ctx, "ellipse", ELLIPSE, 8)


@experiment(
    "fig9",
    "§3.2",
    "ellipse, ETZD γ=25 λ=100: position and orientation errors; update counts vs ZD",
    render_run,
    traces=_etzd,
)
def fig9(ctx: Context) -> dict:
    return error_experiment(ctx, "ellipse", ELLIPSE, 9)


def render_table_ellipse(summary: dict) -> str:
    """The ellipse's numbers: the paper's and ours."""
    et, p = summary["ours"]["ETZD"], summary["paper"]
    rows = [
        ["ETZD update count", str(p["update_count"]), str(et["update_count"])],
        ["share of ZD's updates", pct(p["update_ratio"]), pct(et["update_ratio"])],
        ["max\\|e_pos\\| (m)", f"< {p['position']:g}", sci(et["MAPE"])],
        ["max\\|e_ori\\| (rad)", f"< {p['orientation']:g}", sci(et["MAOE"])],
    ]
    return section(summary, "\n\n" + table(["quantity", "paper", "ours"], rows))


@experiment(
    "table-ellipse",
    "§3.2",
    "ellipse γ=25 λ=100: ETZD update count (paper: 12440 = 77.75%) and error bounds",
    render_table_ellipse,
    traces=_etzd,
)
def table_ellipse(ctx: Context) -> dict:
    etzd = ctx.runner.trace(ctx.spec("ellipse", "ETZD", ELLIPSE["lam"], ELLIPSE["gamma"]))
    zd = ctx.runner.metrics([ctx.spec("ellipse", "ZD", ELLIPSE["lam"])], label="table-ellipse")[0]["metrics"]
    m = etzd.metrics
    paper = PAPER["ellipse"]
    rows = [
        {"quantity": "ETZD update_count", "paper": paper["update_count"], "ours": m["update_count"]},
        {"quantity": "ETZD update_ratio", "paper": paper["update_ratio"], "ours": m["update_ratio"]},
        {"quantity": "ETZD max |e_position| (m)", "paper": paper["position"], "ours": m["MAPE"]},
        {"quantity": "ETZD max |e_orientation| (rad)", "paper": paper["orientation"], "ours": m["MAOE"]},
        {"quantity": "ZD update_count", "paper": PAPER["samples"], "ours": zd["update_count"]},
        {"quantity": "ZD MAPE (m)", "paper": None, "ours": zd["MAPE"]},
        {"quantity": "ZD MAOE (rad)", "paper": None, "ours": zd["MAOE"]},
    ]
    rows_to_csv(rows, ctx.path("table-ellipse.csv"), ["quantity", "paper", "ours"])
    return {
        "params": ELLIPSE,
        "ours": {"ETZD": run_metrics(etzd), "ZD": {k: zd[k] for k in SWEEP_SUMMARY}},
        "paper": paper,
    }


@experiment("fig10", "§3.2", "ellipse, ETZD λ=50: update count, MAPE/AAPE, MAOE/AAOE over γ ∈ (0, 50]", render_sweep)
def fig10(ctx: Context) -> dict:
    return gamma_figure(ctx, "ellipse", 10, "fig10")


@experiment("fig11", "§3.2", "ellipse, ZD vs ETZD γ=25: MAPE, MAOE, AAPE, AAOE over λ ∈ (0, 2500]", render_sweep)
def fig11(ctx: Context) -> dict:
    return lambda_figure(ctx, "ellipse", 11, 25.0, "fig11", ERROR_PANELS)


@experiment("fig12", "§3.2", "ellipse, ZD vs ETZD γ=25: control update count over λ ∈ (0, 2500]", render_sweep)
def fig12(ctx: Context) -> dict:
    return lambda_figure(ctx, "ellipse", 12, 25.0, "fig11", COUNT_PANELS)
