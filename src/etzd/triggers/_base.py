"""The trigger stage's base class and the ``sig`` vector a rule reads (the package's docstring has the rules)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .. import defaults
from .._core import layout as L
from .._core import triggers as kernels
from .._validate import MAX_SAMPLES, integer, whole_number
from ..errors import EtzdError

__all__ = ["signals", "Trigger", "MAX_STATE_SIZE"]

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
    "integral": L.SIG_INTEGRAL,
    "believed": L.SIG_BELIEVED,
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
        ``pose_desired``, ``twist_desired``, ``integral`` (the law's integral of the error),
        ``believed`` (what a hold reports it applies); zero when omitted.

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
