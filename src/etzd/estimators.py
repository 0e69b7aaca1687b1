"""Estimators: what the law and the trigger see of the pose, between the sensor and them.

The estimator is an optional stage of the loop (:func:`etzd.simulate`'s ``estimator``): after the
measurement, before the trigger and the law.  Every metric is still computed against the true
pose.  Built-in kinds (:data:`ESTIMATORS`):

``"none"``
    the measurement is the estimate: the plain run, bit for bit.
``"kalman"``
    a steady-state Kalman filter per pose coordinate on ``[r, d]`` (pose and a constant bias rate)
    whose prediction uses what the controller knows it sent, ``r- = r_hat + tau (A^-1(r_hat) v +
    d_hat)`` (kernel :func:`etzd._core.estimators.kalman`); gains stated directly or from noise
    settings by :func:`kalman_gains`.
``"kalman-startup"``
    the same filter with time-varying gains: those of the least-squares fit to every measurement so
    far (the Kalman filter from a diffuse prior) until they fall to the steady-state ``g`` and ``g_d``
    (kernel :func:`etzd._core.estimators_startup.kalman_startup`): the bias is learnt from the first
    samples instead of at the steady rate ``g_d``.

What the filter assumes: the leg velocities ``v`` are the held command (plus, for the feed-forward
hold, the change of the preloaded leg rates since the last update), clipped at the speed limit; the
first-order hold's extrapolation is not modelled; the controller does not know what the channel
delivered (a delayed or lost update is predicted as if it had arrived), so what persists of the
difference goes into the bias ``d_hat``; and a bias that changes faster than the bias gain allows
is followed late.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._core import estimators as kernels
from ._core import estimators_startup as startup
from ._core import layout as L
from ._validate import non_negative_number, positive_number
from .errors import EtzdError
from .registry import Registry

__all__ = ["Estimator", "ESTIMATORS", "kalman_gains", "get_estimator", "REFRESH"]

#: The pose change (m / rad) after which the ``kalman`` estimator refactors ``A(r_hat)``.
REFRESH = 1e-3


@dataclass(frozen=True)
class _Kind:
    name: str
    description: str
    kernel: Any


ESTIMATORS: Registry[_Kind] = Registry("estimator")
ESTIMATORS.add("none", _Kind("none", "the measurement is the estimate", kernels.no_estimator))
ESTIMATORS.add(
    "kalman",
    _Kind("kalman", "steady-state Kalman filter on pose and bias, predicted with the sent command", kernels.kalman),
)
ESTIMATORS.add(
    "kalman-startup",
    _Kind(
        "kalman-startup",
        "the kalman filter, its gains the least-squares fit's until the steady ones",
        startup.kalman_startup,
    ),
)


@dataclass(frozen=True)
class Estimator:
    """An estimator of the pose for :func:`etzd.simulate`.

    Parameters
    ----------
    kind : {"none", "kalman", "kalman-startup"}
        A registered kind (:data:`ESTIMATORS`).
    gain : float
        ``g`` in (0, 1]: the share of the innovation ``y - r-`` added to the predicted pose each
        sample (1: the measurement itself).  Unused by ``"none"``.
    bias_gain : float
        ``g_d >= 0``: ``tau d_hat`` grows by ``g_d (y - r-)`` each sample (0: no bias state).  The
        filter's error dynamics ``[[1 - g, 1 - g], [-g_d, 1 - g_d]]`` are stable for
        ``0 < g < 2``, ``0 < g_d`` and ``2 g + g_d < 4`` (with ``g_d = 0`` the bias stays zero).
    refresh : float
        0: the prediction's ``A^-1(r_hat) v`` exactly at every sample.  Positive: linearised about
        the path (``etzd._core.estimators``), ``A`` refactored after a pose change of
        ``refresh`` (m / rad).
    """

    kind: str = "none"
    gain: float = 0.02
    bias_gain: float = 0.0
    refresh: float = REFRESH

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", ESTIMATORS.canonical(str(self.kind)))
        gain = positive_number("estimator gain", self.gain, maximum=1.0)
        bias = non_negative_number("estimator bias_gain", self.bias_gain)
        if 2.0 * gain + bias >= 4.0:
            raise EtzdError(f"estimator gains: 2 g + g_d = {2 * gain + bias:g} >= 4 makes the filter unstable")
        object.__setattr__(self, "gain", gain)
        object.__setattr__(self, "bias_gain", bias)
        object.__setattr__(self, "refresh", non_negative_number("estimator refresh", self.refresh, unit="m"))

    @property
    def active(self) -> bool:
        """Whether the loop calls the stage (``"none"`` is skipped)."""
        return self.kind != "none"

    @property
    def kernel(self) -> Any:
        return ESTIMATORS.get(self.kind).kernel

    @property
    def compiled(self) -> bool:
        return hasattr(self.kernel, "signatures") and hasattr(self.kernel, "py_func")

    def params(self, platform, tau: float, jacobian: int, actuator, twist: str, leg_rates, feedforward: bool):
        """The kernel's parameters (``layout.EST_*``): gains, limits, the path's leg rates.

        Parameters
        ----------
        platform : StewartPlatform
            The controller's geometry (its leg speed limit bounds the predicted rates).
        tau : float
            Control period, s.
        jacobian : int
            The law's Jacobian kind (``layout.JAC_*``).
        actuator : Actuator
            The hold (whether it enforces the limits).
        twist : str
            The sensor's twist mode (``"ideal"``: the filter's rate is not used by the trigger).
        leg_rates : ndarray, shape (N * 6,)
            The path's ``l_dot_d = A(r_d) r_d_dot``.
        feedforward : bool
            Whether the hold adds the path's leg rates to the held correction (the feed-forward hold).
            A hold with ``reports_rate`` (``etzd.feedforward``) reports what it applies instead.

        Returns
        -------
        ndarray, shape (EST_SIZE + N * 6,)
        """
        p = np.zeros(L.EST_SIZE)
        p[L.EST_GAIN], p[L.EST_BIAS_GAIN] = self.gain, self.bias_gain
        p[L.EST_MAX_SPEED] = platform.max_leg_speed if getattr(actuator, "limits", True) else np.inf
        p[L.EST_HAS_FF] = L.EST_FF_REPORTED if getattr(actuator, "reports_rate", False) else feedforward
        p[L.EST_REFRESH], p[L.EST_KIND], p[L.EST_TAU] = self.refresh, jacobian, tau
        p[L.EST_TWIST] = twist != "ideal"
        return np.concatenate([p, leg_rates])

    def new_state(self) -> np.ndarray:
        return np.zeros(L.ESS_SIZE)

    def as_dict(self) -> dict:
        if not self.active:
            return {"estimator": "none"}
        out = {"estimator": self.kind, "gain": self.gain, "bias_gain": self.bias_gain}
        if self.refresh != REFRESH:
            out["refresh"] = self.refresh
        return out


def get_estimator(estimator: str | Estimator | None) -> Estimator:
    """An :class:`Estimator` by kind name (default gains), passed through, or ``"none"`` for None."""
    if isinstance(estimator, Estimator):
        return estimator
    if estimator is None:
        return Estimator()
    if not isinstance(estimator, str):
        raise EtzdError(f"estimator: expected an Estimator, a kind name or None, got {estimator!r}")
    return Estimator(estimator)


def kalman_gains(measurement_std: float, process_std: float, bias_std: float = 0.0) -> tuple[float, float]:
    """Steady-state Kalman gains ``(g, g_d)`` of the per-coordinate model of the ``kalman`` estimator.

    Model per sample, state ``x = [r, b]`` with ``b = tau d``: ``r+ = r + b + w_r``, ``b+ = b + w_b``,
    ``y = r + n``; ``w_r ~ N(0, process_std^2)``, ``w_b ~ N(0, bias_std^2)``, ``n ~ N(0,
    measurement_std^2)``.  The gains solve the discrete Riccati equation (iterated to convergence).

    Parameters
    ----------
    measurement_std : float
        The sensor's noise, m or rad (> 0).
    process_std : float
        What the prediction misses per sample, m or rad (> 0).
    bias_std : float
        How much the bias ``tau d`` wanders per sample, m or rad (>= 0; 0: no bias state).

    Returns
    -------
    (float, float)
        ``g`` (on the pose) and ``g_d`` (on ``tau d``), for :class:`Estimator`.
    """
    r = positive_number("measurement_std", measurement_std) ** 2
    q_r = positive_number("process_std", process_std) ** 2
    q_b = non_negative_number("bias_std", bias_std) ** 2
    if q_b == 0.0:  # no bias state: the scalar filter, p = P- (steady) solves p^2 - q p - q r = 0
        p = 0.5 * (q_r + np.sqrt(q_r * q_r + 4.0 * q_r * r))
        return float(p / (p + r)), 0.0
    q = np.diag([q_r, q_b])
    F = np.array([[1.0, 1.0], [0.0, 1.0]])
    P = np.eye(2) * r
    gain = np.zeros(2)
    for _ in range(100_000):
        predicted = F @ P @ F.T + q
        new_gain = predicted[:, 0] / (predicted[0, 0] + r)
        P = predicted - np.outer(new_gain, predicted[0])
        if np.allclose(new_gain, gain, rtol=1e-12, atol=1e-15):
            break
        gain = new_gain
    return float(new_gain[0]), float(new_gain[1])
