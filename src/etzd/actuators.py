"""Actuators: what the legs do with the last transmitted command over one control period.

The actuator is the second stage of the loop, between the trigger (which decides whether a new
command is transmitted) and the plant.  Its kernel::

    flags = kernel(params, state, k, sig, command, fresh, applied)

gets the signals of the sample (``sig``, layout ``etzd._core.layout.SIG_*``), the transmitted
command (``command``, 6; ``fresh`` when it was transmitted at this sample) and writes into
``applied`` (6) the leg velocities over ``[t_k, t_k + tau)``.  It returns ``FLAG_*`` bits
(speed saturated, stroke limit reached) or a negative number on failure.  ``state`` is its
memory (a delay line, the last update's time, ...), zeroed before every run.

The built-in :class:`Hold` is the paper's zero-order hold with the platform's speed and stroke
limits enforced (on by default; ``Hold(limits=False)`` is the ideal hold).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._core import actuators as kernels
from ._core import layout as L
from .registry import Registry

__all__ = ["Actuator", "Hold", "ACTUATORS", "get_actuator"]


class Actuator:
    """An actuator stage: ``kernel``, ``params(platform, tau)`` and ``state_size``.

    Subclasses set ``name`` and ``kernel`` (a numba function compiled with
    ``etzd._core.jit.ACTUATOR_SIG``, or a plain Python function of the same arguments) and
    override :meth:`params`.
    """

    name: str = "actuator"
    description: str = ""
    kernel: Any = None
    state_size: int = 1

    @property
    def kernel_function(self) -> Any:
        return getattr(self.kernel, "__func__", self.kernel)

    @property
    def compiled(self) -> bool:
        kernel = self.kernel_function
        return hasattr(kernel, "signatures") and hasattr(kernel, "py_func")

    def params(self, platform, tau: float) -> np.ndarray:
        """The kernel's parameters for one run on ``platform``."""
        return np.zeros(1)

    def new_state(self) -> np.ndarray:
        return np.zeros(max(int(self.state_size), 1))

    def as_dict(self) -> dict:
        return {"actuator": self.name}


class Hold(Actuator):
    """Zero-order hold (the paper's), with the leg speed and stroke limits of the platform.

    Parameters
    ----------
    limits : bool
        Enforce ``platform.max_leg_speed`` (clip) and the stroke (stop at the limit).  With
        ``False`` the command is applied as it is (the paper's ideal hold; a leg that leaves its
        stroke then stops the run with a :class:`etzd.SimulationError`).
    """

    name = "zoh"
    description = "zero-order hold of the last command, speed and stroke limits enforced"
    kernel = kernels.hold

    def __init__(self, limits: bool = True) -> None:
        self.limits = bool(limits)

    def params(self, platform, tau: float) -> np.ndarray:
        p = np.empty(L.ACT_SIZE)
        if self.limits:
            p[L.ACT_MAX_SPEED] = platform.max_leg_speed
            p[L.ACT_LMIN : L.ACT_LMIN + 6] = platform.min_leg_length
            p[L.ACT_LMAX : L.ACT_LMAX + 6] = platform.max_leg_length
        else:
            p[:] = math.inf
            p[L.ACT_LMIN : L.ACT_LMIN + 6] = -math.inf
        return p

    def as_dict(self) -> dict:
        return {"actuator": self.name, "limits": self.limits}


ACTUATORS: Registry = Registry("actuator")
ACTUATORS.add("zoh", Hold, Hold.description)
ACTUATORS.add("ideal", lambda: Hold(limits=False), "zero-order hold, no limits (the paper's)")


def get_actuator(actuator: str | Actuator | None) -> Actuator:
    """An actuator by registered name, an :class:`Actuator` passed through, or the default ``Hold()``."""
    if actuator is None:
        return Hold()
    if isinstance(actuator, Actuator):
        return actuator
    return ACTUATORS.get(actuator)()
