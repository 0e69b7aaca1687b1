"""Compiled workspace kernels: the path check (stroke, conditioning, leg speed) and leg clearance.

Like ``etzd._core.kinematics`` these trust their inputs and write into caller-provided
arrays; :mod:`etzd.kinematics` validates and delegates here.  The check codes below belong
with the other status codes in ``etzd._core.layout`` and should move there.
"""

from __future__ import annotations

import math

import numpy as np

from .jit import njit
from .kinematics import legs_into, lu6_into, lu6_solve
from .layout import (
    CHECK_OK,
    CHECK_SINGULAR,
    CHECK_SPEED,
    CHECK_STROKE,
    GIMBAL_COS,
    KIND_EXACT,
    OFF_A,
    OFF_LMAX,
    OFF_LMIN,
)


@njit()
def inverse_frobenius(A, LU, piv, x, e):
    """``||A^-1||_F`` of a 6x6 ``A`` via LU with partial pivoting; ``inf`` when a pivot vanishes.

    ``LU`` (6, 6), ``piv``, ``x``, ``e`` (6,) are scratch.
    """
    if lu6_into(A, LU, piv) != 0:
        return math.inf
    total = 0.0
    for j in range(6):  # column j of A^-1
        for i in range(6):
            e[i] = 0.0
        e[j] = 1.0
        lu6_solve(LU, piv, e, x)
        for i in range(6):
            total += x[i] * x[i]
    return math.sqrt(total)


@njit()
def frobenius(A):
    """``||A||_F`` of a 6x6 ``A``."""
    total = 0.0
    for i in range(6):
        for j in range(6):
            total += A[i, j] * A[i, j]
    return math.sqrt(total)


@njit()
def bound_margin(max_condition):
    """Factor the bound must stay under ``max_condition`` by: covers the rounding of ``||A^-1||_F``
    (relative ``~ n eps cond``) and of the Frobenius norms."""
    return 1.0 - 1e-9 - 1e-13 * max_condition


@njit()
def near_reference(A, A_ref, s_ref, limit):
    """The cheap half of the sufficient test: True if ``cond_2(A) <= limit`` follows from a reference.

    ``sigma_min(A) >= sigma_min(A_ref) - ||A - A_ref||_2`` (Weyl) and ``sigma_max(A) <= ||A||_F``
    give ``cond_2(A) <= ||A||_F / (s_ref - ||A - A_ref||_F)`` for any ``s_ref <= sigma_min(A_ref)``.
    """
    if not s_ref > 0.0:
        return False
    norm = 0.0
    distance = 0.0
    for i in range(6):
        for j in range(6):
            norm += A[i, j] * A[i, j]
            d = A[i, j] - A_ref[i, j]
            distance += d * d
    gap = s_ref - math.sqrt(distance)
    return gap > 0.0 and math.sqrt(norm) <= limit * gap


@njit()
def new_reference(A, A_ref, LU, piv, x, e):
    """Make ``A`` the reference: copy it into ``A_ref`` and return ``s_ref = 1 / ||A^-1||_F``
    (a lower bound of its smallest singular value; 0 when LU finds a zero pivot)."""
    for i in range(6):
        for j in range(6):
            A_ref[i, j] = A[i, j]
    return 1.0 / inverse_frobenius(A, LU, piv, x, e)


@njit()
def check_path(model_in, poses, twists, max_condition, max_speed, uncertain, result_index, result_value):
    """Check poses (M, 6) in order; stop at the first one that fails for certain.

    Per sample: the stroke of every leg; gimbal lock; the conditioning of the exact
    Jacobian by a sufficient test (:func:`near_reference` to the last sample that needed an
    LU, else the sample's own ``||A||_F ||A^-1||_F``, and that sample becomes the reference);
    then, if ``twists`` has M rows (pass a (0, 6) array to skip), every feed-forward leg speed
    ``|A r_dot|_i`` against ``max_speed``.  A sample the sufficient test cannot clear is not a
    failure: its index is appended to ``uncertain`` (M,) for the caller to decide with the
    exact condition number, and the sample's speed is still checked.

    ``result_index`` (3,) receives ``[sample, code, leg]`` (code ``CHECK_*``; sample -1 when
    every sample passes), ``result_value`` (1,) the offending value.  Returns the number of
    uncertain samples written (all at or before the failing sample).
    """
    model = model_in.copy()  # writable, as the loop's: the kernels it calls compile for one model type
    R = np.empty((3, 3))
    lv = np.empty((6, 3))
    lens = np.empty(6)
    A = np.empty((6, 6))
    A_ref = np.empty((6, 6))
    s_ref = 0.0
    limit = max_condition * bound_margin(max_condition)
    LU = np.empty((6, 6))
    piv = np.empty(6)
    x = np.empty(6)
    e = np.empty(6)
    with_speed = twists.shape[0] == poses.shape[0]
    n_uncertain = 0
    result_index[0] = -1
    result_index[1] = CHECK_OK
    result_index[2] = -1
    result_value[0] = 0.0
    for m in range(poses.shape[0]):
        pose = poses[m]
        legs_into(model, pose, R, lv, lens, A, np.int64(KIND_EXACT))  # a typed kind: no literal specialisation
        code = CHECK_OK
        leg = -1
        value = 0.0
        for i in range(6):
            if not model[OFF_LMIN + i] <= lens[i] <= model[OFF_LMAX + i]:
                code, leg, value = CHECK_STROKE, i, lens[i]
                break
        if code == CHECK_OK and abs(math.cos(pose[4])) < GIMBAL_COS:
            code, value = CHECK_SINGULAR, math.inf
        if code == CHECK_OK and not near_reference(A, A_ref, s_ref, limit):
            # Sufficient test, second chance: A's own bound ||A||_F ||A^-1||_F, and A the new reference.
            s_ref = new_reference(A, A_ref, LU, piv, x, e)
            if not frobenius(A) <= limit * s_ref:
                uncertain[n_uncertain] = m
                n_uncertain += 1
        if code == CHECK_OK and with_speed:
            for i in range(6):  # A is formed already: A r_dot is cheaper than l_i . (c_dot + omega x T b'_i)
                speed = 0.0
                for j in range(6):
                    speed += A[i, j] * twists[m, j]
                if not abs(speed) <= max_speed:
                    code, leg, value = CHECK_SPEED, i, speed
                    break
        if code != CHECK_OK:
            result_index[0] = m
            result_index[1] = code
            result_index[2] = leg
            result_value[0] = value
            return n_uncertain
    return n_uncertain


