"""The adaptive plant "pose-rk45": ``r_dot = A^-1(r) u`` by Dormand-Prince 5(4) over each period.

The held input ``u`` is integrated over ``[t_k, t_k + tau]`` from ``r_k`` exactly as
``scipy.integrate.solve_ivp(fun, (t_k, t_k + tau), r_k, method="RK45", rtol=rtol, atol=atol)``
does: the same tableau (Dormand & Prince 1980, local extrapolation), the error norm
``rms(err / (atol + rtol max(|y|, |y_new|)))``, safety factor 0.9, step factors within
[0.2, 10] (at most 1 right after a rejection), the minimum step ``10 ulp(t)`` and scipy's
initial step (``select_initial_step``).  The integrator is restarted at every sample, as a MATLAB
``for k`` loop calling ``ode45`` once per control period would be: each period costs the initial
step's two evaluations and at least one step of six.

Params ``[model..., kind, rtol, atol]`` (``layout.IVP_*``); state ``layout.PST_*`` then the
stages, two work vectors and counters (``layout.IVP_*``).  The output twist is ``A^-1(r_(k+1)) u``,
the last stage of the last step (as the "pose" plant's).
"""

from __future__ import annotations

import math

import numpy as np

from . import kinematics as K
from . import layout as L
from .jit import CT_ROWS_SIG, CT_TRIGGER_SIG, PLANT_SIG, njit
from .loop import law_into
from .plants import _lengths_at, _twist, _write_out

