"""The built-in rules: ZD's, ETZD's (eq. 4), the floor, send-on-delta, and the rules on the command."""

from __future__ import annotations

import numpy as np

from .._core import triggers as kernels
from .._validate import MAX_GAIN, non_negative_number, positive_number
from ._base import Trigger

__all__ = [
    "AlwaysTrigger",
    "LyapunovTrigger",
    "LyapunovFloorTrigger",
    "ThresholdTrigger",
    "RelativeTrigger",
    "MixedTrigger",
    "DynamicTrigger",
]


class AlwaysTrigger(Trigger):
    """Recompute at every sample: the periodic (ZD) update.

    Parameters
    ----------
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples (:class:`Trigger`).
    """

    name = "always"
    continuous = True
    kernel = kernels.always

    def __init__(self, min_interval: int = 1, max_interval: int = 0) -> None:
        self.params = np.zeros(1)
        self.set_intervals(min_interval, max_interval)


class LyapunovTrigger(Trigger):
    """The paper's trigger (eq. 4): ``J = V_dot + gamma V > 0``, ``V = e.e / 2``, ``V_dot = e.e_dot``.

    Parameters
    ----------
    gamma : float
        ``gamma > 0``, 1/s.  Larger values trigger more often.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples (:class:`Trigger`).
    """

    name = "lyapunov"
    continuous = True
    kernel = kernels.lyapunov

    def __init__(self, gamma: float, min_interval: int = 1, max_interval: int = 0) -> None:
        self.gamma = positive_number("gamma", gamma, maximum=MAX_GAIN, unit="1/s")
        self.params = np.array([self.gamma])
        self.set_intervals(min_interval, max_interval)

    def describe(self) -> str:
        return f"J = V_dot + {self.gamma:g} V > 0"

    def rule_params(self) -> dict:
        return {"gamma": self.gamma}


class LyapunovFloorTrigger(Trigger):
    """Eq. (4) with an absolute floor: ``J = min(V_dot + gamma V, |e|_inf - epsilon)``.

    No update while ``|e|_inf <= epsilon`` (eq. 4's updates of a small, shrinking error are
    skipped); above the floor, eq. (4) decides.  Source: eq. (4) of the paper, the floor the
    project's.  Per sample: eq. (4) and 6 comparisons.

    Parameters
    ----------
    gamma : float
        ``gamma > 0``, 1/s.
    epsilon : float
        The floor on ``|e|_inf``, ``>= 0`` (m and rad alike).
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "lyapunov-floor"
    continuous = True
    kernel = kernels.lyapunov_floor

    def __init__(self, gamma: float, epsilon: float, min_interval: int = 1, max_interval: int = 0) -> None:
        self.gamma = positive_number("gamma", gamma, maximum=MAX_GAIN, unit="1/s")
        self.epsilon = non_negative_number("epsilon", epsilon)
        self.params = np.array([self.gamma, self.epsilon])
        self.set_intervals(min_interval, max_interval)

    def describe(self) -> str:
        return f"V_dot + {self.gamma:g} V > 0 and |e| > {self.epsilon:g}"

    def rule_params(self) -> dict:
        return {"gamma": self.gamma, "epsilon": self.epsilon}


class ThresholdTrigger(Trigger):
    """Send-on-delta (Miskowicz 2006): ``J = |e|_inf - epsilon``, an update when ``|e|_inf > epsilon``.

    Per sample: 6 comparisons.  Between updates the error grows by at most one period's change
    past ``epsilon`` (noise-free).

    Parameters
    ----------
    epsilon : float
        The band on ``|e|_inf``, ``> 0`` (m and rad alike).
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "threshold"
    continuous = True
    kernel = kernels.threshold

    def __init__(self, epsilon: float, min_interval: int = 1, max_interval: int = 0) -> None:
        self.epsilon = positive_number("epsilon", epsilon)
        self.params = np.array([self.epsilon])
        self.set_intervals(min_interval, max_interval)

    def describe(self) -> str:
        return f"|e| > {self.epsilon:g}"

    def rule_params(self) -> dict:
        return {"epsilon": self.epsilon}