# --------------------------------------------------------------------------- leg clearance


@njit()
def point_segment_squared(x, y, z, q, v):
    """Squared distance from the point ``(x, y, z)`` to the segment ``q + t v``, ``t`` in [0, 1]."""
    wx, wy, wz = x - q[0], y - q[1], z - q[2]
    e = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    t = 0.0
    if e > 0.0:
        t = min(max((wx * v[0] + wy * v[1] + wz * v[2]) / e, 0.0), 1.0)
    dx, dy, dz = wx - t * v[0], wy - t * v[1], wz - t * v[2]
    return dx * dx + dy * dy + dz * dz


@njit()
def segment_distance(p, u, q, v):
    """Distance between segments ``p + s u`` and ``q + t v``, ``s, t`` in [0, 1] (all (3,) arrays).

    ``|p + s u - q - t v|^2`` is convex on the unit square, so its minimum is the stationary
    point of the two lines when that lies inside, else on an edge of the square: an end of one
    segment against the other segment.  Taking the least of the (clamped) stationary point and
    the four end-point distances is exact for crossing, skew, parallel and degenerate segments alike.
    """
    best = min(
        point_segment_squared(p[0], p[1], p[2], q, v),
        point_segment_squared(p[0] + u[0], p[1] + u[1], p[2] + u[2], q, v),
        point_segment_squared(q[0], q[1], q[2], p, u),
        point_segment_squared(q[0] + v[0], q[1] + v[1], q[2] + v[2], p, u),
    )
    a = u[0] * u[0] + u[1] * u[1] + u[2] * u[2]
    b = u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    e = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    denom = a * e - b * b  # a e sin^2(angle between the segments); 0 when parallel
    if denom > 1e-14 * a * e:
        wx, wy, wz = p[0] - q[0], p[1] - q[1], p[2] - q[2]
        c = u[0] * wx + u[1] * wy + u[2] * wz
        f = v[0] * wx + v[1] * wy + v[2] * wz
        s = min(max((b * f - c * e) / denom, 0.0), 1.0)
        t = min(max((a * f - b * c) / denom, 0.0), 1.0)
        dx = wx + s * u[0] - t * v[0]
        dy = wy + s * u[1] - t * v[1]
        dz = wz + s * u[2] - t * v[2]
        best = min(best, dx * dx + dy * dy + dz * dz)
    return math.sqrt(best)


@njit()
def batch_segment_distance(p, u, q, v, out):
    """:func:`segment_distance` for rows of (M, 3) arrays into ``out`` (M,)."""
    for m in range(p.shape[0]):
        out[m] = segment_distance(p[m], u[m], q[m], v[m])


@njit()
def batch_leg_clearance(model_in, poses, distance_out, pair_out):
    """Minimum distance between any two of the six leg segments ``a_i + s l_i`` for poses (M, 6).

    Writes the distance (M,), m, and the two legs (0-based, ``i < j``) that realise it (M, 2).
    """
    model = model_in.copy()  # writable, as the loop's: the kernels it calls compile for one model type
    R = np.empty((3, 3))
    lv = np.empty((6, 3))
    lens = np.empty(6)
    A = np.empty((1, 1))
    a = model[OFF_A : OFF_A + 18].reshape((6, 3))
    for m in range(poses.shape[0]):
        legs_into(model, poses[m], R, lv, lens, A, np.int64(-1))
        best = math.inf
        best_i, best_j = 0, 1
        for i in range(6):
            for j in range(i + 1, 6):
                d = segment_distance(a[i], lv[i], a[j], lv[j])
                if d < best:
                    best, best_i, best_j = d, i, j
        distance_out[m] = best
        pair_out[m, 0] = best_i
        pair_out[m, 1] = best_j
