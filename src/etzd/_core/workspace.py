"""The workspace's array functions: the path check (stroke, conditioning, leg speed) and leg clearance.

Vectorised numpy, not compiled: each runs once per path or platform (before a simulation, when a
platform is built), where compiling a kernel would cost seconds and the array code costs
milliseconds.  The legs come from ``etzd._core.legs_numpy``, bit for bit the loop's.  Like the
kernels these trust their inputs and write their results into caller-provided arrays;
:mod:`etzd.kinematics` validates and delegates here.
"""

from __future__ import annotations

import numpy as np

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
from .legs_numpy import legs

#: Consecutive samples that share one reference matrix in the Weyl test of :func:`check_path`.
REFERENCE_BLOCK = 32
#: The leg pairs ``(i, j)``, ``i < j``, in the order a tie between two of them is broken (the first wins).
LEG_PAIRS = np.array([(i, j) for i in range(6) for j in range(i + 1, 6)])


def frobenius(A: np.ndarray) -> np.ndarray:
    """``||A||_F`` of 6x6 matrices ``A`` (..., 6, 6); shape (...)."""
    return np.sqrt(np.sum(A * A, axis=(-2, -1)))


def inverse_frobenius(A: np.ndarray) -> np.ndarray:
    """``||A^-1||_F`` of 6x6 matrices ``A`` (..., 6, 6); ``inf`` for a matrix LAPACK finds singular."""
    A = np.asarray(A, dtype=float)
    flat = A.reshape(-1, 6, 6)
    with np.errstate(all="ignore"):
        try:
            norms = frobenius(np.linalg.inv(flat))
        except np.linalg.LinAlgError:  # one singular matrix fails the whole stack: one at a time
            norms = np.array([_one_inverse_frobenius(M) for M in flat])
    norms[~np.isfinite(norms)] = np.inf
    return norms.reshape(A.shape[:-2])


def _one_inverse_frobenius(A: np.ndarray) -> float:
    try:
        return float(frobenius(np.linalg.inv(A)))
    except np.linalg.LinAlgError:
        return np.inf


def bound_margin(max_condition: float) -> float:
    """Factor the bound must stay under ``max_condition`` by: covers the rounding of ``||A^-1||_F``
    (relative ``~ n eps cond``) and of the Frobenius norms."""
    return 1.0 - 1e-9 - 1e-13 * max_condition


def reference_bound(A: np.ndarray) -> np.ndarray:
    """``1 / ||A^-1||_F``, a lower bound of the smallest singular value of ``A`` (..., 6, 6); 0 when singular."""
    return 1.0 / inverse_frobenius(A)


def near_reference(A: np.ndarray, A_ref: np.ndarray, s_ref, limit: float) -> np.ndarray:
    """The cheap half of the sufficient test: True where ``cond_2(A) <= limit`` follows from a reference.

    ``sigma_min(A) >= sigma_min(A_ref) - ||A - A_ref||_2`` (Weyl) and ``sigma_max(A) <= ||A||_F``
    give ``cond_2(A) <= ||A||_F / (s_ref - ||A - A_ref||_F)`` for any ``s_ref <= sigma_min(A_ref)``.
    ``A``, ``A_ref`` (..., 6, 6) and ``s_ref`` (...) broadcast.
    """
    with np.errstate(invalid="ignore"):
        gap = s_ref - frobenius(A - A_ref)
        return (np.asarray(s_ref) > 0.0) & (gap > 0.0) & (frobenius(A) <= limit * gap)


def _cleared(A: np.ndarray, limit: float) -> np.ndarray:
    """Where ``cond_2(A) <= limit`` is certain, for matrices (M, 6, 6) in path order.

    Each block of :data:`REFERENCE_BLOCK` samples is tested against its first sample by Weyl's
    bound; a sample that fails it gets its own bound ``||A||_F ||A^-1||_F``.
    """
    starts = np.arange(0, A.shape[0], REFERENCE_BLOCK)
    s_ref = reference_bound(A[starts])
    block = np.arange(A.shape[0]) // REFERENCE_BLOCK
    ok = near_reference(A, A[starts][block], s_ref[block], limit)
    rest = np.flatnonzero(~ok)
    if rest.size:
        ok[rest] = frobenius(A[rest]) <= limit * reference_bound(A[rest])
    return ok


def _speeds(A: np.ndarray, twists: np.ndarray) -> np.ndarray:
    """``A r_dot`` (M, 6) summed in column order, as a per-sample loop sums it."""
    speed = A[:, :, 0] * twists[:, None, 0]
    for j in range(1, 6):
        speed = speed + A[:, :, j] * twists[:, None, j]
    return speed


