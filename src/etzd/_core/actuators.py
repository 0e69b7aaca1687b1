"""Kernels of the built-in actuators (signature :data:`etzd._core.jit.ACTUATOR_SIG`)."""

from __future__ import annotations

from . import layout as L
from .jit import ACTUATOR_SIG, njit

STROKE_MARGIN = 1e-12  # m


@njit(ACTUATOR_SIG, lazy=True)
def hold(params, state, k, sig, command, fresh, applied):
    """Zero-order hold of the transmitted command, within the speed and stroke limits.

    ``params`` (layout.ACT_*): the leg speed limit (m/s) and the stroke ``[lmin, lmax]`` (m) of
    each leg.  A leg speed above the limit is clipped to it (``FLAG_SPEED``); a speed that would
    carry a leg past its stroke within the period is cut so that it stops at the limit (1e-12 m inside it)
    (``FLAG_STROKE``).  Infinite limits give the ideal hold of the paper.
    """
    inv_tau = 1.0 / sig[L.SIG_TAU]
    vmax = params[L.ACT_MAX_SPEED]
    flags = 0
    for i in range(6):
        v = command[i]
        if v > vmax:
            v = vmax
            flags |= L.FLAG_SPEED
        elif v < -vmax:
            v = -vmax
            flags |= L.FLAG_SPEED
        length = sig[L.SIG_LENGTHS + i]
        # 1e-12 m inside the limit, so that rounding of l + tau v never lands past it
        hi = (params[L.ACT_LMAX + i] - STROKE_MARGIN - length) * inv_tau
        lo = (params[L.ACT_LMIN + i] + STROKE_MARGIN - length) * inv_tau
        if v > hi:
            v = hi
            flags |= L.FLAG_STROKE
        elif v < lo:
            v = lo
            flags |= L.FLAG_STROKE
        applied[i] = v
    return flags
