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
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._core import kinematics as K
from ._core import layout as L
from ._core import workspace as W
from ._validate import (
    MAX_ANGLE,
    MAX_POSITION,
    MAX_RATE,
    MAX_TIME,
    POSE_COLUMNS,
    POSE_MAX_ABS,
    POSE_UNITS,
    as_float_array,
    positive_number,
)
from .errors import EtzdError, ForwardKinematicsError, LegSpeedError, SingularityError, UnreachablePoseError

#: An :class:`etzd.StewartPlatform` (geometry imports this module, so the type is not imported here):
#: the functions read its ``model`` vector, limits and tolerances.
StewartPlatform = Any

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

JACOBIAN_KINDS = {"paper": L.KIND_PAPER, "exact": L.KIND_EXACT}


def as_batch(
    value, width: int, name: str, *, max_abs: float | np.ndarray | None = None, unit: str | tuple[str, ...] = ""
) -> tuple[np.ndarray, tuple[int, ...]]:
    """Validate real numbers of shape ``(..., width)``; return them as C-contiguous (M, width) and ``...``.

    Booleans, complex numbers, objects and strings are refused, not cast; so are non-finite values
    and, when ``max_abs`` is given, values beyond it (see :mod:`etzd._validate`).
    """
    arr = as_float_array(name, value, EtzdError, width=width, max_abs=max_abs, unit=unit)
    batch = arr.shape[:-1]
    return np.ascontiguousarray(arr.reshape(-1, width)), batch


def _poses(value, name: str) -> tuple[np.ndarray, tuple[int, ...]]:
    """Poses ``(..., 6)`` within ``MAX_POSITION`` m and ``MAX_ANGLE`` rad, as :func:`as_batch`."""
    arr = as_float_array(name, value, EtzdError, width=6, max_abs=POSE_MAX_ABS, unit=POSE_UNITS, columns=POSE_COLUMNS)
    return np.ascontiguousarray(arr.reshape(-1, 6)), arr.shape[:-1]


def _kind_code(kind: str) -> int:
    try:
        return JACOBIAN_KINDS[kind]
    except (KeyError, TypeError):
        raise EtzdError(f"jacobian kind: expected one of {sorted(JACOBIAN_KINDS)}, got {kind!r}") from None


def _where(batch: tuple[int, ...], flat_index: int) -> str:
    if not batch:
        return ""
    return f" at index {tuple(int(i) for i in np.unravel_index(flat_index, batch))}"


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


def _legs(platform: StewartPlatform, pose, kind: int):
    flat, batch = _poses(pose, "pose")
    m = flat.shape[0]
    lv = np.empty((m, 6, 3))
    lens = np.empty((m, 6))
    A = np.empty((m, 6, 6)) if kind >= 0 else np.empty((m, 1, 1))
    K.batch_legs(platform.model, flat, kind, lv, lens, A)
    return batch, lv, lens, A


def leg_vectors(platform: StewartPlatform, pose) -> np.ndarray:
    """Leg vectors ``l_i = c + T b'_i - a_i`` in the base frame (Appendix).

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)

    Returns
    -------
    ndarray, shape (..., 6, 3), m
    """
    batch, lv, _, _ = _legs(platform, pose, -1)
    return lv.reshape(batch + (6, 3))


def leg_lengths(platform: StewartPlatform, pose) -> np.ndarray:
    """Leg lengths ``lbar_i = |l_i|`` (Appendix, eq. 6): inverse kinematics.

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)

    Returns
    -------
    ndarray, shape (..., 6), m
    """
    batch, _, lens, _ = _legs(platform, pose, -1)
    return lens.reshape(batch + (6,))


def jacobian(platform: StewartPlatform, pose, kind: str = "exact") -> np.ndarray:
    """Velocity inverse kinematics ``lbar_dot = A r_dot`` (eq. 9).

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)
    kind : {"exact", "paper"}
        ``"paper"`` is eq. (9) as printed; ``"exact"`` is ``d lbar / d r``
        (see the module docstring).

    Returns
    -------
    ndarray, shape (..., 6, 6)
    """
    code = _kind_code(kind)
    batch, _, _, A = _legs(platform, pose, code)
    return A.reshape(batch + (6, 6))


def condition_number(platform: StewartPlatform, pose, kind: str = "exact") -> np.ndarray | float:
    """2-norm condition number of the Jacobian (SI units: m and rad mixed).

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)
        m and rad, relative to home.
    kind : {"exact", "paper"}
        Which Jacobian (:func:`jacobian`).

    Returns
    -------
    float or ndarray, shape (...)
        A float for one pose, an array for a batch; ``inf`` where the Jacobian is singular.
    """
    A = jacobian(platform, pose, kind)
    s = np.linalg.svd(A, compute_uv=False)
    with np.errstate(divide="ignore"):
        cond = np.where(s[..., -1] > 0, s[..., 0] / np.maximum(s[..., -1], 1e-300), np.inf)
    return float(cond) if cond.ndim == 0 else cond


