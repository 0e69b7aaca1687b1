"""Tasks from a CSV file of sampled poses: the bounded, line-numbered parser and the spline through the samples."""

from __future__ import annotations

import csv
import io
import math
import os
import re
from pathlib import Path

import numpy as np

from .._validate import MAX_TIME, POSE_COLUMNS, POSE_MAX_ABS, POSE_UNITS, env_limit, file_limit, read_bounded
from ..errors import EtzdError, TaskError
from ._task import Task, _one_line

_CSV_COLUMNS = ("t",) + POSE_COLUMNS
_CSV_MIN_ROWS = 4
_CSV_MAX_ABS = (MAX_TIME,) + tuple(POSE_MAX_ABS)
_CSV_UNITS = ("s",) + POSE_UNITS
#: Largest accepted task CSV, bytes (64 MiB: 10^6 rows of seven 9-character numbers).  ``ETZD_MAX_FILE_MIB``
#: raises it.
MAX_TASK_FILE_BYTES = 64 * 2**20
#: Largest accepted number of data rows in a task CSV: parsing 10^6 rows takes a few seconds and the
#: spline through them 200 MB.  The environment variable :data:`TASK_ROWS_ENV` raises it.
MAX_TASK_ROWS = 10**6
TASK_ROWS_ENV = "ETZD_MAX_TASK_ROWS"
#: Smallest accepted step between two CSV times, s: with |pose| within its limits the spline's slopes
#: then stay below 1e13 and its coefficients far from overflow.
MIN_TIME_STEP = 1e-9
# A plain decimal number: no digit separators ("1_0"), no non-ASCII digits, no hexadecimal.
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NOT_DECIMAL_CHARACTER = re.compile(r"[^0-9eE+\-. \t]")


def from_csv(path: str | os.PathLike, name: str | None = None, duration: float | None = None) -> Task:
    """Task from a CSV of sampled poses, interpolated by cubic splines.

    The first row is a header naming exactly the columns
    ``t,x,y,z,phi,theta,psi`` in any order (missing, duplicate or extra
    columns are rejected; surrounding spaces are ignored).  Each further
    non-blank line holds finite plain decimal numbers, in s, m and rad, with
    ``|t| <= 1e6`` s, ``|x|, |y|, |z| <= 1e3`` m and angles ``<= 1e3`` rad.
    There must be at least 4 rows and at most ``MAX_TASK_ROWS`` (10^6); ``t`` must
    start at exactly 0 and increase by at least ``MIN_TIME_STEP`` (1e-9 s) per row.
    The file may hold at most ``MAX_TASK_FILE_BYTES`` (64 MiB) of UTF-8 text (a
    leading byte-order mark is ignored).

    Between samples the pose is a :class:`scipy.interpolate.CubicSpline`
    (``bc_type='not-a-knot'``, which needs no end derivatives and is exact
    for cubics) through each column, and the twist is the spline's first
    derivative.  The task is defined on ``[0, t_end]``, ``t_end`` the last time.

    Parameters
    ----------
    path : str or PathLike
    name : str or None
        Task name; None: the file's stem.
    duration : float or None
        Run duration, s; None: ``t_end``.

    Returns
    -------
    Task

    Raises
    ------
    TaskError
        One line naming the file and, where it applies, the line and column.
    """
    label = str(path)
    lines = _read_csv_lines(path, label)
    columns = _csv_header(lines, label)
    times, poses = _csv_rows(lines[1:], columns, label)
    if times.size < _CSV_MIN_ROWS:
        raise TaskError(f"{label}: need at least {_CSV_MIN_ROWS} data rows, got {times.size}")
    from scipy.interpolate import CubicSpline  # here, not at import: it costs a built-in task's run 0.3-0.5 s

    spline = CubicSpline(times, poses, axis=0, bc_type="not-a-knot")
    if not np.all(np.isfinite(spline.c)):  # unreachable within the limits above; never a silent inf
        raise TaskError(f"{label}: the spline through the samples overflows (samples too close or too large)")
    velocity = spline.derivative()
    t_end = float(times[-1])
    return Task(
        name=Path(path).stem if name is None else name,
        description=f"cubic spline through {times.size} samples of {label} (t in [0, {t_end:g}] s)",
        pose_fn=spline,
        twist_fn=velocity,
        duration=t_end if duration is None else duration,
        t_end=t_end,
    )


def _read_csv_lines(path, label: str) -> list[tuple[int, list[str]]]:
    """Non-blank CSV records with their (1-based) line numbers; bounded in bytes and rows."""
    text = read_bounded(path, "a task CSV file", TaskError, max_bytes=file_limit(MAX_TASK_FILE_BYTES))
    try:
        max_rows = int(env_limit(TASK_ROWS_ENV, MAX_TASK_ROWS, "rows"))
    except EtzdError as exc:
        raise TaskError(str(exc)) from None
    if text.count("\n") > max_rows and _count_records(text) > max_rows + 1:
        raise TaskError(
            f"{label}: more than {max_rows} data rows, the limit for a task CSV (set {TASK_ROWS_ENV} to raise it)"
        )
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        records = [(reader.line_num, row) for row in reader if "".join(row).strip()]
    except csv.Error as exc:
        raise TaskError(f"{label}:{reader.line_num}: not CSV: {_one_line(exc)}") from None
    if not records:
        raise TaskError(f"{label}: empty file (expected a header row '{','.join(_CSV_COLUMNS)}')")
    return records


