"""Compiled continuous time: scipy's ``solve_ivp`` (RK45, events, ``t_eval``) as one compiled run.

:func:`run_events` is :func:`etzd.continuous`'s event-located run of a trigger (the run's own kernel)
and :func:`run_law` its continuous ZD, each one compiled call: the same segments, and in each the
algorithm of ``scipy.integrate.solve_ivp(fun, (t0, t1), y0, method="RK45", t_eval=..., events=...,
rtol=..., atol=..., max_step=...)``:

* the initial step of ``select_initial_step`` (with ``max_step``), then Dormand-Prince steps with
  scipy's error norm and step control (those of the plant ``"pose-rk45"``);
* after each accepted step, the event ``J`` (terminal, direction +1) at the step's end; an upward
  sign change (``g_old <= 0 <= g_new``) is solved for by Brent's method (scipy's ``brentq.c`` with
  ``xtol = rtol = 4 eps``, 100 iterations) on the step's dense output, the quartic interpolant
  ``y_old + h Q [x, x^2, x^3, x^4]`` with ``Q = K^T P`` (scipy's ``RK45.P``);
* the requested sample times inside each step from that dense output.

Every right-hand side, event and law evaluation is the kernel :mod:`etzd._core.ivp` gives scipy,
in scipy's order, so the results equal scipy's to rounding (a dot product's order).  Failures
return a status and the time they happened: a kernel's ``STATUS_*`` code (the time of the failing
call), :data:`STATUS_STEP` (the step size fell below ``10 ulp(t)``: the time of the last sample
the segment reached), :data:`STATUS_ZENO` (too many events per sample) or :data:`STATUS_ROOT`
(the event's bracket lost its sign change to rounding).
"""

from __future__ import annotations

import math

import numpy as np

from . import layout as L
from .ivp import ERROR_ORDER, MAX_FACTOR, MIN_FACTOR, RK45_A, RK45_B, RK45_C, RK45_E, SAFETY, command_into, rate_into
from .ivp import trigger_at as _trigger
from .jit import CT_EVENTS_SIG, CT_LAW_SIG, njit

__all__ = ["RK45_P", "STATUS_STEP", "STATUS_ZENO", "STATUS_ROOT", "run_events", "run_law"]