def forward_kinematics(platform: StewartPlatform, lengths, guess=None) -> np.ndarray:
    """Pose from leg lengths by Newton iteration with the exact Jacobian.

    Converges to ``platform.fk_tolerance`` (1e-12 m / rad by default) on the
    Newton step within ``platform.fk_max_iterations`` iterations.

    Parameters
    ----------
    platform : StewartPlatform
    lengths : array_like, shape (..., 6)
        Leg lengths, m.
    guess : array_like, shape (6,) or (..., 6), optional
        Warm start (for tracking: the previous pose).  The home pose when omitted.

    Returns
    -------
    ndarray, shape (..., 6)

    Raises
    ------
    ForwardKinematicsError
        If the iteration does not converge; the message gives the residual.
    """
    flat, batch = as_batch(lengths, 6, "lengths", max_abs=MAX_POSITION, unit="m")
    if np.any(flat <= 0):
        m, i = np.argwhere(flat <= 0)[0]
        raise EtzdError(f"lengths{_where(batch, m)}: leg {i + 1} length {flat[m, i]} is not positive")
    if guess is None:
        guesses = np.zeros_like(flat)
    else:
        g, gbatch = _poses(guess, "guess")
        try:
            guesses = np.ascontiguousarray(np.broadcast_to(g.reshape(gbatch + (6,)), batch + (6,)).reshape(-1, 6))
        except ValueError:
            raise EtzdError(f"guess: shape {gbatch + (6,)} does not match lengths {batch + (6,)}") from None
    poses = np.empty_like(flat)
    iterations = np.empty(flat.shape[0], dtype=np.int64)
    K.batch_fk(platform.model, flat, guesses, poses, iterations)
    failed = np.flatnonzero(iterations < 0)
    if failed.size:
        m = int(failed[0])
        reason = "singular Jacobian" if iterations[m] == L.FK_SINGULAR else "no convergence"
        residual = _fk_residual(platform, poses[m], flat[m])
        raise ForwardKinematicsError(
            f"forward kinematics{_where(batch, m)}: {reason} within {platform.fk_max_iterations} "
            f"iterations, leg-length residual {residual:.3e} m"
        )
    return poses.reshape(batch + (6,))


def _fk_residual(platform: StewartPlatform, pose: np.ndarray, target: np.ndarray) -> float:
    if not np.all(np.isfinite(pose)):
        return float("inf")
    return float(np.max(np.abs(leg_lengths(platform, pose) - target)))


def closest_legs(platform: StewartPlatform, pose) -> tuple[np.ndarray, np.ndarray]:
    """:func:`leg_clearance` and the two legs that realise it.

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)
        m and rad, relative to home.

    Returns
    -------
    distance : ndarray, shape (...)
        The smallest distance between two leg segments, m.
    pairs : ndarray of int, shape (..., 2)
        The two legs (0-based).
    """
    flat, batch = _poses(pose, "pose")
    distance = np.empty(flat.shape[0])
    pairs = np.empty((flat.shape[0], 2), dtype=np.int64)
    W.batch_leg_clearance(platform.model, flat, distance, pairs)
    return distance.reshape(batch), pairs.reshape(batch + (2,))


def leg_clearance(platform: StewartPlatform, pose) -> np.ndarray | float:
    """Minimum distance between any two of the six leg segments, m.

    Leg ``i`` is the segment from the base joint ``a_i`` to the platform joint
    ``c + T b'_i``, both in {O1}; the distance is between closest points of the
    segments (not of their lines), so it is 0 exactly when two legs meet.

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)

    Returns
    -------
    float for one pose, ndarray of shape ``(...)`` for a batch, m.
    """
    distance, _ = closest_legs(platform, pose)
    return float(distance) if distance.ndim == 0 else distance


