"""The ``--values`` and ``--seeds`` grammars: the swept parameter's values and the Monte Carlo seeds."""

from __future__ import annotations

import math
from collections import Counter

from ..errors import EtzdError

__all__ = ["parse_values", "parse_seeds", "MAX_VALUES", "MAX_RUNS"]

#: Largest number of values of one swept parameter, of Monte Carlo seeds, or of sweep points.
MAX_VALUES = 100_000
#: Largest number of runs of one sweep (values x controllers x seeds): a million records of ~1 kB.
MAX_RUNS = 1_000_000


def _clean(value: float) -> float:
    """Round away binary noise of ``start + i * step`` (12 significant digits)."""
    return float(f"{value:.12g}")


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise EtzdError(f"{what}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise EtzdError(f"{what}: {text.strip()!r} is not finite")
    return value


def _no_duplicates(values: list, name: str) -> None:
    duplicates = sorted(v for v, n in Counter(values).items() if n > 1)
    if duplicates:
        raise EtzdError(f"{name}: value {duplicates[0]!r} is given twice")


def parse_values(text: str, name: str = "--values") -> list[float]:
    """Parse ``start:stop:step`` (stop included when it lands on the grid) or ``a,b,c``.

    A listed value is taken exactly as given; a range's values ``start + i * step`` are rounded to
    12 significant digits (which drops the binary noise of the sum), and a step too fine for that
    rounding is refused, never merged.

    Parameters
    ----------
    text : str
        The grammar's text.
    name : str
        The option named in errors.

    Returns
    -------
    list of float
        The values in the given order (ranges ascending).

    Raises
    ------
    EtzdError
        Empty, non-numeric or non-finite entries, ``step <= 0``, ``stop < start``, duplicates,
        a step below 12 significant digits of the range, or more than 100000 values (one line,
        naming ``name``).
    """
    if not isinstance(text, str) or not text.strip():
        raise EtzdError(f"{name}: expected start:stop:step or a comma list, got {text!r}")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise EtzdError(f"{name}: expected start:stop:step, got {text!r}")
        start, stop, step = (_number(p, name) for p in parts)
        if step <= 0:
            raise EtzdError(f"{name}: step must be positive, got {step:g}")
        if stop < start:
            raise EtzdError(f"{name}: stop {stop:g} is below start {start:g}")
        steps = (stop - start) / step
        if not steps < MAX_VALUES:
            many = f"{steps + 1:.3g}" if math.isfinite(steps) else "infinitely many"
            raise EtzdError(f"{name}: {text.strip()!r} gives {many} values, more than {MAX_VALUES}")
        count = math.floor(steps + 1e-9) + 1
        values = [_clean(start + i * step) for i in range(count)]
        if any(b <= a for a, b in zip(values, values[1:], strict=False)):
            raise EtzdError(f"{name}: step {step!r} is finer than the 12 significant digits a range's values keep")
    else:
        values = [_number(p, name) for p in text.split(",")]
        if len(values) > MAX_VALUES:
            raise EtzdError(f"{name}: {len(values)} values is more than {MAX_VALUES}")
    _no_duplicates(values, name)
    return values


def _seed(text: str, name: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise EtzdError(f"{name}: {text.strip()!r} is not an integer") from None
    if value < 0:
        raise EtzdError(f"{name}: seeds are non-negative integers, got {value}")
    return value


def parse_seeds(text: str, name: str = "--seeds") -> list[int]:
    """Parse ``A:B`` (the seeds ``A, A+1, ..., B-1``, as Python's ``range``) or ``a,b,c``.

    Parameters
    ----------
    text : str
        The grammar's text.
    name : str
        The option named in errors.

    Returns
    -------
    list of int

    Raises
    ------
    EtzdError
        Empty or non-integer entries, negative seeds, ``B <= A``, duplicates or more than 100000 seeds.
    """
    if not isinstance(text, str) or not text.strip():
        raise EtzdError(f"{name}: expected A:B (seeds A to B-1) or a comma list, got {text!r}")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 2:
            raise EtzdError(f"{name}: expected A:B (seeds A to B-1), got {text!r}")
        start, stop = (_seed(p, name) for p in parts)
        if stop <= start:
            raise EtzdError(f"{name}: A:B needs B > A (seeds A to B-1), got {text!r}")
        seeds = list(range(start, stop))
    else:
        seeds = [_seed(p, name) for p in text.split(",")]
    if len(seeds) > MAX_VALUES:
        raise EtzdError(f"{name}: {len(seeds)} seeds is more than {MAX_VALUES}")
    _no_duplicates(seeds, name)
    return seeds
