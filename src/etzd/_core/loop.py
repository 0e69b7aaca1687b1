"""The one sampled-data loop: (estimator ->) trigger -> actuator -> plant (docs/design.md).

At sample ``k`` (:func:`run_loop`):

1. measure: the pose the plant reports, or the forward kinematics of its noisy leg lengths, plus
   noise; and the twist the applied input produces there (or the backward difference of the
   measured poses, or that difference low-pass filtered); with an estimator (``OPT_ESTIMATOR``)
   its estimate replaces the measured pose (and a measured twist) from here on;
2. ``e = r_d - r_m``, ``e_dot = r_d_dot - twist_m``, into ``sig`` with the held command (with the
   option ``OPT_TRIGGER_NEW``, the twist of the command just computed instead: ``e_dot = -lambda e``);
   the law's integral ``z_k = z_(k-1) + tau e_k`` (with ``lambda_I > 0``; held while the previous
   period saturated a leg speed or stopped a leg at its stroke: anti-windup);
3. the trigger's value ``J``; the command is recomputed and transmitted when :func:`fires`: ``k == 0``,
   or ``J > 0`` and at least ``min_interval`` samples passed, or ``max_interval`` samples passed;
4. the actuator turns the transmitted command into what the legs do over ``[t_k, t_k + tau)``.

5. the plant advances one period with that input.  The control law
``u = A(r_m) (r_d_dot + lambda e)`` (eq. 2) is :func:`law_into`, the only place it is written;
with integral action, ``u = A(r_m) (r_d_dot + lambda e + lambda_I z)`` (the integration-enhanced
ZD of Jin, Zhang et al., IEEE TNNLS 2016) is :func:`law_integral_into`.
"""

from __future__ import annotations

import math

import numpy as np

from . import kinematics as K
from . import layout as L
from . import plants as P
from .jit import LOOP_SIG, njit


@njit(inline=True)
def law_into(A, twist_d, e, lam, u):
    """``u = A (r_d_dot + lambda e)`` (eq. 2): ``A`` (6, 6), ``twist_d``, ``e``, ``u`` (6,)."""
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += A[i, j] * (twist_d[j] + lam * e[j])
        u[i] = s


@njit(inline=True)
def law_integral_into(A, twist_d, e, lam, z, lam_i, u):
    """``u = A (r_d_dot + lambda e + lambda_I z)``, ``z`` the integral of ``e`` (all (6,), ``A`` (6, 6))."""
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += A[i, j] * (twist_d[j] + lam * e[j] + lam_i * z[j])
        u[i] = s


@njit(nrt=False)  # not inlined: its array views then cost no reference counting
def _command_into(model, law, sig, work, u, plant_state, shared):
    """The law's command at the measured pose in ``sig``, with the run's Jacobian kind.

    With ``shared`` (``OPT_PLANT_FACTORS``), ``plant_state`` is a built-in kinematic plant's: when
    the ``A(r)`` it keeps is valid, of the run's kind and at the measured pose bit for bit (an exact
    measurement, :func:`etzd._core.plants.kept_jacobian`), the law takes it rather than computing the
    same matrix again.
    """
    pose = sig[L.SIG_POSE : L.SIG_POSE + 6]
    kind = int(law[L.LAW_KIND])
    A = work[2]
    reuse = False
    if shared:
        reuse, kept = P.kept_jacobian(plant_state, pose, kind)
        if reuse:
            A = kept
    if not reuse:
        K.legs_into(model, pose, work[0], work[1], work[4, 0], A, kind)
    twist_d = sig[L.SIG_TWIST_D : L.SIG_TWIST_D + 6]
    e = sig[L.SIG_E : L.SIG_E + 6]
    lam_i = law[L.LAW_LAMBDA_I]
    if lam_i != 0.0:
        law_integral_into(A, twist_d, e, law[L.LAW_LAMBDA], sig[L.SIG_INTEGRAL : L.SIG_INTEGRAL + 6], lam_i, u)
    else:
        law_into(A, twist_d, e, law[L.LAW_LAMBDA], u)


@njit(inline=True)
def _integrate_error(sig, tau, hold):
    """``z_k = z_(k-1) + tau e_k`` into ``sig[SIG_INTEGRAL]``, unless ``hold`` (anti-windup)."""
    if not hold:
        for i in range(6):
            sig[L.SIG_INTEGRAL + i] += tau * sig[L.SIG_E + i]


