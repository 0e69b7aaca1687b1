"""Kernels of the built-in triggers (signature :data:`etzd._core.jit.TRIGGER_SIG`)."""

from __future__ import annotations

from . import layout as L
from .jit import TRIGGER_SIG, njit


@njit(TRIGGER_SIG, lazy=True)
def always(params, state, k, sig):
    """``J = 1``: every sample is an event (ZD)."""
    return 1.0


@njit(TRIGGER_SIG, lazy=True)
def lyapunov(params, state, k, sig):
    """``J = V_dot + gamma V``, ``V = e.e / 2``, ``V_dot = e.e_dot`` (eq. 4); ``params = [gamma]``."""
    v = 0.0
    v_dot = 0.0
    for i in range(6):
        e = sig[L.SIG_E + i]
        v += e * e
        v_dot += e * sig[L.SIG_E_DOT + i]
    return v_dot + params[0] * 0.5 * v
