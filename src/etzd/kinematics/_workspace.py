"""The workspace: the legs' clearance, and the checks of a pose or a path against stroke, singularity, speed."""

from __future__ import annotations

import numpy as np

from .._core import layout as L
from .._core import workspace as W
from .._validate import MAX_RATE, MAX_TIME, as_float_array, positive_number
from ..errors import EtzdError, LegSpeedError, SingularityError, UnreachablePoseError
from ._arrays import StewartPlatform, _poses, _where, as_batch
from ._legs import condition_number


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
    against ``platform.max_leg_speed``.  A cheap sufficient test clears
    the conditioning of almost every sample (a Weyl bound from a nearby sample's inverse,
    or ``||A||_F ||A^-1||_F``); only samples it cannot clear get the exact SVD.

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
