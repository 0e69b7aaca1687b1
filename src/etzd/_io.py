"""File output: atomic (a reader never sees a half-written file, even after Ctrl-C), with the mode the
umask gives, and the project's one CSV writer.

Every file etzd writes goes through :func:`atomic_path`; every CSV through :func:`write_csv`.

The rule for what is at an output path: etzd writes regular files only.  An absent path is created;
a regular file is replaced; a symbolic link is written through (the file it points to is replaced,
the link stays); anything else (a folder, a FIFO, a device, a socket, a link to one of those) is
refused with :class:`etzd.errors.OutputError` naming the path, before anything is written.  A write
that fails (a full disk, no permission) raises an :class:`OSError` that names the target, never the
temporary file beside it.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import stat
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import OutputError

__all__ = ["atomic_path", "atomic_write_text", "check_output_path", "check_output_folder", "write_csv", "write_rows"]

_KINDS = {
    stat.S_IFREG: "a regular file",
    stat.S_IFDIR: "a folder",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _kind(mode: int) -> str:
    return _KINDS.get(stat.S_IFMT(mode), "an unknown kind of file")


def check_output_folder(folder: str | os.PathLike) -> Path:
    """``folder`` as a :class:`~pathlib.Path`, created if absent; raises :class:`OutputError` if it is
    (or a parent of it is) something other than a folder, or cannot be created."""
    folder = Path(folder)
    try:
        mode = os.stat(folder).st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None
    except OSError as exc:
        raise OutputError(f"{folder}: cannot use as an output folder: {exc.strerror}") from None
    if mode is not None:
        if not stat.S_ISDIR(mode):
            raise OutputError(f"{folder}: is {_kind(mode)}, not a folder; give a folder for the outputs")
        return folder
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        parent = next((p for p in folder.parents if p.exists() and not p.is_dir()), folder)
        raise OutputError(f"{folder}: cannot create the output folder: {parent} is not a folder") from None
    except OSError as exc:
        raise OutputError(f"{folder}: cannot create the output folder: {exc.strerror}") from None
    return folder


def check_output_path(path: str | os.PathLike) -> Path:
    """The regular file that writing ``path`` replaces (``path`` itself, or where its symlinks lead).

    Creates the parent folder.  Raises :class:`OutputError` naming ``path`` if what is there is not
    a regular file (the module's rule); call it before long work so that a bad target is refused first.
    """
    path = Path(path)
    target = Path(os.path.realpath(path)) if path.is_symlink() else path
    try:
        mode = os.stat(target).st_mode
    except (FileNotFoundError, NotADirectoryError):
        mode = None  # absent (a parent that is not a folder is named by check_output_folder)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write here: {exc.strerror}") from None
    if mode is not None and not stat.S_ISREG(mode):
        via = f" (through the link to {target})" if target != path else ""
        raise OutputError(f"{path}: is {_kind(mode)}{via}; etzd writes only regular files and never replaces one")
    check_output_folder(target.parent)
    return target


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path`` atomically.

    ``suffix`` ends the temporary name (a writer that picks its format from the name wants
    ``path``'s own suffix).  What may be at ``path`` follows the module's rule (checked by
    :func:`check_output_path`); an :class:`OSError` while writing names ``path``.

    The file gets the mode an ordinary ``open`` would give it (``0o666`` less the umask), not
    the ``0o600`` of :func:`tempfile.mkstemp`, so a shared results folder stays readable.
    """
    target = check_output_path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    os.close(fd)
    try:
        try:
            yield Path(tmp)
            os.chmod(tmp, 0o666 & ~_umask())
            os.replace(tmp, target)
        except OSError as exc:
            if exc.filename is None or str(exc.filename) == tmp or exc.filename == path:
                raise OSError(exc.errno, exc.strerror, str(path)) from None
            raise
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
