"""The symmetric zig-zag layout of :meth:`StewartPlatform.symmetric` and the default geometry's parameters."""

from __future__ import annotations

import numpy as np

from .._validate import number_in_range
from ..errors import GeometryError
from ._fields import _length

_DEFAULTS = dict(
    base_radius=0.5,
    platform_radius=0.3,
    base_half_angle_deg=15.0,
    platform_half_angle_deg=15.0,
    home_height=0.5,
    stroke=0.16,
    max_leg_speed=0.5,
)


def symmetric_layout(
    base_radius: float,
    platform_radius: float,
    base_half_angle_deg: float,
    platform_half_angle_deg: float,
    home_height: float,
    stroke: float,
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """The joints, home height and stroke limits of :meth:`StewartPlatform.symmetric`, checked.

    Returns
    -------
    base_joints, platform_joints : ndarray, shape (6, 3)
        m.
    home_height : float
        m.
    min_leg_length, max_leg_length : ndarray, shape (6,)
        The home leg lengths minus and plus ``stroke``, m.
    """
    base_radius, platform_radius = _length("base_radius", base_radius), _length("platform_radius", platform_radius)
    stroke, home_height = _length("stroke", stroke), _length("home_height", home_height)
    why = "legs would cross"
    base_half_angle_deg = number_in_range(
        "base_half_angle_deg", base_half_angle_deg, 0.0, 60.0, GeometryError, unit="deg", why=why
    )
    platform_half_angle_deg = number_in_range(
        "platform_half_angle_deg", platform_half_angle_deg, 0.0, 60.0, GeometryError, unit="deg", why=why
    )
    k = np.repeat(np.arange(3), 2)
    s = np.tile([-1.0, 1.0], 3)
    base_deg = 120.0 * k + s * base_half_angle_deg
    plat_deg = 120.0 * k + s * (60.0 - platform_half_angle_deg)

    def ring(radius: float, deg: np.ndarray) -> np.ndarray:
        rad = np.radians(deg)
        return np.column_stack([radius * np.cos(rad), radius * np.sin(rad), np.zeros(6)])

    a, b = ring(base_radius, base_deg), ring(platform_radius, plat_deg)
    home = np.linalg.norm(b + [0.0, 0.0, home_height] - a, axis=1)
    return a, b, home_height, home - stroke, home + stroke
