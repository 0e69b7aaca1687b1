"""The paper's figures and tables as a registry of small functions (paper §3).

Each experiment is registered under its name (``fig3`` ... ``fig12``, ``table2``, ``table-ellipse``,
``models``) with the paper section it reproduces and a one-line description.  It receives a
:class:`Context` (output folder, model, horizon, grid resolution, and a shared
:class:`etzd.sweep.Runner`), writes its figure (PNG, SVG) and the CSV of every number plotted
into the output folder, and returns a JSON-able summary that :mod:`etzd.report` turns into
``report.md``.  Figures that share runs (3/4, 6/7, 8/9, 11/12, the tables) share them through
the runner: nothing is simulated twice in one reproduction.

By default the figures use the paper's own model (plant ``"pose"``, Jacobian ``"paper"``), the
noise-free sensor, tau = 5e-4 s and the task's 8 s.  Full-resolution grids (the paper gives only
the ranges): gamma in (0, 100] step 1 (Figure 5) and (0, 50] step 0.5 (Figure 10); lambda in
(0, 2000] and (0, 2500] step 10 (Figures 6-7, 11-12).  ``points`` replaces every grid by that
many evenly spaced points of the same range (tests use 3).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import defaults
from ._io import atomic_write_text, write_csv
from .config import RunConfig
from .errors import EtzdError
from .geometry import StewartPlatform
from .plotting import plot_run, plot_sweep, save_figure
from .report import build_report
from .results import SimulationResult
from .sensors import Sensor
from .sweep import CSV_COLUMNS, Runner, record_row, rows_to_csv

__all__ = [
    "Experiment",
    "Context",
    "EXPERIMENTS",
    "PAPER",
    "NOISE_SENSOR",
    "MODEL_VARIANTS",
    "names",
    "get",
    "run",
    "reproduce",
    "Reproduction",
]

#: The numbers the paper publishes (§3.1 Table 2 and text; §3.2 text).
PAPER: dict[str, Any] = {
    "table2": {
        "ZD": {
            "update_count": 16000,
            "MAPE": 2.785563e-6,
            "AAPE": 2.827976e-6,
            "MAOE": 1.088682e-6,
            "AAOE": 5.521308e-7,
        },
        "ETZD": {
            "update_count": 13080,
            "MAPE": 3.062545e-6,
            "AAPE": 1.313731e-6,
            "MAOE": 2.827936e-6,
            "AAOE": 5.566368e-7,
        },
    },
    "rhomboid_bounds": {"position": 3e-6, "orientation": 3e-6},
    "ellipse": {"update_count": 12440, "update_ratio": 0.7775, "position": 3e-6, "orientation": 1.5e-6},
    "argmin_lambda": {"rhomboid": 1000.0, "ellipse": 2000.0},
    "samples": 16000,
}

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

# The paper's parameters.
RHOMBOID = {"lam": 50.0, "gamma": 15.0}
ELLIPSE = {"lam": 100.0, "gamma": 25.0}
# (range end, full-resolution number of points) of each sweep.
GRIDS = {
    "fig5": (100.0, 100),
    "fig10": (50.0, 100),
    "fig6": (2000.0, 200),
    "fig11": (2500.0, 250),
    "models-rhomboid": (2000.0, 40),
    "models-ellipse": (2500.0, 50),
}
FORMATS = ("png", "svg")


@dataclass(frozen=True)
class Experiment:
    """A registered experiment: ``func(ctx) -> summary``."""

    name: str
    section: str
    description: str
    func: Callable[[Context], dict]
    traces: Callable[[Context], list[RunConfig]] | None = None


EXPERIMENTS: dict[str, Experiment] = {}


def experiment(
    name: str, section: str, description: str, traces: Callable[[Context], list[RunConfig]] | None = None
) -> Callable:
    """Register ``func`` as the experiment ``name`` reproducing paper ``section``; ``traces(ctx)`` names
    the runs whose per-sample arrays it plots (computed first, so that no sweep simulates them twice)."""

    def register(func: Callable[[Context], dict]) -> Callable[[Context], dict]:
        EXPERIMENTS[name] = Experiment(name, section, description, func, traces)
        return func

    return register


def names() -> list[str]:
    """Registered experiment names, in the paper's order."""
    return list(EXPERIMENTS)


