"""Kernels of the built-in plants (signature ``etzd._core.jit.PLANT_SIG``).

Both keep the state layout ``layout.PST_*`` (pose, leg lengths, then scratch whose LU factors of
the Jacobian are reused while the pose is unchanged) and take ``params = [model..., kind]``.
"""

from __future__ import annotations

import math

import numpy as np

from . import kinematics as K
from . import layout as L
from .jit import PLANT_SIG, njit


@njit(nrt=False)  # not inlined: compiled once, not in each of its four call sites
def _factor(model, pose, work, kind):
    """LU factors of ``A(pose)`` in ``work[3]``, reused while ``pose`` and ``kind`` are unchanged.

    ``work``: slot 0 rotation, 1 leg vectors, 2 Jacobian, 3 its LU factors; slot 4 rows: 0 leg
    lengths, 1 residual, 2 Newton step, 3 twist, 4 pivots, 5 the pose the factors belong to;
    ``work[5, 0] = [valid, kind]``; ``work[5, 1]`` holds the legs plant's pose at ``t_k``.
    """
    cached = work[4, 5]
    valid = work[5, 0]
    if valid[0] == 1.0 and valid[1] == kind:
        same = True
        for i in range(6):
            if cached[i] != pose[i]:
                same = False
                break
        if same:
            return L.STATUS_OK
    K.legs_into(model, pose, work[0], work[1], work[4, 0], work[2], kind)
    if K.lu6_into(work[2], work[3], work[4, 4]) != 0:
        valid[0] = 0.0
        return L.STATUS_SINGULAR
    for i in range(6):
        cached[i] = pose[i]
    valid[0] = 1.0
    valid[1] = kind
    return L.STATUS_OK


@njit(inline=True)
def _same_pose(a, b):
    """``a == b`` bit for bit (six values; a NaN is never the same, and -0.0 is not 0.0)."""
    for i in range(6):
        if not (a[i] == b[i] and math.copysign(1.0, a[i]) == math.copysign(1.0, b[i])):
            return False
    return True


@njit(inline=True)
def kept_jacobian(state, pose, kind):
    """``(kept, A)``: whether the ``A(r)`` that :func:`_factor` keeps in a plant's ``state`` is valid, of
    ``kind`` and at ``pose`` bit for bit, and that matrix (the loop's law takes it then)."""
    work = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    kept = work[5, 0, 0] == 1.0 and work[5, 0, 1] == kind and _same_pose(work[4, 5], pose)
    return kept, work[2]


@njit(inline=True)
def _twist(model, pose, u, rate, work, kind):
    """``rate = A(pose)^-1 u``."""
    status = _factor(model, pose, work, kind)
    if status == L.STATUS_OK:
        K.lu6_solve(work[3], work[4, 4], u, rate)
    return status


@njit(inline=True)
def _stroke_status(model, lengths):
    for i in range(6):
        if not (model[L.OFF_LMIN + i] <= lengths[i] <= model[L.OFF_LMAX + i]):
            return L.STATUS_STROKE
    return L.STATUS_OK


@njit(inline=True)
def _lengths_at(model, pose, lengths, work, kind):
    """Leg lengths at ``pose`` (with ``A(pose)`` and its factors into ``work``, or the cached ones),
    checked against the stroke; a status."""
    status = _factor(model, pose, work, kind)
    if status != L.STATUS_OK:
        return status
    for i in range(6):
        lengths[i] = work[4, 0, i]
    return _stroke_status(model, lengths)


@njit(inline=True)
def _write_out(pose, lengths, twist, out):
    for i in range(6):
        out[L.OUT_POSE + i] = pose[i]
        out[L.OUT_LENGTHS + i] = lengths[i]
        out[L.OUT_TWIST + i] = twist[i]


@njit(PLANT_SIG, lazy=True, nrt=False)
def pose_plant(params, state, k, u, tau, out):
    """Forward Euler of ``r_dot = A^-1(r) u`` with the run's Jacobian kind (the paper's model)."""
    model = params[: L.MODEL_SIZE]
    kind = int(params[L.PLANT_KIND])
    pose = state[L.PST_POSE : L.PST_POSE + 6]
    lengths = state[L.PST_LENGTHS : L.PST_LENGTHS + 6]
    work = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    rate = work[4, 3]
    status = _twist(model, pose, u, rate, work, kind)  # the factors at r_k, kept from the last period
    if status != L.STATUS_OK:
        return status
    for i in range(6):
        pose[i] += tau * rate[i]
        if not abs(pose[i]) < 1e3:
            return L.STATUS_NONFINITE
    status = _lengths_at(model, pose, lengths, work, kind)  # legs, Jacobian and its factors at r_(k+1)
    if status != L.STATUS_OK:
        return status
    K.lu6_solve(work[3], work[4, 4], u, rate)
    _write_out(pose, lengths, rate, out)
    return L.STATUS_OK


@njit(nrt=False)
def _chord_fk(model, target, pose, work):
    """Forward kinematics by chord iterations with the LU factors in ``work`` (of a nearby pose).

    Each iteration costs the leg lengths and one solve, not a Jacobian and its factorisation.
    Stops when the largest step is at most the model's tolerance (as Newton does); returns the
    number of iterations, or -1 when it does not contract fast (the caller then runs Newton).
    """
    tol = model[L.OFF_TOL]
    v = work[4]
    for it in range(8):
        K.legs_into(model, pose, work[0], work[1], v[0], work[2], np.int64(-1))  # typed: no literal specialisation
        for i in range(6):
            v[1, i] = v[0, i] - target[i]
        K.lu6_solve(work[3], v[4], v[1], v[2])
        step = 0.0
        for i in range(6):
            pose[i] -= v[2, i]
            if not abs(v[2, i]) <= step:  # also catches NaN
                step = abs(v[2, i])
        if step <= tol:
            return it + 1
        if not step < 1e-3:
            return -1
    return -1


@njit(PLANT_SIG, lazy=True, nrt=False)
def legs_plant(params, state, k, u, tau, out):
    """Integrate the legs exactly, pose by forward kinematics; twist ``A_exact^-1(r) u``.

    The forward kinematics starts from the first-order prediction ``r_k + tau A^-1(r_k) u``
    and iterates with the factors of ``A(r_k)`` (chord method), converging to the same
    tolerance as Newton's method; Newton from ``r_k`` takes over if that does not contract.
    """
    model = params[: L.MODEL_SIZE]
    pose = state[L.PST_POSE : L.PST_POSE + 6]
    lengths = state[L.PST_LENGTHS : L.PST_LENGTHS + 6]
    work = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    v = work[4]
    for i in range(6):
        lengths[i] += tau * u[i]
        if not abs(lengths[i]) < 1e3:
            return L.STATUS_NONFINITE
    status = _stroke_status(model, lengths)
    if status != L.STATUS_OK:
        return status
    rate = v[3]
    status = _twist(model, pose, u, rate, work, L.KIND_EXACT)  # factors at r_k, kept from the last period
    if status != L.STATUS_OK:
        return status
    start = work[5, 1]
    for i in range(6):
        start[i] = pose[i]
        pose[i] += tau * rate[i]
    if _chord_fk(model, lengths, pose, work) < 0:
        for i in range(6):
            pose[i] = start[i]
        work[5, 0, 0] = 0.0  # Newton overwrites the Jacobian slots
        if K.fk_into(model, lengths, pose, work[0], work[1], v[0], work[2], work[3], v[4], v[1], v[2]) < 0:
            return L.STATUS_FK
    status = _twist(model, pose, u, rate, work, L.KIND_EXACT)
    _write_out(pose, lengths, rate, out)
    return status
