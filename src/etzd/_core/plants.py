"""Kernels of the built-in plants (signature :data:`etzd._core.jit.PLANT_SIG`).

Both keep the state layout ``layout.PST_*`` (pose, leg lengths, then scratch whose LU factors of
the Jacobian are reused while the pose is unchanged) and take ``params = [model..., kind]``.
"""

from __future__ import annotations

from . import kinematics as K
from . import layout as L
from .jit import PLANT_SIG, njit


@njit(inline=True)
def _factor(model, pose, work, kind):
    """LU factors of ``A(pose)`` in ``work[3]``, reused while ``pose`` and ``kind`` are unchanged.

    ``work``: slot 0 rotation, 1 leg vectors, 2 Jacobian, 3 its LU factors; slot 4 rows: 0 leg
    lengths, 1 residual, 2 Newton step, 3 twist, 4 pivots, 5 the pose the factors belong to;
    ``work[5, 0] = [valid, kind]``.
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
def _write_out(pose, lengths, twist, out):
    for i in range(6):
        out[L.OUT_POSE + i] = pose[i]
        out[L.OUT_LENGTHS + i] = lengths[i]
        out[L.OUT_TWIST + i] = twist[i]


@njit(PLANT_SIG)
def pose_plant(params, state, k, u, tau, out):
    """Forward Euler of ``r_dot = A^-1(r) u`` with the run's Jacobian kind (the paper's model)."""
    model = params[: L.MODEL_SIZE]
    kind = int(params[L.PLANT_KIND])
    pose = state[L.PST_POSE : L.PST_POSE + 6]
    lengths = state[L.PST_LENGTHS : L.PST_LENGTHS + 6]
    work = state[L.PST_WORK :].reshape((6, 6, 6))
    rate = work[4, 3]
    status = _twist(model, pose, u, rate, work, kind)
    if status != L.STATUS_OK:
        return status
    for i in range(6):
        pose[i] += tau * rate[i]
        if not abs(pose[i]) < 1e3:
            return L.STATUS_NONFINITE
    K.legs_into(model, pose, work[0], work[1], lengths, work[2], -1)
    status = _stroke_status(model, lengths)
    if status != L.STATUS_OK:
        return status
    status = _twist(model, pose, u, rate, work, kind)  # factors kept for the next period
    _write_out(pose, lengths, rate, out)
    return status


@njit(PLANT_SIG)
def legs_plant(params, state, k, u, tau, out):
    """Integrate the legs exactly, pose by warm-started Newton FK; twist ``A_exact^-1(r) u``."""
    model = params[: L.MODEL_SIZE]
    pose = state[L.PST_POSE : L.PST_POSE + 6]
    lengths = state[L.PST_LENGTHS : L.PST_LENGTHS + 6]
    work = state[L.PST_WORK :].reshape((6, 6, 6))
    for i in range(6):
        lengths[i] += tau * u[i]
        if not abs(lengths[i]) < 1e3:
            return L.STATUS_NONFINITE
    status = _stroke_status(model, lengths)
    if status != L.STATUS_OK:
        return status
    v = work[4]
    work[5, 0, 0] = 0.0  # FK overwrites the Jacobian slots
    it = K.fk_into(model, lengths, pose, work[0], work[1], v[0], work[2], work[3], v[4], v[1], v[2])
    if it < 0:
        return L.STATUS_FK
    rate = v[3]
    status = _twist(model, pose, u, rate, work, L.KIND_EXACT)
    _write_out(pose, lengths, rate, out)
    return status