def check_path(
    platform: StewartPlatform,
    poses,
    twists=None,
    times=None,
    *,
    max_condition: float | None = None,
    what: str = "pose",
) -> None:
    """Raise at the first pose of a path (or batch) that the platform cannot follow.

    In order, for each sample: every leg length against its stroke
    ``[min_leg_length, max_leg_length]``; gimbal lock (``|cos theta| < 1e-6``);
    the exact Jacobian's 2-norm condition number against ``max_condition``; and,
    when ``twists`` are given, every feed-forward leg speed ``|A_exact(r) r_dot|_i``
    against ``platform.max_leg_speed``.  Compiled: a cheap sufficient test clears
    the conditioning of almost every sample (``||A||_F ||A^-1||_F``, or a Weyl bound
    from a nearby sample's LU); only samples it cannot clear get the exact SVD.

    Parameters
    ----------
    platform : StewartPlatform
    poses : array_like, shape (..., 6)
        Poses ``r``, m and rad.
    twists : array_like, shape (..., 6), optional
        Pose rates ``r_dot`` (m/s, rad/s), the same shape as ``poses``.
    times : array_like, shape (...), optional
        Sample times, s: errors then name ``t = ... s (sample k)`` instead of the batch index.
    max_condition : float, optional
        Default ``platform.max_condition``.
    what : str
        What the poses are, to start the error message (``"pose"``, ``"task 'ellipse'"``).

    Raises
    ------
    UnreachablePoseError
        A leg length outside its stroke: names the sample, the leg and the length.
    SingularityError
        Gimbal lock or a condition number above the limit: names the sample and the number.
    LegSpeedError
        A leg speed above ``platform.max_leg_speed``: names the sample, the leg and the speed.
    """
    flat, batch = _poses(poses, what)
    rates = np.empty((0, 6))
    if twists is not None:
        rates, twist_batch = as_batch(twists, 6, "twists", max_abs=MAX_RATE, unit=("m/s",) * 3 + ("rad/s",) * 3)
        if twist_batch != batch:
            raise EtzdError(f"twists: shape {twist_batch + (6,)} does not match {what} {batch + (6,)}")
    stamps = None
    if times is not None:
        stamps = as_float_array("times", times, EtzdError, max_abs=MAX_TIME, unit="s")
        if stamps.shape != batch:
            raise EtzdError(f"times: shape {stamps.shape} does not match {what} {batch + (6,)}")
        stamps = stamps.reshape(-1, 1)
    limit = platform.max_condition if max_condition is None else positive_number("max_condition", max_condition)
    uncertain = np.empty(flat.shape[0], dtype=np.int64)
    index = np.empty(3, dtype=np.int64)
    value = np.empty(1)
    count = W.check_path(platform.model, flat, rates, limit, platform.max_leg_speed, uncertain, index, value)
    m, code, leg = (int(v) for v in index)
    if count:  # the sufficient test could not clear these: the exact condition number decides
        candidates = uncertain[:count]
        cond = np.atleast_1d(condition_number(platform, flat[candidates]))
        over = np.flatnonzero(~(cond <= limit))
        if over.size:
            m, code, value[0] = int(candidates[over[0]]), L.CHECK_SINGULAR, cond[over[0]]
    if code == L.CHECK_OK:
        return
    where = _where(batch, m) if stamps is None else f" at t = {stamps[m, 0]:.6g} s (sample {_sample(batch, m)})"
    _raise_check(platform, f"{what}{where}", code, leg, float(value[0]), limit)


def _sample(batch: tuple[int, ...], flat_index: int) -> str:
    if len(batch) <= 1:
        return str(flat_index)
    return str(tuple(int(i) for i in np.unravel_index(flat_index, batch)))


def _decimals(value: float, bound: float, least: int = 6) -> int:
    """The fewest decimals (at least ``least``, at most 15) that print ``value`` and ``bound`` apart."""
    for decimals in range(least, 16):
        if f"{value:.{decimals}f}" != f"{bound:.{decimals}f}":
            return decimals
    return 15


def _raise_check(platform: StewartPlatform, where: str, code: int, leg: int, value: float, limit: float) -> None:
    if code == L.CHECK_STROKE:
        lo, hi = platform.min_leg_length[leg], platform.max_leg_length[leg]
        d = _decimals(value, hi if value > hi else lo)  # the digits that show the length past its bound
        raise UnreachablePoseError(
            f"{where}: leg {leg + 1} length {value:.{d}f} m is outside its stroke [{lo:.{d}f}, {hi:.{d}f}] m"
        )
    if code == L.CHECK_SINGULAR:
        raise SingularityError(f"{where}: Jacobian condition number {value:.4g} exceeds the limit {limit:.4g}")
    raise LegSpeedError(
        f"{where}: leg {leg + 1} speed {value:+.6f} m/s exceeds the limit {platform.max_leg_speed:.6g} m/s"
    )


def check_pose(platform: StewartPlatform, pose, max_condition: float | None = None) -> None:
    """Raise if a pose (or any pose of a batch) is outside the workspace: :func:`check_path` without twists.

    Checks every leg length against its stroke ``[min_leg_length, max_leg_length]``
    and the exact Jacobian's condition number against ``max_condition``
    (default ``platform.max_condition``), pose by pose.

    Parameters
    ----------
    platform : StewartPlatform
    pose : array_like, shape (..., 6)
        m and rad, relative to home.
    max_condition : float, optional
        Condition-number limit; ``platform.max_condition`` when omitted.

    Raises
    ------
    UnreachablePoseError
        Naming the first bad pose's index, the leg and its length.
    SingularityError
        Naming the first bad pose's index and its condition number.
    """
    check_path(platform, pose, max_condition=max_condition)
