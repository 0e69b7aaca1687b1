"""Beyond the paper: every trigger x hold over its parameter range, updates (and bytes)
against accuracy, the Pareto front, and the best configuration for each target.

At lambda = 50 on the consistent model (plant ``"legs"``, Jacobian ``"exact"``), each trigger of
:data:`TRIGGER_GRID` runs with each hold of :data:`HOLDS`; ZD with the zero-order hold is the
reference.  A run is on the front when no other run has at most its update count (or bytes) and at
most its MAPE, one of them strictly less.  :func:`pareto_study` computes one task under one sensor
(``etzd pareto`` is a thin wrapper of it); the registered experiment ``pareto`` runs both tasks,
noise-free and with :data:`etzd.paper.NOISE_SENSOR`, and re-runs each target's best configuration
with that noisy sensor and over a channel with delay 2 and loss 0.1.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import defaults
from .._io import atomic_write_text, check_output_folder
from ..batch.runner import Runner
from ..batch.sweep import check_configs
from ..batch.table import rows_to_csv, rows_to_dataframe, table_repr
from ..config import RunConfig
from ..errors import EtzdError
from ..plotting import plot_pareto
from .context import Context, sensor_dict
from .markdown import sci, sensor_text, table
from .models import NOISE_SENSOR
from .registry import experiment

__all__ = [
    "LAM",
    "HOLDS",
    "TRIGGER_GRID",
    "TARGETS",
    "PARAMETERS",
    "PARETO_COLUMNS",
    "PARETO_MODEL",
    "FULL_POINTS",
    "REPRODUCE_POINTS",
    "CHANNEL",
    "ParetoOutput",
    "pareto_front",
    "trigger_settings",
    "pareto_configs",
    "pareto_study",
    "best_configuration",
    "describe",
    "pareto",
]

LAM = 50.0
HOLDS = ("zoh", "foh", "feedforward")
PARETO_MODEL = {"plant": "legs", "jacobian": "exact"}
#: The channel the best configurations are re-run over: delay (control periods), loss probability.
CHANNEL = {"delay": 2, "loss": 0.1}
#: Full-resolution points of each swept range (``points`` replaces it): 120 settings x 3 holds.
FULL_POINTS = 10
#: Points of each swept range in ``etzd reproduce``, noise-free and noisy (48 and 36 settings x 3 holds),
#: which keeps the whole reproduction within a minute on two cores; ``etzd pareto`` runs the full grid.
REPRODUCE_POINTS = {"noise-free": 4, "noisy": 3}

# controller -> (fixed values of the other parameters (their product), swept parameter, its log range).
TRIGGER_GRID: dict[str, tuple[dict[str, Sequence[float]], str, tuple[float, float]]] = {
    "etzd": ({}, "gamma", (2.0, 200.0)),
    "etzd-floor": ({"gamma": (5.0, 15.0, 50.0)}, "epsilon", (5e-7, 8e-6)),
    "threshold": ({}, "epsilon", (5e-7, 1e-5)),
    "relative": ({}, "sigma", (1e-3, 0.3)),
    "mixed": ({"sigma": (0.005, 0.02, 0.05)}, "delta", (1e-6, 1e-3)),
    "dynamic": ({"sigma": (0.005, 0.02, 0.05), "beta": (200.0,), "theta": (1.0,)}, "delta", (1e-6, 1e-3)),
}
#: Every trigger parameter, in the CSV's order.
PARAMETERS = ("gamma", "epsilon", "sigma", "delta", "beta", "theta")

#: (name, label, holds allowed, max share of ZD's updates, max MAPE / ZD's MAPE)
TARGETS = (
    ("feedforward", "feedforward: <= 2% of ZD's updates at MAPE <= 1.5x ZD's", ("feedforward",), 0.02, 1.5),
    ("zoh/foh", "no preloaded path (zoh or foh): <= 5% at <= 2x", ("zoh", "foh"), 0.05, 2.0),
)

PARETO_COLUMNS = (
    "task",
    "trigger",
    *PARAMETERS,
    "hold",
    "noise_position",
    "noise_orientation",
    "duration",
    "update_count",
    "bytes_sent",
    "MAPE",
    "MAOE",
    "update_ratio",
    "bytes_ratio",
    "MAPE_ratio",
    "MAOE_ratio",
    "front_updates",
    "front_bytes",
    "error",
)


def pareto_front(costs: np.ndarray) -> np.ndarray:
    """The non-dominated points of ``costs``, every column to minimise.

    Parameters
    ----------
    costs : (n, m) array
        One point per row.

    Returns
    -------
    (n,) bool array
        True where no other point is ``<=`` in every column and ``<`` in one.  Equal points are
        all non-dominated.
    """
    costs = np.asarray(costs, dtype=float)
    if costs.ndim != 2:
        raise EtzdError(f"pareto_front: expected an (n, m) array, got shape {costs.shape}")
    no_worse = np.all(costs[:, None, :] <= costs[None, :, :], axis=2)  # [j, i]: j no worse than i
    better = np.any(costs[:, None, :] < costs[None, :, :], axis=2)
    return ~np.any(no_worse & better, axis=0)


def _sweep_values(bounds: tuple[float, float], points: int) -> list[float]:
    low, high = bounds
    if points == 1:
        return [float(f"{np.sqrt(low * high):.3g}")]
    return [float(f"{v:.3g}") for v in np.geomspace(low, high, points)]


def trigger_settings(points: int | None = None) -> list[tuple[str, dict[str, float]]]:
    """The trigger settings of the grid: each swept range at ``points`` log-spaced values, times the
    fixed values of the other parameters.

    Parameters
    ----------
    points : int, optional
        Values of each swept range; :data:`FULL_POINTS` when omitted.

    Returns
    -------
    list of (str, dict)
        ``(controller, parameters)`` per setting, in :data:`TRIGGER_GRID`'s order.

    Raises
    ------
    EtzdError
        For ``points`` that is not a positive integer.
    """
    count = FULL_POINTS if points is None else points
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise EtzdError(f"points: expected a positive integer, got {points!r}")
    settings = []
    for controller, (fixed, swept, bounds) in TRIGGER_GRID.items():
        combos: list[dict[str, float]] = [{}]
        for name, values in fixed.items():
            combos = [{**c, name: v} for c in combos for v in values]
        settings += [(controller, {**c, swept: v}) for c in combos for v in _sweep_values(bounds, count)]
    return settings


def _config(task: str, controller: str, params: dict, hold: str, lam: float = LAM, **model) -> RunConfig:
    options = tuple((k, v) for k, v in params.items() if k != "gamma")
    return RunConfig(task, controller, lam, params.get("gamma"), options, actuator=hold, **{**PARETO_MODEL, **model})


def pareto_configs(task: str, points: int | None = None, **model) -> list[RunConfig]:
    """The study's runs: ZD (zero-order hold) first, then every trigger setting x hold.

    Parameters
    ----------
    task : str
        A registered task or a task CSV.
    points : int, optional
        Values of each swept range (:func:`trigger_settings`).
    **model
        Further :class:`etzd.RunConfig` fields: ``sensor``, ``tau``, ``duration``, the channel.

    Returns
    -------
    list of RunConfig
    """
    configs = [_config(task, "zd", {}, "zoh", **model)]
    configs += [_config(task, c, p, hold, **model) for c, p in trigger_settings(points) for hold in HOLDS]
    return configs


def _row(config: RunConfig, record: dict, reference: dict) -> dict[str, Any]:
    metrics = record.get("metrics") or {}
    params = {**dict(config.options), **({} if config.gamma is None else {"gamma": config.gamma})}
    sensor = config.sensor
    row: dict[str, Any] = {
        "task": config.task,
        "trigger": config.controller,
        **{p: params.get(p) for p in PARAMETERS},
        "hold": config.actuator,
        "noise_position": 0.0 if sensor is None else sensor.position_std,
        "noise_orientation": 0.0 if sensor is None else sensor.orientation_std,
        "duration": config.duration,
        **{m: metrics.get(m) for m in ("update_count", "bytes_sent", "MAPE", "MAOE")},
        "error": record.get("error"),
    }
    ratios = {"update_count": "update_ratio", "bytes_sent": "bytes_ratio", "MAPE": "MAPE_ratio", "MAOE": "MAOE_ratio"}
    for metric, ratio in ratios.items():  # to ZD's, under the same sensor
        row[ratio] = None if row[metric] is None else row[metric] / reference[metric]
    return row


def _mark_fronts(rows: list[dict]) -> None:
    good = [r for r in rows if r["error"] is None]
    for cost, flag in (("update_count", "front_updates"), ("bytes_sent", "front_bytes")):
        mask = pareto_front(np.array([[r[cost], r["MAPE"]] for r in good])) if good else []
        for row in rows:
            row[flag] = False
        for row, on in zip(good, mask, strict=True):
            row[flag] = bool(on)


def best_configuration(rows: Sequence[dict], holds: Sequence[str], share: float, max_ratio: float) -> dict | None:
    """The row of ``holds`` with the fewest updates (then bytes, then MAPE) within ``max_ratio`` x ZD's MAPE.

    Parameters
    ----------
    rows : sequence of dict
        The study's rows (:data:`PARETO_COLUMNS`).
    holds : sequence of str
        The holds allowed.
    share : float
        The target's largest share of ZD's updates.
    max_ratio : float
        The target's largest MAPE over ZD's.

    Returns
    -------
    dict or None
        The row with ``met``: whether it is also within ``share`` of ZD's updates; None if no row
        is within ``max_ratio``.
    """
    fits = [r for r in rows if r["error"] is None and r["hold"] in holds and r["MAPE_ratio"] <= max_ratio]
    if not fits:
        return None
    pick = min(fits, key=lambda r: (r["update_count"], r["bytes_sent"], r["MAPE"]))
    return {**pick, "met": pick["update_ratio"] <= share}


def _settings_of(row: dict) -> dict[str, float]:
    return {p: row[p] for p in PARAMETERS if row.get(p) is not None}


def describe(row: dict) -> str:
    """A row's configuration in words.

    Parameters
    ----------
    row : dict
        A study row, with ``trigger``, ``hold`` and the trigger's parameters.

    Returns
    -------
    str
        ``trigger (p=v, ...) + hold``.
    """
    params = ", ".join(f"{k}={v:g}" for k, v in _settings_of(row).items())
    return f"{row['trigger']} ({params}) + {row['hold']}"


@dataclass
class ParetoOutput:
    """What :func:`pareto_study` wrote.

    Parameters
    ----------
    csv, json : Path
        The tidy CSV (one row per run) and the JSON summary.
    figures : list of Path
        The figure's files.
    rows : list of dict
        The rows of the CSV, with the front flags.
    summary : dict
        What the JSON holds: ZD's numbers, both fronts, the best configuration per target.
    simulated, recalled : int
        Runs computed and runs read back from the store.
    """

    csv: Path
    json: Path
    figures: list[Path]
    rows: list[dict]
    summary: dict
    simulated: int
    recalled: int

    def to_dataframe(self):
        """The runs' rows as a pandas DataFrame (needs pandas).

        Returns
        -------
        pandas.DataFrame
            One row per run, the columns :data:`PARETO_COLUMNS`.
        """
        return rows_to_dataframe(self.rows, PARETO_COLUMNS)

    def __repr__(self) -> str:
        counts = {"csv": str(self.csv), "simulated": self.simulated, "recalled": self.recalled}
        return table_repr("ParetoOutput", self.rows, **counts)


def _front_rows(rows: Sequence[dict], flag: str) -> list[dict]:
    keep = ("trigger", *PARAMETERS, "hold", "update_count", "bytes_sent", "MAPE", "MAPE_ratio", "update_ratio")
    front = sorted((r for r in rows if r[flag]), key=lambda r: (r["MAPE"], r["update_count"], r["bytes_sent"]))
    return [{k: r[k] for k in keep if r[k] is not None} for r in front]


def pareto_study(
    task: str,
    out: str | os.PathLike,
    runner: Runner,
    sensor: tuple | None = None,
    points: int | None = None,
    duration: float | None = None,
    tau: float = defaults.TAU,
    formats: Sequence[str] = ("png",),
    stem: str | None = None,
    lam: float = LAM,
    **model,
) -> ParetoOutput:
    """Run the grid on ``task`` and write ``<out>/<stem>.csv`` (one row per run, :data:`PARETO_COLUMNS`),
    ``<stem>.json`` (ZD's numbers, both fronts, the best configuration per target) and the figure.

    The hold of each run is the grid's: an ``actuator`` in ``model`` is refused.

    Parameters
    ----------
    task : str
        A registered task or a task CSV.
    out : path-like
        The output folder (created).
    runner : etzd.batch.Runner
        Computes the runs (and keeps them, when it has a store).
    sensor : Sensor or tuple, optional
        A :class:`etzd.Sensor`, its fields ``(position_std, orientation_std, twist, seed)``, or None
        (the ideal sensor).
    points : int, optional
        Values of each swept range; :data:`FULL_POINTS` when omitted.
    duration : float, optional
        Simulated time, s; the task's when omitted.
    tau : float
        Control period, s.
    formats : sequence of {"png", "svg", "pdf"}
        The figure's formats.
    stem : str, optional
        The files' name; ``pareto-<task>[-noisy]`` when omitted.
    lam : float
        ``lambda`` of every run, 1/s.
    **model
        Further :class:`etzd.RunConfig` fields (default :data:`PARETO_MODEL`: plant ``legs``,
        Jacobian ``exact``).

    Returns
    -------
    ParetoOutput

    Raises
    ------
    EtzdError
        When ZD's reference run fails, or ``model`` names an ``actuator``.
    """
    if "actuator" in model:
        raise EtzdError("actuator: the Pareto study runs every hold of its grid (zoh, foh, feedforward)")
    configs = pareto_configs(task, points, sensor=sensor, duration=duration, tau=tau, lam=lam, **model)
    check_configs(configs)
    name = Path(task).stem if task.endswith(".csv") else task
    stem = stem or f"pareto-{name}" + ("" if sensor is None else "-noisy")
    out = Path(out)
    check_output_folder(out)
    simulated, recalled = runner.simulated, runner.recalled
    records = runner.metrics(configs, label=stem)
    if records[0]["error"] is not None:
        raise EtzdError(f"{task}: the ZD reference run failed: {records[0]['error']}")
    reference = {m: records[0]["metrics"][m] for m in ("update_count", "bytes_sent", "MAPE", "MAOE")}
    rows = [_row(c.resolved(), r, reference) for c, r in zip(configs[1:], records[1:], strict=True)]
    _mark_fronts(rows)
    csv_path = rows_to_csv(rows, out / f"{stem}.csv", PARETO_COLUMNS)
    summary = _study_summary(task, configs[0].resolved(), rows, reference, points)
    json_path = atomic_write_text(out / f"{stem}.json", json.dumps(summary, indent=1, allow_nan=False) + "\n")
    noise = "" if sensor is None else ", noisy sensor"
    zd = configs[0]
    title = f"{name}: every trigger x hold at λ = {lam:g} (plant {zd.plant}, Jacobian {zd.jacobian}{noise})"
    corners = [(f"{name} target", share, ratio) for name, _, _, share, ratio in TARGETS]
    figures = plot_pareto(rows, reference, out / f"{stem}.png", title=title, formats=formats, targets=corners)
    return ParetoOutput(
        csv_path, json_path, list(figures), rows, summary, runner.simulated - simulated, runner.recalled - recalled
    )


def _study_summary(task: str, zd: RunConfig, rows: Sequence[dict], reference: dict, points: int | None) -> dict:
    targets = {}
    for name, label, holds, share, ratio in TARGETS:
        pick = best_configuration(rows, holds, share, ratio)
        targets[name] = {
            "label": label,
            "holds": list(holds),
            "max_update_ratio": share,
            "max_MAPE_ratio": ratio,
            "best": None if pick is None else {k: v for k, v in pick.items() if v is not None},
        }
    return {
        "task": task,
        "lambda": LAM,
        "model": {**PARETO_MODEL, "sensor": zd.sensor and zd.sensor.as_dict(), "tau": zd.tau, "duration": zd.duration},
        "grid": {
            "points": FULL_POINTS if points is None else points,
            "settings": len(rows) // len(HOLDS),
            "holds": list(HOLDS),
            "runs": len(rows) + 1,
        },
        "failed": sum(r["error"] is not None for r in rows),
        "reference": {"controller": "zd", "hold": "zoh", **reference},
        "front_updates": _front_rows(rows, "front_updates"),
        "front_bytes": _front_rows(rows, "front_bytes"),
        "targets": targets,
    }


# ------------------------------------------------------------------------------------ the experiment


def _rerun(ctx: Context, task: str, best: dict, reference: dict, **model) -> dict:
    """The best configuration and ZD under ``model`` (sensor or channel): numbers and ratios."""
    specs = [
        _config(task, "zd", {}, "zoh", tau=ctx.tau, duration=ctx.duration, platform=ctx.platform, **model),
        _config(
            task,
            best["trigger"],
            _settings_of(best),
            best["hold"],
            tau=ctx.tau,
            duration=ctx.duration,
            platform=ctx.platform,
            **model,
        ),
    ]
    zd, run = (r["metrics"] for r in ctx.runner.metrics(specs, label=f"pareto {task} re-runs"))
    if zd is None or run is None:
        raise EtzdError(f"pareto {task}: a re-run of {describe(best)} failed")
    return {
        "update_count": run["update_count"],
        "bytes_sent": run["bytes_sent"],
        "MAPE": run["MAPE"],
        "MAPE_ratio_noise_free_zd": run["MAPE"] / reference["MAPE"],
        "zd_MAPE": zd["MAPE"],
        "MAPE_ratio_zd_same": run["MAPE"] / zd["MAPE"],
        "update_ratio": run["update_count"] / reference["update_count"],
    }


def _best_cells(best: dict | None) -> list[str]:
    if best is None:
        return ["none within the MAPE bound", "–", "–", "–", "–"]
    met = "met" if best["met"] else "**not met**"
    return [
        describe(best),
        f"{best['update_count']} ({100 * best['update_ratio']:.2f}%)",
        f"{best['MAPE_ratio']:.2f}x",
        str(best["bytes_sent"]),
        met,
    ]


def _robust_rows(study: dict) -> list[list[str]]:
    rows = []
    for name, block in study.get("robustness", {}).items():
        for what, r in block.items():
            rows.append(
                [
                    f"{study['task']}, {name}",
                    what,
                    f"{r['update_count']} ({100 * r['update_ratio']:.2f}%)",
                    f"{r['MAPE_ratio_zd_same']:.2f}x ({r['MAPE_ratio_noise_free_zd']:.2f}x)",
                    sci(r["zd_MAPE"]),
                    str(r["bytes_sent"]),
                ]
            )
    return rows


def _grid_text(studies: Sequence[dict]) -> str:
    sizes = {}
    for study in studies:
        variant = "noise-free" if study["sensor"] is None else "noisy"
        grid = study["grid"]
        sizes[variant] = f"{variant} {grid['points']} values, {grid['settings']} settings, {grid['runs']} runs per task"
    return "; ".join(sizes.values())


def render_pareto(summary: dict) -> str:
    """The section: figures, model and grid, the best configuration per target, the re-runs."""
    first = summary["studies"][0]
    grid = first["grid"]
    lines = [f"### {summary['name']} — {summary['section']}: {summary['description']}", ""]
    lines += [f"![{summary['name']}]({f})\n" for f in summary["files"] if f.endswith(".png")]
    lines += [
        f"Model: λ = {summary['lambda']:g}, plant `legs`, Jacobian `exact` (this experiment's own, whatever the "
        f"reproduction's model), τ = {first['model']['tau']:g} s, {first['model']['duration']:g} s; ZD with "
        "the zero-order hold is the reference of every ratio. Noisy variant: sensor "
        f"{sensor_text(summary['studies'][1]['sensor'])}, ratios to ZD under the same sensor.",
        "",
        f"Grid: each trigger's swept range at log-spaced values x {len(grid['holds'])} holds "
        f"({', '.join(grid['holds'])}), plus ZD: {_grid_text(summary['studies'])} (`etzd pareto` runs "
        f"{FULL_POINTS} values per range). On the front: no other run with at most its updates (or bytes) and at "
        "most its MAPE.",
        "",
        "Ours, the best configuration for each target (fewest updates within the MAPE bound):",
        "",
    ]
    rows = []
    for study in summary["studies"]:
        variant = "noise-free" if study["sensor"] is None else "noisy sensor"
        ref = study["reference"]
        for name, target in study["targets"].items():
            rows.append([study["task"], variant, name, *_best_cells(target["best"])])
        zd = [f"ZD + zoh (reference, MAPE {sci(ref['MAPE'])} m)", str(ref["update_count"]), "1.00x"]
        rows.append([study["task"], variant, "–", *zd, str(ref["bytes_sent"]), "–"])
    lines += [table(["task", "sensor", "target", "configuration", "updates", "MAPE / ZD", "bytes", "met?"], rows)]
    lines += [
        "",
        "The noise-free best configurations re-run with the noisy sensor and over a channel with delay 2 and loss "
        "0.1 (MAPE against ZD under the same sensor or channel; in brackets, against noise-free ZD). Under the "
        "delay the legs get no command for the first two periods, so a path that starts moving (the ellipse) "
        "starts with an error that dominates ZD's own MAPE:",
        "",
        table(
            ["task, target", "condition", "updates", "MAPE / ZD", "ZD's MAPE under it (m)", "bytes"],
            [r for s in summary["studies"] for r in _robust_rows(s)],
        ),
        "",
        "Files: " + ", ".join(f"[{f}]({f})" for f in summary["files"] if not f.endswith(".png")),
        "",
    ]
    return "\n".join(lines)


@experiment(
    "pareto",
    "Beyond the paper",
    "every trigger x hold at λ=50: update count and bytes vs MAPE, Pareto fronts, best per target",
    render_pareto,
)
def pareto(ctx: Context) -> dict:
    variants = [
        (task, sensor, REPRODUCE_POINTS["noise-free" if sensor is None else "noisy"])
        for task in ("rhomboid", "ellipse")
        for sensor in (None, NOISE_SENSOR)
    ]
    variants = [(t, s, p if ctx.points is None else min(ctx.points, p)) for t, s, p in variants]
    model = {"duration": ctx.duration, "tau": ctx.tau, **({} if ctx.platform is None else {"platform": ctx.platform})}
    # Every grid in one batch (one pool, no idle tail between grids); the studies then recall them.
    ctx.runner.metrics([c for t, s, p in variants for c in pareto_configs(t, p, sensor=s, **model)], label="pareto")
    studies = []
    for task, sensor, points in variants:
        extra = {} if ctx.platform is None else {"platform": ctx.platform}
        done = pareto_study(task, ctx.out, ctx.runner, sensor, points, ctx.duration, ctx.tau, ctx.formats, **extra)
        ctx.files += [done.csv.name, done.json.name] + [p.name for p in done.figures]
        study = {"task": task, "sensor": sensor_dict(sensor), **done.summary}
        if sensor is None:
            study["robustness"] = _robustness(ctx, task, done.summary)
        studies.append(study)
    return {"studies": studies, "lambda": LAM, "pareto_model": PARETO_MODEL, "channel": CHANNEL}


def _robustness(ctx: Context, task: str, summary: dict) -> dict:
    """Each target's best configuration re-run with the noisy sensor and over :data:`CHANNEL`."""
    out = {}
    for name, target in summary["targets"].items():
        best = target["best"]
        if best is not None:
            out[name] = {
                "noisy sensor": _rerun(ctx, task, best, summary["reference"], sensor=NOISE_SENSOR),
                "delay 2, loss 0.1": _rerun(ctx, task, best, summary["reference"], **CHANNEL),
            }
    return out
