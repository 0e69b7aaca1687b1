"""The Pareto study's grid: every trigger over its parameter range x every hold, at one lambda, on one model."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..config import RunConfig
from ..errors import EtzdError

LAM = 50.0
HOLDS = ("zoh", "foh", "feedforward")
PARETO_MODEL = {"plant": "legs", "jacobian": "exact"}
#: Full-resolution points of each swept range (``points`` replaces it): 120 settings x 3 holds.
FULL_POINTS = 10

# controller -> (fixed values of the other parameters (their product), swept parameter, its log range).
TRIGGER_GRID: dict[str, tuple[dict[str, Sequence[float]], str, tuple[float, float]]] = {
    "etzd": ({}, "gamma", (2.0, 200.0)),
    "etzd-floor": ({"gamma": (5.0, 15.0, 50.0)}, "epsilon", (5e-7, 8e-6)),
    "threshold": ({}, "epsilon", (5e-7, 1e-5)),
    "relative": ({}, "sigma", (1e-3, 0.3)),
    "mixed": ({"sigma": (0.005, 0.02, 0.05)}, "delta", (1e-6, 1e-3)),
    "dynamic": ({"sigma": (0.005, 0.02, 0.05), "beta": (200.0,), "theta": (1.0,)}, "delta", (1e-6, 1e-3)),
}
#: Every trigger parameter, in the CSV's order.
PARAMETERS = ("gamma", "epsilon", "sigma", "delta", "beta", "theta")


def _sweep_values(bounds: tuple[float, float], points: int) -> list[float]:
    low, high = bounds
    if points == 1:
        return [float(f"{np.sqrt(low * high):.3g}")]
    return [float(f"{v:.3g}") for v in np.geomspace(low, high, points)]


def trigger_settings(points: int | None = None) -> list[tuple[str, dict[str, float]]]:
    """The trigger settings of the grid: each swept range at ``points`` log-spaced values, times the
    fixed values of the other parameters.

    Parameters
    ----------
    points : int, optional
        Values of each swept range; :data:`FULL_POINTS` when omitted.

    Returns
    -------
    list of (str, dict)
        ``(controller, parameters)`` per setting, in :data:`TRIGGER_GRID`'s order.

    Raises
    ------
    EtzdError
        For ``points`` that is not a positive integer.
    """
    count = FULL_POINTS if points is None else points
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise EtzdError(f"points: expected a positive integer, got {points!r}")
    settings = []
    for controller, (fixed, swept, bounds) in TRIGGER_GRID.items():
        combos: list[dict[str, float]] = [{}]
        for name, values in fixed.items():
            combos = [{**c, name: v} for c in combos for v in values]
        settings += [(controller, {**c, swept: v}) for c in combos for v in _sweep_values(bounds, count)]
    return settings


def _config(task: str, controller: str, params: dict, hold: str, lam: float = LAM, **model) -> RunConfig:
    options = tuple((k, v) for k, v in params.items() if k != "gamma")
    return RunConfig(task, controller, lam, params.get("gamma"), options, actuator=hold, **{**PARETO_MODEL, **model})


def pareto_configs(task: str, points: int | None = None, **model) -> list[RunConfig]:
    """The study's runs: ZD (zero-order hold) first, then every trigger setting x hold.

    Parameters
    ----------
    task : str
        A registered task or a task CSV.
    points : int, optional
        Values of each swept range (:func:`trigger_settings`).
    **model
        Further :class:`etzd.RunConfig` fields: ``sensor``, ``tau``, ``duration``, the channel.

    Returns
    -------
    list of RunConfig
    """
    configs = [_config(task, "zd", {}, "zoh", **model)]
    configs += [_config(task, c, p, hold, **model) for c, p in trigger_settings(points) for hold in HOLDS]
    return configs
