"""Event triggers: when the ZD law's command is recomputed and transmitted.

A trigger's ``kernel(params, state, k, sig) -> J`` is the first stage of the loop; the command is
recomputed and transmitted at ``k = 0``, and when ``J > 0`` once at least ``min_interval`` samples
passed since the last update (a Zeno guard; 1: none), and whenever ``max_interval`` samples passed
(a heartbeat; 0: none).  Both bounds are arguments of every trigger (and of every controller).
``sig`` (layout ``etzd._core.layout.SIG_*``) holds the error and its rate, the measured pose and
twist, the held command, the leg lengths, the desired pose and twist, ``t_k``, ``tau`` and the
samples since the last update; and, when the trigger sets ``needs_command = True``, the command the
law gives at this sample (``SIG_U_NEW``) -- which costs a Jacobian and the law at every sample: such
a trigger saves transmissions, not computation.  The kernel is a numba function compiled with
``etzd._core.jit.TRIGGER_SIG`` (the loop is then compiled) or a plain Python function of the
same arguments (the same loop then runs uncompiled).  ``state`` is a float array the trigger may
use as memory; it is zeroed by :meth:`etzd.Controller.reset` and before every run.

Norms are infinity norms: ``|e|`` is the largest of the six error components (m and rad mixed,
as MAPE and MAOE are), ``|u|`` the fastest leg (m/s).  Built-in rules (registered, each with the ZD law,
in the one rule registry :data:`etzd.CONTROLLERS`), with what a
sample costs besides measuring:

==================  ===================================================  ===========================
``always``          ``J = 1`` (ZD, eq. 2)                                law every sample
``lyapunov``        ``J = V_dot + gamma V`` (eq. 4, ETZD eq. 5)          12 multiply-adds
``lyapunov-floor``  ``min(V_dot + gamma V, |e| - epsilon)``              eq. 4 + 6 comparisons
``threshold``       ``|e| - epsilon`` (send-on-delta, Miskowicz 2006)    6 comparisons
``relative``        ``|u_held - u_new| - sigma |u_new|`` (Tabuada 2007)  Jacobian + law every sample
``mixed``           ``... - sigma |u_new| - delta`` (Donkers, Heemels)   Jacobian + law every sample
``dynamic``         mixed with a filter state (Girard 2015)              Jacobian + law + one exp
==================  ===================================================  ===========================
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from . import defaults
from ._core import layout as L
from ._core import triggers as kernels
from ._validate import MAX_GAIN, MAX_SAMPLES, integer, non_negative_number, positive_number, whole_number
from .errors import EtzdError

__all__ = [
    "signals",
    "Trigger",
    "AlwaysTrigger",
    "LyapunovTrigger",
    "LyapunovFloorTrigger",
    "ThresholdTrigger",
    "RelativeTrigger",
    "MixedTrigger",
    "DynamicTrigger",
]

#: Largest state vector a trigger may ask for, floats (8 MB): far above any rule's memory.
MAX_STATE_SIZE = 10**6

_SIGNAL_SLOTS = {
    "e": L.SIG_E,
    "e_dot": L.SIG_E_DOT,
    "pose": L.SIG_POSE,
    "twist": L.SIG_TWIST,
    "u_held": L.SIG_U_HELD,
    "u_new": L.SIG_U_NEW,
    "leg_lengths": L.SIG_LENGTHS,
    "pose_desired": L.SIG_POSE_D,
    "twist_desired": L.SIG_TWIST_D,
}


def signals(t: float = 0.0, tau: float = defaults.TAU, since: int = 0, **parts) -> np.ndarray:
    """A ``sig`` vector (what a trigger or an actuator sees at one sample) from named parts.

    Parameters
    ----------
    t, tau : float
        ``t_k`` and the control period, s.
    since : int
        Samples since the last update.
    **parts : array_like, shape (6,)
        Any of ``e``, ``e_dot``, ``pose``, ``twist``, ``u_held``, ``u_new``, ``leg_lengths``,
        ``pose_desired``, ``twist_desired``; zero when omitted.

    Returns
    -------
    ndarray, shape (etzd._core.layout.SIG_SIZE,)
    """
    sig = np.zeros(L.SIG_SIZE)
    for name, value in parts.items():
        if name not in _SIGNAL_SLOTS:
            raise EtzdError(f"signals: unknown part {name!r} (known: {', '.join(_SIGNAL_SLOTS)})")
        if value is not None:
            offset = _SIGNAL_SLOTS[name]
            sig[offset : offset + 6] = np.broadcast_to(np.asarray(value, dtype=float), (6,))
    sig[L.SIG_T], sig[L.SIG_TAU], sig[L.SIG_SINCE] = t, tau, since
    return sig


class Trigger:
    """An event trigger: ``kernel(params, state, k, sig) -> J``; an event when ``J > 0``.

    Subclasses set ``name``, ``kernel``, and ``params`` (float array) and may set
    ``state_size``, ``needs_command`` (the kernel reads ``SIG_U_NEW``), ``continuous`` (the rule
    is a function of ``e`` and ``e_dot`` at any time, so :func:`etzd.simulate_continuous` can run
    it as an event of continuous time), ``min_interval``
    (at least this many samples between updates, a Zeno guard; 1: none) and
    ``max_interval`` (an update at least every this many samples, a heartbeat; 0: none);
    :meth:`set_intervals` validates the last two.
    """

    name: str = "trigger"
    kernel: Callable = kernels.always
    state_size: int = 1
    needs_command: bool = False
    continuous: bool = False
    min_interval: int = 1
    max_interval: int = 0

    def __init__(self) -> None:
        self.params = np.zeros(1)

    def set_intervals(self, min_interval: int = 1, max_interval: int = 0) -> None:
        """Set the Zeno guard and the heartbeat.

        Parameters
        ----------
        min_interval : int
            At least this many samples between two updates, ``>= 1`` (1: no guard).
        max_interval : int
            An update at least every this many samples, ``>= 0`` (0: no heartbeat).

        Raises
        ------
        EtzdError
            For a bound that is not a whole number in range (at most the sample limit), or a
            ``min_interval`` above a non-zero ``max_interval`` (no run can keep both).
        """
        self.min_interval = whole_number("min_interval", min_interval, 1, MAX_SAMPLES)
        self.max_interval = whole_number("max_interval", max_interval, 0, MAX_SAMPLES)
        if self.max_interval and self.min_interval > self.max_interval:
            raise EtzdError(
                f"min_interval {self.min_interval} is above max_interval {self.max_interval}: no run can keep "
                f"at least {self.min_interval} samples between updates and update every {self.max_interval}"
            )

    @property
    def kernel_function(self) -> Callable:
        """The kernel as a plain function (unbound, even when set as a class attribute)."""
        return getattr(self.kernel, "__func__", self.kernel)

    @property
    def compiled(self) -> bool:
        """Whether the kernel is a numba function (the loop can then be compiled)."""
        kernel = self.kernel_function
        return hasattr(kernel, "signatures") and hasattr(kernel, "py_func")

    def new_state(self) -> np.ndarray:
        """A zeroed state vector for one run.

        Returns
        -------
        ndarray, shape (max(state_size, 1),)

        Raises
        ------
        EtzdError
            ``state_size`` is not a whole number of at most ``MAX_STATE_SIZE`` (checked before
            anything is allocated).
        """
        size = integer(f"{type(self).__name__}.state_size", self.state_size, minimum=0, maximum=MAX_STATE_SIZE)
        return np.zeros(max(size, 1))

    def value(self, state: np.ndarray, k: int, sig: np.ndarray) -> float:
        """Evaluate the event function once (outside the simulation loop) on a ``sig`` vector.

        Parameters
        ----------
        state : ndarray
            The trigger's memory (:meth:`new_state`); the kernel may update it.
        k : int
            Sample index.
        sig : array_like, shape (SIG_SIZE,)
            What the loop sees at this sample (:func:`etzd.signals`).

        Returns
        -------
        float
            ``J``; an update when ``J > 0``.
        """
        return float(self.kernel_function(self.params, state, int(k), np.ascontiguousarray(sig, dtype=float)))

    def describe(self) -> str:
        return self.name

    def rule_params(self) -> dict:
        """The rule's parameters by name (``as_dict`` and the labels).

        Returns
        -------
        dict of str to float
        """
        return {}

    def as_dict(self) -> dict:
        out = {"trigger": self.name, **self.rule_params()}
        if self.min_interval != 1:  # the bounds are left out at their defaults (identities unchanged)
            out["min_interval"] = self.min_interval
        if self.max_interval != 0:
            out["max_interval"] = self.max_interval
        return out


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
