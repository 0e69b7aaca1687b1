"""The Pareto study's rows: each run against ZD's, the non-dominated fronts, the best configuration per target."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..config import RunConfig
from ..errors import EtzdError
from ._pareto_grid import PARAMETERS

#: (name, label, holds allowed, max share of ZD's updates, max MAPE / ZD's MAPE)
TARGETS = (
    ("feedforward", "feedforward: <= 2% of ZD's updates at MAPE <= 1.5x ZD's", ("feedforward",), 0.02, 1.5),
    ("zoh/foh", "no preloaded path (zoh or foh): <= 5% at <= 2x", ("zoh", "foh"), 0.05, 2.0),
)

PARETO_COLUMNS = (
    "task",
    "controller",
    *PARAMETERS,
    "actuator",
    "position_std",
    "orientation_std",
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


def _row(config: RunConfig, record: dict, reference: dict) -> dict[str, Any]:
    metrics = record.get("metrics") or {}
    params = {**dict(config.options), **({} if config.gamma is None else {"gamma": config.gamma})}
    sensor = config.sensor
    row: dict[str, Any] = {
        "task": config.task,
        "controller": config.controller,
        **{p: params.get(p) for p in PARAMETERS},
        "actuator": config.actuator,
        "position_std": 0.0 if sensor is None else sensor.position_std,
        "orientation_std": 0.0 if sensor is None else sensor.orientation_std,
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
    fits = [r for r in rows if r["error"] is None and r["actuator"] in holds and r["MAPE_ratio"] <= max_ratio]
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
        A study row, with ``controller``, ``actuator`` and the trigger's parameters.

    Returns
    -------
    str
        ``controller (p=v, ...) + actuator``.
    """
    params = ", ".join(f"{k}={v:g}" for k, v in _settings_of(row).items())
    return f"{row['controller']} ({params}) + {row['actuator']}"


def _front_rows(rows: Sequence[dict], flag: str) -> list[dict]:
    keep = ("controller", *PARAMETERS, "actuator", "update_count", "bytes_sent", "MAPE", "MAPE_ratio", "update_ratio")
    front = sorted((r for r in rows if r[flag]), key=lambda r: (r["MAPE"], r["update_count"], r["bytes_sent"]))
    return [{k: r[k] for k in keep if r[k] is not None} for r in front]
