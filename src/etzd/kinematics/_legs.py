"""The legs of a pose: leg vectors and lengths (eq. 6), the Jacobians (eq. 9), conditioning, forward kinematics."""

from __future__ import annotations

import numpy as np

from .._core import kinematics as K
from .._core import layout as L
from .._core.legs_numpy import legs
from .._validate import MAX_POSITION
from ..errors import EtzdError, ForwardKinematicsError
from ._arrays import StewartPlatform, _kind_code, _poses, _where, as_batch


def _legs(platform: StewartPlatform, pose, kind: int):
    flat, batch = _poses(pose, "pose")
    lv, lens, A = legs(platform.model, flat, kind)  # numpy, bit for bit the loop's kernel: nothing to compile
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
