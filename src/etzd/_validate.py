"""The one validation layer of the public boundary: scalars, arrays and file reads.

Every check raises a subclass of :class:`~etzd.errors.EtzdError` (the caller chooses which) with a
one-line message that names the argument (or file, field, line) and says what was expected.  Inner
code and the compiled kernels trust what these functions return.

Magnitude limits are where the maths stops being trustworthy, not where platforms end: a pose
component beyond :data:`MAX_POSITION` m or :data:`MAX_ANGLE` rad overflows squares in the leg
lengths (1e200 m gives ``inf``) or leaves ``sin`` and ``cos`` no significant digit (at 1e17 rad the
spacing of doubles is 16 rad), and a time beyond :data:`MAX_TIME` s leaves a control period of
1e-4 s fewer than 7 digits.  File reads are bounded (:data:`MAX_FILE_BYTES`, overridable with the
environment variable named by :data:`FILE_LIMIT_ENV`) so that a wrong path cannot exhaust memory.
"""

from __future__ import annotations

import math
import numbers
import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from .errors import EtzdError

__all__ = [
    "MAX_POSITION",
    "MAX_ANGLE",
    "MAX_RATE",
    "MAX_TIME",
    "POSE_COLUMNS",
    "POSE_MAX_ABS",
    "POSE_UNITS",
    "MAX_FILE_BYTES",
    "FILE_LIMIT_ENV",
    "MAX_SAMPLES",
    "SAMPLES_LIMIT_ENV",
    "MAX_GAIN",
    "sample_limit",
    "sample_count",
    "describe",
    "real_number",
    "positive_number",
    "non_negative_number",
    "number_in_range",
    "integer",
    "one_line_text",
    "real_array",
    "as_float_array",
    "env_limit",
    "file_limit",
    "read_bounded",
    "read_bounded_bytes",
]

#: Largest accepted |position| (and length), m: 1e3 m keeps every square and product of the
#: kinematics (|l|^2 ~ 1e6) far from overflow, and is 1000 times any real Stewart platform.
MAX_POSITION = 1e3
#: Largest accepted |Euler angle|, rad: at 1e3 rad doubles are spaced 1.1e-13 rad apart.
MAX_ANGLE = 1e3
#: Largest accepted |rate| (m/s, rad/s, leg speeds): A @ r_dot then cannot overflow.
MAX_RATE = 1e12
#: Largest accepted time or duration, s (11.6 days; doubles there are spaced 1.2e-10 s apart).
MAX_TIME = 1e6
#: Names, ``max_abs`` and units of the six components of a pose ``[x, y, z, phi, theta, psi]``.
POSE_COLUMNS = ("x", "y", "z", "phi", "theta", "psi")
POSE_MAX_ABS = np.array([MAX_POSITION] * 3 + [MAX_ANGLE] * 3)
POSE_MAX_ABS.setflags(write=False)
POSE_UNITS = ("m",) * 3 + ("rad",) * 3
#: Default bound of any one input file, bytes (64 MiB).
MAX_FILE_BYTES = 64 * 2**20
#: Environment variable that raises (or lowers) every file-size limit, in MiB.
FILE_LIMIT_ENV = "ETZD_MAX_FILE_MIB"

#: Default bound of the samples of one run, ``N = duration / tau``: the loop holds about 450 bytes
#: per sample (the record's 31 doubles, flags, 12 noise and 12 desired values), so 10^7 samples
#: is about 4.5 GB -- a few such runs in parallel still fit a 24 GiB machine.
MAX_SAMPLES = 10**7
#: Environment variable that raises (or lowers) :data:`MAX_SAMPLES`.
SAMPLES_LIMIT_ENV = "ETZD_MAX_SAMPLES"
#: Largest accepted rate parameter (``lambda``, ``gamma``), 1/s: ``exp(-gamma t)`` and
#: ``gamma V`` stay far from overflow, and ``tau * lambda < 2`` needs ``tau < 2e-9`` s beyond it.
MAX_GAIN = 1e9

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


# --- arrays --------------------------------------------------------------------------------------------------------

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


# --- files ---------------------------------------------------------------------------------------------------------


def env_limit(variable: str, default: float, what: str) -> float:
    """``default``, or the positive number in the environment variable ``variable`` (``what`` names its unit)."""
    text = os.environ.get(variable)
    if text is None or not text.strip():
        return default
    try:
        number = float(text)
    except ValueError:
        number = math.nan
    if not (math.isfinite(number) and number > 0):
        raise EtzdError(f"{variable}: expected a positive number of {what}, got {text!r}")
    return number


def file_limit(default: int = MAX_FILE_BYTES) -> int:
    """The file-size bound, bytes: ``default``, or the MiB in the environment variable :data:`FILE_LIMIT_ENV`."""
    if not os.environ.get(FILE_LIMIT_ENV, "").strip():
        return default
    return int(min(env_limit(FILE_LIMIT_ENV, default / 2**20, "MiB"), 2.0**40) * 2**20)


#: Bytes one sample of a run holds (its arrays and the loop's rows), for the memory bound of the sample limit.
SAMPLE_BYTES = 450


def _memory_bytes() -> int:
    """The machine's physical memory, bytes (2**40 where the platform does not say)."""
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return 2**40


def sample_limit() -> int:
    """The samples-per-run bound: :data:`MAX_SAMPLES`, or the number in :data:`SAMPLES_LIMIT_ENV`.

    A limit whose run could not fit in this machine's memory (about :data:`SAMPLE_BYTES` a sample)
    is refused, naming the variable, before any run allocates it.
    """
    limit = env_limit(SAMPLES_LIMIT_ENV, MAX_SAMPLES, "samples")
    fits = _memory_bytes() // SAMPLE_BYTES
    if limit > fits:
        raise EtzdError(
            f"{SAMPLES_LIMIT_ENV}: {limit:g} samples per run is more than this machine's memory holds "
            f"({fits:.3g} samples of about {SAMPLE_BYTES} bytes); set at most {fits}"
        )
    return int(limit)


def sample_count(duration: float, tau: float, error: type[EtzdError] = EtzdError) -> int:
    """``N = round(duration / tau)``, checked against :func:`sample_limit` before anything is allocated."""
    count = duration / tau
    limit = sample_limit()
    if not count < limit + 0.5:
        raise error(
            f"duration {duration:g} s with tau {tau:g} s is {count:.3g} samples, above the limit of {limit:g} "
            f"samples per run (about 450 bytes each): use shorter runs or a larger tau, "
            f"or set {SAMPLES_LIMIT_ENV} to raise the limit"
        )
    return int(round(count))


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
