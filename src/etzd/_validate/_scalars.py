"""Scalars: real numbers within a range, positive or not, integers, one line of text; ``describe`` for messages."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ..errors import EtzdError

_NUMBER_TYPES = (numbers.Real, np.integer, np.floating)
_BOOLS = (bool, np.bool_)
_TEXT_LIMIT = 60


def describe(value: Any) -> str:
    """A short one-line rendering of ``value`` for an error message, with its kind where it matters."""
    if isinstance(value, _BOOLS):
        return f"the boolean {value!r}"
    if isinstance(value, (str, bytes)):
        text = repr(value)
        return text[:_TEXT_LIMIT] + "..." if len(text) > _TEXT_LIMIT else text
    if isinstance(value, (complex, np.complexfloating)):
        return f"the complex number {value!r}"
    if isinstance(value, dict):
        return "a table" if not value else f"a table (keys {', '.join(map(str, list(value)[:5]))})"
    if isinstance(value, np.ndarray):
        return f"an array of shape {value.shape} and dtype {value.dtype}"
    text = " ".join(repr(value).split())
    return text[:_TEXT_LIMIT] + "..." if len(text) > _TEXT_LIMIT else text


def _float(name: str, value: Any, error: type[EtzdError], expected: str) -> float:
    """``value`` as a float if it is a real, finite number; otherwise ``error`` stating ``expected``."""
    if isinstance(value, _BOOLS) or not isinstance(value, _NUMBER_TYPES):
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    try:
        number = float(value)
    except (OverflowError, ValueError, TypeError):
        raise error(f"{name}: expected {expected}, got {describe(value)} (too large for a double)") from None
    if not math.isfinite(number):
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    return number


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def _at_most(name: str, number: float, value: Any, maximum: float | None, error: type[EtzdError], unit: str) -> None:
    if maximum is not None and number > maximum:
        raise error(f"{name}: {describe(value)}{_unit(unit)} is above the limit {maximum:g}{_unit(unit)}")


def real_number(
    name: str, value: Any, error: type[EtzdError] = EtzdError, *, max_abs: float | None = None, unit: str = ""
) -> float:
    """``value`` as a finite float, ``|value| <= max_abs`` when given; booleans, strings, complex refused."""
    number = _float(name, value, error, "a finite number")
    if max_abs is not None and abs(number) > max_abs:
        raise error(f"{name}: {describe(value)}{_unit(unit)} is beyond the limit |value| <= {max_abs:g}{_unit(unit)}")
    return number


def positive_number(
    name: str, value: Any, error: type[EtzdError] = EtzdError, *, maximum: float | None = None, unit: str = ""
) -> float:
    """``value`` as a finite float > 0 (and ``<= maximum`` when given)."""
    number = _float(name, value, error, "a positive finite number")
    if number <= 0:
        raise error(f"{name}: expected a positive finite number, got {describe(value)}")
    _at_most(name, number, value, maximum, error, unit)
    return number


def whole_number(name: str, value: Any, minimum: int = 0, maximum: int | None = None) -> int:
    """``value`` as an int in ``[minimum, maximum]``.

    Integers are taken exactly (never through a float, so ``2**53 + 1`` stays itself); a float is
    accepted when it is integral and at most ``2**53`` in size (where every whole number is exact).
    """
    bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
    if isinstance(value, (numbers.Integral, np.integer)) and not isinstance(value, _BOOLS):
        number = int(value)
    else:
        real = real_number(name, value)
        if real != math.floor(real) or real < minimum or (maximum is not None and real > maximum):
            raise EtzdError(f"{name}: expected a whole number {bound}, got {describe(value)}")
        if abs(real) > 2.0**53:
            raise EtzdError(f"{name}: {describe(value)} is a float too large to be exact; give it as an integer")
        number = int(real)
    if number < minimum or (maximum is not None and number > maximum):
        raise EtzdError(f"{name}: expected a whole number {bound}, got {number}")
    return number


def non_negative_number(
    name: str, value: Any, error: type[EtzdError] = EtzdError, *, maximum: float | None = None, unit: str = ""
) -> float:
    """``value`` as a finite float >= 0 (and ``<= maximum`` when given)."""
    expected = f"a finite number >= 0{_unit(unit)}"
    number = _float(name, value, error, expected)
    if number < 0:
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    _at_most(name, number, value, maximum, error, unit)
    return number


def number_in_range(
    name: str,
    value: Any,
    low: float,
    high: float,
    error: type[EtzdError] = EtzdError,
    *,
    unit: str = "",
    closed: bool = False,
    why: str = "",
) -> float:
    """``value`` as a float in ``(low, high)`` (``[low, high]`` if ``closed``); ``why`` is added to the message."""
    brackets = "[]" if closed else "()"
    expected = f"a number in {brackets[0]}{low:g}, {high:g}{brackets[1]}{_unit(unit)}" + (f" ({why})" if why else "")
    number = _float(name, value, error, expected)
    inside = low <= number <= high if closed else low < number < high
    if not inside:
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    return number


def integer(
    name: str,
    value: Any,
    error: type[EtzdError] = EtzdError,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
) -> int:
    """``value`` as an int ``>= minimum`` and ``<= maximum``; booleans and floats (even 5.0) are refused."""
    expected = {None: "an integer", 0: "an integer >= 0", 1: "a positive integer"}.get(
        minimum, f"an integer >= {minimum}"
    )
    if isinstance(value, _BOOLS) or not isinstance(value, (numbers.Integral, np.integer)):
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    number = int(value)
    if minimum is not None and number < minimum:
        raise error(f"{name}: expected {expected}, got {describe(value)}")
    if maximum is not None and number > maximum:
        raise error(f"{name}: {number} is above the limit {maximum}")
    return number


def one_line_text(
    name: str, value: Any, error: type[EtzdError] = EtzdError, *, max_length: int = 200, empty: bool = False
) -> str:
    """``value`` if it is a string of at most ``max_length`` printable characters on one line."""
    expected = f"a {'' if empty else 'non-empty '}one-line string of at most {max_length} characters"
    if not isinstance(value, str) or (not value and not empty) or len(value) > max_length:
        shown = f"a string of {len(value)} characters" if isinstance(value, str) and value else describe(value)
        raise error(f"{name}: expected {expected}, got {shown}")
    if not value.isprintable():
        raise error(f"{name}: expected {expected}, got {describe(value)} (line breaks or control characters)")
    return value
