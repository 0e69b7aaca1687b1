"""How close a variant comes to the paper: the interior minimum over lambda, the distance ``D``, the
2% test, the ranking key and the seed spread."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..published import PAPER

__all__ = ["MIN_DIP", "COUNT_SCALE", "interior_minimum", "distance"]

_COUNTS = {"rhomboid": PAPER["table2"]["ETZD"]["update_count"], "ellipse": PAPER["ellipse"]["update_count"]}
# the paper's counts as shares of its 16000 samples: what a run of another duration is compared with
_SHARES = {task: count / PAPER["samples"] for task, count in _COUNTS.items()}
# (task, error metric, the paper's bound)
_BOUNDS = (
    ("rhomboid", "MAPE", PAPER["rhomboid_bounds"]["position"]),
    ("rhomboid", "MAOE", PAPER["rhomboid_bounds"]["orientation"]),
    ("ellipse", "MAPE", PAPER["ellipse"]["position"]),
    ("ellipse", "MAOE", PAPER["ellipse"]["orientation"]),
)
_TABLE2 = ("MAPE", "AAPE", "MAOE", "AAOE")


#: An interior minimum of the update count over lambda must lie this share of the samples below both
#: ends of the sweep (a dip of a few updates in a flat curve is noise, not a minimum).
MIN_DIP = 0.02


def interior_minimum(lams: Sequence[float], counts: Sequence[int | None], samples: int) -> float | None:
    """The lambda of the fewest updates when that minimum is inside the grid, at least
    :data:`MIN_DIP` of the ``samples`` below both ends; else None (also when a run failed)."""
    if len(counts) < 3 or any(c is None for c in counts):
        return None
    low = min(counts)
    if min(counts[0], counts[-1]) - low < MIN_DIP * samples:
        return None
    return float(lams[counts.index(low)])


#: The relative count difference that weighs as much as a missing minimum over lambda in :func:`distance`.
COUNT_SCALE = 0.1


def distance(numbers: dict, grid_end: dict[str, float]) -> dict:
    """The distance to the paper's numbers, ``D = D_counts + D_bounds + D_lambda`` (0: all reproduced).

    Each part is 1 for a plain miss: a count 10% off, an error bound exceeded tenfold, no minimum over
    lambda on one task.

    * ``D_counts = (|s_r / 0.8175 - 1| + |s_e / 0.7775 - 1|) / 0.1``: the relative differences of ETZD's
      update counts as shares of the samples (13080 and 12440 of 16000 in the paper), per 10%;
    * ``D_bounds``: over the four error bounds the paper states (rhomboid max|e_pos| and max|e_ori|
      below 3e-6; ellipse below 3e-6 and 1.5e-6), the decades by which a bound is exceeded,
      ``max(0, log10(value / bound))``;
    * ``D_lambda``: per task, ``|lambda* - lambda_paper| / grid end`` when the sweep's update count has an
      interior minimum at ``lambda*``, else 1 (the paper: 1000 rhomboid, 2000 ellipse).

    A variant whose runs at the paper's settings fail has no distance (None) and ranks last.
    """
    if numbers["failed"] is not None:
        return {"counts": None, "bounds": None, "lambda": None, "total": None}
    counts = sum(abs(numbers["shares"][t] / _SHARES[t] - 1.0) for t in _SHARES) / COUNT_SCALE
    values = {("rhomboid", m): numbers["table2"]["ETZD"][m] for m in ("MAPE", "MAOE")}
    values.update({("ellipse", m): numbers["ellipse"][m] for m in ("MAPE", "MAOE")})
    bounds = sum(max(0.0, math.log10(values[(t, m)] / b)) for t, m, b in _BOUNDS)
    lam = 0.0
    for task, block in numbers["sweeps"].items():
        at = block["interior_minimum"]
        lam += 1.0 if at is None else abs(at - PAPER["argmin_lambda"][task]) / grid_end[task]
    return {"counts": counts, "bounds": bounds, "lambda": lam, "total": counts + bounds + lam}


def _within(numbers: dict, tolerance: float = 0.02) -> bool:
    """Both ETZD update counts within ``tolerance`` of the paper's."""
    if numbers["failed"] is not None:
        return False
    return all(abs(numbers["shares"][t] / _SHARES[t] - 1.0) <= tolerance for t in _SHARES)


def _rank_key(entry: dict) -> tuple:
    total = entry["distance"]["total"]
    return (math.inf if total is None else total, entry["label"])


def _spread(entry: dict, numbers: Sequence[dict]) -> dict:
    """ETZD's counts of ``entry`` over seed 0 and :data:`SPREAD_SEEDS`: each seed's, mean, deviation."""
    out: dict[str, Any] = {"label": entry["label"], "within_2pct_every_seed": entry["within_2pct"]}
    for task in _COUNTS:
        counts = [entry["counts"][task], *(n["counts"][task] for n in numbers)]
        if any(c is None for c in counts):
            out[task] = {"counts": counts, "mean": None, "std": None}
            continue
        mean = sum(counts) / len(counts)
        std = math.sqrt(sum((c - mean) ** 2 for c in counts) / (len(counts) - 1))
        out[task] = {"counts": counts, "mean": mean, "std": std}
    out["within_2pct_every_seed"] = entry["within_2pct"] and all(_within(n) for n in numbers)
    return out
