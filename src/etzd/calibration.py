"""Kinematic calibration error: a plant whose geometry is not exactly the controller's.

A real hexapod's joints sit where they were built, not where its model says; the controller's law,
feed-forward and estimator use the nominal :class:`~etzd.geometry.StewartPlatform`, the plant the
perturbed one (:func:`etzd.simulate`'s ``plant_platform``, :class:`etzd.RunConfig`'s
``calibration_error``).
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from ._validate import MAX_POSITION, non_negative_number, whole_number
from .geometry import StewartPlatform

__all__ = ["perturbed_platform"]


def perturbed_platform(platform: StewartPlatform, sigma: float, seed: int = 0) -> StewartPlatform:
    """``platform`` with every joint coordinate moved by ``N(0, sigma^2)``, seeded.

    Parameters
    ----------
    platform : StewartPlatform
        The nominal geometry (what the controller knows).
    sigma : float
        Standard deviation of the error on each coordinate of every base joint ``a_i`` and platform
        joint ``b'_i``, m (>= 0; 0 returns ``platform`` itself).
    seed : int
        Seed of ``numpy.random.default_rng``; the base joints' errors (6, 3) are drawn first,
        then the platform joints' (6, 3).

    Returns
    -------
    StewartPlatform
        The same home height, strokes, speed limit and tolerances; named
        ``"<name> + calibration error <sigma> m (seed <seed>)"``.

    Raises
    ------
    GeometryError
        When the perturbed home pose leaves a stroke or is near-singular.
    """
    sigma = non_negative_number("calibration_error", sigma, maximum=MAX_POSITION, unit="m")
    seed = whole_number("calibration_seed", seed, 0, 2**63 - 1)
    if sigma == 0.0:
        return platform
    rng = np.random.default_rng(seed)
    base = platform.base_joints + sigma * rng.standard_normal((6, 3))
    top = platform.platform_joints + sigma * rng.standard_normal((6, 3))
    values = {f.name: getattr(platform, f.name) for f in fields(platform) if f.init}
    values.update(
        base_joints=base,
        platform_joints=top,
        name=f"{platform.name} + calibration error {sigma:g} m (seed {seed})",
    )
    return StewartPlatform(**values)