@njit()  # not inlined: only runs with leg-length noise, and keeps the loop's body small
def _pose_from_legs(model, out, noise, k, sig, work):
    """The pose by forward kinematics of the noisy leg lengths into ``work[5, 0]``; an FK status.

    Newton (exact Jacobian) warm-started at the previous measured pose (the true one at ``k = 0``).
    """
    pose = work[5, 0]
    lengths = work[5, 1]
    for i in range(6):
        pose[i] = sig[L.SIG_POSE + i] if k > 0 else out[L.OUT_POSE + i]
        lengths[i] = out[L.OUT_LENGTHS + i] + noise[k, L.NOISE_LEGS + i]
    v = work[4]
    it = K.fk_into(model, lengths, pose, work[0], work[1], v[0], work[2], work[3], v[4], v[1], v[2])
    return L.STATUS_OK if it > 0 else L.STATUS_FK


@njit(nrt=False)  # not inlined: its array views then cost no reference counting
def _measure_into(out, noise, pose_d, twist_d, twist_mode, alpha, leg_noise, model, work, k, tau, sig, rec):
    """Steps 1-2: the measured pose and twist, ``e``, ``e_dot`` into ``sig``; row ``k`` of ``rec``.

    The measured pose is the plant's pose, or with ``leg_noise`` the forward kinematics of the
    noisy leg lengths (:func:`_pose_from_legs`), plus the pose noise.  The twist is the plant's
    (``TWIST_IDEAL``), or the backward difference ``d_k`` of the measured poses, or that
    difference filtered, ``v_k = v_(k-1) + alpha (d_k - v_(k-1))`` (both zero at ``k = 0``).
    Returns a status.
    """
    row = rec[k]
    source = out[L.OUT_POSE : L.OUT_POSE + 6]
    if leg_noise:
        if _pose_from_legs(model, out, noise, k, sig, work) != L.STATUS_OK:
            return L.STATUS_FK
        source = work[5, 0]
    for i in range(6):
        measured = source[i] + noise[k, L.NOISE_POSE + i]
        if twist_mode == L.TWIST_IDEAL:
            twist = out[L.OUT_TWIST + i]
        elif k == 0:
            twist = 0.0
        else:
            twist = (measured - sig[L.SIG_POSE + i]) / tau
            if twist_mode == L.TWIST_FILTERED:
                twist = sig[L.SIG_TWIST + i] + alpha * (twist - sig[L.SIG_TWIST + i])
        sig[L.SIG_POSE + i] = measured
        sig[L.SIG_TWIST + i] = twist
        sig[L.SIG_POSE_D + i] = pose_d[k, i]
        sig[L.SIG_TWIST_D + i] = twist_d[k, i]
        sig[L.SIG_E + i] = pose_d[k, i] - measured
        sig[L.SIG_E_DOT + i] = twist_d[k, i] - twist
        sig[L.SIG_LENGTHS + i] = out[L.OUT_LENGTHS + i]
        row[L.REC_POSE + i] = out[L.OUT_POSE + i]
        row[L.REC_POSE_M + i] = measured
        row[L.REC_LENGTHS + i] = out[L.OUT_LENGTHS + i]
    sig[L.SIG_T] = k * tau
    return L.STATUS_OK


@njit(inline=True)
def _e_dot_of_new_command(lam, lam_i, sig):
    """``e_dot`` with the twist the command just computed produces through the law's model,
    ``A^-1 u_new = r_d_dot + lambda e + lambda_I z`` (exactly): ``e_dot = -lambda e - lambda_I z``
    (``OPT_TRIGGER_NEW``).  The measured twist in ``sig`` is left as measured."""
    for i in range(6):
        sig[L.SIG_E_DOT + i] = -lam * sig[L.SIG_E + i] - lam_i * sig[L.SIG_INTEGRAL + i]


@njit(inline=True)
def _transmit(sig, command, fire):
    """Step 3's outcome: on an event the law's command becomes the transmitted one; count samples since."""
    if fire:
        for i in range(6):
            command[i] = sig[L.SIG_U_NEW + i]
        sig[L.SIG_SINCE] = 1.0
    else:
        sig[L.SIG_SINCE] += 1.0


@njit(inline=True)
def _record_input(command, applied, k, rec):
    """The transmitted and the applied input of sample ``k``; False when either is not finite."""
    finite = True
    for i in range(6):
        rec[k, L.REC_U + i] = command[i]
        rec[k, L.REC_U_APPLIED + i] = applied[i]
        if not (math.isfinite(command[i]) and math.isfinite(applied[i])):
            finite = False
    return finite


