"""Plants: how the platform's pose evolves under a held leg-velocity command.

A plant is one compiled function with the signature
:data:`etzd._core.jit.ADVANCE_SIG`, passed to the one simulation loop as a
first-class function:

``advance(model, pose, lengths, u, tau, twist, work) -> status``
    move the true state (pose (6,), leg lengths (6,)) over one control period
    ``[t_k, t_k + tau)`` with the leg velocities ``u`` (6,) held, and write
    into ``twist`` (6,) the pose rate the held ``u`` produces at the new state
    (what an ideal sensor reads at ``t_(k+1)``, DESIGN.md step 1).

Built-in plants (DESIGN.md, "Plants"):

``"pose"``
    the paper's model, ``r_{k+1} = r_k + tau A^-1(r_k) u_k`` (forward Euler of
    eq. 9 inverted), with the Jacobian kind chosen for the run.
``"legs"``
    physically consistent: ``lbar_{k+1} = lbar_k + tau u_k``, then
    ``r_{k+1} = FK(lbar_{k+1})`` by Newton iteration warm-started at ``r_k``;
    its twist is the exact ``A_exact^-1(r) u``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ._core import kinematics as K
from ._core import layout as L
from ._core.jit import ADVANCE_SIG, njit
from .errors import EtzdError

__all__ = ["Plant", "PLANTS", "get_plant", "STATUS_MESSAGES", "WORK_SHAPE"]

WORK_SHAPE = (6, 6, 6)
STATUS_OK = 0
STATUS_SINGULAR = 1
STATUS_STROKE = 2
STATUS_FK = 3
STATUS_NONFINITE = 4
STATUS_TRIGGER = 5

STATUS_MESSAGES = {
    STATUS_SINGULAR: "the Jacobian became singular",
    STATUS_STROKE: "a leg left its stroke",
    STATUS_FK: "forward kinematics did not converge",
    STATUS_NONFINITE: "the state or the command became non-finite",
    STATUS_TRIGGER: "the trigger returned a non-finite value",
}


# Scratch ``work`` (6, 6, 6), allocated once per run by the loop: slot 0 rotation, 1 leg vectors,
# 2 Jacobian, 3 its LU factors; slot 4 rows: 0 leg lengths, 1 residual, 2 Newton step, 3 twist,
# 4 pivots, 5 the pose the factors belong to; work[5, 0, 0] = 1 when those factors are valid.


@njit(inline=True)
def _factor(model, pose, work, kind):
    """LU factors of ``A(pose)`` in ``work[3]``, reused while ``pose`` is unchanged."""
    cached = work[4, 5]
    valid = work[5, 0]
    if valid[0] == 1.0 and valid[1] == kind:
        same = True
        for i in range(6):
            if cached[i] != pose[i]:
                same = False
                break
        if same:
            return STATUS_OK
    K.legs_into(model, pose, work[0], work[1], work[4, 0], work[2], kind)
    if K.lu6_into(work[2], work[3], work[4, 4]) != 0:
        valid[0] = 0.0
        return STATUS_SINGULAR
    for i in range(6):
        cached[i] = pose[i]
    valid[0] = 1.0
    valid[1] = kind
    return STATUS_OK


@njit(inline=True)
def _twist(model, pose, u, out, work, kind):
    status = _factor(model, pose, work, kind)
    if status == STATUS_OK:
        K.lu6_solve(work[3], work[4, 4], u, out)
    return status


@njit(inline=True)
def _stroke_status(model, lengths):
    for i in range(6):
        if not (model[L.OFF_LMIN + i] <= lengths[i] <= model[L.OFF_LMAX + i]):
            return STATUS_STROKE
    return STATUS_OK


@njit(ADVANCE_SIG)
def pose_plant_advance(model, pose, lengths, u, tau, twist, work):
    """Forward Euler of ``r_dot = A^-1(r) u`` with the run's Jacobian kind (the paper's model)."""
    kind = int(model[L.OFF_KIND])
    rate = work[4, 3]
    status = _twist(model, pose, u, rate, work, kind)
    if status != STATUS_OK:
        return status
    for i in range(6):
        pose[i] += tau * rate[i]
        if not abs(pose[i]) < 1e3:
            return STATUS_NONFINITE
    K.legs_into(model, pose, work[0], work[1], lengths, work[2], -1)
    status = _stroke_status(model, lengths)
    if status != STATUS_OK:
        return status
    return _twist(model, pose, u, twist, work, kind)  # factors kept for the next period


@njit(ADVANCE_SIG)
def legs_plant_advance(model, pose, lengths, u, tau, twist, work):
    """Integrate the legs exactly, warm-started Newton FK; twist ``A_exact^-1(r) u``."""
    for i in range(6):
        lengths[i] += tau * u[i]
        if not abs(lengths[i]) < 1e3:
            return STATUS_NONFINITE
    status = _stroke_status(model, lengths)
    if status != STATUS_OK:
        return status
    v = work[4]
    work[5, 0, 0] = 0.0  # FK overwrites the Jacobian slots
    it = K.fk_into(model, lengths, pose, work[0], work[1], v[0], work[2], work[3], v[4], v[1], v[2])
    if it < 0:
        return STATUS_FK
    return _twist(model, pose, u, twist, work, L.KIND_EXACT)


@dataclass(frozen=True)
class Plant:
    """A plant for :func:`etzd.simulate`: a name, a one-line description and its kernel.

    ``advance`` is a numba function compiled with ``ADVANCE_SIG`` (the run is
    then compiled), or a plain Python function of the same arguments (the
    same loop then runs uncompiled).
    """

    name: str
    description: str
    advance: Any


PLANTS: dict[str, Plant] = {
    "pose": Plant("pose", "the paper's model: forward Euler of r_dot = A^-1(r) u", pose_plant_advance),
    "legs": Plant(
        "legs", "legs integrated exactly, pose by warm-started Newton forward kinematics", legs_plant_advance
    ),
}


def get_plant(plant: str | Plant) -> Plant:
    """Look a plant up by name (``"pose"``, ``"legs"``), or pass a :class:`Plant` through."""
    if isinstance(plant, Plant):
        return plant
    try:
        return PLANTS[plant]
    except (KeyError, TypeError):
        raise EtzdError(f"plant: unknown plant {plant!r} (known: {', '.join(sorted(PLANTS))})") from None
