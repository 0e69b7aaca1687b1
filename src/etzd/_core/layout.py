"""Array layouts and status codes shared by the compiled kernels, named in one place.

The platform ``model`` vector (built by :class:`etzd.StewartPlatform`, read by every kernel):

==========  ======================================================
``0:18``    base joints ``a_i`` (row-major 6x3, base frame {O1}), m
``18:36``   platform joints ``b'_i`` (row-major 6x3, frame {O2}), m
``36:39``   home position of the platform centre ``c_home``, m
``39:45``   minimum leg lengths, m
``45:51``   maximum leg lengths, m
``51``      Jacobian kind of the controller / "pose" plant (0 paper, 1 exact)
``52``      forward-kinematics tolerance on the Newton step, m / rad
``53``      forward-kinematics iteration limit
==========  ======================================================
"""

from __future__ import annotations

# Jacobian kinds (eq. 9 as printed; the exact derivative of the leg lengths).
KIND_PAPER = 0
KIND_EXACT = 1

# The platform model vector.
OFF_A, OFF_B, OFF_C, OFF_LMIN, OFF_LMAX = 0, 18, 36, 39, 45
OFF_KIND, OFF_TOL, OFF_MAXIT = 51, 52, 53
MODEL_SIZE = 54

# Forward kinematics: the iteration count on success, or one of these.
FK_OK = 0
FK_NOT_CONVERGED = -1
FK_SINGULAR = -2
