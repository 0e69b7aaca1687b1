"""The tidy table of a batch: one row per run, the configuration's columns then the metrics'."""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .._io import write_rows
from ..config import CONFIG_COLUMNS
from ..errors import EtzdError

__all__ = ["METRIC_COLUMNS", "CSV_COLUMNS", "record_row", "rows_to_csv", "rows_to_dataframe", "table_repr"]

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
    "bytes_sent",
    "upload_bytes",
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


def rows_to_dataframe(rows: Iterable[Mapping[str, Any]], columns: Sequence[str] | None = None):
    """The rows as a pandas DataFrame, one column per name of ``columns`` (default: the first row's keys)."""
    try:
        import pandas as pd
    except ImportError:
        raise EtzdError("to_dataframe needs pandas: pip install pandas") from None
    rows = list(rows)
    return pd.DataFrame(rows, columns=list(columns if columns is not None else (rows[0] if rows else [])))


def table_repr(kind: str, rows: Sequence[Mapping[str, Any]], **counts: Any) -> str:
    """A one-line repr: the kind, the row count, the failed rows, the given counts, the first tasks and controllers."""
    failed = sum(1 for r in rows if r.get("error") is not None)
    parts = [f"{len(rows)} rows", f"{failed} failed"] + [f"{k} {v}" for k, v in counts.items() if v is not None]
    for key in ("task", "controller", "trigger"):
        values = list(dict.fromkeys(str(r[key]) for r in rows if key in r))
        if values:
            more = f" (+{len(values) - 3})" if len(values) > 3 else ""
            parts.append(f"{key} {', '.join(values[:3])}{more}")
    return f"{kind}({'; '.join(parts)})"
