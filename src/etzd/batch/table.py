"""The tidy table of a batch: one row per run, the configuration's columns then the metrics'."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .._io import write_rows
from ..config import CONFIG_COLUMNS

__all__ = ["METRIC_COLUMNS", "CSV_COLUMNS", "record_row", "rows_to_csv"]

METRIC_COLUMNS = (
    "update_count",
    "samples",
    "update_ratio",
    "MAPE",
    "AAPE",
    "MAOE",
    "AAOE",
    "max_abs_e_x",
    "max_abs_e_y",
    "max_abs_e_z",
    "max_abs_e_phi",
    "max_abs_e_theta",
    "max_abs_e_psi",
    "min_inter_event_time",
    "mean_inter_event_time",
    "final_position_error",
    "final_orientation_error",
    "max_leg_speed",
    "max_command_speed",
    "saturated_samples",
    "stroke_limited_samples",
)
CSV_COLUMNS = CONFIG_COLUMNS + METRIC_COLUMNS + ("error",)


def record_row(record: Mapping[str, Any]) -> dict:
    """One tidy row (:data:`CSV_COLUMNS`) of a stored run record.

    Parameters
    ----------
    record : dict
        A run's record (``spec``, ``metrics``, ``error``).

    Returns
    -------
    dict
    """
    metrics = record.get("metrics") or {}
    return {**record["spec"], **{m: metrics.get(m) for m in METRIC_COLUMNS}, "error": record.get("error")}


def rows_to_csv(
    rows: Iterable[Mapping[str, Any]], path: str | os.PathLike, columns: Sequence[str] | None = None
) -> Path:
    """Write rows as CSV, atomically (floats as ``repr``, None as an empty cell).

    Parameters
    ----------
    rows : iterable of dict
        The rows.
    path : path-like
        The file.
    columns : sequence of str, optional
        The columns, in order; the first row's keys when omitted.

    Returns
    -------
    Path
        The file written.
    """
    rows = list(rows)
    return write_rows(path, rows, list(columns if columns is not None else (rows[0] if rows else [])))
