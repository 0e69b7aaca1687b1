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

The modules behind this package: ``_limits`` (the limits and their environment variables), ``_scalars``,
``_arrays`` and ``_files`` (bounded reads).
"""

from __future__ import annotations

from ._arrays import as_float_array, real_array
from ._files import read_bounded, read_bounded_bytes
from ._limits import (
    FILE_LIMIT_ENV,
    MAX_ANGLE,
    MAX_FILE_BYTES,
    MAX_GAIN,
    MAX_POSITION,
    MAX_RATE,
    MAX_SAMPLES,
    MAX_TIME,
    POSE_COLUMNS,
    POSE_MAX_ABS,
    POSE_UNITS,
    SAMPLE_BYTES,
    SAMPLES_LIMIT_ENV,
    env_limit,
    file_limit,
    sample_count,
    sample_limit,
)
from ._scalars import (
    describe,
    integer,
    non_negative_number,
    number_in_range,
    one_line_text,
    positive_number,
    real_number,
    whole_number,
)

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
    "whole_number",
    "SAMPLE_BYTES",
]
