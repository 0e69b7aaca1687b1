"""Controllers: the ZD law (eq. 2) recomputed when an event trigger (:mod:`etzd.triggers`) fires.

Every controller applies the same law, the ZD design formula ``e_dot = -lambda e`` mapped to the
legs through the Jacobian (eq. 2)::

    u = A(r) (r_d_dot + lambda (r_d - r_a))

and differs only in *when* it recomputes it, decided by its :class:`etzd.Trigger`; the input is
recomputed when ``J > 0`` and at the first sample (no earlier input exists), and held otherwise.
Registered (``CONTROLLERS``; factory ``(lam, **params)``, every one also taking
``min_interval`` and ``max_interval``, samples):

* ``zd`` -- :class:`ZD`: every sample;
* ``etzd`` -- :class:`ETZD` (``gamma``): eq. (4-5);
* ``etzd-floor`` -- :class:`ETZDFloor` (``gamma``, ``epsilon``): eq. (4) above a floor on ``|e|``;
* ``threshold`` -- :class:`ThresholdZD` (``epsilon``): send-on-delta on ``|e|``;
* ``relative`` -- :class:`RelativeZD` (``sigma``), ``mixed`` -- :class:`MixedZD` (``sigma``,
  ``delta``), ``dynamic`` -- :class:`DynamicZD` (``sigma``, ``delta``, ``beta``, ``theta``,
  ``eta0``): rules on the held command against the law's.
"""

from __future__ import annotations

import math

import numpy as np

from ._core import layout as L
from ._core.loop import fires, law_into
from ._validate import MAX_GAIN, positive_number
from .errors import EtzdError
from .registry import Registry
from .triggers import (
    AlwaysTrigger,
    DynamicTrigger,
    LyapunovFloorTrigger,
    LyapunovTrigger,
    MixedTrigger,
    RelativeTrigger,
    ThresholdTrigger,
    Trigger,
    signals,
)

__all__ = [
    "Controller",
    "ZD",
    "ETZD",
    "ETZDFloor",
    "ThresholdZD",
    "RelativeZD",
    "MixedZD",
    "DynamicZD",
    "CONTROLLERS",
]


class Controller:
    """The ZD velocity law (eq. 2) recomputed when its trigger fires.

    Parameters
    ----------
    lam : float
        ``lambda > 0``, the ZD convergence rate, 1/s.
    trigger : Trigger
        Decides when the input is recomputed; :class:`AlwaysTrigger` gives ZD.
    """

    name = "controller"

    def __init__(self, lam: float, trigger: Trigger) -> None:
        self.lam = positive_number("lambda", lam, maximum=MAX_GAIN, unit="1/s")
        if not isinstance(trigger, Trigger):
            raise EtzdError(f"trigger: expected an etzd Trigger, got {trigger!r}")
        self.trigger = trigger
        self.reset()

    def reset(self) -> None:
        """Forget the held input and the trigger's memory (before a new run)."""
        self.u = np.zeros(6)
        self.state = self.trigger.new_state()
        self.last_J = math.nan
        self._since = 0

    def step(self, k: int, e, e_dot, twist_desired, jacobian, pose=None, twist=None) -> tuple[np.ndarray, bool]:
        """One control sample outside the simulator (e.g. on hardware): the loop's steps 2-3.

        Parameters
        ----------
        k : int
            Sample index (the input is always computed at ``k = 0``).
        e, e_dot : array_like, shape (6,)
            Measured pose error ``r_d - r_a`` and its rate.
        twist_desired : array_like, shape (6,)
            ``r_d_dot`` at this sample.
        jacobian : array_like (6, 6) or callable
            ``A`` at the measured pose, or a function returning it, called only when the
            input is recomputed (or at every sample for a trigger that ``needs_command``).
        pose, twist : array_like, shape (6,), optional
            The measured pose and twist, for triggers that read them.

        Returns
        -------
        u : ndarray, shape (6,)
            Leg velocities to hold until the next sample, m/s.
        recomputed : bool
        """
        e = np.ascontiguousarray(e, dtype=float)
        twist_desired = np.ascontiguousarray(twist_desired, dtype=float)
        sig = signals(
            since=self._since, e=e, e_dot=e_dot, twist_desired=twist_desired, u_held=self.u, pose=pose, twist=twist
        )
        u_new = None
        if self.trigger.needs_command:
            u_new = self._command(jacobian, twist_desired, e)
            sig[L.SIG_U_NEW : L.SIG_U_NEW + 6] = u_new
        J = self.trigger.value(self.state, k, sig)
        self.last_J = J
        trig = self.trigger
        fire = fires.py_func(k, J, self._since, trig.min_interval, trig.max_interval)
        if not fire:
            self._since += 1
            return self.u.copy(), False
        self.u = self._command(jacobian, twist_desired, e) if u_new is None else u_new
        self._since = 1
        return self.u.copy(), True

    def _command(self, jacobian, twist_desired: np.ndarray, e: np.ndarray) -> np.ndarray:
        A = np.ascontiguousarray(jacobian() if callable(jacobian) else jacobian, dtype=float)
        u = np.empty(6)
        law_into(A, twist_desired, e, self.lam, u)
        return u

    @property
    def label(self) -> str:
        return f"{self.name} (λ={self.lam:g})"

    def as_dict(self) -> dict:
        return {"controller": self.name, "lambda": self.lam, **self.trigger.as_dict()}

    def __repr__(self) -> str:
        return f"{type(self).__name__}(lam={self.lam:g}, trigger={self.trigger.describe()!r})"


