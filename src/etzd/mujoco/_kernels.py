"""Compiled per-period arithmetic of :class:`~etzd.mujoco.HexapodSim` (no MuJoCo calls).

What runs after every ``mj_step`` -- the pose and its rate from the free joint, the leg lengths,
the health of the state -- is a few dozen flops; as numpy expressions it cost more than the
step itself (benchmarks/bench_mujoco.py), so it is compiled.  The arrays are MuJoCo's own
(``qpos``, ``qvel``, ``site_xpos``), read in place.
"""

from __future__ import annotations

import math

from .._core import layout as L
from .._core.jit import njit
from ._status import STATUS_CONSTRAINT

__all__ = ["free_joint_pose_into", "output_into", "state_status"]


@njit()
def free_joint_pose_into(qpos, qvel, home_height, out):
    """Pose ``out[0:6]`` and pose rate ``out[6:12]`` from a free joint's ``qpos`` (7,), ``qvel`` (6,).

    ``T = Rz(psi) Ry(theta) Rx(phi)`` from the unit quaternion ``qpos[3:7]``; MuJoCo's angular
    velocity ``qvel[3:6]`` is in the body frame, ``T omega_body = E(q) q_dot``.
    """
    w, x, y, z = qpos[3], qpos[4], qpos[5], qpos[6]
    s = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w * s, x * s, y * s, z * s
    t00, t01, t02 = 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)
    t10, t11, t12 = 2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)
    t20, t21, t22 = 2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)
    phi, psi = math.atan2(t21, t22), math.atan2(t10, t00)
    theta = -math.asin(max(-1.0, min(1.0, t20)))
    out[0], out[1], out[2] = qpos[0], qpos[1], qpos[2] - home_height
    out[3], out[4], out[5] = phi, theta, psi
    out[6], out[7], out[8] = qvel[0], qvel[1], qvel[2]
    bx, by, bz = qvel[3], qvel[4], qvel[5]
    wx = t00 * bx + t01 * by + t02 * bz
    wy = t10 * bx + t11 * by + t12 * bz
    wz = t20 * bx + t21 * by + t22 * bz
    cs, sn = math.cos(psi), math.sin(psi)
    phi_dot = (wx * cs + wy * sn) / math.cos(theta)
    out[9], out[10], out[11] = phi_dot, wy * cs - wx * sn, wz + phi_dot * math.sin(theta)


@njit()
def output_into(qpos, qvel, free_q, free_v, slide_q, home_lengths, home_height, out):
    """``out`` (layout ``OUT_*``): pose, pose rate, leg lengths ``home_lengths + qpos[slide_q]``."""
    free_joint_pose_into(qpos[free_q : free_q + 7], qvel[free_v : free_v + 6], home_height, out)
    for i in range(6):
        out[L.OUT_LENGTHS + i] = home_lengths[i] + qpos[int(slide_q[i])]


@njit()
def max_gap(site_xpos, tips, anchors):
    """Largest distance between sites ``tips[i]`` and ``anchors[i]`` (6 each), m."""
    worst = 0.0
    for i in range(6):
        d2 = 0.0
        for j in range(3):
            d = site_xpos[int(tips[i]), j] - site_xpos[int(anchors[i]), j]
            d2 += d * d
        if d2 > worst or d2 != d2:  # a NaN gap is the worst, and stays
            worst = d2
    return math.sqrt(worst)


@njit()
def state_status(qpos, site_xpos, tips, anchors, separation_limit):
    """``STATUS_NONFINITE`` for a non-finite ``qpos``, ``STATUS_CONSTRAINT`` for a tip-anchor gap over the limit."""
    for v in qpos:
        if not math.isfinite(v):
            return L.STATUS_NONFINITE
    if not max_gap(site_xpos, tips, anchors) <= separation_limit:
        return STATUS_CONSTRAINT
    return L.STATUS_OK
