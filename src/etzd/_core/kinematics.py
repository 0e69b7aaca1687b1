"""Compiled single-pose kinematics kernels (Appendix, eq. 6-9) and their batch loops.

The simulation loop and the forward kinematics of :mod:`etzd.kinematics` call them; the legs of a
batch of poses are ``etzd._core.legs_numpy``, numpy formed to agree with :func:`legs_into` bit for bit.
They trust their inputs and write into caller-provided arrays so that the simulation's inner loop
allocates nothing.

The platform is passed as a flat ``model`` vector; its layout is in ``etzd._core.layout``.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .layout import (
    FK_NOT_CONVERGED,
    FK_SINGULAR,
    KIND_EXACT,
    OFF_A,
    OFF_B,
    OFF_C,
    OFF_MAXIT,
    OFF_TOL,
)


@njit(nrt=False)
def rotation_into(phi, theta, psi, R):
    """``R = Rz(psi) @ Ry(theta) @ Rx(phi)`` (paper Appendix), written into ``R`` (3, 3).

    Returns ``(cos theta, sin theta, cos psi, sin psi)``, which ``E(q)`` needs too.
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    R[0, 0] = cp * ct
    R[0, 1] = cp * st * sf - sp * cf
    R[0, 2] = cp * st * cf + sp * sf
    R[1, 0] = sp * ct
    R[1, 1] = sp * st * sf + cp * cf
    R[1, 2] = sp * st * cf - cp * sf
    R[2, 0] = -st
    R[2, 1] = ct * sf
    R[2, 2] = ct * cf
    return ct, st, cp, sp


@njit(nrt=False)
def euler_rate_into(theta, psi, E):
    """``E(q)`` with ``omega = E(q) q_dot`` for ZYX Euler angles, written into ``E`` (3, 3)."""
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    E[0, 0] = cp * ct
    E[1, 0] = sp * ct
    E[2, 0] = -st
    E[0, 1] = -sp
    E[1, 1] = cp
    E[2, 1] = 0.0
    E[0, 2] = 0.0
    E[1, 2] = 0.0
    E[2, 2] = 1.0


@njit(nrt=False)
def legs_into(model, pose, R, lv, lens, A, kind):
    """Leg vectors ``l_i`` (6, 3), lengths (6,) and, if ``kind >= 0``, the Jacobian (6, 6).

    Rows of the ``paper`` Jacobian are ``[l_i^T / |l_i|, (T b'_i x l_i)^T / |l_i|]``
    (eq. 9); the ``exact`` one right-multiplies the angular block by ``E(q)``.
    """
    ct, st, cp, sp = rotation_into(pose[3], pose[4], pose[5], R)
    cx = model[OFF_C] + pose[0]
    cy = model[OFF_C + 1] + pose[1]
    cz = model[OFF_C + 2] + pose[2]
    for i in range(6):
        bx = model[OFF_B + 3 * i]
        by = model[OFF_B + 3 * i + 1]
        bz = model[OFF_B + 3 * i + 2]
        px = R[0, 0] * bx + R[0, 1] * by + R[0, 2] * bz
        py = R[1, 0] * bx + R[1, 1] * by + R[1, 2] * bz
        pz = R[2, 0] * bx + R[2, 1] * by + R[2, 2] * bz
        lx = cx + px - model[OFF_A + 3 * i]
        ly = cy + py - model[OFF_A + 3 * i + 1]
        lz = cz + pz - model[OFF_A + 3 * i + 2]
        lv[i, 0] = lx
        lv[i, 1] = ly
        lv[i, 2] = lz
        length = math.sqrt(lx * lx + ly * ly + lz * lz)
        lens[i] = length
        if kind < 0:
            continue
        inv = 1.0 / length
        A[i, 0] = lx * inv
        A[i, 1] = ly * inv
        A[i, 2] = lz * inv
        w0 = (py * lz - pz * ly) * inv
        w1 = (pz * lx - px * lz) * inv
        w2 = (px * ly - py * lx) * inv
        A[i, 3] = w0
        A[i, 4] = w1
        A[i, 5] = w2
    if kind == KIND_EXACT:
        for i in range(6):
            w0, w1, w2 = A[i, 3], A[i, 4], A[i, 5]
            A[i, 3] = w0 * cp * ct + w1 * sp * ct - w2 * st
            A[i, 4] = -w0 * sp + w1 * cp


