"""The legs of a batch of poses (Appendix, eq. 6-9) in vectorised numpy, for work done once per call.

The compiled per-pose kernel ``etzd._core.kinematics.legs_into`` is the loop's; this module computes
the same leg vectors, lengths and Jacobians for a whole batch with numpy, for what runs once before a
simulation (the workspace check of a path, the legs at one pose, a feed-forward hold's path rates)
and the public batch functions, so that none of them waits for a kernel to compile.

Every value is formed by the same IEEE operations in the same order as in ``legs_into`` (products
and sums left to right, no fused multiply-add, ``cos``/``sin`` from the C library as numba's), so the
two agree bit for bit: a run's numbers do not depend on which of them computed its set-up.
"""

from __future__ import annotations

import numpy as np

from .layout import KIND_EXACT, OFF_A, OFF_B, OFF_C

__all__ = ["rotations", "legs"]


def rotations(angles: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
    """``R = Rz(psi) Ry(theta) Rx(phi)`` for Euler angles (M, 3), as ``rotation_into``.

    Returns
    -------
    R : ndarray, shape (M, 3, 3)
    trig : tuple of four ndarrays, shape (M,)
        ``(cos theta, sin theta, cos psi, sin psi)``, which ``E(q)`` needs too.
    """
    phi, theta, psi = angles[:, 0], angles[:, 1], angles[:, 2]
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    R = np.empty((angles.shape[0], 3, 3))
    R[:, 0, 0] = cp * ct
    R[:, 0, 1] = cp * st * sf - sp * cf
    R[:, 0, 2] = cp * st * cf + sp * sf
    R[:, 1, 0] = sp * ct
    R[:, 1, 1] = sp * st * sf + cp * cf
    R[:, 1, 2] = sp * st * cf - cp * sf
    R[:, 2, 0] = -st
    R[:, 2, 1] = ct * sf
    R[:, 2, 2] = ct * cf
    return R, (ct, st, cp, sp)


def legs(model: np.ndarray, poses: np.ndarray, kind: int) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Leg vectors, lengths and (``kind >= 0``) the Jacobians of poses (M, 6).

    Parameters
    ----------
    model : ndarray, shape (MODEL_SIZE,)
        The platform (``etzd._core.layout``).
    poses : ndarray, shape (M, 6)
        m and rad, relative to home.
    kind : int
        ``KIND_PAPER`` (eq. 9 as printed), ``KIND_EXACT`` (its angular block times ``E(q)``),
        or negative for no Jacobian.

    Returns
    -------
    lv : ndarray, shape (M, 6, 3)
        ``l_i = c + T b'_i - a_i`` (eq. 6), m.
    lens : ndarray, shape (M, 6)
        ``|l_i|``, m.
    A : ndarray, shape (M, 6, 6), or None when ``kind < 0``
    """
    R, (ct, st, cp, sp) = rotations(poses[:, 3:6])
    a = model[OFF_A : OFF_A + 18].reshape(6, 3)
    b = model[OFF_B : OFF_B + 18].reshape(6, 3)
    centre = model[OFF_C : OFF_C + 3] + poses[:, :3]  # (M, 3)
    # T b'_i, row r: R[r, 0] b_x + R[r, 1] b_y + R[r, 2] b_z, summed in that order
    p = R[:, None, :, 0] * b[None, :, 0, None] + R[:, None, :, 1] * b[None, :, 1, None]
    p += R[:, None, :, 2] * b[None, :, 2, None]  # (M, 6, 3)
    lv = centre[:, None, :] + p - a
    lens = np.sqrt(lv[..., 0] * lv[..., 0] + lv[..., 1] * lv[..., 1] + lv[..., 2] * lv[..., 2])
    if kind < 0:
        return lv, lens, None
    inv = 1.0 / lens
    lx, ly, lz = lv[..., 0], lv[..., 1], lv[..., 2]
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    A = np.empty(lens.shape + (6,))
    A[..., 0] = lx * inv
    A[..., 1] = ly * inv
    A[..., 2] = lz * inv
    w0 = (py * lz - pz * ly) * inv
    w1 = (pz * lx - px * lz) * inv
    w2 = (px * ly - py * lx) * inv
    if kind == KIND_EXACT:  # the angular block times E(q): omega = E(q) q_dot
        ct, st, cp, sp = (c[:, None] for c in (ct, st, cp, sp))
        A[..., 3] = w0 * cp * ct + w1 * sp * ct - w2 * st
        A[..., 4] = -w0 * sp + w1 * cp
    else:
        A[..., 3] = w0
        A[..., 4] = w1
    A[..., 5] = w2
    return lv, lens, A
