"""The compiled maxima of a run (``_core/summary.py``) against numpy's and values worked out by hand.

The mutation target of ``_core/summary.py`` (``mutation/core_summary.toml``).  Each column's largest
value sits in another row, the largest ``|u|`` and ``|command|`` are negative
values, and a NaN anywhere in a reduction is its result, as ``numpy.max`` gives it.
"""

from __future__ import annotations

import numpy as np
import pytest

from etzd._core.jit import HAVE_NUMBA, ensure_compiled
from etzd._core.summary import MAXIMA_SIG, maxima_into

#: |e| of five samples: column i's largest value is in row (i % 4) + 1, the last column's in row 0.
ABS_E = np.array(
    [
        [0.10, 0.20, 0.30, 0.40, 0.50, 0.90],
        [0.70, 0.10, 0.20, 0.30, 0.80, 0.10],
        [0.20, 0.60, 0.10, 0.20, 0.30, 0.20],
        [0.30, 0.50, 0.40, 0.10, 0.20, 0.30],
        [0.40, 0.30, 0.20, 0.50, 0.10, 0.40],
    ]
)
U = np.array(
    [
        [0.1, -0.2, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.3],
        [0.0, 0.0, -0.8, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, -0.4],
    ]
)
COMMAND = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.6, 0.0],
        [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, -0.9, 0.0, 0.0, 0.0, 0.7],
    ]
)
# by hand: the column maxima of ABS_E, then |u| = 0.8 (row 2) and |command| = 0.9 (row 4)
HAND = np.array([0.70, 0.60, 0.40, 0.50, 0.80, 0.90, 0.8, 0.9])


def _maxima(abs_e: np.ndarray, u: np.ndarray, command: np.ndarray) -> np.ndarray:
    out = np.full(8, np.nan)  # whatever ``out`` held before, every slot is written
    ensure_compiled(maxima_into)(abs_e, u, command, out)
    return out


def _numpy(abs_e: np.ndarray, u: np.ndarray, command: np.ndarray) -> np.ndarray:
    return np.array([*abs_e.max(axis=0), np.abs(u).max(), np.abs(command).max()])


def test_maxima_of_a_hand_worked_run():
    got = _maxima(ABS_E, U, COMMAND)
    np.testing.assert_array_equal(got, HAND)
    np.testing.assert_array_equal(got, _numpy(ABS_E, U, COMMAND))


@pytest.mark.parametrize("rows", [slice(0, 1), slice(4, 5), slice(1, 4), slice(None, None, -1)])
def test_any_rows_give_numpys_maxima(rows):
    # one row (the first and the last, whose |u| and |command| lie in other columns), three rows, reversed rows
    parts = [a[rows] for a in (ABS_E, U, COMMAND)]
    np.testing.assert_array_equal(_maxima(*parts), _numpy(*parts))


def test_seven_rows_give_numpys_maxima():
    # more rows than columns: a loop over the rows that stopped at six would miss the last
    abs_e, u, command = (np.vstack([a, a[::-1][:2] * 0.5]) for a in (ABS_E, U, COMMAND))
    abs_e[6, 2], u[6, 1], command[6, 3] = 0.95, -0.85, 0.99
    np.testing.assert_array_equal(_maxima(abs_e, u, command), _numpy(abs_e, u, command))


@pytest.mark.parametrize("row", [0, 2, 4])
@pytest.mark.parametrize("column", [0, 3, 5])
def test_a_nan_anywhere_is_the_result(row, column):
    for which in range(3):
        parts = [a.copy() for a in (ABS_E, U, COMMAND)]
        parts[which][row, column] = np.nan
        got, want = _maxima(*parts), _numpy(*parts)
        np.testing.assert_array_equal(got, want)  # NaN where numpy has it, the same maxima elsewhere
        assert np.isnan(got).sum() == 1


def test_strided_and_fortran_columns():
    record = np.zeros((5, 20))
    record[:, 1:7], record[:, 8:14], record[:, 14:20] = ABS_E, U, COMMAND
    parts = (record[:, 1:7], np.asfortranarray(U), record[:, 14:20])
    np.testing.assert_array_equal(_maxima(*parts), HAND)


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_one_signature_for_every_layout():
    # three (N, 6) float arrays of any layout (C, Fortran or strided record columns) and a contiguous (8,) output
    assert [str(a) for a in MAXIMA_SIG.args] == ["array(float64, 2d, A)"] * 3 + ["array(float64, 1d, C)"]
    assert str(MAXIMA_SIG.return_type) == "none"