@njit(nrt=False)  # not inlined: one compiled copy (inlined, every caller compiled its own)
def lu6_into(A, LU, piv):
    """LU factorisation with partial pivoting of a 6x6 ``A`` into ``LU``; row swaps in ``piv`` (6,).

    Returns 0, or 1 when a pivot is zero to working precision (``A`` singular).
    """
    n = 6
    scale = 0.0
    for i in range(n):
        for j in range(n):
            LU[i, j] = A[i, j]
            if abs(A[i, j]) > scale:
                scale = abs(A[i, j])
    if not scale > 0.0:
        return 1
    for col in range(n):
        p = col
        big = abs(LU[col, col])
        for r in range(col + 1, n):
            if abs(LU[r, col]) > big:
                big = abs(LU[r, col])
                p = r
        if not big > 1e-14 * scale:
            return 1
        piv[col] = p
        if p != col:
            for j in range(n):
                LU[col, j], LU[p, j] = LU[p, j], LU[col, j]
        inv = 1.0 / LU[col, col]
        for r in range(col + 1, n):
            f = LU[r, col] * inv
            LU[r, col] = f
            if f != 0.0:
                for j in range(col + 1, n):
                    LU[r, j] -= f * LU[col, j]
    return 0


@njit(nrt=False)  # not inlined: one compiled copy (inlined, every caller compiled its own)
def lu6_solve(LU, piv, b, x):
    """Solve ``A x = b`` from the factors of :func:`lu6_into`; ``b`` is not modified."""
    for i in range(6):
        x[i] = b[i]
    for col in range(6):  # the row swaps of the factorisation, in order, then L y = P b
        p = int(piv[col])
        if p != col:
            x[col], x[p] = x[p], x[col]
    for col in range(6):
        for r in range(col + 1, 6):
            x[r] -= LU[r, col] * x[col]
    for i in range(5, -1, -1):
        s = x[i]
        for j in range(i + 1, 6):
            s -= LU[i, j] * x[j]
        x[i] = s / LU[i, i]


@njit(nrt=False)
def solve6_into(A, b, x, M, piv):
    """Solve ``A x = b`` for a 6x6 ``A``; ``M`` (6, 6) and ``piv`` (6,) are scratch.

    Returns 0, or 1 when ``A`` is singular to working precision.
    """
    if lu6_into(A, M, piv) != 0:
        return 1
    lu6_solve(M, piv, b, x)
    return 0


@njit(nrt=False)
def fk_into(model, target, pose, R, lv, lens, A, M, piv, f, dr):
    """Newton iteration ``pose <- pose - J^-1 (lbar(pose) - target)`` with the exact Jacobian.

    ``pose`` (6,) is the warm start on entry and the solution on exit.  Stops
    when the largest Newton step is at most ``model[OFF_TOL]``.  Returns the
    number of iterations, :data:`FK_NOT_CONVERGED` or :data:`FK_SINGULAR`.
    """
    tol = model[OFF_TOL]
    max_iter = int(model[OFF_MAXIT])
    for it in range(max_iter):
        legs_into(model, pose, R, lv, lens, A, np.int64(KIND_EXACT))  # a typed kind: no literal specialisation
        for i in range(6):
            f[i] = lens[i] - target[i]
        if solve6_into(A, f, dr, M, piv) != 0:
            return FK_SINGULAR
        step = 0.0
        for i in range(6):
            pose[i] -= dr[i]
            if not abs(dr[i]) <= step:  # also catches NaN
                step = abs(dr[i])
        if step <= tol:
            return it + 1
        if not step < 1e3:
            return FK_NOT_CONVERGED
    return FK_NOT_CONVERGED


# --------------------------------------------------------------------------- batch loops


@njit()
def batch_legs(model_in, poses, kind, lv_out, lens_out, A_out):
    """Legs (and Jacobians if ``kind >= 0``) for poses (M, 6) into (M, 6, 3), (M, 6), (M, 6, 6)."""
    model = model_in.copy()  # writable, as the loop's: the kernels it calls compile for one model type
    R = np.empty((3, 3))
    for m in range(poses.shape[0]):
        legs_into(model, poses[m], R, lv_out[m], lens_out[m], A_out[m], kind)


@njit()
def batch_fk(model_in, lengths, guesses, poses_out, iterations_out):
    """Forward kinematics for leg lengths (M, 6), warm-started at ``guesses`` (M, 6)."""
    model = model_in.copy()  # writable, as the loop's: the kernels it calls compile for one model type
    R = np.empty((3, 3))
    lv = np.empty((6, 3))
    lens = np.empty(6)
    A = np.empty((6, 6))
    M = np.empty((6, 6))
    piv = np.empty(6)
    f = np.empty(6)
    dr = np.empty(6)
    for m in range(lengths.shape[0]):
        for i in range(6):
            poses_out[m, i] = guesses[m, i]
        iterations_out[m] = fk_into(model, lengths[m], poses_out[m], R, lv, lens, A, M, piv, f, dr)


@njit()
def batch_rotation(angles, R_out):
    """Rotation matrices (M, 3, 3) for Euler angles (M, 3)."""
    for m in range(angles.shape[0]):
        rotation_into(angles[m, 0], angles[m, 1], angles[m, 2], R_out[m])


@njit()
def batch_euler_rate(angles, E_out):
    """Euler-rate matrices ``E(q)`` (M, 3, 3) for Euler angles (M, 3)."""
    for m in range(angles.shape[0]):
        euler_rate_into(angles[m, 1], angles[m, 2], E_out[m])
