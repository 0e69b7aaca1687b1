"""Arrays: real numbers of a shape, within magnitude limits, named by element in the messages."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import EtzdError
from ._scalars import _BOOLS, _NUMBER_TYPES, _unit, describe

_REFUSED_KINDS = {
    "b": "booleans",
    "c": "complex numbers",
    "O": "objects (mixed or non-numeric elements)",
    "U": "strings",
    "S": "bytes",
    "V": "structured records",
    "M": "dates",
    "m": "time differences",
}


def _index(index: tuple[int, ...]) -> str:
    return f" at index {tuple(int(i) for i in index)}" if index else ""


def real_array(name: str, value: Any, error: type[EtzdError] = EtzdError, *, wanted: str = "...") -> np.ndarray:
    """``value`` as a new float64 array of any shape, possibly non-finite; only its element type is checked.

    Integers and floats are converted; booleans, complex numbers, strings, dates and objects that are not
    all real numbers are refused (``wanted`` is the shape named in the message), never cast.
    """
    expected = "numbers" if wanted == "..." else f"numbers of shape {wanted}"
    if isinstance(value, (str, bytes, dict)):
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name}: expected {expected}, got {describe(value)} (ragged or not numeric)") from None
    if raw.dtype.kind == "O":
        raw = _numeric_objects(raw)
    elif raw.dtype.kind in "iuf" and isinstance(value, (list, tuple)) and _holds_bool(value):
        raise error(f"{name}: expected {expected}, got booleans among the numbers")
    if raw.dtype.kind in _REFUSED_KINDS:
        raise error(f"{name}: expected {expected}, got {_REFUSED_KINDS[raw.dtype.kind]}")
    with np.errstate(over="ignore"):  # a longdouble beyond the double range becomes inf
        return raw.astype(np.float64, copy=True)


def as_float_array(
    name: str,
    value: Any,
    error: type[EtzdError] = EtzdError,
    *,
    shape: tuple[int, ...] | None = None,
    width: int | None = None,
    max_abs: float | np.ndarray | None = None,
    unit: str | tuple[str, ...] = "",
    columns: tuple[str, ...] | None = None,
) -> np.ndarray:
    """``value`` as a new float64 array, checked; one line naming ``name`` and the first bad element.

    Parameters
    ----------
    name : str
        What the array is, to start the message.
    value : array_like
        Real numbers: bool, complex, object, string and date arrays are refused, not cast.
    shape : tuple of int, optional
        The exact shape required.
    width : int, optional
        The size of the last axis required: shape ``(..., width)``.
    max_abs : float or array of shape (width,), optional
        Largest accepted ``|value|``, per column of the last axis when an array.
    unit : str or tuple of str
        Unit of ``max_abs`` for the message, or one per column of the last axis.
    columns : tuple of str, optional
        Names of the last axis' columns, to name the bad element (``"psi = 1e+308"``).
    """
    wanted = shape if shape is not None else ("..." if width is None else f"(..., {width})")
    arr = real_array(name, value, error, wanted=str(wanted))
    if shape is not None and arr.shape != tuple(shape):
        raise error(f"{name}: expected shape {tuple(shape)}, got {arr.shape}")
    if width is not None and (arr.ndim == 0 or arr.shape[-1] != width):
        raise error(f"{name}: expected shape (..., {width}), got {arr.shape}")
    finite = np.isfinite(arr)
    if not finite.all():
        bad = tuple(np.argwhere(~finite)[0])
        raise error(f"{name}: non-finite value {_element(arr, bad, None)}{_index(bad)}")
    if max_abs is not None:
        limit = np.broadcast_to(np.asarray(max_abs, dtype=float), arr.shape[-1:] if arr.ndim else ())
        over = np.abs(arr) > limit
        if over.any():
            bad = tuple(np.argwhere(over)[0])
            column_limit = float(limit[bad[-1]] if limit.ndim else limit)
            column_unit = unit[bad[-1]] if isinstance(unit, tuple) else unit
            raise error(
                f"{name}: {_element(arr, bad, columns)}{_index(bad)} is beyond the limit "
                f"|value| <= {column_limit:g}{_unit(column_unit)}"
            )
    return arr


def _holds_bool(value: list | tuple) -> bool:
    """Whether a nested list of numbers holds a boolean (numpy silently promotes ``[True, 0.5]`` to floats)."""
    items = np.asarray(value, dtype=object).ravel().tolist()
    return any(isinstance(x, _BOOLS) for x in items)


def _numeric_objects(raw: np.ndarray) -> np.ndarray:
    """An object array whose elements are all real numbers (huge ints, Fractions, ...) as floats; else unchanged."""
    items = raw.ravel().tolist()
    if not all(isinstance(x, _NUMBER_TYPES) and not isinstance(x, _BOOLS) for x in items):
        return raw
    return np.array([_as_double(x) for x in items], dtype=np.float64).reshape(raw.shape)


def _as_double(number: Any) -> float:
    try:
        return float(number)
    except OverflowError:  # an int beyond the double range: infinite, refused by the caller as non-finite
        return math.inf if number > 0 else -math.inf


def _element(arr: np.ndarray, index: tuple[int, ...], columns: tuple[str, ...] | None) -> str:
    value = arr[index] if index else arr[()]
    return f"{columns[index[-1]]} = {value:g}" if columns and index else f"{value:g}"