def _count_records(text: str) -> int:
    return sum(1 for line in text.splitlines() if line.strip())


def _csv_header(lines: list[tuple[int, list[str]]], label: str) -> list[str]:
    line, header = lines[0]
    columns = [cell.strip() for cell in header]
    expected = ",".join(_CSV_COLUMNS)
    for column in columns:
        if column not in _CSV_COLUMNS:
            raise TaskError(f"{label}:{line}: unexpected column {_shown(column)} (header must name exactly {expected})")
        if columns.count(column) > 1:
            raise TaskError(f"{label}:{line}: duplicate column {column!r}")
    for column in _CSV_COLUMNS:
        if column not in columns:
            raise TaskError(f"{label}:{line}: missing column {column!r} (header must name exactly {expected})")
    return columns


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 40 else repr(text[:40]) + "..."


def _csv_rows(lines: list[tuple[int, list[str]]], columns: list[str], label: str) -> tuple[np.ndarray, np.ndarray]:
    """The samples, columns in ``_CSV_COLUMNS`` order: vectorised when all is well, else row by row to the error."""
    values = _csv_table(lines, columns)
    if values is None:
        _csv_first_error(lines, columns, label)
        raise AssertionError("unreachable: the row-by-row pass finds the error the vectorised pass saw")
    return values[:, 0], values[:, 1:]


def _csv_table(lines: list[tuple[int, list[str]]], columns: list[str]) -> np.ndarray | None:
    """All rows parsed and checked at once (10^6 rows in about a second), or None if any check fails."""
    width = len(columns)
    if any(len(row) != width for _, row in lines):
        return None
    cells = [cell for _, row in lines for cell in row]
    if _NOT_DECIMAL_CHARACTER.search("".join(cells)):  # "1_0", "nan", non-ASCII digits, ...
        return None
    try:  # what float() parses from these characters alone is a plain decimal number
        with np.errstate(over="ignore"):
            table = np.array(cells, dtype=np.float64).reshape(len(lines), width)
    except ValueError:
        return None
    values = table[:, [columns.index(c) for c in _CSV_COLUMNS]]
    if not np.all(np.abs(values) <= np.array(_CSV_MAX_ABS)):  # also catches 1e400, parsed as inf
        return None
    t = values[:, 0]
    if t.size and (t[0] != 0.0 or not np.all(np.diff(t) >= MIN_TIME_STEP)):
        return None
    return values


def _csv_first_error(lines: list[tuple[int, list[str]]], columns: list[str], label: str) -> None:
    """Raise the error of the first bad row, in row order (a slow pass run only when there is one)."""
    order = [columns.index(c) for c in _CSV_COLUMNS]
    previous = None
    for line, row in lines:
        if len(row) != len(columns):
            raise TaskError(f"{label}:{line}: expected {len(columns)} fields, got {len(row)}")
        values = [_csv_number(row[k], label, line, j) for j, k in enumerate(order)]
        t = values[0]
        if previous is None and t != 0.0:
            raise TaskError(f"{label}:{line}: column 't': the first time must be 0, got {row[order[0]].strip()!r}")
        if previous is not None and t <= previous:
            raise TaskError(f"{label}: t must be strictly increasing (line {line}: {t:g} after {previous:g})")
        if previous is not None and t - previous < MIN_TIME_STEP:
            raise TaskError(
                f"{label}:{line}: column 't': step {t - previous:g} s from the previous row "
                f"is below the limit {MIN_TIME_STEP:g} s"
            )
        previous = t


def _csv_number(text: str, label: str, line: int, j: int) -> float:
    column, cell = _CSV_COLUMNS[j], text.strip()
    try:
        number = float(cell)
    except ValueError:
        raise TaskError(f"{label}:{line}: column {column!r}: {_shown(cell)} is not a number") from None
    if not math.isfinite(number):
        raise TaskError(f"{label}:{line}: column {column!r}: {_shown(cell)} is not finite")
    if not _DECIMAL.fullmatch(cell):
        raise TaskError(f"{label}:{line}: column {column!r}: {_shown(cell)} is not a plain decimal number")
    if abs(number) > _CSV_MAX_ABS[j]:
        raise TaskError(
            f"{label}:{line}: column {column!r}: {_shown(cell)} is beyond the limit "
            f"|value| <= {_CSV_MAX_ABS[j]:g} {_CSV_UNITS[j]}"
        )
    return number
