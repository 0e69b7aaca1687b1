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

A trigger's ``kernel(params, state, k, e, e_dot) -> J`` is a numba function
compiled with :data:`etzd._core.jit.TRIGGER_SIG` (the simulation loop is then
compiled) or a plain Python function of the same arguments (the same loop
then runs uncompiled).  ``state`` is a float array the trigger may use as
memory; it is zeroed by :meth:`Controller.reset` and before every run.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._core.jit import TRIGGER_SIG, njit
from ._validate import positive_number
from .errors import EtzdError

__all__ = ["Trigger", "AlwaysTrigger", "LyapunovTrigger", "Controller", "ZD", "ETZD", "CONTROLLERS"]


@njit(TRIGGER_SIG)
def always_kernel(params, state, k, e, e_dot):
    """``J = 1``: every sample is an event."""
    return 1.0


@njit(TRIGGER_SIG)
def lyapunov_kernel(params, state, k, e, e_dot):
    """``J = V_dot + gamma V``, ``V = e.e / 2``, ``V_dot = e.e_dot`` (eq. 4); ``params = [gamma]``."""
    v = 0.0
    v_dot = 0.0
    for i in range(e.shape[0]):
        v += e[i] * e[i]
        v_dot += e[i] * e_dot[i]
    return v_dot + params[0] * 0.5 * v


class Trigger:
    """An event trigger: ``kernel(params, state, k, e, e_dot) -> J``; an event when ``J > 0``.

    Subclasses set ``name``, ``kernel``, and ``params`` (float array) and may
    set ``state_size``.
    """

    name: str = "trigger"
    kernel: Callable = always_kernel
    state_size: int = 1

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

    def value(self, state: np.ndarray, k: int, e, e_dot) -> float:
        """Evaluate the event function once (outside the simulation loop)."""
        e = np.ascontiguousarray(e, dtype=float)
        e_dot = np.ascontiguousarray(e_dot, dtype=float)
        return float(self.kernel_function(self.params, state, int(k), e, e_dot))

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

    def step(self, k: int, e, e_dot, twist_desired, jacobian) -> tuple[np.ndarray, bool]:
        """One control sample outside the simulator (e.g. on hardware).

        Parameters
        ----------
        k : int
            Sample index (the input is always computed at ``k = 0``).
        e, e_dot : array_like, shape (6,)
            Measured pose error ``r_d - r_a`` and its rate.
        twist_desired : array_like, shape (6,)
            ``r_d_dot`` at this sample.
        jacobian : array_like (6, 6) or callable
            ``A`` at the measured pose, or a function returning it, called only
            when the input is recomputed.

        Returns
        -------
        u : ndarray, shape (6,)
            Leg velocities to hold until the next sample, m/s.
        recomputed : bool
        """
        e = np.ascontiguousarray(e, dtype=float)
        J = self.trigger.value(self.state, k, e, e_dot)
        self.last_J = J
        if not (k == 0 or J > 0):
            return self.u.copy(), False
        A = np.asarray(jacobian() if callable(jacobian) else jacobian, dtype=float)
        self.u = A @ (np.asarray(twist_desired, dtype=float) + self.lam * e)
        return self.u.copy(), True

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


CONTROLLERS = {"zd": ZD, "etzd": ETZD}
