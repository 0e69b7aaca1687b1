"""The kinematics' inputs: batches of poses or angles validated into contiguous arrays, the Jacobian kinds."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._core import layout as L
from .._validate import POSE_COLUMNS, POSE_MAX_ABS, POSE_UNITS, as_float_array
from ..errors import EtzdError

#: An :class:`etzd.StewartPlatform` (geometry imports this module, so the type is not imported here):
#: the functions read its ``model`` vector, limits and tolerances.
StewartPlatform = Any

JACOBIAN_KINDS = {"paper": L.KIND_PAPER, "exact": L.KIND_EXACT}


def as_batch(
    value, width: int, name: str, *, max_abs: float | np.ndarray | None = None, unit: str | tuple[str, ...] = ""
) -> tuple[np.ndarray, tuple[int, ...]]:
    """Validate real numbers of shape ``(..., width)``; return them as C-contiguous (M, width) and ``...``.

    Booleans, complex numbers, objects and strings are refused, not cast; so are non-finite values
    and, when ``max_abs`` is given, values beyond it (see :mod:`etzd._validate`).
    """
    arr = as_float_array(name, value, EtzdError, width=width, max_abs=max_abs, unit=unit)
    batch = arr.shape[:-1]
    return np.ascontiguousarray(arr.reshape(-1, width)), batch


def _poses(value, name: str) -> tuple[np.ndarray, tuple[int, ...]]:
    """Poses ``(..., 6)`` within ``MAX_POSITION`` m and ``MAX_ANGLE`` rad, as :func:`as_batch`."""
    arr = as_float_array(name, value, EtzdError, width=6, max_abs=POSE_MAX_ABS, unit=POSE_UNITS, columns=POSE_COLUMNS)
    return np.ascontiguousarray(arr.reshape(-1, 6)), arr.shape[:-1]


def _kind_code(kind: str) -> int:
    try:
        return JACOBIAN_KINDS[kind]
    except (KeyError, TypeError):
        raise EtzdError(f"jacobian kind: expected one of {sorted(JACOBIAN_KINDS)}, got {kind!r}") from None


def _where(batch: tuple[int, ...], flat_index: int) -> str:
    if not batch:
        return ""
    return f" at index {tuple(int(i) for i in np.unravel_index(flat_index, batch))}"
