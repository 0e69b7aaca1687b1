"""The rotation ``T = Rz(psi) Ry(theta) Rx(phi)`` and the Euler-rate matrix ``E(q)`` (paper Appendix)."""

from __future__ import annotations

import numpy as np

from .._core import kinematics as K
from .._validate import MAX_ANGLE
from ._arrays import as_batch


def _angles_to_matrices(q, batch_kernel) -> np.ndarray:
    flat, batch = as_batch(q, 3, "q", max_abs=MAX_ANGLE, unit="rad")
    out = np.empty((flat.shape[0], 3, 3))
    batch_kernel(flat, out)
    return out.reshape(batch + (3, 3))


def rotation_matrix(q) -> np.ndarray:
    """Rotation ``T = Rz(psi) Ry(theta) Rx(phi)`` (paper Appendix).

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Euler angles ``[phi, theta, psi]``, rad.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    return _angles_to_matrices(q, K.batch_rotation)


def euler_rate_matrix(q) -> np.ndarray:
    """``E(q)`` such that the angular velocity is ``omega = E(q) q_dot``.

    Columns ``[Rz(psi) Ry(theta) e_x, Rz(psi) e_y, e_z]``; singular at
    ``theta = +-pi/2``.

    Parameters
    ----------
    q : array_like, shape (..., 3)
        Euler angles ``[phi, theta, psi]``, rad.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    return _angles_to_matrices(q, K.batch_euler_rate)