class ZD(Controller):
    """The ZD controller (eq. 2): the input is recomputed at every sample (or every ``min_interval``).

    Parameters
    ----------
    lam : float
        ``lambda > 0``, the ZD convergence rate, 1/s.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples (:class:`etzd.Trigger`).
    """

    name = "ZD"

    def __init__(self, lam: float, min_interval: int = 1, max_interval: int = 0) -> None:
        super().__init__(lam, AlwaysTrigger(min_interval, max_interval))

    def __repr__(self) -> str:
        return f"ZD(lam={self.lam:g})"


class ETZD(Controller):
    """The ETZD controller (eq. 5): recomputed only when ``J = V_dot + gamma V > 0``.

    Parameters
    ----------
    lam : float
        ``lambda > 0``, the ZD convergence rate, 1/s.
    gamma : float
        ``gamma > 0``, the trigger's parameter (eq. 4), 1/s.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples (:class:`etzd.Trigger`).
    """

    name = "ETZD"

    def __init__(self, lam: float, gamma: float, min_interval: int = 1, max_interval: int = 0) -> None:
        super().__init__(lam, LyapunovTrigger(gamma, min_interval, max_interval))

    @property
    def gamma(self) -> float:
        return self.trigger.gamma

    @property
    def label(self) -> str:
        return f"ETZD (λ={self.lam:g}, γ={self.gamma:g})"

    def __repr__(self) -> str:
        return f"ETZD(lam={self.lam:g}, gamma={self.gamma:g})"


class _RuleController(Controller):
    """The ZD law behind one of the further triggers; its label names the rule's parameters."""

    @property
    def label(self) -> str:
        values = ", ".join(f"{k}={v:g}" for k, v in self.trigger.rule_params().items())
        return f"{self.name} (λ={self.lam:g}, {values})"

    def __repr__(self) -> str:
        values = ", ".join(f"{k}={v:g}" for k, v in self.trigger.rule_params().items())
        return f"{type(self).__name__}(lam={self.lam:g}, {values})"


