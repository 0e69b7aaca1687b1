"""Kernels of the built-in triggers (signature ``etzd._core.jit.TRIGGER_SIG``).

Every kernel returns ``J``; the loop fires when ``J > 0`` (and at ``k = 0``).  Norms are
infinity norms throughout: ``|e|`` is the largest of the six error components (m and rad
mixed, as in MAPE / MAOE) and ``|u|`` the fastest leg, m/s.
"""

from __future__ import annotations

import math

from . import layout as L
from .jit import TRIGGER_SIG, njit


@njit(inline=True)
def _error_inf(sig):
    """``|e|_inf``: the largest error component at this sample (m or rad)."""
    worst = 0.0
    for i in range(6):
        worst = max(worst, abs(sig[L.SIG_E + i]))
    return worst


@njit(inline=True)
def _command_gap(sig):
    """``(|u_held - u_new|_inf, |u_new|_inf)``, m/s."""
    gap = 0.0
    size = 0.0
    for i in range(6):
        new = sig[L.SIG_U_NEW + i]
        gap = max(gap, abs(sig[L.SIG_U_HELD + i] - new))
        size = max(size, abs(new))
    return gap, size


@njit(inline=True)
def _lyapunov(gamma, sig):
    v = 0.0
    v_dot = 0.0
    for i in range(6):
        e = sig[L.SIG_E + i]
        v += e * e
        v_dot += e * sig[L.SIG_E_DOT + i]
    return v_dot + gamma * 0.5 * v


@njit(TRIGGER_SIG, lazy=True, nrt=False)
def always(params, state, k, sig):
    """``J = 1``: every sample is an event (ZD)."""
    return 1.0


@njit(TRIGGER_SIG, lazy=True, nrt=False)
def lyapunov(params, state, k, sig):
    """``J = V_dot + gamma V``, ``V = e.e / 2``, ``V_dot = e.e_dot`` (eq. 4); ``params = [gamma]``."""
    return _lyapunov(params[0], sig)


@njit(TRIGGER_SIG, lazy=True, nrt=False)
def lyapunov_floor(params, state, k, sig):
    """``J = min(V_dot + gamma V, |e|_inf - epsilon)``; ``params = [gamma, epsilon]``.

    Eq. (4) with an absolute floor: no event while ``|e|_inf <= epsilon``; above it, eq. (4)'s sign.
    """
    return min(_lyapunov(params[0], sig), _error_inf(sig) - params[1])


@njit(TRIGGER_SIG, lazy=True, nrt=False)
def threshold(params, state, k, sig):
    """Send-on-delta: ``J = |e|_inf - epsilon``; ``params = [epsilon]``."""
    return _error_inf(sig) - params[0]


@njit(TRIGGER_SIG, lazy=True, nrt=False)
def mixed(params, state, k, sig):
    """``J = |u_held - u_new|_inf - sigma |u_new|_inf - delta``; ``params = [sigma, delta]``.

    ``delta = 0`` is the relative rule.  Reads ``SIG_U_NEW`` (the trigger ``needs_command``).
    """
    gap, size = _command_gap(sig)
    return gap - params[0] * size - params[1]


@njit(TRIGGER_SIG, lazy=True, nrt=False)
def dynamic(params, state, k, sig):
    """Dynamic (Girard 2015) mixed rule with the filter state ``eta = state[0]``.

    ``params = [sigma, delta, beta, theta, eta0]``; ``state = [eta, m_(k-1), gap_(k-1)]``.  The
    static margin ``g = sigma |u_new|_inf + delta - |u_held - u_new|_inf``; over one period,
    with ``g`` held at its value after sample ``k - 1``'s decision (its gap is 0 when that
    sample updated, ``SIG_SINCE == 1``), ``eta`` is integrated exactly:
    ``eta_k = a eta_(k-1) + b g_(k-1)``, ``a = exp(-beta tau)``, ``b = (1 - a) / beta``
    (``tau`` when ``beta = 0``); ``eta_0 = eta0``.  ``J = -(eta_k + theta g_k)``: an event
    when ``eta_k + theta g_k < 0``.
    """
    sigma, delta, beta, theta = params[0], params[1], params[2], params[3]
    gap, size = _command_gap(sig)
    if k == 0:
        state[0] = params[4]
    else:
        tau = sig[L.SIG_TAU]
        a = math.exp(-beta * tau)
        b = (1.0 - a) / beta if beta > 0.0 else tau
        held_gap = 0.0 if sig[L.SIG_SINCE] == 1.0 else state[2]
        state[0] = a * state[0] + b * (state[1] - held_gap)
    margin = sigma * size + delta
    state[1] = margin
    state[2] = gap
    return -(state[0] + theta * (margin - gap))
