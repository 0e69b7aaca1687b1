"""The paper's numbers under every model of :data:`MODEL_VARIANTS` (not in the paper): the runs,
``models.csv``, the figures over lambda per model; the report's side-by-side table is rendered by
:mod:`etzd.paper.comparison`."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import astuple
from typing import Any

from ..batch.table import CSV_COLUMNS, rows_to_csv
from ..plotting import plot_sweep
from ..sensors import Sensor
from .comparison import comparison, render_models
from .context import Context, sensor_dict
from .published import PAPER
from .registry import experiment
from .sweeps import SWEEP_SUMMARY

__all__ = ["models", "MODEL_VARIANTS", "NOISE_SENSOR"]

#: The noisy sensor of the report: N(0, (1 um)^2) on positions, N(0, (1 urad)^2) on angles, the twist
#: as the backward difference of the measured poses, seed 0.
NOISE_SENSOR = (1e-6, 1e-6, "difference", 0)

#: The models of the report's side-by-side table: (label, plant, Jacobian, sensor).
MODEL_VARIANTS = (
    ("paper model", "pose", "paper", None),
    ("paper model + noise", "pose", "paper", NOISE_SENSOR),
    ("consistent model", "legs", "exact", None),
    ("consistent model + noise", "legs", "exact", NOISE_SENSOR),
    ("paper's Jacobian on the real plant", "legs", "paper", None),
)


def _nearest(rows: Sequence[dict], lam: float) -> dict:
    """``{"lambda", "update_count"}`` of the row whose lambda is nearest ``lam``."""
    row = min(rows, key=lambda r: (abs(r["lambda"] - lam), r["lambda"]))
    return {"lambda": row["lambda"], "update_count": row["update_count"]}


def _variant_numbers(ctx: Context, plant: str, jacobian: str, sensor: tuple | None, fine: bool) -> dict:
    model = {"plant": plant, "jacobian": jacobian, "sensor": sensor}
    single = [
        ctx.spec("rhomboid", "ZD", 50.0, **model),
        ctx.spec("rhomboid", "ETZD", 50.0, 15.0, **model),
        ctx.spec("ellipse", "ZD", 100.0, **model),
        ctx.spec("ellipse", "ETZD", 100.0, 25.0, **model),
    ]
    r_zd, r_et, e_zd, e_et = ctx.sweep_rows(single, "models")
    out: dict[str, Any] = {
        "rhomboid": {"ZD": {k: r_zd[k] for k in SWEEP_SUMMARY}, "ETZD": {k: r_et[k] for k in SWEEP_SUMMARY}},
        "ellipse": {
            "ZD": {k: e_zd[k] for k in SWEEP_SUMMARY},
            "ETZD": {k: e_et[k] for k in (*SWEEP_SUMMARY, "update_ratio")},
        },
        "argmin": {},
    }
    for task, gamma, fine_grid, coarse_grid in (
        ("rhomboid", 15.0, "fig6", "models-rhomboid"),
        ("ellipse", 25.0, "fig11", "models-ellipse"),
    ):
        grid = ctx.grid(fine_grid if fine else coarse_grid)
        specs = [ctx.spec(task, "ETZD", lam, gamma, **model) for lam in grid]
        rows = ctx.sweep_rows(specs, f"models {task}")
        counts = [r["update_count"] for r in rows]
        low = min(counts)
        out["argmin"][task] = {
            "gamma": gamma,
            "grid_min": grid[0],
            "grid_max": grid[-1],
            "grid_points": len(grid),
            "min_update_count": low,
            "max_update_count": max(counts),
            "argmin_lambda": [r["lambda"] for r in rows if r["update_count"] == low],
            "at_paper_lambda": _nearest(rows, PAPER["argmin_lambda"][task]),
        }
    return out


@experiment(
    "models",
    "§3.1-3.2",
    "the paper's published numbers under the paper's and the consistent model, "
    "with and without sensor noise, and the paper's Jacobian on the real plant",
    render_models,
    preamble=comparison,
)
def models(ctx: Context) -> dict:
    variants = []
    rows = []
    for label, plant, jacobian, sensor in MODEL_VARIANTS:
        fine = (plant, jacobian, sensor) == ("pose", "paper", None)
        numbers = _variant_numbers(ctx, plant, jacobian, sensor, fine)
        variants.append(
            {"label": label, "plant": plant, "jacobian": jacobian, "sensor": sensor_dict(sensor), "numbers": numbers}
        )
        for task, block in (("rhomboid", numbers["rhomboid"]), ("ellipse", numbers["ellipse"])):
            for controller, metrics in block.items():
                for metric, value in metrics.items():
                    rows.append(
                        {
                            "model": label,
                            "plant": plant,
                            "jacobian": jacobian,
                            "noise": "" if sensor is None else "noisy",
                            "task": task,
                            "quantity": f"{controller} {metric}",
                            "value": value,
                        }
                    )
        for task, block in numbers["argmin"].items():
            rows.append(
                {
                    "model": label,
                    "plant": plant,
                    "jacobian": jacobian,
                    "noise": "" if sensor is None else "noisy",
                    "task": task,
                    "quantity": "ETZD argmin_lambda update_count",
                    "value": block["argmin_lambda"][0],
                }
            )
    rows_to_csv(rows, ctx.path("models.csv"), list(rows[0]))
    _models_figures(ctx, variants)
    return {"variants": variants, "paper": PAPER, "noise_sensor": sensor_dict(NOISE_SENSOR)}


def _models_figures(ctx: Context, variants: Sequence[dict]) -> None:
    """ETZD update count and MAPE over lambda under each model (runs already computed)."""
    for task, gamma, fine_grid, coarse_grid in (
        ("rhomboid", 15.0, "fig6", "models-rhomboid"),
        ("ellipse", 25.0, "fig11", "models-ellipse"),
    ):
        rows = []
        for variant in variants:
            sensor = variant["sensor"]
            sensor = None if sensor is None else astuple(Sensor(**sensor))
            fine = (variant["plant"], variant["jacobian"], sensor) == ("pose", "paper", None)
            specs = [
                ctx.spec(task, "ETZD", lam, gamma, plant=variant["plant"], jacobian=variant["jacobian"], sensor=sensor)
                for lam in ctx.grid(fine_grid if fine else coarse_grid)
            ]
            rows += [{**row, "model": variant["label"]} for row in ctx.sweep_rows(specs, f"models {task}")]
        rows_to_csv(rows, ctx.path(f"models-{task}.csv"), ["model", *CSV_COLUMNS])
        title = f"{task}: ETZD (γ = {gamma:g}) under {len(MODEL_VARIANTS)} models"
        fig = plot_sweep(
            rows, "lambda", None, metrics=(("update_count",), ("MAPE",), ("MAOE",)), group="model", title=title
        )
        ctx.figure(fig, f"models-{task}")
