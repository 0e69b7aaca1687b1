"""The magnitude limits of every input, and the bounds a user may move through the environment."""

from __future__ import annotations

import math
import os

import numpy as np

from ..errors import EtzdError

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
