"""Checks of scalar arguments at the public boundary, with one-line messages naming the argument."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import EtzdError

__all__ = ["real_number", "positive_number"]


def real_number(name: str, value: Any, error: type[EtzdError] = EtzdError) -> float:
    """``value`` as a finite float; booleans and strings are refused."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise error(f"{name}: expected a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise error(f"{name}: expected a finite number, got {value!r}")
    return number


def positive_number(name: str, value: Any, error: type[EtzdError] = EtzdError) -> float:
    """``value`` as a finite float > 0."""
    number = real_number(name, value, error)
    if number <= 0:
        raise error(f"{name}: expected a positive finite number, got {value!r}")
    return number


def non_negative_number(name: str, value: Any, error: type[EtzdError] = EtzdError) -> float:
    """``value`` as a finite float >= 0."""
    number = real_number(name, value, error)
    if number < 0:
        raise error(f"{name}: expected a non-negative finite number, got {value!r}")
    return number


def whole_number(name: str, value: Any, minimum: int = 0, maximum: int | None = None) -> int:
    """``value`` as an int in ``[minimum, maximum]``; a float is accepted when it is integral (options)."""
    number = real_number(name, value)
    if number != int(number) or number < minimum or (maximum is not None and number > maximum):
        bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise EtzdError(f"{name}: expected a whole number {bound}, got {value!r}")
    return int(number)
