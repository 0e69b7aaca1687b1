"""The key file: the secret both sides sign their packets with (HMAC-SHA256, :mod:`.codec`).

A key file holds the key as hexadecimal text on one line (64 digits for the 32 bytes
:func:`new_key` writes; at least 32 digits, 16 bytes), readable by its owner only
(``chmod 600``): a file that the group or others can read is refused, as ssh refuses such a key.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

from ..errors import EtzdError

__all__ = ["read_key", "new_key", "KEY_BYTES"]

KEY_BYTES = 32
_MIN_BYTES = 16
_MAX_TEXT = 4096


def read_key(path: str | os.PathLike) -> bytes:
    """The key in ``path`` (hex text), checked: owner-only permissions, at least 16 bytes.

    Parameters
    ----------
    path : str or os.PathLike
        The key file: one line of hexadecimal digits, readable by its owner only.

    Returns
    -------
    bytes
        The key.

    Raises
    ------
    EtzdError
        A missing or unreadable file, one the group or others can read, or not a key.
    """
    path = Path(path)
    try:
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):
            raise EtzdError(f"key file {path}: not a regular file")
        if os.name == "posix" and mode & 0o077:
            raise EtzdError(
                f"key file {path}: readable by other users (mode {stat.S_IMODE(mode):04o}); chmod 600 {path}"
            )
        with open(path, "rb") as handle:
            raw = handle.read(_MAX_TEXT + 1)
    except OSError as exc:
        raise EtzdError(f"key file {path}: {exc.strerror or exc}") from None
    if len(raw) > _MAX_TEXT:
        raise EtzdError(f"key file {path}: longer than {_MAX_TEXT} bytes; expected one line of hex digits")
    try:
        key = bytes.fromhex(raw.decode("ascii").strip())
    except (UnicodeDecodeError, ValueError):
        raise EtzdError(f"key file {path}: expected one line of hexadecimal digits (etzd serve --new-key)") from None
    if len(key) < _MIN_BYTES:
        raise EtzdError(f"key file {path}: {len(key)} bytes; a key needs at least {_MIN_BYTES} (32 recommended)")
    return key


def new_key(path: str | os.PathLike) -> Path:
    """Write a fresh random 32-byte key to ``path`` (mode 600); refuse to overwrite a file.

    Parameters
    ----------
    path : str or os.PathLike
        Where to write it (the file must not exist).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        raise EtzdError(f"key file {path}: exists already; remove it first to replace the key") from None
    except OSError as exc:
        raise EtzdError(f"key file {path}: {exc.strerror or exc}") from None
    with os.fdopen(fd, "w") as handle:
        handle.write(secrets.token_hex(KEY_BYTES) + "\n")
    return path
