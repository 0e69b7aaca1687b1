"""Measurement models: what the controller sees of the platform's pose and twist."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import EtzdError

__all__ = ["Sensor", "TWIST_MODES"]

TWIST_MODES = ("ideal", "difference")


@dataclass(frozen=True)
class Sensor:
    """Gaussian noise on the measured pose; the measured twist ideal or differenced.

    Parameters
    ----------
    position_std : float
        Standard deviation of the noise on x, y, z, m.
    orientation_std : float
        Standard deviation of the noise on phi, theta, psi, rad.
    twist : {"ideal", "difference"}
        ``"ideal"``: the true twist the held input produces (DESIGN.md, step 1).
        ``"difference"``: backward difference of the measured poses,
        ``(r_m(t_k) - r_m(t_{k-1})) / tau`` (zero at ``k = 0``), which also
        differentiates the noise.
    seed : int or None
        Seed of the noise when :func:`etzd.simulate` is given no ``rng``.
    """

    position_std: float = 0.0
    orientation_std: float = 0.0
    twist: str = "ideal"
    seed: int | None = 0

    def __post_init__(self) -> None:
        for name in ("position_std", "orientation_std"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise EtzdError(f"sensor {name}: expected a non-negative finite number, got {value!r}")
        if self.twist not in TWIST_MODES:
            raise EtzdError(f"sensor twist: expected one of {', '.join(TWIST_MODES)}, got {self.twist!r}")

    def noise(self, n: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """Pose measurement noise for ``n`` samples, shape (n, 6)."""
        if rng is None:
            rng = np.random.default_rng(self.seed)
        std = np.array([self.position_std] * 3 + [self.orientation_std] * 3)
        if not np.any(std):
            return np.zeros((n, 6))
        return rng.standard_normal((n, 6)) * std

    def as_dict(self) -> dict:
        return {
            "position_std": self.position_std,
            "orientation_std": self.orientation_std,
            "twist": self.twist,
            "seed": self.seed,
        }