# scipy.integrate.RK45's tableau: nodes C, stage coefficients A (row s uses A[s, :s]),
# weights B of the fifth-order solution and E = B - B_hat of the error estimate (7 stages, FSAL).
RK45_C = np.array([0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1])
RK45_A = np.array(
    [
        [0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
RK45_B = np.array([35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
RK45_E = np.array([-71 / 57600, 0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERROR_ORDER = 4  # the error estimator's order: step factors go as error_norm ** (-1 / (ERROR_ORDER + 1))
MAX_STEPS = 1_000_000  # accepted and rejected steps in one period before the plant gives up

_RMS = 6.0**0.5  # scipy's norm(x) = |x|_2 / sqrt(x.size)


@njit(inline=True)
def _initial_step(model, u, work, kind, y0, f0, interval, rtol, atol, y1, f1):
    """scipy's ``select_initial_step`` (Hairer, Norsett & Wanner, II.4) with no maximum step.

    Returns ``(h, status)``; costs one evaluation of the right-hand side.
    """
    d0 = 0.0
    d1 = 0.0
    for i in range(6):
        scale = atol + abs(y0[i]) * rtol
        d0 += (y0[i] / scale) ** 2
        d1 += (f0[i] / scale) ** 2
    d0 = math.sqrt(d0) / _RMS
    d1 = math.sqrt(d1) / _RMS
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    for i in range(6):
        y1[i] = y0[i] + h0 * f0[i]
    status = _twist(model, y1, u, f1, work, kind)
    if status != L.STATUS_OK:
        return 0.0, status
    d2 = 0.0
    for i in range(6):
        d2 += ((f1[i] - f0[i]) / (atol + abs(y0[i]) * rtol)) ** 2
    d2 = math.sqrt(d2) / _RMS / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (ERROR_ORDER + 1))
    return min(100 * h0, h1, interval), L.STATUS_OK


@njit(inline=True)
def _rk_step(model, u, work, kind, rtol, atol, y, h, stages, y_new, y_stage):
    """One Dormand-Prince step of size ``h`` from ``y`` (``stages[0]`` = f(y)); fills the stages.

    Returns ``(error_norm, status)``: scipy's rms norm of the embedded error estimate, scaled by
    ``atol + rtol max(|y|, |y_new|)``.
    """
    for s in range(1, 6):
        for i in range(6):
            dy = 0.0
            for j in range(s):
                dy += stages[j, i] * RK45_A[s, j]
            y_stage[i] = y[i] + dy * h
        status = _twist(model, y_stage, u, stages[s], work, kind)
        if status != L.STATUS_OK:
            return 0.0, status
    for i in range(6):
        dy = 0.0
        for j in range(6):
            dy += stages[j, i] * RK45_B[j]
        y_new[i] = y[i] + h * dy
    status = _twist(model, y_new, u, stages[6], work, kind)
    if status != L.STATUS_OK:
        return 0.0, status
    total = 0.0
    for i in range(6):
        err = 0.0
        for j in range(7):
            err += stages[j, i] * RK45_E[j]
        scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        total += (err * h / scale) ** 2
    return math.sqrt(total) / _RMS, L.STATUS_OK


@njit(inline=True)
def _step_factor(error_norm):
    """scipy's step-size factor ``SAFETY error_norm^(-1/5)`` (``MAX_FACTOR`` for a zero error)."""
    if error_norm == 0.0:
        return MAX_FACTOR
    return SAFETY * error_norm ** (-1.0 / (ERROR_ORDER + 1))


@njit(inline=True)
def integrate_period(model, u, work, kind, rtol, atol, t0, t_bound, y, stages, y_new, y_stage, counts):
    """Integrate ``y_dot = A^-1(y) u`` from ``t0`` to ``t_bound`` in place, as scipy's RK45 does.

    ``stages[0]`` must hold ``f(y)`` on entry; on exit ``stages[6]`` holds ``f`` at the end.
    ``counts`` (3,) accumulates accepted steps, rejected steps and right-hand-side evaluations.
    Returns a status (``STATUS_PLANT`` when the step size falls below scipy's minimum).
    """
    h_abs, status = _initial_step(model, u, work, kind, y, stages[0], t_bound - t0, rtol, atol, y_stage, y_new)
    counts[2] += 1.0
    if status != L.STATUS_OK:
        return status
    t = t0
    for _ in range(MAX_STEPS):
        if t == t_bound:
            return L.STATUS_OK
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return L.STATUS_PLANT
            t_new = t + h_abs
            if t_new > t_bound:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            error_norm, status = _rk_step(model, u, work, kind, rtol, atol, y, h, stages, y_new, y_stage)
            counts[2] += 6.0
            if status != L.STATUS_OK:
                return status
            if error_norm < 1.0:
                factor = min(MAX_FACTOR, _step_factor(error_norm))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(MIN_FACTOR, _step_factor(error_norm))
            rejected = True
            counts[1] += 1.0
        counts[0] += 1.0
        t = t_new
        for i in range(6):
            y[i] = y_new[i]
            stages[0, i] = stages[6, i]
            if not abs(y[i]) < 1e3:
                return L.STATUS_NONFINITE
    return L.STATUS_PLANT


@njit(PLANT_SIG, lazy=True, nrt=False)
def rk45_plant(params, state, k, u, tau, out):
    """``r_dot = A^-1(r) u`` over ``[t_k, t_k + tau]`` by scipy's RK45, restarted every period."""
    model = params[: L.MODEL_SIZE]
    kind = int(params[L.PLANT_KIND])
    rtol = params[L.IVP_RTOL]
    atol = params[L.IVP_ATOL]
    pose = state[L.PST_POSE : L.PST_POSE + 6]
    lengths = state[L.PST_LENGTHS : L.PST_LENGTHS + 6]
    work = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    stages = state[L.IVP_K : L.IVP_K + 42].reshape((7, 6))
    y_new = state[L.IVP_Y_NEW : L.IVP_Y_NEW + 6]
    y_stage = state[L.IVP_Y_STAGE : L.IVP_Y_STAGE + 6]
    counts = state[L.IVP_STEPS : L.IVP_STEPS + 3]
    status = _twist(model, pose, u, stages[0], work, kind)  # the factors at r_k, kept from the last period
    counts[2] += 1.0
    if status != L.STATUS_OK:
        return status
    t0 = k * tau
    status = integrate_period(model, u, work, kind, rtol, atol, t0, t0 + tau, pose, stages, y_new, y_stage, counts)
    if status != L.STATUS_OK:
        return status
    status = _lengths_at(model, pose, lengths, work, kind)  # factors cached: the last stage was at r_(k+1)
    if status != L.STATUS_OK:
        return status
    _write_out(pose, lengths, stages[6], out)
    return L.STATUS_OK


# --------------------------------------------------------------------------- continuous time
# Kernels of etzd.continuous, called from Python by scipy's solve_ivp (right-hand side, event
# function) with ``ctx`` (layout.CT_*), the desired path's grid (layout.GRID_*) and scratch
# ``work`` (6, 6, 6) as the plants use it.  They report failures in ``ctx[CT_STATUS]``.


@njit(inline=True)
def desired_into(grid, t, pose_d, twist_d):
    """``r_d(t)``, ``r_d_dot(t)`` by the cubic Hermite interpolant of the grid's poses and twists.

    Exact at the grid's times; between them the error is ``h^4 max|r_d''''| / 384`` in the pose
    (``h`` the grid's spacing).  ``twist_d`` is the interpolant's derivative.
    """
    m = grid.shape[0]
    if m == 1:
        for i in range(6):
            pose_d[i] = grid[0, L.GRID_POSE + i]
            twist_d[i] = grid[0, L.GRID_TWIST + i]
        return
    h = grid[1, L.GRID_T] - grid[0, L.GRID_T]
    j = min(max(int((t - grid[0, L.GRID_T]) / h), 0), m - 2)
    while j > 0 and t < grid[j, L.GRID_T]:
        j -= 1
    while j < m - 2 and t >= grid[j + 1, L.GRID_T]:
        j += 1
    dt = grid[j + 1, L.GRID_T] - grid[j, L.GRID_T]
    s = (t - grid[j, L.GRID_T]) / dt
    h00 = (1.0 + 2.0 * s) * (1.0 - s) ** 2
    h10 = s * (1.0 - s) ** 2
    h01 = s * s * (3.0 - 2.0 * s)
    h11 = s * s * (s - 1.0)
    d00 = 6.0 * s * (s - 1.0)
    d10 = (3.0 * s - 1.0) * (s - 1.0)
    d11 = s * (3.0 * s - 2.0)
    for i in range(6):
        p0 = grid[j, L.GRID_POSE + i]
        p1 = grid[j + 1, L.GRID_POSE + i]
        m0 = grid[j, L.GRID_TWIST + i]
        m1 = grid[j + 1, L.GRID_TWIST + i]
        pose_d[i] = h00 * p0 + h10 * dt * m0 + h01 * p1 + h11 * dt * m1
        twist_d[i] = d00 * (p0 - p1) / dt + d10 * m0 + d11 * m1


@njit(inline=True)
def _pose_of(ctx, y, work, pose):
    """The pose of state ``y``: ``y`` itself (plant "pose"), or the forward kinematics of the leg
    lengths ``y`` warm-started at (and updating) ``ctx[CT_GUESS]`` (plant "legs"); a status."""
    if int(ctx[L.CT_PLANT]) == L.CT_PLANT_POSE:
        for i in range(6):
            pose[i] = y[i]
        return L.STATUS_OK
    guess = ctx[L.CT_GUESS : L.CT_GUESS + 6]
    for i in range(6):
        pose[i] = guess[i]
    v = work[4]
    work[5, 0, 0] = 0.0  # Newton overwrites the cached Jacobian
    it = K.fk_into(ctx[: L.MODEL_SIZE], y, pose, work[0], work[1], v[0], work[2], work[3], v[4], v[1], v[2])
    if it < 0:
        return L.STATUS_FK
    for i in range(6):
        guess[i] = pose[i]
    return L.STATUS_OK


@njit(inline=True)
def _law(ctx, t, pose, grid, work, u):
    """``u = A(pose) (r_d_dot(t) + lambda (r_d(t) - pose))`` with the law's kind (eq. 2); a status."""
    pose_d = work[5, 2]
    twist_d = work[5, 3]
    e = work[5, 4]
    desired_into(grid, t, pose_d, twist_d)
    for i in range(6):
        e[i] = pose_d[i] - pose[i]
    K.legs_into(ctx[: L.MODEL_SIZE], pose, work[0], work[1], work[4, 0], work[2], int(ctx[L.CT_KIND]))
    work[5, 0, 0] = 0.0  # the Jacobian slot no longer holds the cached factors' matrix
    law_into(work[2], twist_d, e, ctx[L.CT_LAMBDA], u)
    for i in range(6):
        if not math.isfinite(u[i]):
            return L.STATUS_NONFINITE
    return L.STATUS_OK


@njit()
def rhs(t, y, ctx, grid, work):
    """The state's rate at ``t`` (:func:`rate_into`), a new array."""
    f = np.zeros(6)
    rate_into(t, y, ctx, grid, work, f)
    return f


@njit()
def rate_into(t, y, ctx, grid, work, f):
    """The state's rate at ``t`` into ``f`` (6): ``A^-1(y) u`` (plant "pose") or ``u`` (plant "legs",
    ``y`` the leg lengths), ``u`` the held input, or with ``ctx[CT_LAW]`` the law's at ``t``
    (continuous ZD).  The status goes to ``ctx[CT_STATUS]``."""
    u = ctx[L.CT_U : L.CT_U + 6]
    pose = work[5, 5]
    status = L.STATUS_OK
    if ctx[L.CT_LAW] != 0.0:
        status = _pose_of(ctx, y, work, pose)
        if status == L.STATUS_OK:
            status = _law(ctx, t, pose, grid, work, u)
    if status == L.STATUS_OK:
        if int(ctx[L.CT_PLANT]) == L.CT_PLANT_POSE:
            status = _twist(ctx[: L.MODEL_SIZE], y, u, f, work, int(ctx[L.CT_KIND]))
        else:
            for i in range(6):
                f[i] = u[i]
    ctx[L.CT_STATUS] = status


@njit(inline=True)
def _measure(ctx, t, y, u, grid, work, pose, lengths, kernel, rule):
    """Pose and leg lengths of ``y``, and the trigger's ``J`` with the twist ``A^-1 u`` (the held input).

    ``kernel`` is the run's trigger, ``rule = (params, state, sig)`` its memory and a ``sig`` vector
    that receives the signals at ``(t, y)`` -- ``e``, ``e_dot`` (ideal twist), the pose and twist, the held input, the
    leg lengths, the desired pose and twist, ``t`` and ``tau`` -- what the sampled loop's measurement
    writes; ``J = kernel(params, state, k, sig)`` with ``k = floor(t / tau)``.
    """
    status = _pose_of(ctx, y, work, pose)
    if status != L.STATUS_OK:
        return math.nan, status
    twist = work[5, 1]
    status = _twist(ctx[: L.MODEL_SIZE], pose, u, twist, work, int(ctx[L.CT_TWIST_KIND]))
    if status != L.STATUS_OK:
        return math.nan, status
    legs = int(ctx[L.CT_PLANT]) == L.CT_PLANT_LEGS
    for i in range(6):  # the legs plant's state is its leg lengths
        lengths[i] = y[i] if legs else work[4, 0, i]
    pose_d = work[5, 2]
    twist_d = work[5, 3]
    desired_into(grid, t, pose_d, twist_d)
    params, state, sig = rule
    for i in range(6):
        sig[L.SIG_E + i] = pose_d[i] - pose[i]
        sig[L.SIG_E_DOT + i] = twist_d[i] - twist[i]
        sig[L.SIG_POSE + i] = pose[i]
        sig[L.SIG_TWIST + i] = twist[i]
        sig[L.SIG_U_HELD + i] = u[i]
        sig[L.SIG_LENGTHS + i] = lengths[i]
        sig[L.SIG_POSE_D + i] = pose_d[i]
        sig[L.SIG_TWIST_D + i] = twist_d[i]
    tau = ctx[L.CT_TAU]
    sig[L.SIG_T] = t
    sig[L.SIG_TAU] = tau
    return kernel(params, state, int(t / tau), sig), L.STATUS_OK


@njit()
def trigger_at(t, y, ctx, grid, work, kernel, rule):
    """The trigger's ``J(t)`` (eq. 4 for ETZD) at state ``y`` with the held input (the event function)."""
    J, status = _measure(ctx, t, y, ctx[L.CT_U : L.CT_U + 6], grid, work, work[5, 5], work[4, 1], kernel, rule)
    ctx[L.CT_STATUS] = status
    return J


@njit(CT_TRIGGER_SIG, lazy=True)
def trigger_value(t, y, ctx, grid, work, kernel, rule):
    """:func:`trigger_at`, typed for a call from Python (the trigger as a first-class function)."""
    return trigger_at(t, y, ctx, grid, work, kernel, rule)


@njit()
def command_into(t, y, ctx, grid, work):
    """Recompute the held input ``ctx[CT_U]`` by the law at ``(t, y)``; a status."""
    pose = work[5, 5]
    status = _pose_of(ctx, y, work, pose)
    if status == L.STATUS_OK:
        status = _law(ctx, t, pose, grid, work, ctx[L.CT_U : L.CT_U + 6])
    ctx[L.CT_STATUS] = status
    return status


@njit(CT_ROWS_SIG, lazy=True)
def rows_into(times, states, u_before, ctx, grid, work, poses, lengths, J, kernel, rule):
    """Per recorded sample: the pose and leg lengths of ``states[k]`` and ``J`` with ``u_before[k]``.

    Returns the number of complete rows (fewer on a failure, whose status is in ``ctx[CT_STATUS]``).
    """
    ctx[L.CT_STATUS] = L.STATUS_OK
    for k in range(times.shape[0]):
        J[k], status = _measure(ctx, times[k], states[k], u_before[k], grid, work, poses[k], lengths[k], kernel, rule)
        if status != L.STATUS_OK:
            ctx[L.CT_STATUS] = status
            return k
    return times.shape[0]
