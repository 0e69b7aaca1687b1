"""Beyond the paper: every trigger x hold over its parameter range, updates (and bytes)
against accuracy, the Pareto front, and the best configuration for each target.

At lambda = 50 on the consistent model (plant ``"legs"``, Jacobian ``"exact"``), each trigger of
:data:`TRIGGER_GRID` runs with each hold of :data:`HOLDS`; ZD with the zero-order hold is the
reference.  A run is on the front when no other run has at most its update count (or bytes) and at
most its MAPE, one of them strictly less.  :func:`pareto_study` computes one task under one sensor;
``etzd pareto`` runs it, and so does the paper's registered experiment ``pareto``
(:mod:`etzd.paper.pareto`) on both tasks, noise-free and with a noisy sensor.

The grid is in ``_pareto_grid``, the rows, fronts and targets in ``_pareto_front``; this module runs
the study, writes its files and re-exports the names of both.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .. import defaults
from .._io import atomic_write_text, check_output_folder
from ..batch.runner import Runner
from ..batch.sweep import check_configs
from ..batch.table import rows_to_csv, rows_to_dataframe, table_repr
from ..config import RunConfig
from ..errors import EtzdError
from ..plotting import plot_pareto
from ._pareto_front import (
    PARETO_COLUMNS,
    TARGETS,
    _front_rows,
    _mark_fronts,
    _row,
    best_configuration,
    describe,
    pareto_front,
)
from ._pareto_grid import (
    FULL_POINTS,
    HOLDS,
    LAM,
    PARAMETERS,
    PARETO_MODEL,
    TRIGGER_GRID,
    pareto_configs,
    trigger_settings,
)

__all__ = [
    "LAM",
    "HOLDS",
    "TRIGGER_GRID",
    "TARGETS",
    "PARAMETERS",
    "PARETO_COLUMNS",
    "PARETO_MODEL",
    "FULL_POINTS",
    "ParetoOutput",
    "pareto_front",
    "trigger_settings",
    "pareto_configs",
    "pareto_study",
    "best_configuration",
    "describe",
]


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
        "reference": {"controller": "zd", "actuator": "zoh", **reference},
        "front_updates": _front_rows(rows, "front_updates"),
        "front_bytes": _front_rows(rows, "front_bytes"),
        "targets": targets,
    }