def check_path(model, poses, twists, max_condition, max_speed, uncertain, result_index, result_value) -> int:
    """Check poses (M, 6) in order; find the first one that fails for certain.

    Per sample: the stroke of every leg; gimbal lock; the conditioning of the exact Jacobian by a
    sufficient test (:func:`near_reference` to the first sample of its block, else the sample's own
    ``||A||_F ||A^-1||_F``); then, if ``twists`` has M rows (pass a (0, 6) array to skip), every
    feed-forward leg speed ``|A r_dot|_i`` against ``max_speed``.  A sample the sufficient test cannot
    clear is not a failure: its index is written to ``uncertain`` (M,) for the caller to decide with
    the exact condition number, and the sample's speed is still checked.

    ``result_index`` (3,) receives ``[sample, code, leg]`` (code ``CHECK_*``; sample -1 when every
    sample passes), ``result_value`` (1,) the offending value.  Returns the number of uncertain
    samples written (in order, all at or before the failing sample).
    """
    count = poses.shape[0]
    _, lens, A = legs(model, poses, KIND_EXACT)
    stroke = ~((model[OFF_LMIN : OFF_LMIN + 6] <= lens) & (lens <= model[OFF_LMAX : OFF_LMAX + 6]))
    gimbal = np.abs(np.cos(poses[:, 4])) < GIMBAL_COS
    speeds = _speeds(A, twists) if twists.shape[0] == count else None
    speeding = ~(np.abs(speeds) <= max_speed) if speeds is not None else np.zeros((count, 6), dtype=bool)
    failed = stroke.any(axis=1) | gimbal | speeding.any(axis=1)
    first = int(np.argmax(failed)) if failed.any() else count
    tested = np.flatnonzero(~(stroke.any(axis=1) | gimbal)[: first + 1])
    doubtful = tested[~_cleared(A[tested], max_condition * bound_margin(max_condition))]
    uncertain[: doubtful.size] = doubtful
    result_index[:] = (-1, CHECK_OK, -1)
    result_value[0] = 0.0
    if first < count:
        if stroke[first].any():
            leg = int(np.argmax(stroke[first]))
            result_index[:] = (first, CHECK_STROKE, leg)
            result_value[0] = lens[first, leg]
        elif gimbal[first]:
            result_index[:] = (first, CHECK_SINGULAR, -1)
            result_value[0] = np.inf
        else:
            leg = int(np.argmax(speeding[first]))
            result_index[:] = (first, CHECK_SPEED, leg)
            result_value[0] = speeds[first, leg]
    return int(doubtful.size)


# --------------------------------------------------------------------------- leg clearance


def _dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def _clamp(x: np.ndarray) -> np.ndarray:
    return np.minimum(np.maximum(x, 0.0), 1.0)


def point_segment_squared(x, y, z, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Squared distance from the points ``(x, y, z)`` (each (...)) to the segments ``q + t v``, ``t`` in [0, 1]."""
    w = np.stack(np.broadcast_arrays(x - q[..., 0], y - q[..., 1], z - q[..., 2]), axis=-1)
    e = _dot(v, v)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(e > 0.0, _clamp(_dot(w, v) / e), 0.0)
    d = w - t[..., None] * v
    return _dot(d, d)


def segment_distance(p: np.ndarray, u: np.ndarray, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Distance between segments ``p + s u`` and ``q + t v``, ``s, t`` in [0, 1] (arrays (..., 3)).

    ``|p + s u - q - t v|^2`` is convex on the unit square, so its minimum is the stationary
    point of the two lines when that lies inside, else on an edge of the square: an end of one
    segment against the other segment.  Taking the least of the (clamped) stationary point and
    the four end-point distances is exact for crossing, skew, parallel and degenerate segments alike,
    but for segments within about 1e-7 rad of parallel (the squared sine of their angle at most
    1e-14): their stationary point is not formed, and the end-point distances can exceed the true
    one by up to about 1e-7 times half the shorter segment's length (2.5e-8 m for a 0.5 m segment
    crossing a longer one at its middle, at 1e-7 rad).  Every value returned is the distance of
    two points of the segments, never less than the true one.
    """
    best = np.minimum(
        np.minimum(
            point_segment_squared(p[..., 0], p[..., 1], p[..., 2], q, v),
            point_segment_squared(p[..., 0] + u[..., 0], p[..., 1] + u[..., 1], p[..., 2] + u[..., 2], q, v),
        ),
        np.minimum(
            point_segment_squared(q[..., 0], q[..., 1], q[..., 2], p, u),
            point_segment_squared(q[..., 0] + v[..., 0], q[..., 1] + v[..., 1], q[..., 2] + v[..., 2], p, u),
        ),
    )
    a, b, e = _dot(u, u), _dot(u, v), _dot(v, v)
    denom = a * e - b * b  # a e sin^2(angle between the segments); 0 when parallel
    w = p - q
    c, f = _dot(u, w), _dot(v, w)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = _clamp((b * f - c * e) / denom)
        t = _clamp((a * f - b * c) / denom)
    d = w + s[..., None] * u - t[..., None] * v
    crossing = np.where(denom > 1e-14 * a * e, _dot(d, d), np.inf)
    return np.sqrt(np.minimum(best, crossing))


def batch_segment_distance(p, u, q, v, out) -> None:
    """:func:`segment_distance` for rows of (M, 3) arrays into ``out`` (M,)."""
    out[:] = segment_distance(p, u, q, v)


def batch_leg_clearance(model, poses, distance_out, pair_out) -> None:
    """Minimum distance between any two of the six leg segments ``a_i + s l_i`` for poses (M, 6).

    Writes the distance (M,), m, and the two legs (0-based, ``i < j``) that realise it (M, 2).
    """
    lv, _, _ = legs(model, poses, -1)
    a = model[OFF_A : OFF_A + 18].reshape(6, 3)
    i, j = LEG_PAIRS[:, 0], LEG_PAIRS[:, 1]
    distances = segment_distance(a[i], lv[:, i], a[j], lv[:, j])  # (M, 15)
    nearest = np.argmin(distances, axis=1)
    distance_out[:] = distances[np.arange(poses.shape[0]), nearest]
    pair_out[:] = LEG_PAIRS[nearest]