class ETZDFloor(_RuleController):
    """ETZD with a floor: eq. (4-5), and no update while ``|e|_inf <= epsilon`` (:class:`LyapunovFloorTrigger`).

    Parameters
    ----------
    lam : float
        ``lambda > 0``, 1/s.
    gamma : float
        ``gamma > 0``, 1/s.
    epsilon : float
        The floor on ``|e|_inf``, ``>= 0`` (m and rad alike).
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "ETZD-floor"

    def __init__(self, lam: float, gamma: float, epsilon: float, min_interval: int = 1, max_interval: int = 0):
        super().__init__(lam, LyapunovFloorTrigger(gamma, epsilon, min_interval, max_interval))


class ThresholdZD(_RuleController):
    """ZD law, send-on-delta: an update when ``|e|_inf > epsilon`` (:class:`ThresholdTrigger`).

    Parameters
    ----------
    lam : float
        ``lambda > 0``, 1/s.
    epsilon : float
        The band on ``|e|_inf``, ``> 0`` (m and rad alike).
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "threshold"

    def __init__(self, lam: float, epsilon: float = 2e-6, min_interval: int = 1, max_interval: int = 0):
        super().__init__(lam, ThresholdTrigger(epsilon, min_interval, max_interval))


class RelativeZD(_RuleController):
    """ZD law, relative rule: ``|u_held - u_new|_inf > sigma |u_new|_inf`` (:class:`RelativeTrigger`).

    Parameters
    ----------
    lam : float
        ``lambda > 0``, 1/s.
    sigma : float
        Relative band, ``> 0``.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "relative"

    def __init__(self, lam: float, sigma: float = 0.05, min_interval: int = 1, max_interval: int = 0):
        super().__init__(lam, RelativeTrigger(sigma, min_interval, max_interval))


class MixedZD(_RuleController):
    """ZD law, mixed rule: ``|u_held - u_new|_inf > sigma |u_new|_inf + delta`` (:class:`MixedTrigger`).

    Parameters
    ----------
    lam : float
        ``lambda > 0``, 1/s.
    sigma : float
        Relative band, ``>= 0``.
    delta : float
        Absolute band, m/s, ``>= 0``.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "mixed"

    def __init__(
        self, lam: float, sigma: float = 0.05, delta: float = 1e-4, min_interval: int = 1, max_interval: int = 0
    ):
        super().__init__(lam, MixedTrigger(sigma, delta, min_interval, max_interval))


class DynamicZD(_RuleController):
    """ZD law, dynamic mixed rule with a filter state (:class:`DynamicTrigger`).

    Parameters
    ----------
    lam : float
        ``lambda > 0``, 1/s.
    sigma, delta : float
        The mixed rule's bands, ``>= 0`` (delta in m/s).
    beta : float
        Filter rate, 1/s, ``>= 0``.
    theta : float
        Weight of the static margin, ``> 0``.
    eta0 : float
        The filter state at ``t = 0``, m/s, ``>= 0``.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "dynamic"

    def __init__(
        self,
        lam: float,
        sigma: float = 0.05,
        delta: float = 1e-4,
        beta: float = 100.0,
        theta: float = 1.0,
        eta0: float = 0.0,
        min_interval: int = 1,
        max_interval: int = 0,
    ):
        super().__init__(lam, DynamicTrigger(sigma, delta, beta, theta, eta0, min_interval, max_interval))


CONTROLLERS: Registry = Registry("controller")
CONTROLLERS.add("zd", ZD, "ZD (eq. 2): the command recomputed at every sample")
CONTROLLERS.add("etzd", ETZD, "ETZD (eq. 4-5): recomputed when J = V_dot + gamma V > 0")
CONTROLLERS.add("etzd-floor", ETZDFloor, "ETZD, and no update while |e|_inf <= epsilon")
CONTROLLERS.add("threshold", ThresholdZD, "send-on-delta: recomputed when |e|_inf > epsilon")
CONTROLLERS.add("relative", RelativeZD, "recomputed when |u_held - u_new| > sigma |u_new|")
CONTROLLERS.add("mixed", MixedZD, "recomputed when |u_held - u_new| > sigma |u_new| + delta")
CONTROLLERS.add("dynamic", DynamicZD, "dynamic mixed rule with a filter state (Girard 2015)")
