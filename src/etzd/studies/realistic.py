"""Beyond the paper: the savings of event-triggering under realistic conditions.

Five conditions (:data:`STUDY_CONDITIONS`, the targets'): a noisy pose sensor, the MuJoCo multibody
plant, a kinematic calibration error, a lossy delayed channel, and all of them at once; and two more
of :data:`CONDITIONS`, the noise and the channel on the MuJoCo plant.  Under each, the threshold
trigger runs with each epsilon x firing-rule guard (``min_interval``) x hold x estimator x integral
gain of a stated grid (:data:`FULL_GRIDS`); the reference is the best ZD under the same condition
(the lowest MAPE over the grid's holds, estimators and integral gains).  The best configuration is
the one with the fewest updates within the target's MAPE bound, marked met when it is also within
the target's share of ZD's updates.  Each study's JSON names the best configuration and its
reference as :meth:`etzd.RunConfig.to_dict` dicts, so ``RunConfig.from_dict(d).run()`` gives the
same figures.  ``etzd pareto --condition`` runs the full grid; the registered experiment
``realistic`` of ``etzd reproduce`` (``etzd.paper.realistic_report``) a reduced one
(:data:`REPRODUCE_GRIDS`); :func:`plot_realistic` draws the figure of both.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .._io import atomic_write_text
from ..batch.runner import Runner
from ..batch.table import rows_to_csv
from ..config import RunConfig
from ..errors import EtzdError
from ._realistic_grid import (
    CONDITION_TEXT,
    CONDITIONS,
    FULL_GRIDS,
    LAMBDAS,
    NOISE_SENSOR,
    REPRODUCE_GRIDS,
    STUDY_CONDITIONS,
    TARGETS,
    Grid,
)
from ._realistic_plot import plot_realistic

__all__ = [
    "CONDITIONS",
    "STUDY_CONDITIONS",
    "TARGETS",
    "LAMBDAS",
    "Grid",
    "FULL_GRIDS",
    "REPRODUCE_GRIDS",
    "REALISTIC_COLUMNS",
    "study_configs",
    "realistic_study",
    "describe_config",
    "CONDITION_TEXT",
    "NOISE_SENSOR",
    "plot_realistic",
]

REALISTIC_COLUMNS = (
    "condition",
    "task",
    "controller",
    "epsilon",
    "min_interval",
    "actuator",
    "estimator",
    "estimator_gain",
    "estimator_bias_gain",
    "integral_gain",
    "update_count",
    "MAPE",
    "MAOE",
    "update_ratio",
    "MAPE_ratio",
    "error",
)


def _config(
    task: str,
    condition: str,
    controller: str,
    epsilon: float | None,
    min_interval: int,
    hold: str,
    estimator: dict,
    integral_gain: float,
    grid: Grid,
    tau: float,
    duration: float | None,
) -> RunConfig:
    options = () if epsilon is None else (("epsilon", epsilon),)
    if min_interval != 1:
        options += (("min_interval", min_interval),)
    return RunConfig(
        task,
        controller,
        LAMBDAS[task],
        None,
        options,
        actuator=hold,
        jacobian="exact",
        tau=tau,
        duration=grid.duration if duration is None else duration,
        integral_gain=integral_gain,
        **estimator,
        **CONDITIONS[condition],
    )


def study_configs(task: str, condition: str, grid: Grid, tau: float = 5e-4, duration: float | None = None):
    """The runs of one task under one condition.

    Parameters
    ----------
    task : {"rhomboid", "ellipse"}
        A task of :data:`LAMBDAS` (its lambda is the paper's).
    condition : str
        A condition of :data:`CONDITIONS`.
    grid : Grid
        The grid to run.
    tau : float
        Control period, s.
    duration : float, optional
        Horizon, s; None: the grid's (or the task's).

    Returns
    -------
    (list of RunConfig, list of RunConfig)
        ZD's runs (the reference's candidates) and the threshold trigger's.
    """
    if task not in LAMBDAS:
        raise EtzdError(f"realistic study: task {task!r} has no paper lambda (known: {', '.join(LAMBDAS)})")
    if condition not in CONDITIONS:
        raise EtzdError(f"condition: expected one of {', '.join(CONDITIONS)}, got {condition!r}")
    zd = [
        _config(task, condition, "zd", None, 1, hold, est, gain, grid, tau, duration)
        for hold in grid.reference_holds
        for est in grid.zd_estimators
        for gain in grid.zd_integral_gains
    ]
    triggered = [
        _config(task, condition, "threshold", eps, spacing, hold, est, gain, grid, tau, duration)
        for eps in grid.epsilons
        for spacing in grid.min_intervals
        for hold in grid.holds
        for est in grid.estimators
        for gain in grid.integral_gains
    ]
    return zd, triggered


def describe_config(config: RunConfig) -> str:
    """One line naming a run of the study.

    Parameters
    ----------
    config : RunConfig
        A run of :func:`study_configs`.

    Returns
    -------
    str
        E.g. ``threshold (ε=5e-06, min_interval=4) + feedforward, kalman (g=0.02, g_d=0.0005), λ_I=500``.
    """
    options = dict(config.options)
    spacing = f", min_interval={options['min_interval']:g}" if options.get("min_interval", 1) != 1 else ""
    head = "ZD" if config.controller == "zd" else f"{config.controller} (ε={options.get('epsilon', 0.0):g}{spacing})"
    estimator = (
        ""
        if config.estimator == "none"
        else (f", {config.estimator} (g={config.estimator_gain:g}, g_d={config.estimator_bias_gain:g})")
    )
    return f"{head} + {config.actuator}{estimator}, λ_I={config.integral_gain:g}"


def _row(condition: str, config: RunConfig, record: dict) -> dict:
    metrics = record.get("metrics") or {}
    return {
        "condition": condition,
        "task": config.task,
        "controller": config.controller,
        "epsilon": dict(config.options).get("epsilon"),
        "min_interval": int(dict(config.options).get("min_interval", 1)) if config.controller != "zd" else None,
        "actuator": config.actuator,
        "estimator": config.estimator,
        "estimator_gain": config.estimator_gain if config.estimator != "none" else None,
        "estimator_bias_gain": config.estimator_bias_gain if config.estimator != "none" else None,
        "integral_gain": config.integral_gain,
        **{m: metrics.get(m) for m in ("update_count", "MAPE", "MAOE")},
        "error": record.get("error"),
    }


def _entry(config: RunConfig, row: dict) -> dict:
    return {
        "config": config.to_dict(),
        "label": describe_config(config),
        **{k: row[k] for k in ("update_count", "MAPE", "MAOE")},
    }


def _best(rows: list[dict], configs: list[RunConfig], reference: dict, share: float, bound: float) -> dict | None:
    """The triggered run with the fewest updates (then the lowest MAPE) within ``bound`` x the
    reference's MAPE, with its ratios and ``met`` (within ``share`` of the reference's updates)."""
    fits = [i for i, r in enumerate(rows) if r["error"] is None and r["MAPE"] <= bound * reference["MAPE"]]
    if not fits:
        return None
    pick = min(fits, key=lambda i: (rows[i]["update_count"], rows[i]["MAPE"]))
    row = rows[pick]
    ratio = row["update_count"] / reference["update_count"]
    return {
        **_entry(configs[pick], row),
        "update_ratio": ratio,
        "MAPE_ratio": row["MAPE"] / reference["MAPE"],
        "met": ratio <= share,
    }


def realistic_study(
    task: str,
    condition: str,
    out: str | os.PathLike,
    runner: Runner,
    grid: Grid | None = None,
    tau: float = 5e-4,
    duration: float | None = None,
) -> dict:
    """Run one task under one condition; write ``realistic-<condition>-<task>.csv`` and ``.json``.

    Parameters
    ----------
    task : {"rhomboid", "ellipse"}
        A task of :data:`LAMBDAS`.
    condition : str
        A condition of :data:`CONDITIONS`.
    out : str or os.PathLike
        The output folder (created).
    runner : etzd.batch.Runner
        Runs (or recalls) the configurations.
    grid : Grid, optional
        None: the condition's :data:`FULL_GRIDS` entry.
    tau : float
        Control period, s.
    duration : float, optional
        Horizon, s; None: the grid's (or the task's).

    Returns
    -------
    dict
        The JSON's content: the condition, the grid, the target, the reference (the best ZD over the
        grid's holds, estimators and integral gains) and the best configuration against it (fewest
        updates within the MAPE bound; None if none is); the same against the best ZD of the plain
        law (``lambda_I = 0``: ``reference_plain``, ``best_plain``) and with every integral gain at
        most each of ZD's (``by_max_integral_gain``: gain -> reference, best); each with its
        ``config`` (:meth:`etzd.RunConfig.to_dict`), ``update_count``, ``MAPE`` and ratios; and
        every row (``rows``, not in the JSON).
    """
    grid = FULL_GRIDS[condition] if grid is None else grid
    zd, triggered = study_configs(task, condition, grid, tau, duration)
    records = runner.metrics([*zd, *triggered], label=f"realistic {condition} {task}")
    rows = [_row(condition, c, r) for c, r in zip([*zd, *triggered], records, strict=True)]
    good_zd = [i for i in range(len(zd)) if rows[i]["error"] is None]
    if not good_zd:
        raise EtzdError(f"realistic {condition} {task}: every ZD reference run failed: {rows[0]['error']}")
    ref = min(good_zd, key=lambda i: rows[i]["MAPE"])
    reference = rows[ref]
    for row in rows:
        ok = row["error"] is None
        row["update_ratio"] = row["update_count"] / reference["update_count"] if ok else None
        row["MAPE_ratio"] = row["MAPE"] / reference["MAPE"] if ok else None
    share, bound = TARGETS[condition]
    best = _best(rows[len(zd) :], triggered, reference, share, bound)
    plain = [i for i in good_zd if zd[i].integral_gain == 0.0]
    ref_plain = min(plain, key=lambda i: rows[i]["MAPE"]) if plain else None
    best_plain = None if ref_plain is None else _best(rows[len(zd) :], triggered, rows[ref_plain], share, bound)
    by_gain = {}  # the same with every integral gain (ZD's and the trigger's) at most each of ZD's grid
    for gain in sorted(set(grid.zd_integral_gains)):
        ref_g = min((i for i in good_zd if zd[i].integral_gain <= gain), key=lambda i: rows[i]["MAPE"], default=None)
        if ref_g is None:
            by_gain[f"{gain:g}"] = {"reference": None, "best": None}
            continue
        pick = [j for j, c in enumerate(triggered) if c.integral_gain <= gain]
        best_g = _best([rows[len(zd) + j] for j in pick], [triggered[j] for j in pick], rows[ref_g], share, bound)
        by_gain[f"{gain:g}"] = {"reference": _entry(zd[ref_g], rows[ref_g]), "best": best_g}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"realistic-{condition}-{task}"
    rows_to_csv(rows, out / f"{stem}.csv", REALISTIC_COLUMNS)
    summary = {
        "condition": condition,
        "condition_text": CONDITION_TEXT[condition],
        "condition_fields": {k: v for k, v in CONDITIONS[condition].items()},
        "task": task,
        "lambda": LAMBDAS[task],
        "grid": grid.describe(),
        "runs": len(rows),
        "failed": sum(r["error"] is not None for r in rows),
        "target": {"max_update_ratio": share, "max_MAPE_ratio": bound},
        "reference": _entry(zd[ref], reference),
        "best": best,
        "reference_plain": None if ref_plain is None else _entry(zd[ref_plain], rows[ref_plain]),
        "best_plain": best_plain,
        "by_max_integral_gain": by_gain,
        "files": [f"{stem}.csv", f"{stem}.json"],
    }
    atomic_write_text(out / f"{stem}.json", json.dumps(summary, indent=1, allow_nan=False) + "\n")
    return {**summary, "rows": rows}
