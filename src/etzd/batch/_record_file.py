"""A stored record's file written atomically with few system calls (:class:`etzd.batch.RunStore`)."""

from __future__ import annotations

import contextlib
import itertools
import os
import stat
from pathlib import Path

from .._io import atomic_write_text

__all__ = ["write_record"]

_written = itertools.count()


def write_record(path: Path, text: str) -> None:
    """Write a record's text atomically: a new file beside ``path``, then renamed over it.

    Where ``path`` is absent or a regular file (a store's own records), with the few system calls
    that takes; anything else there, or a failure, goes through :func:`etzd._io.atomic_write_text`
    (which follows a link, refuses what is not a regular file and names the path in its errors).
    """
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        mode = None
    except OSError:
        mode = 0
    if mode is None or stat.S_ISREG(mode):
        tmp = path.with_name(f".{path.name}.{os.getpid()}-{next(_written)}.tmp")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the mode ``open`` gives, less the umask
        except OSError:
            fd = None
        if fd is not None:
            try:
                with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as handle:
                    handle.write(text)
                os.replace(tmp, path)
                return
            except OSError:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
    atomic_write_text(path, text)