@njit(inline=True)
def fires(k, J, since, min_interval, max_interval):
    """The firing rule (eq. 5 with the guards): an event at ``k == 0``, or when ``J > 0`` and at least
    ``min_interval`` samples passed since the last update, or when ``max_interval > 0`` samples passed."""
    return k == 0 or (J > 0.0 and since >= min_interval) or (max_interval > 0 and since >= max_interval)


@njit(LOOP_SIG, lazy=True)
def run_loop(trigger, actuator, plant, estimator, stage, path, setup, record):
    """Run every sample; return the number of complete rows, with ``status = [code, step]``.

    ``stage`` holds the stages' parameters and states (``layout.STAGE_*``), ``path`` the desired
    poses, twists and the sensor noise (``PATH_*``), ``setup`` the platform model, the law, the
    plant's first output and the options (``SETUP_*``), ``record`` the arrays the loop writes:
    ``rec``, ``flags`` and ``status`` (``RECORD_*``).

    Sample ``k``: measure (:func:`_measure_into`); the estimate (with ``OPT_ESTIMATOR``); the
    error's integral (with ``lambda_I > 0``); the trigger's ``J``; on an event (:func:`fires`) the
    law's command (:func:`law_into`) is transmitted and held; the actuator turns the held command
    into the applied input; the plant advances one period.  When a stage is plain Python this
    function's ``py_func`` runs the same steps, calling the compiled helpers.
    """
    tp, ts, ap, ast, pp, pst, ep, est = stage
    pose_d, twist_d, noise = path
    model, law, out0, options = setup
    rec, flags, status = record
    n = pose_d.shape[0]
    tau = law[L.LAW_TAU]
    twist_mode = options[L.OPT_TWIST]
    alpha = law[L.LAW_TWIST_ALPHA]
    trigger_new = options[L.OPT_TRIGGER_NEW] != 0
    needs_u_new = options[L.OPT_NEEDS_U_NEW] != 0 or trigger_new
    min_interval = options[L.OPT_MIN_INTERVAL]
    max_interval = options[L.OPT_MAX_INTERVAL]
    leg_noise = options[L.OPT_LEG_NOISE] != 0
    use_estimator = options[L.OPT_ESTIMATOR] != 0
    shared = options[L.OPT_PLANT_FACTORS] != 0
    lam_i = law[L.LAW_LAMBDA_I]
    windup = L.FLAG_SPEED | L.FLAG_STROKE
    out = out0.copy()
    sig = np.zeros(L.SIG_SIZE)
    sig[L.SIG_TAU] = tau
    sig[L.SIG_LAMBDA] = law[L.LAW_LAMBDA]
    work = np.zeros((6, 6, 6))
    command = np.zeros(6)
    applied = np.zeros(6)
    u_new = sig[L.SIG_U_NEW : L.SIG_U_NEW + 6]
    for k in range(n):
        status[1] = k  # the sample in progress, should a stage raise
        code = _measure_into(out, noise, pose_d, twist_d, twist_mode, alpha, leg_noise, model, work, k, tau, sig, rec)
        if code != L.STATUS_OK:
            status[0] = code
            status[1] = k
            return k
        if use_estimator:
            code = estimator(ep, est, k, model, sig)
            if code != L.STATUS_OK:
                status[0] = code
                status[1] = k
                return k
        if lam_i != 0.0:
            _integrate_error(sig, tau, k > 0 and (flags[k - 1] & windup) != 0)
        if needs_u_new:
            _command_into(model, law, sig, work, u_new, pst, shared)
            if trigger_new:
                _e_dot_of_new_command(law[L.LAW_LAMBDA], lam_i, sig)
        J = trigger(tp, ts, k, sig)
        rec[k, L.REC_J] = J
        if not math.isfinite(J):
            status[0] = L.STATUS_TRIGGER
            status[1] = k
            return k
        since = sig[L.SIG_SINCE]
        fire = fires(k, J, since, min_interval, max_interval)
        if fire and not needs_u_new:
            _command_into(model, law, sig, work, u_new, pst, shared)
        _transmit(sig, command, fire)
        code = actuator(ap, ast, k, sig, command, fire, applied)
        flags[k] = (L.FLAG_UPDATED if fire else 0) | max(code, 0)
        if code < 0 or not _record_input(command, applied, k, rec):
            status[0] = L.STATUS_ACTUATOR if code < 0 else L.STATUS_NONFINITE
            status[1] = k
            return k
        for i in range(6):
            sig[L.SIG_U_HELD + i] = command[i]
        code = plant(pp, pst, k, applied, tau, out)
        if code != L.STATUS_OK:
            status[0] = code
            status[1] = k
            return k + 1
    status[0] = L.STATUS_OK
    status[1] = n
    return n
