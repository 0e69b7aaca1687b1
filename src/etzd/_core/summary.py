"""Compiled reductions of a run's arrays for :func:`etzd.metrics.compute_metrics`.

A maximum is the same whatever the order it is taken in, so one pass over the rows gives numpy's
maxima bit for bit; the means stay numpy's (their summation order fixes their last bits).
"""

from __future__ import annotations

import math

from .jit import HAVE_NUMBA, njit

if HAVE_NUMBA:
    from numba import types

    _any = types.float64[:, :]
    #: One compiled version for every layout: C, Fortran or strided (N, 6) arrays (a run's record columns).
    MAXIMA_SIG = types.void(_any, _any, _any, types.float64[::1])
else:  # pragma: no cover
    MAXIMA_SIG = None


@njit(inline=True)
def _larger(best, value):
    """``max(best, value)`` as ``numpy.max`` takes it: a NaN, once met, is the result."""
    if best == best and not value <= best:
        return value
    return best


@njit(MAXIMA_SIG, lazy=True, nrt=False)
def maxima_into(abs_e, u, command, out):
    """Maxima of a run, written into ``out`` (8,).

    Parameters
    ----------
    abs_e : ndarray, shape (N, 6)
        ``|e|`` per sample and axis (m, rad), ``N >= 1``.
    u, command : ndarray, shape (N, 6)
        The applied and the transmitted leg velocities, m/s.
    out : ndarray, shape (8,)
        ``out[i]`` the largest ``abs_e[:, i]``; ``out[6]`` the largest ``|u|``, ``out[7]`` the largest
        ``|command|``.
    """
    for i in range(6):
        out[i] = abs_e[0, i]
    out[6] = abs(u[0, 0])
    out[7] = abs(command[0, 0])
    for k in range(abs_e.shape[0]):
        for i in range(6):
            out[i] = _larger(out[i], abs_e[k, i])
            out[6] = _larger(out[6], math.fabs(u[k, i]))
            out[7] = _larger(out[7], math.fabs(command[k, i]))