#: scipy.integrate.RK45.P: the dense output's coefficients (7 stages x powers 1..4 of x).
RK45_P = np.array(
    [
        [1, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0, 0, 0, 0],
        [0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
        [0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
        [0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)
#: Status codes beyond layout's: the step size fell below scipy's minimum, Zeno, the event bracket.
STATUS_STEP = 101
STATUS_ZENO = 102
STATUS_ROOT = 103
_EPS4 = 4.0 * np.finfo(np.float64).eps
_BRENT_ITER = 100
_RMS = 6.0**0.5


@njit(inline=True)
def _rate(t, y, ctx, grid, work, f):
    rate_into(t, y, ctx, grid, work, f)
    return int(ctx[L.CT_STATUS])


@njit(inline=True)
def _norm_sq(v, scale):
    total = 0.0
    for i in range(6):
        total += (v[i] / scale[i]) ** 2
    return math.sqrt(total) / _RMS


@njit()
def _initial_step(t0, y0, f0, t_bound, max_step, rtol, atol, ctx, grid, work, scratch):
    """scipy's ``select_initial_step`` (one evaluation); ``(h, status)``, a failure at ``t0 + h0``."""
    interval = abs(t_bound - t0)
    scale = scratch[0]
    y1 = scratch[1]
    f1 = scratch[2]
    for i in range(6):
        scale[i] = atol + abs(y0[i]) * rtol
    d0 = _norm_sq(y0, scale)
    d1 = _norm_sq(f0, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(6):
        y1[i] = y0[i] + h0 * f0[i]
    status = _rate(t0 + h0, y1, ctx, grid, work, f1)
    if status != L.STATUS_OK:
        return h0, status
    for i in range(6):
        y1[i] = f1[i] - f0[i]
    d2 = _norm_sq(y1, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (ERROR_ORDER + 1))
    return min(100.0 * h0, h1, interval, max_step), L.STATUS_OK


@njit()
def _attempt(t, y, h, K, y_new, y_stage, rtol, atol, ctx, grid, work):
    """One Dormand-Prince step of size ``h`` (``K[0] = f(t, y)``); ``(error_norm, status, t_fail)``."""
    for s in range(1, 6):
        for i in range(6):
            dy = 0.0
            for j in range(s):
                dy += K[j, i] * RK45_A[s, j]
            y_stage[i] = y[i] + dy * h
        status = _rate(t + RK45_C[s] * h, y_stage, ctx, grid, work, K[s])
        if status != L.STATUS_OK:
            return 0.0, status, t + RK45_C[s] * h
    for i in range(6):
        dy = 0.0
        for j in range(6):
            dy += K[j, i] * RK45_B[j]
        y_new[i] = y[i] + h * dy
    status = _rate(t + h, y_new, ctx, grid, work, K[6])
    if status != L.STATUS_OK:
        return 0.0, status, t + h
    total = 0.0
    for i in range(6):
        err = 0.0
        for j in range(7):
            err += K[j, i] * RK45_E[j]
        scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        total += (err * h / scale) ** 2
    return math.sqrt(total) / _RMS, L.STATUS_OK, t


@njit(inline=True)
def _dense(Q, y_old, t_old, h, t, out):
    """The step's dense output at ``t``: ``y_old + h Q [x, x^2, x^3, x^4]``, ``x = (t - t_old) / h``."""
    x = (t - t_old) / h
    p1 = x
    p2 = p1 * x
    p3 = p2 * x
    p4 = p3 * x
    for i in range(6):
        out[i] = h * (Q[i, 0] * p1 + Q[i, 1] * p2 + Q[i, 2] * p3 + Q[i, 3] * p4) + y_old[i]


@njit(inline=True)
def _dense_coefficients(K, Q):
    for i in range(6):
        for j in range(4):
            q = 0.0
            for s in range(7):
                q += K[s, i] * RK45_P[s, j]
            Q[i, j] = q


@njit()
def _event_at(t, Q, y_old, t_old, h, ctx, grid, work, y, kernel, rule):
    _dense(Q, y_old, t_old, h, t, y)
    J = _trigger(t, y, ctx, grid, work, kernel, rule)
    return J, int(ctx[L.CT_STATUS])


@njit()
def _brentq(xa, xb, Q, y_old, t_old, h, ctx, grid, work, y, kernel, rule):
    """scipy's ``brentq`` (brentq.c) on ``J(t, dense(t))`` over ``[xa, xb]``: ``(root, status, t_fail)``."""
    xpre, xcur = xa, xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre, status = _event_at(xpre, Q, y_old, t_old, h, ctx, grid, work, y, kernel, rule)
    if status != L.STATUS_OK:
        return xpre, status
    fcur, status = _event_at(xcur, Q, y_old, t_old, h, ctx, grid, work, y, kernel, rule)
    if status != L.STATUS_OK:
        return xcur, status
    if fpre == 0.0:
        return xpre, L.STATUS_OK
    if fcur == 0.0:
        return xcur, L.STATUS_OK
    if np.signbit(fpre) == np.signbit(fcur):
        return xcur, STATUS_ROOT
    for _ in range(_BRENT_ITER):
        if fpre != 0.0 and fcur != 0.0 and np.signbit(fpre) != np.signbit(fcur):
            xblk = xpre
            fblk = fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre = xcur
            xcur = xblk
            xblk = xpre
            fpre = fcur
            fcur = fblk
            fblk = fpre
        delta = (_EPS4 + _EPS4 * abs(xcur)) / 2.0
        sbis = (xblk - xcur) / 2.0
        if fcur == 0.0 or abs(sbis) < delta:
            return xcur, L.STATUS_OK
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
                spre = scur
                scur = stry
            else:
                spre = sbis
                scur = sbis
        else:
            spre = sbis
            scur = sbis
        xpre = xcur
        fpre = fcur
        if abs(scur) > delta:
            xcur += scur
        else:
            xcur += delta if sbis > 0 else -delta
        fcur, status = _event_at(xcur, Q, y_old, t_old, h, ctx, grid, work, y, kernel, rule)
        if status != L.STATUS_OK:
            return xcur, status
    return xcur, STATUS_ROOT  # no convergence in 100 iterations (scipy raises)


@njit()
def _segment(t0, t1, y0, times, k0, kend, armed, tol, ctx, grid, work, K, Q, vec, states, y_end, nfev, kernel, rule):
    """``solve_ivp`` from ``(t0, y0)`` to ``t1`` with ``t_eval = times[k0:kend]`` (and ``t1``), the
    event ``J`` (terminal, upward) when ``armed``.

    Writes ``states[k]`` for the sample times reached, ``y_end`` at the end (``t1``, or the event);
    ``nfev[0]`` counts right-hand-side evaluations.  ``tol = (rtol, atol, max_step)``.
    Returns ``(status, t, fired)``: ``t`` the end (or the time of a failure).
    """
    rtol, atol, max_step = tol[0], tol[1], tol[2]
    y, y_new, y_stage, y_dense = vec[0], vec[1], vec[2], vec[3]
    for i in range(6):
        y[i] = y0[i]
    status = _rate(t0, y, ctx, grid, work, K[0])
    nfev[0] += 1
    if status != L.STATUS_OK:
        return status, t0, False
    h_abs, status = _initial_step(t0, y, K[0], t1, max_step, rtol, atol, ctx, grid, work, vec[4:7])
    nfev[0] += 1
    if status != L.STATUS_OK:
        return status, t0 + h_abs, False
    g = 0.0
    if armed:
        g = _trigger(t0, y, ctx, grid, work, kernel, rule)
        if ctx[L.CT_STATUS] != 0.0:
            return int(ctx[L.CT_STATUS]), t0, False
    t, kk, reached = t0, k0, t0
    while True:
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs > max_step:
            h_abs = max_step
        elif h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return STATUS_STEP, reached, False
            t_new = min(t + h_abs, t1)
            h = t_new - t
            h_abs = abs(h)
            error_norm, status, t_fail = _attempt(t, y, h, K, y_new, y_stage, rtol, atol, ctx, grid, work)
            nfev[0] += 6
            if status != L.STATUS_OK:
                return status, t_fail, False
            if error_norm < 1.0:
                factor = MAX_FACTOR if error_norm == 0.0 else min(MAX_FACTOR, SAFETY * error_norm**-0.2)
                h_abs *= min(1.0, factor) if rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * error_norm**-0.2)
            rejected = True
        _dense_coefficients(K, Q)
        end, fired = t_new, False
        if armed:
            g_new = _trigger(t_new, y_new, ctx, grid, work, kernel, rule)
            if ctx[L.CT_STATUS] != 0.0:
                return int(ctx[L.CT_STATUS]), t_new, False
            if g <= 0.0 and g_new >= 0.0:
                end, status = _brentq(t, t_new, Q, y, t, h, ctx, grid, work, y_dense, kernel, rule)
                if status != L.STATUS_OK:
                    return status, end, False
                fired = True
            g = g_new
        while kk < kend and times[kk] <= end:
            _dense(Q, y, t, h, times[kk], states[kk])
            reached = times[kk]
            kk += 1
        if fired or t_new >= t1:
            if not fired and kk > k0 and times[kk - 1] == t1:
                for i in range(6):
                    y_end[i] = states[kk - 1, i]
            else:
                _dense(Q, y, t, h, end, y_end)
            return L.STATUS_OK, end, fired
        for i in range(6):
            y[i] = y_new[i]
            K[0, i] = K[6, i]
        t = t_new


@njit()
def _buffers():
    return np.zeros((7, 6)), np.zeros((6, 4)), np.zeros((9, 6)), np.zeros(6), np.zeros(1, dtype=np.int64)


@njit(CT_EVENTS_SIG, lazy=True)
def run_events(
    ctx, grid, work, y0, times, tol, min_dwell, max_per_sample, states, u_before, u_after, event_times, kernel, rule
):
    """A trigger (``kernel``, ``rule``: ``ivp.trigger_at``) as an event of continuous time.

    Each segment starts at an update or a sample: armed when ``J < 0`` there and no dwell is pending,
    else disarmed up to the dwell's end (no dwell: the next sample), where ``J > 0`` is an update.
    Fills ``states``, ``u_before``, ``u_after`` (rows ``0..rows-1``) and ``event_times``.
    Returns ``(rows, events, status, t)``: ``t`` the time of a failure.
    """
    n = times.shape[0]
    t_last = times[n - 1]
    u = ctx[L.CT_U : L.CT_U + 6]
    K, Q, vec, y_end, nfev = _buffers()
    y = vec[7]  # apart from the segment's own vectors (0-6)
    before = vec[8]
    for i in range(6):
        y[i] = y0[i]
    t, k, events, update = 0.0, 0, 0, True
    while True:
        for i in range(6):
            before[i] = u[i]
        if update:
            status = command_into(t, y, ctx, grid, work)
            if status != L.STATUS_OK:
                return k, events, status, t
            event_times[events] = t
            events += 1
            if events > max_per_sample * (k + 1):
                return k, events, STATUS_ZENO, t
        if k < n and times[k] == t:  # a sample at the segment's start: its state is exact
            for i in range(6):
                states[k, i] = y[i]
                u_before[k, i] = before[i]
                u_after[k, i] = u[i]
            k += 1
        if t >= t_last:
            return k, events, L.STATUS_OK, t
        until = t + min_dwell if update else t
        armed = False
        if until <= t:
            J = _trigger(t, y, ctx, grid, work, kernel, rule)
            if ctx[L.CT_STATUS] != 0.0:
                return k, events, int(ctx[L.CT_STATUS]), t
            armed = J < 0.0
        stop = t_last if armed else min(until if until > t else times[k], t_last)
        kend = np.searchsorted(times, stop, side="right")
        status, end, fired = _segment(t, stop, y, times, k, kend, armed, tol, ctx, grid, work, K, Q, vec,
                                      states, y_end, nfev, kernel, rule)  # fmt: skip
        if status != L.STATUS_OK:
            return k, events, status, end
        while k < kend and times[k] < end:
            for i in range(6):
                u_before[k, i] = u[i]
                u_after[k, i] = u[i]
            k += 1
        for i in range(6):
            y[i] = y_end[i]
        update = fired
        if not fired and not armed:
            J = _trigger(end, y, ctx, grid, work, kernel, rule)
            if ctx[L.CT_STATUS] != 0.0:
                return k, events, int(ctx[L.CT_STATUS]), end
            update = J > 0.0
        t = end


@njit(CT_LAW_SIG, lazy=True)
def run_law(ctx, grid, work, y0, times, tol, states, u_before, u_after, kernel, rule):
    """Continuous ZD: the law inside the right-hand side, then its input at each sample (``kernel``, ZD's
    trigger, never evaluated; ``_segment`` typed as run_events calls it). Returns ``(rows, evaluations, status, t)``."""
    n = times.shape[0]
    u = ctx[L.CT_U : L.CT_U + 6]
    K, Q, vec, y_end, nfev = _buffers()
    if n > 1:
        ctx[L.CT_LAW] = 1.0
        status, end, _ = _segment(0.0, times[n - 1], y0, times, np.int64(0), n, np.bool_(False), tol, ctx, grid,
                                  work, K, Q, vec, states, y_end, nfev, kernel, rule)  # fmt: skip
        ctx[L.CT_LAW] = 0.0
        if status != L.STATUS_OK:
            return 0, nfev[0], status, end
    else:
        for i in range(6):
            states[0, i] = y0[i]
        nfev[0] = 1
    for k in range(n):
        status = command_into(times[k], states[k], ctx, grid, work)
        if status != L.STATUS_OK:
            return k, nfev[0], status, times[k]
        for i in range(6):
            u_before[k, i] = u[i]
            u_after[k, i] = u[i]
    return n, nfev[0], L.STATUS_OK, times[n - 1]
