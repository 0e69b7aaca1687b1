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

__all__ = [
    "atomic_path",
    "atomic_write_text",
    "check_output_path",
    "check_output_folder",
    "file_stem",
    "safe_stem",
    "write_csv",
    "write_rows",
]

#: Longest file stem etzd makes from a name (leaves room for suffixes under the usual 255-byte limit).
MAX_STEM = 120
#: Folder names inside an output folder that etzd itself uses; no output file takes them as a stem.
RESERVED_STEMS = ("runs",)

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


def file_stem(name: str, what: str) -> str:
    """``name`` if it can name a file inside an output folder, else :class:`OutputError` naming ``what``.

    A stem has no path separator, is not ``.`` or ``..`` and does not start with a dot, holds no
    control character, is at most :data:`MAX_STEM` characters and is not a folder etzd uses there
    (:data:`RESERVED_STEMS`): every file a command writes lands inside its ``--out``.
    """
    shown = repr(name[:40] + "...") if isinstance(name, str) and len(name) > 40 else repr(name)
    if not isinstance(name, str) or not name:
        raise OutputError(f"{what}: expected a file name, got {shown}")
    if "/" in name or "\\" in name or os.sep in name or (os.altsep and os.altsep in name):
        raise OutputError(f"{what}: {shown} holds a path separator; give a plain file name (the folder is --out)")
    if name.startswith("."):
        raise OutputError(f"{what}: {shown} starts with a dot; give a plain, visible file name")
    if any(ord(c) < 32 or c == "\x7f" for c in name):
        raise OutputError(f"{what}: {shown} holds a control character")
    if len(name) > MAX_STEM:
        raise OutputError(f"{what}: {shown} is {len(name)} characters, more than {MAX_STEM}")
    if name in RESERVED_STEMS:
        raise OutputError(f"{what}: {shown} is the name of a folder etzd keeps in --out")
    return name


def safe_stem(text: str) -> str:
    """A file stem made from ``text`` (a task's name or file): unsafe characters become ``_``, and it is
    cut to :data:`MAX_STEM`; it passes :func:`file_stem`."""
    stem = "".join(c if c.isalnum() or c in "-_.,=+" else "_" for c in text).lstrip(".") or "_"
    return stem[:MAX_STEM]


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
    try:
        os.close(fd)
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
