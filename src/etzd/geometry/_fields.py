"""The checks of a platform's fields and of its home pose, and the ``model`` vector the kernels read."""

from __future__ import annotations

import numpy as np

from .. import kinematics
from .._core import layout as L
from .._validate import (
    MAX_POSITION,
    MAX_RATE,
    as_float_array,
    describe,
    integer,
    non_negative_number,
    one_line_text,
    positive_number,
    real_array,
)
from ..errors import GeometryError

#: Largest accepted Newton tolerance, m / rad: a looser one would return a wrong pose as converged.
MAX_FK_TOLERANCE = 1e-3
#: Largest accepted Newton iteration limit (it converges in under 10 from any pose it can reach).
MAX_FK_ITERATIONS = 10_000


def _frozen_array(value, shape: tuple[int, ...], name: str) -> np.ndarray:
    arr = as_float_array(name, value, GeometryError, shape=shape, max_abs=MAX_POSITION, unit="m")
    arr.setflags(write=False)
    return arr


def _per_leg(value, name: str) -> np.ndarray:
    expected = f"{name}: expected a number or 6 numbers (m)"
    if isinstance(value, (bool, np.bool_, str, bytes, dict)) or value is None:
        raise GeometryError(f"{expected}, got {describe(value)}")
    arr = real_array(name, value, GeometryError, wanted="() or (6,)")
    if arr.ndim > 1:
        raise GeometryError(f"{expected}, got shape {arr.shape}")
    if arr.ndim == 1 and arr.shape != (6,):
        raise GeometryError(f"{expected}, got {arr.shape[0]} values")
    return _frozen_array(np.broadcast_to(arr, (6,)), (6,), name)


def _length(name: str, value) -> float:
    return positive_number(name, value, GeometryError, maximum=MAX_POSITION, unit="m")


def _check_joints(joints: np.ndarray, name: str, scale: float) -> None:
    for i in range(6):
        for j in range(i + 1, 6):
            if np.linalg.norm(joints[i] - joints[j]) < 1e-9 * scale:
                raise GeometryError(f"{name}: joints {i + 1} and {j + 1} coincide at {joints[i].tolist()}")
    centred = joints - joints.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    if s[1] < 1e-9 * scale:
        raise GeometryError(f"{name}: all six joints are collinear")


def checked_fields(platform) -> dict:
    """Every field of ``platform`` checked and converted: read-only arrays, floats, an int, a one-line name.

    Also refuses coincident or collinear joints and a stroke that is not ``0 < min < max``.
    """
    a = _frozen_array(platform.base_joints, (6, 3), "base_joints")
    b = _frozen_array(platform.platform_joints, (6, 3), "platform_joints")
    lo = _per_leg(platform.min_leg_length, "min_leg_length")
    hi = _per_leg(platform.max_leg_length, "max_leg_length")
    checked = dict(
        base_joints=a,
        platform_joints=b,
        min_leg_length=lo,
        max_leg_length=hi,
        home_height=_length("home_height", platform.home_height),
        max_leg_speed=positive_number("max_leg_speed", platform.max_leg_speed, GeometryError, maximum=MAX_RATE),
        max_condition=positive_number("max_condition", platform.max_condition, GeometryError),
        fk_tolerance=positive_number("fk_tolerance", platform.fk_tolerance, GeometryError, maximum=MAX_FK_TOLERANCE),
        fk_max_iterations=integer(
            "fk_max_iterations", platform.fk_max_iterations, GeometryError, minimum=1, maximum=MAX_FK_ITERATIONS
        ),
        min_leg_clearance=non_negative_number(
            "min_leg_clearance", platform.min_leg_clearance, GeometryError, maximum=MAX_POSITION, unit="m"
        ),
        name=one_line_text("name", platform.name, GeometryError),
    )
    scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), checked["home_height"])
    _check_joints(a, "base_joints", scale)
    _check_joints(b, "platform_joints", scale)
    for i in range(6):
        if not 0 < lo[i] < hi[i]:
            raise GeometryError(f"leg {i + 1}: stroke [{lo[i]}, {hi[i]}] m is not 0 < min < max")
    return checked


def model_vector(platform) -> np.ndarray:
    """The platform's read-only ``model`` vector (joints, home centre, strokes, Newton's tolerance and limit)."""
    model = np.zeros(L.MODEL_SIZE)
    model[L.OFF_A : L.OFF_A + 18] = platform.base_joints.ravel()
    model[L.OFF_B : L.OFF_B + 18] = platform.platform_joints.ravel()
    model[L.OFF_C + 2] = platform.home_height
    model[L.OFF_LMIN : L.OFF_LMIN + 6] = platform.min_leg_length
    model[L.OFF_LMAX : L.OFF_LMAX + 6] = platform.max_leg_length
    model[L.OFF_TOL] = platform.fk_tolerance
    model[L.OFF_MAXIT] = platform.fk_max_iterations
    model.setflags(write=False)
    return model


def check_home(platform) -> None:
    """Refuse a home pose outside the stroke, near-singular, or with two legs closer than ``min_leg_clearance``."""
    home = platform.home_leg_lengths
    for i in range(6):
        if not platform.min_leg_length[i] <= home[i] <= platform.max_leg_length[i]:
            raise GeometryError(
                f"home pose outside the stroke: leg {i + 1} length {home[i]:.6f} m not in "
                f"[{platform.min_leg_length[i]:.6f}, {platform.max_leg_length[i]:.6f}] m"
            )
    cond = platform.condition_number(np.zeros(6))
    if not cond <= platform.max_condition:
        raise GeometryError(
            f"the Jacobian at the home pose is singular or near-singular "
            f"(condition number {cond:.4g} > max_condition {platform.max_condition:.4g})"
        )
    distance, (i, j) = kinematics.closest_legs(platform, np.zeros(6))
    if distance < platform.min_leg_clearance:
        raise GeometryError(
            f"legs {i + 1} and {j + 1} meet at the home pose: their segments are {float(distance):.3g} m apart "
            f"(min_leg_clearance {platform.min_leg_clearance:.3g} m)"
        )
