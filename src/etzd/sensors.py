"""Measurement models: what the controller sees of the platform's pose and twist."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._core.layout import NOISE_LEGS, NOISE_POSE, NOISE_SIZE
from ._validate import MAX_ANGLE, MAX_POSITION, MAX_TIME, non_negative_number, positive_number, whole_number
from .errors import EtzdError

__all__ = ["Sensor", "TWIST_MODES", "TWIST_FILTER"]

TWIST_MODES = ("ideal", "difference", "filtered")
#: The twist filter's default time constant, s (ten of the paper's control periods).
TWIST_FILTER = 5e-3
_STD_LIMITS = (
    ("position_std", MAX_POSITION, "m"),
    ("orientation_std", MAX_ANGLE, "rad"),
    ("leg_length_std", MAX_POSITION, "m"),
)


#: How many seeded draws :func:`_seeded_draws` keeps (a study reuses a few seeds at one length).
_DRAWS_KEPT = 8
_draws: dict[tuple[int, int, bool, bool], tuple[np.ndarray | None, np.ndarray | None]] = {}


def _seeded_draws(seed: int, n: int, pose: bool, legs: bool) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The standard normal draws of ``default_rng(seed)``, (n, 6) each: the pose's first (if ``pose``),
    then the legs' (if ``legs``); read-only, computed once per process for each argument tuple.

    The same draws as a fresh generator gives, so a run's noise is the same bits; the runs of a study
    share a few seeds, and drawing 2 x 96 000 normals costs more than the rest of a short run's set-up.
    """
    key = (seed, n, pose, legs)
    draws = _draws.get(key)
    if draws is None:
        rng = np.random.default_rng(seed)
        pose_draws = rng.standard_normal((n, 6)) if pose else None
        leg_draws = rng.standard_normal((n, 6)) if legs else None
        for array in (pose_draws, leg_draws):
            if array is not None:
                array.setflags(write=False)
        if len(_draws) >= _DRAWS_KEPT:
            _draws.pop(next(iter(_draws)))
        draws = _draws[key] = (pose_draws, leg_draws)
    return draws


@dataclass(frozen=True)
class Sensor:
    """Gaussian noise on the measured pose and leg lengths; the measured twist ideal or differenced.

    Parameters
    ----------
    position_std : float
        Standard deviation of the noise on x, y, z, m.
    orientation_std : float
        Standard deviation of the noise on phi, theta, psi, rad.
    twist : {"ideal", "difference", "filtered"}
        ``"ideal"``: the true twist the held input produces (docs/design.md, step 1).
        ``"difference"``: backward difference of the measured poses,
        ``d_k = (r_m(t_k) - r_m(t_{k-1})) / tau`` (zero at ``k = 0``), which also
        differentiates the noise.  ``"filtered"``: that difference through a first-order
        low-pass filter of time constant ``twist_filter``, discretised by backward Euler,
        ``v_k = v_(k-1) + alpha (d_k - v_(k-1))``, ``alpha = tau / (twist_filter + tau)``
        (``v_0 = 0``).
    seed : int or None
        Seed of the noise when :func:`etzd.simulate` is given no ``rng``.
    leg_length_std : float
        Standard deviation of the noise on each measured leg length, m.  When positive the
        measured pose is the forward kinematics of the noisy lengths (Newton, warm-started at the
        previous measured pose), to which the pose noise is then added; the ideal twist stays the
        plant's.
    twist_filter : float
        Time constant of the ``"filtered"`` twist, s (unused by the other twists).
    """

    position_std: float = 0.0
    orientation_std: float = 0.0
    twist: str = "ideal"
    seed: int | None = 0
    leg_length_std: float = 0.0
    twist_filter: float = TWIST_FILTER

    def __post_init__(self) -> None:
        # a deviation beyond the workspace bounds only measures noise (and squares overflow sooner)
        for name, limit, unit in _STD_LIMITS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise EtzdError(f"sensor {name}: expected a non-negative finite number, got {value!r}")
            non_negative_number(f"sensor {name}", value, maximum=limit, unit=unit)
        if self.seed is not None:
            object.__setattr__(self, "seed", whole_number("sensor seed", self.seed, 0, 2**63 - 1))
        if self.twist not in TWIST_MODES:
            raise EtzdError(f"sensor twist: expected one of {', '.join(TWIST_MODES)}, got {self.twist!r}")
        time_constant = positive_number("sensor twist_filter", self.twist_filter, maximum=MAX_TIME, unit="s")
        object.__setattr__(self, "twist_filter", time_constant)

    def filter_gain(self, tau: float) -> float:
        """The ``"filtered"`` twist's gain at a control period.

        Parameters
        ----------
        tau : float
            Control period, s.

        Returns
        -------
        float
            ``alpha = tau / (twist_filter + tau)``.
        """
        return tau / (self.twist_filter + tau)

    def noise(self, n: int, rng: np.random.Generator | None = None) -> np.ndarray:
        """Measurement noise for ``n`` samples, shape (n, 12): on the pose (6), on the leg lengths (6).

        The pose noise is drawn first (when its deviations are not zero), then the leg-length noise
        (when ``leg_length_std > 0``), from one generator, so a run without leg-length noise draws
        only the pose noise.

        Parameters
        ----------
        n : int
            Samples.
        rng : numpy.random.Generator, optional
            Source of the noise; ``default_rng(seed)`` when omitted.

        Returns
        -------
        ndarray, shape (n, 12)
            Position and orientation noise (m, rad), then leg-length noise (m).
        """
        out = np.zeros((n, NOISE_SIZE))
        std = np.array([self.position_std] * 3 + [self.orientation_std] * 3)
        pose, legs = bool(np.any(std)), self.leg_length_std > 0
        if rng is None and self.seed is not None:
            pose_draws, leg_draws = _seeded_draws(self.seed, n, pose, legs)
        else:
            rng = np.random.default_rng(self.seed) if rng is None else rng
            pose_draws = rng.standard_normal((n, 6)) if pose else None
            leg_draws = rng.standard_normal((n, 6)) if legs else None
        if pose:
            np.multiply(pose_draws, std, out=out[:, NOISE_POSE : NOISE_POSE + 6])
        if legs:
            np.multiply(leg_draws, self.leg_length_std, out=out[:, NOISE_LEGS : NOISE_LEGS + 6])
        return out

    @property
    def leg_noise(self) -> bool:
        """Whether the measured pose comes from noisy leg lengths by forward kinematics."""
        return self.leg_length_std > 0

    def as_dict(self) -> dict:
        return {
            "position_std": self.position_std,
            "orientation_std": self.orientation_std,
            "twist": self.twist,
            "seed": self.seed,
            # left out at zero: a run without leg-length noise keeps its identity (its store key)
            **({"leg_length_std": self.leg_length_std} if self.leg_length_std else {}),
            **({"twist_filter": self.twist_filter} if self.twist == "filtered" else {}),
        }