def get(name: str) -> Experiment:
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise EtzdError(f"unknown experiment {name!r} (known: {', '.join(EXPERIMENTS)})") from None


@dataclass
class Context:
    """What an experiment needs: where to write, which model, how fine, and the shared runner.

    Parameters
    ----------
    out : Path
        Output folder (created).
    runner : Runner
        Computes or recalls runs; shared by the experiments of one reproduction.
    duration : float or None
        Simulated time, s (None: the task's 8 s).
    points : int or None
        Points of every sweep grid (None: full resolution, see :data:`GRIDS`).
    plant, jacobian, actuator : str
        Model of the figures (default the paper's: ``"pose"``, ``"paper"``, the ideal hold ``"ideal"``).
    sensor : tuple or None
        ``(position_std, orientation_std, twist, seed)`` or None (ideal).
    tau : float
        Control period, s.
    formats : sequence of str
        Figure formats.
    """

    out: Path
    runner: Runner
    duration: float | None = None
    points: int | None = None
    plant: str = defaults.PAPER_MODEL["plant"]
    jacobian: str = defaults.PAPER_MODEL["jacobian"]
    actuator: str = defaults.PAPER_MODEL["actuator"]
    sensor: tuple | None = None
    tau: float = defaults.TAU
    formats: Sequence[str] = FORMATS
    files: list[str] = field(default_factory=list)

    def spec(self, task: str, controller: str, lam: float, gamma: float | None = None, **model) -> RunConfig:
        """A run at this context's model and horizon (``model`` overrides plant / jacobian / sensor)."""
        base = {"plant": self.plant, "jacobian": self.jacobian, "actuator": self.actuator, "sensor": self.sensor}
        return RunConfig(task, controller, lam, gamma, tau=self.tau, duration=self.duration, **{**base, **model})

    def grid(self, name: str) -> list[float]:
        """The sweep values of grid ``name``: ``points`` evenly spaced values in (0, end]."""
        end, full = GRIDS[name]
        count = full if self.points is None else self.points
        return [float(f"{end * i / count:.12g}") for i in range(1, count + 1)]

    def model(self) -> dict:
        return {
            "plant": self.plant,
            "jacobian": self.jacobian,
            "actuator": self.actuator,
            "sensor": _sensor_dict(self.sensor),
            "tau": self.tau,
            "duration": self.duration,
        }

    def path(self, name: str) -> Path:
        self.files.append(name)
        return self.out / name

    def figure(self, fig, stem: str) -> None:
        for path in save_figure(fig, self.out / stem, self.formats):
            self.files.append(path.name)

    def sweep_rows(self, specs: Sequence[RunConfig], label: str) -> list[dict]:
        rows = [record_row(r) for r in self.runner.metrics(specs, label=label)]
        failed = [r for r in rows if r["error"] is not None]
        if failed:
            raise EtzdError(f"{label}: {len(failed)} of {len(rows)} runs failed; first: {failed[0]['error']}")
        return rows


def _sensor_dict(sensor: tuple | None) -> dict | None:
    if sensor is None:
        return None
    return dict(zip(("position_std", "orientation_std", "twist", "seed"), sensor, strict=True))


# --------------------------------------------------------------------------------------------
# Helpers shared by the experiments
# --------------------------------------------------------------------------------------------


_AXES = ("x", "y", "z", "phi", "theta", "psi")


def _run_metrics(trace: SimulationResult) -> dict:
    keys = ("update_count", "samples", "update_ratio", "MAPE", "AAPE", "MAOE", "AAOE")
    return {k: trace.metrics[k] for k in keys}


