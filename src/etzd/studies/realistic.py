"""Beyond the paper: the savings of event-triggering under realistic conditions.

Five conditions (:data:`CONDITIONS`): a noisy pose sensor, the MuJoCo multibody plant, a kinematic
calibration error, a lossy delayed channel, and all of them at once.  Under each, the threshold
trigger runs with each hold x estimator x integral gain of a stated grid (:data:`FULL_GRIDS`); the
reference is the best ZD under the same condition (the lowest MAPE over the grid's estimators and
integral gains, with either hold).  The best configuration is the one with the fewest updates within the target's
MAPE bound, marked met when it is also within the target's share of ZD's updates.  Each study's
JSON names the best configuration and its reference as :meth:`etzd.RunConfig.to_dict` dicts, so
``RunConfig.from_dict(d).run()`` gives the same figures.  ``etzd pareto --condition`` runs the full
grid; the registered experiment ``realistic`` of ``etzd reproduce`` (:mod:`etzd.paper.realistic_report`)
a reduced one (:data:`REPRODUCE_GRIDS`); :func:`plot_realistic` draws the figure of both.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._io import atomic_write_text
from ..batch.runner import Runner
from ..batch.table import rows_to_csv
from ..config import RunConfig
from ..errors import EtzdError
from ._realistic_plot import plot_realistic

__all__ = [
    "CONDITIONS",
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

#: lambda of each task, as in the paper's sections (1/s; ``etzd.paper.RHOMBOID``, ``etzd.paper.ELLIPSE``).
LAMBDAS = {"rhomboid": 50.0, "ellipse": 100.0}
#: The noisy pose sensor (position std m, orientation std rad, twist, seed), ``etzd.paper.NOISE_SENSOR``'s.
NOISE_SENSOR = (1e-6, 1e-6, "difference", 0)
_CALIBRATION = {"calibration_error": 5e-4, "calibration_seed": 123}
_CHANNEL = {"delay": 2, "loss": 0.1}
#: The RunConfig fields of each condition (model: Jacobian ``exact``; sensor :data:`NOISE_SENSOR`).
CONDITIONS: dict[str, dict[str, Any]] = {
    "noisy": {"plant": "legs", "sensor": NOISE_SENSOR},
    "mujoco": {"plant": "mujoco"},
    "calibration": {"plant": "legs", **_CALIBRATION},
    "channel": {"plant": "legs", **_CHANNEL},
    "all": {"plant": "mujoco", "sensor": NOISE_SENSOR, **_CALIBRATION, **_CHANNEL},
}
CONDITION_TEXT = {
    "noisy": "plant `legs`, pose noise σ = 1e-6 m / 1e-6 rad (twist differenced)",
    "mujoco": "plant `mujoco` (servo lag, gravity sag), exact sensor",
    "calibration": "plant `legs` on joints perturbed by N(0, (0.5 mm)²), seed 123",
    "channel": "plant `legs`, channel delay 2 periods, loss 0.1",
    "all": "plant `mujoco` + pose noise 1e-6 + calibration error 0.5 mm + delay 2 + loss 0.1",
}
#: condition -> (max share of ZD's updates, max MAPE / the reference's); the channel's bound is ours.
TARGETS = {
    "noisy": (0.03, 1.5),
    "mujoco": (0.05, 1.5),
    "calibration": (0.10, 2.0),
    "channel": (0.10, 1.5),
    "all": (0.10, 1.5),
}

_NONE: dict[str, Any] = {}
_KALMAN = {"estimator": "kalman", "estimator_gain": 0.02}
_KALMAN_BIAS = {**_KALMAN, "estimator_bias_gain": 5e-4}


@dataclass(frozen=True)
class Grid:
    """The grid of one condition: the threshold trigger's epsilons (m / rad) x holds x estimators
    (RunConfig fields) x integral gains (1/s^2); ZD over its own holds (None: the same) x estimators x
    integral gains (with an update at every sample the feed-forward holds apply ZD's command, the
    period-mean ones plus ``m - l_dot_d``, and they play the path on time under a delay)."""

    epsilons: tuple[float, ...]
    holds: tuple[str, ...]
    estimators: tuple[dict, ...]
    integral_gains: tuple[float, ...]
    zd_estimators: tuple[dict, ...]
    zd_integral_gains: tuple[float, ...]
    duration: float | None = None
    zd_holds: tuple[str, ...] | None = None

    @property
    def reference_holds(self) -> tuple[str, ...]:
        return self.holds if self.zd_holds is None else self.zd_holds

    @property
    def runs(self) -> int:
        triggered = len(self.epsilons) * len(self.holds) * len(self.estimators) * len(self.integral_gains)
        return triggered + len(self.reference_holds) * len(self.zd_estimators) * len(self.zd_integral_gains)

    def describe(self) -> str:
        def est(fields: dict) -> str:
            if not fields:
                return "none"
            return f"kalman g={fields['estimator_gain']:g}, g_d={fields.get('estimator_bias_gain', 0.0):g}"

        def gains(values) -> str:
            return ", ".join(f"{g:g}" for g in values)

        time = "" if self.duration is None else f", {self.duration:g} s"
        return (
            f"ε ∈ {{{', '.join(f'{e:g}' for e in self.epsilons)}}} x {{{', '.join(self.holds)}}} x estimator "
            f"{{{'; '.join(map(est, self.estimators))}}} x λ_I ∈ {{{gains(self.integral_gains)}}}; "
            f"ZD: {{{', '.join(self.reference_holds)}}} x estimator {{{'; '.join(map(est, self.zd_estimators))}}} "
            f"x λ_I ∈ {{{gains(self.zd_integral_gains)}}}{time} ({self.runs} runs per task)"
        )


_GAINS = (0.0, 500.0, 2000.0, 5000.0)
_HOLDS = ("feedforward", "feedforward-mean", "feedforward-decay")
_ZD_HOLDS = ("feedforward", "feedforward-mean")
_EPSILONS = (2e-7, 3e-7, 5e-7, 7e-7, 1e-6, 1.5e-6, 2.5e-6, 5e-6)
_ESTIMATORS = (_NONE, _KALMAN, _KALMAN_BIAS)
#: The grid of ``etzd pareto --condition`` (both tasks, all five conditions: 1398 runs).
FULL_GRIDS = {
    "noisy": Grid(_EPSILONS, _HOLDS, _ESTIMATORS, _GAINS, _ESTIMATORS, _GAINS, zd_holds=_ZD_HOLDS),
    "mujoco": Grid((4e-6, 6e-6, 9e-6), _HOLDS, (_NONE,), (500.0, 2000.0, 5000.0), (_NONE,), _GAINS, zd_holds=_ZD_HOLDS),
    "calibration": Grid(_EPSILONS, _HOLDS, (_NONE,), _GAINS, (_NONE,), _GAINS, zd_holds=_ZD_HOLDS),
    "channel": Grid(
        _EPSILONS, _HOLDS, (_NONE, _KALMAN_BIAS), _GAINS, (_NONE, _KALMAN_BIAS), _GAINS, zd_holds=_ZD_HOLDS
    ),
    "all": Grid(
        (5e-6, 7e-6, 1e-5, 1.5e-5),
        ("feedforward", "feedforward-decay"),
        (_KALMAN_BIAS,),
        (500.0, 2000.0, 5000.0),
        (_NONE, _KALMAN_BIAS),
        _GAINS,
        zd_holds=_ZD_HOLDS,
    ),
}
#: The reduced grid of the registered experiment (``etzd reproduce``): about 5 s of CPU time.
REPRODUCE_GRIDS = {
    "noisy": Grid(
        (7e-7, 1e-6),
        ("feedforward-decay",),
        (_KALMAN_BIAS,),
        (0.0,),
        (_KALMAN_BIAS,),
        (0.0, 2000.0),
        zd_holds=("feedforward-mean",),
    ),
    "mujoco": Grid(
        (6e-6,),
        ("feedforward-decay",),
        (_NONE,),
        (500.0, 2000.0),
        (_NONE,),
        (2000.0, 5000.0),
        duration=2.0,
        zd_holds=_ZD_HOLDS,
    ),
    "calibration": Grid(
        (7e-7, 1.5e-6),
        ("feedforward-decay",),
        (_NONE,),
        (2000.0, 5000.0),
        (_NONE,),
        (2000.0, 5000.0),
        zd_holds=_ZD_HOLDS,
    ),
    "channel": Grid(
        (2e-7, 1e-6),
        ("feedforward-decay",),
        (_KALMAN_BIAS,),
        (0.0,),
        (_NONE,),
        (0.0, 2000.0),
        zd_holds=("feedforward-mean",),
    ),
    "all": Grid(
        (1e-5, 1.5e-5),
        ("feedforward-decay",),
        (_KALMAN_BIAS,),
        (500.0,),
        (_NONE, _KALMAN_BIAS),
        (2000.0, 5000.0),
        duration=2.0,
        zd_holds=("feedforward-mean",),
    ),
}

REALISTIC_COLUMNS = (
    "condition",
    "task",
    "controller",
    "epsilon",
    "hold",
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
    hold: str,
    estimator: dict,
    integral_gain: float,
    grid: Grid,
    tau: float,
    duration: float | None,
) -> RunConfig:
    options = () if epsilon is None else (("epsilon", epsilon),)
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
    """``(zd_configs, triggered_configs)`` of one task under one condition."""
    if task not in LAMBDAS:
        raise EtzdError(f"realistic study: task {task!r} has no paper lambda (known: {', '.join(LAMBDAS)})")
    if condition not in CONDITIONS:
        raise EtzdError(f"condition: expected one of {', '.join(CONDITIONS)}, got {condition!r}")
    zd = [
        _config(task, condition, "zd", None, hold, est, gain, grid, tau, duration)
        for hold in grid.reference_holds
        for est in grid.zd_estimators
        for gain in grid.zd_integral_gains
    ]
    triggered = [
        _config(task, condition, "threshold", eps, hold, est, gain, grid, tau, duration)
        for eps in grid.epsilons
        for hold in grid.holds
        for est in grid.estimators
        for gain in grid.integral_gains
    ]
    return zd, triggered


def describe_config(config: RunConfig) -> str:
    """``threshold (ε=5e-06) + feedforward, kalman (g=0.02, g_d=0.0005), λ_I=500``."""
    options = dict(config.options)
    head = "ZD" if config.controller == "zd" else f"{config.controller} (ε={options.get('epsilon', 0.0):g})"
    estimator = (
        ""
        if config.estimator == "none"
        else (f", kalman (g={config.estimator_gain:g}, g_d={config.estimator_bias_gain:g})")
    )
    return f"{head} + {config.actuator}{estimator}, λ_I={config.integral_gain:g}"


def _row(condition: str, config: RunConfig, record: dict) -> dict:
    metrics = record.get("metrics") or {}
    return {
        "condition": condition,
        "task": config.task,
        "controller": config.controller,
        "epsilon": dict(config.options).get("epsilon"),
        "hold": config.actuator,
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

    Returns the JSON's content: the condition, the grid, the target, the reference (the best ZD over
    the grid's estimators and integral gains) and the best configuration against it (fewest updates
    within the MAPE bound; None if none is); the same against the best ZD of the plain law
    (``lambda_I = 0``: ``reference_plain``, ``best_plain``) and with every integral gain at most each of
    ZD's (``by_max_integral_gain``: gain -> reference, best); each with its ``config``
    (:meth:`RunConfig.to_dict`), ``update_count``, ``MAPE`` and ratios; and every row.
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