class MixedTrigger(Trigger):
    """Mixed (Donkers & Heemels 2012): ``J = |u_held - u_new|_inf - sigma |u_new|_inf - delta``.

    An update when the held command is further from the law's than ``sigma`` of its size plus
    ``delta``.  Needs the law's command at every sample (a Jacobian and the law per sample).

    Parameters
    ----------
    sigma : float
        Relative band, ``>= 0``.
    delta : float
        Absolute band, m/s, ``>= 0``.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "mixed"
    kernel = kernels.mixed
    needs_command = True

    def __init__(self, sigma: float, delta: float, min_interval: int = 1, max_interval: int = 0) -> None:
        self.sigma = non_negative_number("sigma", sigma)
        self.delta = non_negative_number("delta", delta)
        self.params = np.array([self.sigma, self.delta])
        self.set_intervals(min_interval, max_interval)

    def describe(self) -> str:
        return f"|u_held - u_new| > {self.sigma:g} |u_new| + {self.delta:g}"

    def rule_params(self) -> dict:
        return {"sigma": self.sigma, "delta": self.delta}


class RelativeTrigger(MixedTrigger):
    """Relative (Tabuada 2007): ``J = |u_held - u_new|_inf - sigma |u_new|_inf`` (mixed, ``delta = 0``).

    Needs the law's command at every sample (a Jacobian and the law per sample).

    Parameters
    ----------
    sigma : float
        Relative band, ``> 0``.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "relative"

    def __init__(self, sigma: float, min_interval: int = 1, max_interval: int = 0) -> None:
        super().__init__(positive_number("sigma", sigma), 0.0, min_interval, max_interval)

    def describe(self) -> str:
        return f"|u_held - u_new| > {self.sigma:g} |u_new|"

    def rule_params(self) -> dict:
        return {"sigma": self.sigma}


class DynamicTrigger(Trigger):
    """Dynamic (Girard 2015): the mixed rule with an internal filter state ``eta`` (``state[0]``).

    With the static margin ``g_k = sigma |u_new|_inf + delta - |u_held - u_new|_inf`` (>= 0 while
    the mixed rule holds), ``eta_dot = -beta eta + g`` is integrated exactly over each period with
    ``g`` held at its value after the previous sample's decision (its gap zero when that sample
    updated)::

        eta_k = a eta_(k-1) + b g_(k-1),  a = exp(-beta tau),  b = (1 - a) / beta  (tau if beta = 0)
        eta_0 = eta0;   J_k = -(eta_k + theta g_k):  an update when eta_k + theta g_k < 0.

    ``eta`` banks the margin left unused, so the held command may stray past the mixed band for a
    while: fewer updates than :class:`MixedTrigger` with the same bands.  Per sample: a Jacobian,
    the law and one ``exp``.

    Parameters
    ----------
    sigma, delta : float
        The mixed rule's bands, ``>= 0`` (delta in m/s).
    beta : float
        Filter rate, 1/s, ``>= 0``.
    theta : float
        Weight of the static margin, ``> 0``.
    eta0 : float
        ``eta`` at ``t = 0``, m/s, ``>= 0``.
    min_interval, max_interval : int
        Zeno guard and heartbeat, samples.
    """

    name = "dynamic"
    kernel = kernels.dynamic
    needs_command = True
    state_size = 3

    def __init__(
        self,
        sigma: float,
        delta: float,
        beta: float,
        theta: float,
        eta0: float = 0.0,
        min_interval: int = 1,
        max_interval: int = 0,
    ) -> None:
        self.sigma = non_negative_number("sigma", sigma)
        self.delta = non_negative_number("delta", delta)
        self.beta = non_negative_number("beta", beta)
        self.theta = positive_number("theta", theta)
        self.eta0 = non_negative_number("eta0", eta0)
        self.params = np.array([self.sigma, self.delta, self.beta, self.theta, self.eta0])
        self.set_intervals(min_interval, max_interval)

    def describe(self) -> str:
        return f"eta + {self.theta:g} ({self.sigma:g} |u_new| + {self.delta:g} - |u_held - u_new|) < 0"

    def rule_params(self) -> dict:
        return {"sigma": self.sigma, "delta": self.delta, "beta": self.beta, "theta": self.theta, "eta0": self.eta0}