def _pose_experiment(ctx: Context, task: str, params: dict, number: int) -> dict:
    trace = ctx.runner.trace(ctx.spec(task, "ETZD", params["lam"], params["gamma"]))
    title = f"Figure {number}: {task}, {trace.label}, plant {ctx.plant!r}, Jacobian {ctx.jacobian!r}"
    ctx.figure(plot_run(trace, None, title=title)["pose"], f"fig{number}")
    columns = {"t": trace.t}
    columns.update({f"rd_{a}": trace.pose_desired[:, i] for i, a in enumerate(_AXES)})
    columns.update({f"ra_{a}": trace.pose_actual[:, i] for i, a in enumerate(_AXES[:3])})
    write_csv(ctx.path(f"fig{number}.csv"), columns)
    return {"params": params, "metrics": _run_metrics(trace)}


def _error_experiment(ctx: Context, task: str, params: dict, number: int) -> dict:
    trace = ctx.runner.trace(ctx.spec(task, "ETZD", params["lam"], params["gamma"]))
    title = f"Figure {number}: {task}, {trace.label}, plant {ctx.plant!r}, Jacobian {ctx.jacobian!r}"
    ctx.figure(plot_run(trace, None, title=title)["errors"], f"fig{number}")
    columns = {"t": trace.t}
    columns.update({f"e_{a}": trace.error[:, i] for i, a in enumerate(_AXES)})
    columns["updated"] = trace.updated.astype(np.int64)
    columns["update_count_etzd"] = np.cumsum(trace.updated)
    columns["update_count_zd"] = np.arange(1, trace.t.size + 1)
    write_csv(ctx.path(f"fig{number}.csv"), columns, ("updated", "update_count_etzd", "update_count_zd"))
    return {
        "params": params,
        "metrics": _run_metrics(trace),
        "max_abs_position_error": trace.metrics["MAPE"],
        "max_abs_orientation_error": trace.metrics["MAOE"],
    }


_SWEEP_SUMMARY = ("update_count", "MAPE", "AAPE", "MAOE", "AAOE")


