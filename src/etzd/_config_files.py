"""Files a run names: a task CSV or a registered task, a platform TOML, each read once per content.

Part of :mod:`etzd.config` (which re-exports :func:`load_platform` and :func:`load_task`).
"""

from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path

from . import tasks
from ._validate import read_bounded_bytes
from .calibration import perturbed_platform
from .errors import ConfigError
from .geometry import StewartPlatform

__all__ = ["load_platform", "load_task"]


def _is_file_task(name: str) -> bool:
    """Whether ``name`` names a CSV file rather than a registered task.

    A registered name always means the registered task (a file of that name is given as ``./name``);
    any other name is a file when it ends in ``.csv``, holds a path separator or is an existing file.
    """
    if name in tasks.TASKS:
        return False
    return (
        name.endswith(".csv") or os.sep in name or (os.altsep is not None and os.altsep in name) or Path(name).is_file()
    )


def _file_digest(path: str, what: str) -> str:
    """A short hash of a file's content, read bounded; recomputed whenever its mtime or size changes."""
    try:
        status = os.stat(path)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from exc  # a file-system error
    return _digest_of(path, status.st_mtime_ns, status.st_size, what)


@lru_cache(maxsize=32)
def _digest_of(path: str, mtime_ns: int, size: int, what: str) -> str:
    # keyed on (mtime, size): an edited file is hashed again; a FIFO or an oversized file is refused
    return hashlib.sha1(read_bounded_bytes(path, what, ConfigError)).hexdigest()[:16]


@lru_cache(maxsize=16)
def _platform_cached(path: str | None, digest: str | None) -> StewartPlatform:
    return StewartPlatform.default() if path is None else StewartPlatform.from_toml(path)


@lru_cache(maxsize=16)
def _perturbed_cached(path: str | None, digest: str | None, sigma: float, seed: int) -> StewartPlatform:
    return perturbed_platform(_platform_cached(path, digest), sigma, seed)


def load_platform(path: str | None) -> StewartPlatform:
    """The platform of a TOML file, built once per file content and process.

    Parameters
    ----------
    path : str or None
        A platform TOML file; None: :meth:`etzd.StewartPlatform.default`.

    Returns
    -------
    StewartPlatform
    """
    return _platform_cached(path, None if path is None else _file_digest(path, "a platform TOML file"))


def load_task(name: str, options=()):
    """A registered task by name, or a task CSV file (columns ``t, x, y, z, phi, theta, psi``).

    Parameters
    ----------
    name : str
        A name of ``etzd.tasks.TASKS`` or the path of a CSV file.
    options : tuple of (name, value) or dict
        Keyword arguments of a registered task's factory (a CSV file takes none).

    Returns
    -------
    Task
    """
    options = dict(options)
    if _is_file_task(name):
        if options:
            raise ConfigError(f"task_options: a task CSV file takes no options, got {', '.join(options)}")
        return tasks.from_csv(name)
    return tasks.get(name, **options)
