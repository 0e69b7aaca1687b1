"""File reads bounded in size: regular files only, UTF-8 text without NUL bytes."""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import EtzdError
from ._limits import FILE_LIMIT_ENV, file_limit
from ._scalars import describe


def _size(nbytes: int) -> str:
    return f"{nbytes / 2**20:.4g} MiB" if nbytes >= 2**20 else f"{nbytes} bytes"


def read_bounded_bytes(
    path: str | os.PathLike, what: str, error: type[EtzdError] = EtzdError, *, max_bytes: int | None = None
) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (default :func:`file_limit`).

    Raises ``error`` (one line starting with the path) if the file cannot be opened or read, is not
    a regular file (a FIFO is refused, never waited on) or is larger than the bound (the message
    states it and the environment variable that raises it).  Never reads more than ``max_bytes + 1`` bytes.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise error(f"{what}: expected a file path, got {describe(path)}")
    label = str(path)
    limit = file_limit() if max_bytes is None else max_bytes
    how = f"set {FILE_LIMIT_ENV} to a larger size in MiB to read it"
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below as not a regular file.
        fd = os.open(Path(path), os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            status = os.fstat(handle.fileno())
            if not stat.S_ISREG(status.st_mode):
                raise error(f"{label}: not a regular file (a pipe, device or socket), expected {what}")
            if status.st_size > limit:
                raise error(
                    f"{label}: {_size(status.st_size)} is larger than the {_size(limit)} limit for {what} ({how})"
                )
            data = handle.read(limit + 1)
    except OSError as exc:
        reason = f"{type(exc).__name__}: {exc.strerror}" if exc.strerror else type(exc).__name__
        raise error(f"{label}: cannot read file: {reason}") from exc  # the cause marks a file-system error
    if len(data) > limit:  # the file grew after fstat
        raise error(f"{label}: larger than the {_size(limit)} limit for {what} ({how})")
    return data


def read_bounded(
    path: str | os.PathLike, what: str, error: type[EtzdError] = EtzdError, *, max_bytes: int | None = None
) -> str:
    """The text of a UTF-8 file of at most ``max_bytes`` (default :func:`file_limit`); a leading BOM is dropped.

    Raises ``error`` (one line starting with the path) as :func:`read_bounded_bytes` does, and if the
    file is not UTF-8 or holds NUL bytes (a binary file).
    """
    label = str(path)
    data = read_bounded_bytes(path, what, error, max_bytes=max_bytes)
    nul = data.find(b"\x00")
    if nul >= 0:
        raise error(f"{label}: binary data (NUL byte at offset {nul}), expected {what}")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(
            f"{label}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start}), expected {what}"
        ) from None