def _series_summary(rows: Sequence[dict], param: str) -> dict:
    """Per controller: range of each metric, and where the update count is lowest."""
    out: dict[str, Any] = {}
    for name in sorted({r["controller"] for r in rows}):
        mine = [r for r in rows if r["controller"] == name]
        counts = [r["update_count"] for r in mine]
        low = min(counts)
        out[name] = {
            "points": len(mine),
            "first": {m: mine[0][m] for m in _SWEEP_SUMMARY} | {param: mine[0][param]},
            "last": {m: mine[-1][m] for m in _SWEEP_SUMMARY} | {param: mine[-1][param]},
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


def _lambda_specs(ctx: Context, task: str, gamma: float, grid: str, **model) -> list[RunConfig]:
    return [ctx.spec(task, c, lam, gamma, **model) for c in ("ZD", "ETZD") for lam in ctx.grid(grid)]


def _model_title(ctx: Context) -> str:
    noise = "" if ctx.sensor is None else ", noisy sensor"
    return f"plant {ctx.plant!r}, Jacobian {ctx.jacobian!r}{noise}"


# --------------------------------------------------------------------------------------------
# §3.1 Rhomboid-shaped path
# --------------------------------------------------------------------------------------------


def _rhomboid_etzd(ctx: Context) -> list[RunConfig]:
    return [ctx.spec("rhomboid", "ETZD", RHOMBOID["lam"], RHOMBOID["gamma"])]


def _ellipse_etzd(ctx: Context) -> list[RunConfig]:
    return [ctx.spec("ellipse", "ETZD", ELLIPSE["lam"], ELLIPSE["gamma"])]


def _rhomboid_both(ctx: Context) -> list[RunConfig]:
    return [ctx.spec("rhomboid", "ZD", RHOMBOID["lam"]), *_rhomboid_etzd(ctx)]


@experiment(
    "fig3", "§3.1", "rhomboid, ETZD γ=15 λ=50: desired positions, orientations; desired vs actual path", _rhomboid_etzd
)
def fig3(ctx: Context) -> dict:
    return _pose_experiment(ctx, "rhomboid", RHOMBOID, 3)


@experiment(
    "fig4", "§3.1", "rhomboid, ETZD γ=15 λ=50: position and orientation errors; update counts vs ZD", _rhomboid_etzd
)
def fig4(ctx: Context) -> dict:
    return _error_experiment(ctx, "rhomboid", RHOMBOID, 4)


_GAMMA_PANELS = (("update_count",), ("MAPE", "AAPE"), ("MAOE", "AAOE"))
_ERROR_PANELS = (("MAPE",), ("MAOE",), ("AAPE",), ("AAOE",))
_COUNT_PANELS = (("update_count",),)


def _gamma_figure(ctx: Context, task: str, number: int, grid: str) -> dict:
    """ETZD at lambda = 50 over the gamma grid (Figures 5 and 10)."""
    end = GRIDS[grid][0]
    specs = [ctx.spec(task, "ETZD", 50.0, g) for g in ctx.grid(grid)]
    title = f"Figure {number}: {task}, ETZD, λ = 50, γ ∈ (0, {end:g}] ({_model_title(ctx)})"
    return _sweep_experiment(ctx, number, specs, "gamma", _GAMMA_PANELS, title, {"lambda": 50.0})


def _lambda_figure(ctx: Context, task: str, number: int, gamma: float, grid: str, panels) -> dict:
    """ZD vs ETZD over the lambda grid: errors (Figures 6, 11) or update counts (Figures 7, 12)."""
    end = GRIDS[grid][0]
    if panels is _COUNT_PANELS:
        title = f"Figure {number}: {task}, ZD vs ETZD, γ = {gamma:g}\n({_model_title(ctx)})"
    else:
        title = f"Figure {number}: {task}, ZD vs ETZD, γ = {gamma:g}, λ ∈ (0, {end:g}] ({_model_title(ctx)})"
    specs = _lambda_specs(ctx, task, gamma, grid)
    return _sweep_experiment(ctx, number, specs, "lambda", panels, title, {"gamma": gamma})


@experiment("fig5", "§3.1", "rhomboid, ETZD λ=50: update count, MAPE/AAPE, MAOE/AAOE over γ ∈ (0, 100]")
def fig5(ctx: Context) -> dict:
    return _gamma_figure(ctx, "rhomboid", 5, "fig5")


@experiment("fig6", "§3.1", "rhomboid, ZD vs ETZD γ=15: MAPE, MAOE, AAPE, AAOE over λ ∈ (0, 2000]")
def fig6(ctx: Context) -> dict:
    return _lambda_figure(ctx, "rhomboid", 6, 15.0, "fig6", _ERROR_PANELS)


@experiment("fig7", "§3.1", "rhomboid, ZD vs ETZD γ=15: control update count over λ ∈ (0, 2000]")
def fig7(ctx: Context) -> dict:
    return _lambda_figure(ctx, "rhomboid", 7, 15.0, "fig6", _COUNT_PANELS)


def _table_rows(paper: dict, ours: dict) -> list[dict]:
    rows = []
    for metric in ("update_count", "MAPE", "AAPE", "MAOE", "AAOE"):
        row = {"metric": metric}
        for name in ("ZD", "ETZD"):
            row[f"paper_{name}"] = paper[name][metric]
            row[f"ours_{name}"] = ours[name][metric]
        rows.append(row)
    return rows


def lag_analysis(zd: SimulationResult, gamma: float, platform=None) -> dict:
    """Why a noise-free sampled ETZD fires at nearly every sample, measured on a ZD run.

    In steady state the sampled ZD loop lags by ``e ≈ tau r_d_ddot / (2 lambda)``; then
    ``e_dot ≈ lambda e`` and ``J = V_dot + gamma V ≈ (lambda + gamma / 2) |e|^2 > 0``.

    Returns
    -------
    dict
        ``lag_ratio_median``, ``lag_ratio_p05``, ``lag_ratio_p95``: ``|e_k| / (tau |r_d_ddot| / (2 lambda))``
        over the samples where ``|r_d_ddot|`` exceeds 10% of its maximum (and after ``5 / lambda`` s);
        ``J_positive_fraction``: share of samples ``k >= 1`` at which eq. (4) evaluated along the ZD
        run is positive (the ideal twist ``A^-1(r_k) u_(k-1)``).
    """
    platform = StewartPlatform.default() if platform is None else platform
    spec = zd.config
    tau, lam = spec.tau, spec.lam
    accel = np.gradient(zd.twist_desired, tau, axis=0)
    predicted = tau * np.linalg.norm(accel, axis=1) / (2.0 * lam)
    measured = np.linalg.norm(zd.error, axis=1)
    mask = (predicted > 0.1 * predicted.max()) & (zd.t > 5.0 / lam)
    ratio = measured[mask] / predicted[mask]
    kind = "exact" if spec.plant == "legs" else spec.jacobian
    A = platform.jacobian(zd.pose_actual[1:], kind)
    twist = np.linalg.solve(A, zd.u[:-1][..., None])[..., 0]
    e, e_dot = zd.error[1:], zd.twist_desired[1:] - twist
    J = np.einsum("ij,ij->i", e, e_dot) + 0.5 * gamma * np.einsum("ij,ij->i", e, e)
    return {
        "lag_ratio_median": float(np.median(ratio)) if ratio.size else None,
        "lag_ratio_p05": float(np.percentile(ratio, 5)) if ratio.size else None,
        "lag_ratio_p95": float(np.percentile(ratio, 95)) if ratio.size else None,
        "lag_samples": int(ratio.size),
        "J_positive_fraction": float(np.mean(J > 0)) if J.size else None,
        "gamma": gamma,
    }


@experiment(
    "table2",
    "§3.1",
    "rhomboid γ=15 λ=50: update count, MAPE, AAPE, MAOE, AAOE of ZD and ETZD (Table 2)",
    _rhomboid_both,
)
def table2(ctx: Context) -> dict:
    zd = ctx.runner.trace(ctx.spec("rhomboid", "ZD", RHOMBOID["lam"]))
    etzd = ctx.runner.trace(ctx.spec("rhomboid", "ETZD", RHOMBOID["lam"], RHOMBOID["gamma"]))
    ours = {"ZD": _run_metrics(zd), "ETZD": _run_metrics(etzd)}
    rows = _table_rows(PAPER["table2"], ours)
    rows_to_csv(rows, ctx.path("table2.csv"), list(rows[0]))
    summary: dict[str, Any] = {"params": RHOMBOID, "ours": ours, "paper": PAPER["table2"]}
    if ctx.sensor is None:
        summary["lag"] = lag_analysis(zd, RHOMBOID["gamma"])
    return summary


# --------------------------------------------------------------------------------------------
# §3.2 Ellipse-shaped path
# --------------------------------------------------------------------------------------------


@experiment(
    "fig8", "§3.2", "ellipse, ETZD γ=25 λ=100: desired positions, orientations; desired vs actual path", _ellipse_etzd
)
def fig8(ctx: Context) -> dict:
    return _pose_experiment(ctx, "ellipse", ELLIPSE, 8)


@experiment(
    "fig9", "§3.2", "ellipse, ETZD γ=25 λ=100: position and orientation errors; update counts vs ZD", _ellipse_etzd
)
def fig9(ctx: Context) -> dict:
    return _error_experiment(ctx, "ellipse", ELLIPSE, 9)


@experiment(
    "table-ellipse",
    "§3.2",
    "ellipse γ=25 λ=100: ETZD update count (paper: 12440 = 77.75%) and error bounds",
    _ellipse_etzd,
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
        "ours": {"ETZD": _run_metrics(etzd), "ZD": {k: zd[k] for k in _SWEEP_SUMMARY}},
        "paper": paper,
    }


@experiment("fig10", "§3.2", "ellipse, ETZD λ=50: update count, MAPE/AAPE, MAOE/AAOE over γ ∈ (0, 50]")
def fig10(ctx: Context) -> dict:
    return _gamma_figure(ctx, "ellipse", 10, "fig10")


@experiment("fig11", "§3.2", "ellipse, ZD vs ETZD γ=25: MAPE, MAOE, AAPE, AAOE over λ ∈ (0, 2500]")
def fig11(ctx: Context) -> dict:
    return _lambda_figure(ctx, "ellipse", 11, 25.0, "fig11", _ERROR_PANELS)


@experiment("fig12", "§3.2", "ellipse, ZD vs ETZD γ=25: control update count over λ ∈ (0, 2500]")
def fig12(ctx: Context) -> dict:
    return _lambda_figure(ctx, "ellipse", 12, 25.0, "fig11", _COUNT_PANELS)


# --------------------------------------------------------------------------------------------
# The paper's numbers under every model of MODEL_VARIANTS (the report's side-by-side table)
# --------------------------------------------------------------------------------------------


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
        "rhomboid": {"ZD": {k: r_zd[k] for k in _SWEEP_SUMMARY}, "ETZD": {k: r_et[k] for k in _SWEEP_SUMMARY}},
        "ellipse": {
            "ZD": {k: e_zd[k] for k in _SWEEP_SUMMARY},
            "ETZD": {k: e_et[k] for k in (*_SWEEP_SUMMARY, "update_ratio")},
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
)
def models(ctx: Context) -> dict:
    variants = []
    rows = []
    for label, plant, jacobian, sensor in MODEL_VARIANTS:
        fine = (plant, jacobian, sensor) == ("pose", "paper", None)
        numbers = _variant_numbers(ctx, plant, jacobian, sensor, fine)
        variants.append(
            {"label": label, "plant": plant, "jacobian": jacobian, "sensor": _sensor_dict(sensor), "numbers": numbers}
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
    return {"variants": variants, "paper": PAPER, "noise_sensor": _sensor_dict(NOISE_SENSOR)}


def _models_figures(ctx: Context, variants: Sequence[dict]) -> None:
    """ETZD update count and MAPE over lambda under each model (runs already computed)."""
    for task, gamma, fine_grid, coarse_grid in (
        ("rhomboid", 15.0, "fig6", "models-rhomboid"),
        ("ellipse", 25.0, "fig11", "models-ellipse"),
    ):
        rows = []
        for variant in variants:
            sensor = variant["sensor"]
            sensor = None if sensor is None else tuple(sensor.values())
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


# --------------------------------------------------------------------------------------------
# Running experiments
# --------------------------------------------------------------------------------------------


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


def _context(out: str | os.PathLike, runner: Runner, options: dict) -> Context:
    known = {"duration", "points", "plant", "jacobian", "actuator", "sensor", "tau", "formats"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise EtzdError(f"unknown experiment option {unknown[0]!r} (known: {', '.join(sorted(known))})")
    points = options.get("points")
    if points is not None and (isinstance(points, bool) or not isinstance(points, int) or points < 1):
        raise EtzdError(f"points: expected a positive integer, got {points!r}")
    sensor = options.get("sensor")
    if sensor is not None and not isinstance(sensor, tuple):
        sensor = (sensor.position_std, sensor.orientation_std, sensor.twist, sensor.seed)
    ctx = Context(Path(out), runner, **{**options, "sensor": sensor})
    if sensor is not None:
        Sensor(*sensor)  # validates
    ctx.spec("rhomboid", "ZD", 1.0)  # plant, Jacobian, actuator, tau, duration: validated once, up front
    return ctx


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
    **options,
) -> dict:
    """Run one registered experiment into ``out`` (options: duration, points, plant, jacobian,
    sensor, tau, formats); return its summary."""
    runner = Runner(Path(out) / "runs", workers=workers, resume=resume, progress=progress)
    return run_one(name, _context(out, runner, options))


def reproduce(
    out: str | os.PathLike,
    only: Sequence[str] | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    report: bool = True,
    runner: Runner | None = None,
    **options,
) -> Reproduction:
    """Run the registered experiments (all, or ``only``) into ``out``, then write ``report.md``
    and ``timings.log``.  Runs go to ``out/runs/``; ``resume=True`` reuses the finished ones."""
    chosen = names() if not only else list(dict.fromkeys(only))
    for name in chosen:
        get(name)
    out = Path(out)
    runner = runner or Runner(out / "runs", workers=workers, resume=resume, progress=progress)
    ctx = _context(out, runner, options)
    summaries, seconds = {}, {}
    start = time.perf_counter()
    for name in chosen:  # the plotted runs first: a sweep that contains one then recalls it
        for spec in (get(name).traces or (lambda _: []))(ctx):
            runner.trace(spec)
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
    result = Reproduction(out, summaries, runner.simulated, runner.recalled, runner.distinct, seconds, report_path)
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
