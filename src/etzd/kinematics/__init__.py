"""Stewart platform kinematics (paper Appendix, eq. 6-9), validated and vectorised.

Every function accepts a single pose ``(6,)`` or a batch ``(..., 6)`` and
returns arrays with the same leading shape.  Poses are
``r = [x, y, z, phi, theta, psi]`` (m, rad) relative to the home pose, in the
base frame {O1}; rotation ``T = Rz(psi) Ry(theta) Rx(phi)``.

Two Jacobians map pose rates to leg-length rates, ``lbar_dot = A r_dot``:

``"paper"``
    eq. (9) as printed: rows ``[l_i^T/lbar_i, (T b'_i x l_i)^T/lbar_i]``.  Its
    derivation uses ``T_dot = [q_dot]x T``, true for the angular velocity
    ``omega`` but not for Euler-angle rates ``q_dot``, so it is the map
    ``[c_dot; omega] -> lbar_dot`` that the paper applies to ``[c_dot; q_dot]``.
``"exact"``
    ``A_paper @ blkdiag(I3, E(q))`` with ``omega = E(q) q_dot``: the true
    derivative of :func:`leg_lengths` with respect to the pose.

They agree at zero angles.  ``A_paper - A_exact = [0, W (I - E(q))]`` where
``W`` is the angular block, so the matrices differ to first order in the
angles and the leg rates they predict differ by ``W (I - E(q)) q_dot``, a
term bilinear (second order) in angle and angular rate.

The modules behind this package: ``_arrays`` (validated batches, :data:`JACOBIAN_KINDS`), ``_rotations``,
``_legs`` (eq. 6-9 and the forward kinematics) and ``_workspace`` (clearance and the workspace checks).
"""

from __future__ import annotations

from ._arrays import JACOBIAN_KINDS
from ._arrays import as_batch as as_batch
from ._legs import condition_number, forward_kinematics, jacobian, leg_lengths, leg_vectors
from ._rotations import euler_rate_matrix, rotation_matrix
from ._workspace import check_path, check_pose, closest_legs, leg_clearance

__all__ = [
    "JACOBIAN_KINDS",
    "rotation_matrix",
    "euler_rate_matrix",
    "leg_vectors",
    "leg_lengths",
    "jacobian",
    "forward_kinematics",
    "condition_number",
    "leg_clearance",
    "closest_legs",
    "check_path",
    "check_pose",
]
