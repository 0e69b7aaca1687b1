"""ZD and ETZD velocity controllers (eq. 2 and eq. 4-5) and their event triggers.

Both controllers apply the same law, the ZD design formula ``e_dot = -lambda e``
mapped to the legs through the Jacobian (eq. 2)::

    u = A(r) (r_d_dot + lambda (r_d - r_a))

and differ only in *when* they recompute it, decided by a :class:`Trigger`:
an event function ``J(k, e, e_dot)``; the input is recomputed when ``J > 0``
and at the first sample (no earlier input exists), and held otherwise.

* :class:`AlwaysTrigger` -- ``J = 1``: recompute at every sample (ZD).
* :class:`LyapunovTrigger` -- ``J = V_dot + gamma V`` with ``V = e.e / 2``,
  ``V_dot = e.e_dot`` (eq. 4): the ETZD controller of eq. (5).

A trigger's ``kernel(params, state, k, sig) -> J`` is the first stage of the loop.  ``sig``
(layout ``etzd._core.layout.SIG_*``) holds the error and its rate, the measured pose and twist,
the held command, the leg lengths, the desired pose and twist, ``t_k``, ``tau`` and the samples
since the last update; and, when the trigger sets ``needs_command = True``, the command the law
gives at this sample (``SIG_U_NEW``) -- which costs a Jacobian at every sample: such a trigger
saves transmissions, not computation.  The kernel is a numba function compiled with
:data:`etzd._core.jit.TRIGGER_SIG` (the loop is then compiled) or a plain Python function of the
same arguments (the same loop then runs uncompiled).  ``state`` is a float array the trigger may
use as memory; it is zeroed by :meth:`Controller.reset` and before every run.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from . import defaults
from ._core import layout as L
from ._core import triggers as kernels
from ._core.loop import law_into
from ._validate import positive_number
from .errors import EtzdError
from .registry import Registry

__all__ = [
    "signals",
    "TRIGGERS",
    "Trigger",
    "AlwaysTrigger",
    "LyapunovTrigger",
    "Controller",
    "ZD",
    "ETZD",
    "CONTROLLERS",
]


always_kernel = kernels.always
lyapunov_kernel = kernels.lyapunov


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
    ``state_size``, ``needs_command`` (the kernel reads ``SIG_U_NEW``), ``min_interval``
    (at least this many samples between updates, a Zeno guard; 1: none) and
    ``max_interval`` (an update at least every this many samples, a heartbeat; 0: none).
    """

    name: str = "trigger"
    kernel: Callable = always_kernel
    state_size: int = 1
    needs_command: bool = False
    min_interval: int = 1
    max_interval: int = 0

    def __init__(self) -> None:
        self.params = np.zeros(1)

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
        """A zeroed state vector for one run."""
        return np.zeros(max(int(self.state_size), 1))

    def value(self, state: np.ndarray, k: int, sig: np.ndarray) -> float:
        """Evaluate the event function once (outside the simulation loop) on a ``sig`` vector."""
        return float(self.kernel_function(self.params, state, int(k), np.ascontiguousarray(sig, dtype=float)))

    def describe(self) -> str:
        return self.name

    def as_dict(self) -> dict:
        return {"trigger": self.name}


class AlwaysTrigger(Trigger):
    """Recompute at every sample: the periodic (ZD) update."""

    name = "always"
    kernel = always_kernel


class LyapunovTrigger(Trigger):
    """The paper's trigger (eq. 4): ``J = V_dot + gamma V > 0``.

    Parameters
    ----------
    gamma : float
        ``gamma > 0``, 1/s.  Larger values trigger more often.
    """

    name = "lyapunov"
    kernel = lyapunov_kernel

    def __init__(self, gamma: float) -> None:
        self.gamma = positive_number("gamma", gamma)
        self.params = np.array([self.gamma])

    def describe(self) -> str:
        return f"J = V_dot + {self.gamma:g} V > 0"

    def as_dict(self) -> dict:
        return {"trigger": self.name, "gamma": self.gamma}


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
        self.lam = positive_number("lambda", lam)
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
        since, trig = self._since, self.trigger
        fire = k == 0 or (J > 0 and since >= trig.min_interval) or (0 < trig.max_interval <= since)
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
    """The ZD controller (eq. 2): the input is recomputed at every sample."""

    name = "ZD"

    def __init__(self, lam: float) -> None:
        super().__init__(lam, AlwaysTrigger())

    def __repr__(self) -> str:
        return f"ZD(lam={self.lam:g})"


class ETZD(Controller):
    """The ETZD controller (eq. 5): recomputed only when ``J = V_dot + gamma V > 0``."""

    name = "ETZD"

    def __init__(self, lam: float, gamma: float) -> None:
        super().__init__(lam, LyapunovTrigger(gamma))

    @property
    def gamma(self) -> float:
        return self.trigger.gamma

    @property
    def label(self) -> str:
        return f"ETZD (λ={self.lam:g}, γ={self.gamma:g})"

    def __repr__(self) -> str:
        return f"ETZD(lam={self.lam:g}, gamma={self.gamma:g})"


TRIGGERS: Registry = Registry("trigger")
TRIGGERS.add("always", AlwaysTrigger, "J = 1: every sample (ZD)")
TRIGGERS.add("lyapunov", LyapunovTrigger, "J = V_dot + gamma V (eq. 4)")

CONTROLLERS: Registry = Registry("controller")
CONTROLLERS.add("zd", ZD, "ZD (eq. 2): the command recomputed at every sample")
CONTROLLERS.add("etzd", ETZD, "ETZD (eq. 4-5): recomputed when J = V_dot + gamma V > 0")
