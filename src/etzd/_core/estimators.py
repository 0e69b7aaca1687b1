"""Kernels of the built-in estimators (signature :data:`etzd._core.jit.ESTIMATOR_SIG`).

The estimator stage sits between the sensor and the law/trigger (docs/design.md, "The sampled-data
loop"): it gets the measured pose in ``sig[SIG_POSE]`` and writes its estimate there, with
``e = r_d - r_hat``; the record keeps the true and the measured pose.

``kalman`` is a steady-state Kalman filter per pose coordinate, on the state ``[r, d]`` (pose and a
constant bias rate, the sag or the servo's lag as the controller's model sees it)::

    predict:  r- = r_hat + tau (A^-1(r_hat) v + d_hat)
    correct:  r_hat = r- + g (y - r-),   d_hat = d_hat + (g_d / tau) (y - r-)

``v`` is the leg velocity the controller believes the hold applied over the last period, from what
it sent: the held command ``u``, plus for the feed-forward hold ``l_dot_d(t_(k-1)) - l_dot_d(t_j)``
(``j`` the last update), clipped at the leg speed limit; a hold that reports the sender's belief of
what it applies (``sig[SIG_BELIEVED]``: the period-mean feed-forward holds of :mod:`etzd.feedforward`)
gives ``v`` itself.  The controller does not see the channel: a delayed or lost update is predicted
as if it had arrived, and the bias state absorbs what persists.

``A^-1(r_hat) v`` is computed exactly at every sample when ``refresh = 0``.  With ``refresh > 0``
it is linearised about the path, ``r_d_dot(t_(k-1)) + A^-1(r_f) (v - l_dot_d(t_(k-1)))`` with
``l_dot_d = A(r_d) r_d_dot`` the path's leg rates and ``r_f`` the last pose ``A`` was factored at,
refactored when ``r_hat`` moved more than ``refresh`` (m / rad) from it: the large part of ``v``
(the path's own rate) is then exact and the stale factors touch only the small correction.  The
linearisation misses ``(A^-1(r_hat) - A^-1(r_d)) l_dot_d``, of the order of ``|e| / |l| |l_dot_d|``.
"""

from __future__ import annotations

from . import kinematics as K
from . import layout as L
from .jit import ESTIMATOR_SIG, njit


@njit(ESTIMATOR_SIG, lazy=True, nrt=False)
def no_estimator(params, state, k, model, sig):
    """The measurement is the estimate (the loop does not call it; the stage of estimator ``none``)."""
    return L.STATUS_OK


@njit(nrt=False)
def _believed_rate(params, state, k, model, sig, work):
    """``A^-1(r_hat) v`` into ``work[4, 3]``: ``v`` the leg velocities the sender believes applied."""
    v = work[4, 1]
    vmax = params[L.EST_MAX_SPEED]
    source = int(params[L.EST_HAS_FF])
    last = k - int(sig[L.SIG_SINCE])  # the sample of the last update
    for i in range(6):
        if source == L.EST_FF_REPORTED:
            rate = sig[L.SIG_BELIEVED + i]
        else:
            rate = sig[L.SIG_U_HELD + i]
            if source == L.EST_FF_PATH:
                rate += params[L.EST_FF + 6 * (k - 1) + i] - params[L.EST_FF + 6 * last + i]
        v[i] = min(vmax, max(-vmax, rate))
    pose = state[L.ESS_POSE : L.ESS_POSE + 6]
    factored = state[L.ESS_FACTORED : L.ESS_FACTORED + 6]
    refresh = params[L.EST_REFRESH]
    stale = k == 1 or refresh == 0.0
    for i in range(6):
        if not abs(pose[i] - factored[i]) <= refresh:
            stale = True
    if stale:
        K.legs_into(model, pose, work[0], work[1], work[4, 0], work[2], int(params[L.EST_KIND]))
        if K.lu6_into(work[2], work[3], work[4, 4]) != 0:
            return L.STATUS_SINGULAR
        for i in range(6):
            factored[i] = pose[i]
    rate = work[4, 3]
    if refresh == 0.0:
        K.lu6_solve(work[3], work[4, 4], v, rate)
        return L.STATUS_OK
    path = L.EST_FF + 6 * (k - 1)
    for i in range(6):
        v[i] -= params[path + i]
    K.lu6_solve(work[3], work[4, 4], v, rate)
    for i in range(6):
        rate[i] += state[L.ESS_TWIST_D + i]
    return L.STATUS_OK


@njit(ESTIMATOR_SIG, lazy=True, nrt=False)
def kalman(params, state, k, model, sig):
    """Predict with the believed input, correct with the measurement; the estimate into ``sig``.

    ``params``: ``layout.EST_*``; ``state``: ``layout.ESS_*`` (zeroed before the run).  At ``k = 0``
    the estimate is the measurement and the bias zero.  A measured twist (``difference`` or
    ``filtered``) is replaced by the estimator's rate ``A^-1(r_hat) v + d_hat``; the ideal twist
    is kept (``params[EST_TWIST] = 0``).  Returns a status.
    """
    if k == 0:
        return kalman_first(state, sig)
    return kalman_step(params, state, k, model, sig, params[L.EST_GAIN], params[L.EST_BIAS_GAIN] / params[L.EST_TAU])


@njit(inline=True)
def kalman_first(state, sig):
    """``k = 0``: the estimate is the measurement, the bias zero.  Returns ``STATUS_OK``."""
    for i in range(6):
        state[L.ESS_POSE + i] = sig[L.SIG_POSE + i]
        state[L.ESS_BIAS + i] = 0.0
    _keep_twist_d(state, sig)
    return L.STATUS_OK


@njit(nrt=False)
def kalman_step(params, state, k, model, sig, gain, bias_gain):
    """One predict-correct step at ``k > 0`` with the gains ``gain`` (on the pose, per sample) and
    ``bias_gain`` (on ``d_hat``, 1/s: ``g_d / tau``); the estimate into ``sig``.  Returns a status."""
    pose = state[L.ESS_POSE : L.ESS_POSE + 6]
    bias = state[L.ESS_BIAS : L.ESS_BIAS + 6]
    work = state[L.ESS_WORK : L.ESS_WORK + 216].reshape((6, 6, 6))
    status = _believed_rate(params, state, k, model, sig, work)
    if status != L.STATUS_OK:
        return status
    rate = work[4, 3]
    tau = params[L.EST_TAU]
    twist = params[L.EST_TWIST] != 0.0
    for i in range(6):
        predicted = pose[i] + tau * (rate[i] + bias[i])
        if twist:
            sig[L.SIG_TWIST + i] = rate[i] + bias[i]
            sig[L.SIG_E_DOT + i] = sig[L.SIG_TWIST_D + i] - sig[L.SIG_TWIST + i]
        innovation = sig[L.SIG_POSE + i] - predicted
        pose[i] = predicted + gain * innovation
        bias[i] += bias_gain * innovation
        sig[L.SIG_POSE + i] = pose[i]
        sig[L.SIG_E + i] = sig[L.SIG_POSE_D + i] - pose[i]
    _keep_twist_d(state, sig)
    return L.STATUS_OK


@njit(inline=True)
def _keep_twist_d(state, sig):
    for i in range(6):
        state[L.ESS_TWIST_D + i] = sig[L.SIG_TWIST_D + i]
