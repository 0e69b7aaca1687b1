"""File output: atomic (a reader never sees a half-written file, even after Ctrl-C), with the mode the
umask gives, and the project's one CSV writer.

Every file etzd writes goes through :func:`atomic_path`; every CSV through :func:`write_csv`.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["atomic_path", "atomic_write_text", "write_csv", "write_rows"]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    ``suffix`` ends the temporary name (a writer that picks its format from the name wants
    ``path``'s own suffix).

    The file gets the mode an ordinary ``open`` would give it (``0o666`` less the umask), not
    the ``0o600`` of :func:`tempfile.mkstemp`, so a shared results folder stays readable.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8, ``\\n`` newlines) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="\n")
    return Path(path)


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def write_rows(path: str | os.PathLike, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> Path:
    """Records as CSV, one row each: floats as ``repr`` (round-trips exactly), None empty, atomically."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return atomic_write_text(path, buf.getvalue())


def write_csv(path: str | os.PathLike, columns: Mapping[str, np.ndarray], int_columns: Sequence[str] = ()) -> Path:
    """Numeric columns of equal length as CSV: ``%.17g`` (round-trips exactly), ``int_columns`` as ``%d``."""
    table = np.column_stack([np.asarray(c, dtype=float) for c in columns.values()])
    fmt = ["%d" if name in int_columns else "%.17g" for name in columns]
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    np.savetxt(buf, table, fmt=fmt, delimiter=",")
    return atomic_write_text(path, buf.getvalue())
