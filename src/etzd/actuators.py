"""Actuators: what the legs do with the last transmitted command over one control period.

The actuator is the second stage of the loop, between the trigger (which decides whether a new
command is transmitted) and the plant.  Its kernel::

    flags = kernel(params, state, k, sig, command, fresh, applied)

gets the signals of the sample (``sig``, layout ``etzd._core.layout.SIG_*``), the transmitted
command (``command``, 6; ``fresh`` when it was transmitted at this sample) and writes into
``applied`` (6) the leg velocities over ``[t_k, t_k + tau)``.  It returns ``FLAG_*`` bits
(speed saturated, stroke limit reached) or a negative number on failure.  ``state`` is its
memory (a delay line, the last update's time, ...), zeroed before every run.

The built-in holds (``etzd._core.actuators``), all with the platform's speed and stroke limits
(on by default; ``limits=False`` is the ideal hold) and the same channel between the controller
and the legs (``delay`` control periods, loss with probability ``loss`` per update, seeded):

``"zoh"`` (:class:`Hold`)
    the paper's zero-order hold; 6 float64 (48 B) per update.
``"foh"`` (:class:`FirstOrderHold`)
    the command and its rate over the last two updates, extrapolated; 12 float64 (96 B) per update.
``"feedforward"`` (:class:`FeedForwardHold`)
    the path's leg-space feed-forward, uploaded once, plus a held correction; 48 B per update
    and ``48 N`` B once.
"""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from ._core import actuators as kernels
from ._core import layout as L
from ._validate import MAX_SAMPLES, real_number, whole_number
from .errors import EtzdError
from .kinematics import jacobian
from .registry import Registry

__all__ = ["Actuator", "Hold", "FirstOrderHold", "FeedForwardHold", "ACTUATORS", "get_actuator", "FLOAT_BYTES"]

#: Bytes of one transmitted number (float64).
FLOAT_BYTES = 8


class Actuator:
    """An actuator stage: ``kernel``, ``params(platform, tau, pose_desired, twist_desired)``, ``state_size``.

    Subclasses set ``name`` and ``kernel`` (a numba function compiled with
    ``etzd._core.jit.ACTUATOR_SIG``, or a plain Python function of the same arguments) and
    override :meth:`params`.  ``bytes_per_update`` and :meth:`upload_bytes` are its byte model
    (the run's ``bytes_sent`` metric).
    """

    name: str = "actuator"
    description: str = ""
    kernel: Any = None
    state_size: int = 1
    bytes_per_update: int = 6 * FLOAT_BYTES

    @property
    def kernel_function(self) -> Any:
        return getattr(self.kernel, "__func__", self.kernel)

    @property
    def compiled(self) -> bool:
        kernel = self.kernel_function
        return hasattr(kernel, "signatures") and hasattr(kernel, "py_func")

    def params(self, platform, tau: float, pose_desired=None, twist_desired=None) -> np.ndarray:
        """The kernel's parameters for one run.

        Parameters
        ----------
        platform : StewartPlatform
            The platform of the run (its limits, its model).
        tau : float
            Control period, s.
        pose_desired, twist_desired : ndarray, shape (N, 6), optional
            The desired path's samples (a hold that plays the path needs them).

        Returns
        -------
        ndarray
            A float vector, passed to the kernel as ``params``.
        """
        return np.zeros(1)

    def upload_bytes(self, samples: int) -> int:
        """Bytes sent once before a run (a preloaded trajectory); 0 here.

        Parameters
        ----------
        samples : int
            The run's samples.

        Returns
        -------
        int
        """
        return 0

    def new_state(self) -> np.ndarray:
        return np.zeros(max(int(self.state_size), 1))

    def as_dict(self) -> dict:
        return {"actuator": self.name}


class Hold(Actuator):
    """Zero-order hold (the paper's) behind a channel, with the leg speed and stroke limits.

    Parameters
    ----------
    limits : bool
        Enforce ``platform.max_leg_speed`` (clip) and the stroke (stop at the limit).  With
        ``False`` the command is applied as it is (the paper's ideal hold; a leg that leaves its
        stroke then stops the run with a :class:`etzd.SimulationError`).
    delay : int
        Control periods between the controller and the legs: an update sent at ``t_k`` arrives at
        ``t_(k + delay)``; until the first arrives the legs hold still (the feedforward hold plays
        its trajectory).
    loss : float
        Probability, in [0, 1), that an update is lost; the legs then keep the last one received.
        Drawn from a counter-based hash of ``(seed, k)``: deterministic and independent of the noise.
    seed : int
        Seed of the loss draws, in [0, 2^32).
    """

    name = "zoh"
    description = "zero-order hold of the last command, speed and stroke limits enforced"
    kernel = kernels.hold

    def __init__(self, limits: bool = True, delay: int = 0, loss: float = 0.0, seed: int = 0) -> None:
        self.limits = bool(limits)
        self.delay = whole_number("delay", delay, 0, MAX_SAMPLES)
        self.loss = real_number("loss", loss)
        if not 0.0 <= self.loss < 1.0:
            raise EtzdError(f"loss: expected a probability in [0, 1), got {loss!r}")
        self.seed = whole_number("seed", seed, 0, 2**32 - 1)

    @property
    def state_size(self) -> int:  # type: ignore[override]
        return L.AST_LINE + self.delay * L.AST_SLOT

    def params(self, platform, tau: float, pose_desired=None, twist_desired=None) -> np.ndarray:
        p = np.empty(L.ACT_SIZE)
        if self.limits:
            p[L.ACT_MAX_SPEED] = platform.max_leg_speed
            p[L.ACT_LMIN : L.ACT_LMIN + 6] = platform.min_leg_length
            p[L.ACT_LMAX : L.ACT_LMAX + 6] = platform.max_leg_length
        else:
            p[: L.ACT_DELAY] = math.inf
            p[L.ACT_LMIN : L.ACT_LMIN + 6] = -math.inf
        p[L.ACT_DELAY], p[L.ACT_LOSS], p[L.ACT_SEED] = self.delay, self.loss, self.seed
        return p

    def as_dict(self) -> dict:
        out: dict = {"actuator": self.name, "limits": self.limits}
        if self.delay or self.loss:  # left out when ideal, so a plain run's parameters are unchanged
            out.update(delay=self.delay, loss=self.loss, loss_seed=self.seed)
        return out


class FirstOrderHold(Hold):
    """First-order hold: each update carries the command and its rate; the legs extrapolate.

    The rate is ``(u_k - u_prev) / (t_k - t_prev)`` over the last two updates (zero at the
    first).  The actuator extrapolates linearly from the sample the update arrived at and applies
    over each period ``[t_j, t_j + tau)`` the mean of the line there,
    ``u_k + rate (t_j + tau / 2 - t_arrival)``, until the next update: a command linear in time
    is reproduced exactly.  12 float64 (96 B) per update; no clock shared with the controller.

    Parameters
    ----------
    limits : bool
        Enforce the platform's leg speed and stroke limits (:class:`Hold`).
    delay : int
        Control periods between the controller and the legs.
    loss : float
        Probability, in [0, 1), that an update is lost.
    seed : int
        Seed of the loss draws.
    """

    name = "foh"
    description = "first-order hold: command and its rate from the last two updates, extrapolated"
    kernel = kernels.first_order_hold
    bytes_per_update = 12 * FLOAT_BYTES


class FeedForwardHold(Hold):
    """The path's leg-space feed-forward, buffered in the actuator, plus a held correction.

    Before the run the leg velocities of the desired path ``l_dot_d(t_k) = A_exact(r_d(t_k))
    r_d_dot(t_k)`` are computed and uploaded (``N x 6`` float64, ``48 N`` B once).  An update
    transmits only the correction ``c = u - l_dot_d(t_k)`` (48 B), which is held; the legs apply
    ``l_dot_d(t_j) + c`` over ``[t_j, t_j + tau)``.  This assumes of the actuator that it stores
    the whole trajectory, plays it on a clock shared with the controller (sample ``j`` on both
    sides, also under a delay: the correction arrives late, the trajectory does not), and starts it
    at ``t = 0``.  With an update at every sample it applies the law's command (to rounding).

    Parameters
    ----------
    limits : bool
        Enforce the platform's leg speed and stroke limits (:class:`Hold`).
    delay : int
        Control periods between the controller and the legs.
    loss : float
        Probability, in [0, 1), that an update is lost.
    seed : int
        Seed of the loss draws.
    """

    name = "feedforward"
    description = "leg-space feed-forward of the path, preloaded, plus a held correction"
    kernel = kernels.feedforward

    def params(self, platform, tau: float, pose_desired=None, twist_desired=None) -> np.ndarray:
        if pose_desired is None or twist_desired is None:
            raise EtzdError("the feedforward hold needs the desired path (pose_desired, twist_desired)")
        return np.concatenate([super().params(platform, tau), _path_leg_rates(platform, pose_desired, twist_desired)])

    def upload_bytes(self, samples: int) -> int:
        return 6 * FLOAT_BYTES * int(samples)


# The path's leg rates of the last few read-only paths (the samples simulate keeps for a built-in
# task are the same read-only arrays from one run to the next): (pose ref, twist ref, model, rates).
_LEG_RATES: list[tuple] = []


def _path_leg_rates(platform, pose_desired, twist_desired) -> np.ndarray:
    """``A_exact(r_d(t_k)) r_d_dot(t_k)`` of every sample, flattened (N * 6,); computed once per
    read-only path array and platform (arrays that can change are computed every time)."""
    frozen = all(isinstance(a, np.ndarray) and not a.flags.writeable and a.base is None
                 for a in (pose_desired, twist_desired))  # fmt: skip
    if frozen:
        for pose_ref, twist_ref, model, rates in _LEG_RATES:
            if pose_ref() is pose_desired and twist_ref() is twist_desired and np.array_equal(model, platform.model):
                return rates
    rates = np.einsum("nij,nj->ni", jacobian(platform, pose_desired, "exact"), np.asarray(twist_desired)).ravel()
    if frozen:
        rates.setflags(write=False)
        if len(_LEG_RATES) >= 4:
            _LEG_RATES.pop(0)
        _LEG_RATES.append((weakref.ref(pose_desired), weakref.ref(twist_desired), platform.model.copy(), rates))
    return rates


ACTUATORS: Registry = Registry("actuator")
ACTUATORS.add("zoh", Hold, Hold.description)
ACTUATORS.add(
    "ideal",
    lambda delay=0, loss=0.0, seed=0: Hold(limits=False, delay=delay, loss=loss, seed=seed),
    "zero-order hold, no limits (the paper's)",
)
ACTUATORS.add("foh", FirstOrderHold, FirstOrderHold.description)
ACTUATORS.add("feedforward", FeedForwardHold, FeedForwardHold.description)
# the period-mean feed-forward holds (etzd.feedforward, built on the holds above), by import path: the
# module is imported at their first lookup
ACTUATORS.add(
    "feedforward-mean",
    "etzd.feedforward:MeanFeedForwardHold",
    "the path's period-mean leg rates, preloaded, plus a held correction",
)
ACTUATORS.add(
    "feedforward-decay",
    "etzd.feedforward:DecayingFeedForwardHold",
    "period-mean feed-forward plus a held correction and a proportional one decaying as ZD's error",
)


def get_actuator(actuator: str | Actuator | None, **channel) -> Actuator:
    """An actuator by registered name, an :class:`Actuator` passed through, or the default ``Hold()``.

    Parameters
    ----------
    actuator : str, Actuator or None
        A name of :data:`etzd.ACTUATORS`, an actuator object, or None (the default hold).
    **channel
        ``delay``, ``loss``, ``seed``: passed to the registered factory.

    Returns
    -------
    Actuator

    Raises
    ------
    EtzdError
        For an unknown name (listing the known ones).
    """
    if isinstance(actuator, Actuator):
        return actuator
    factory = Hold if actuator is None else ACTUATORS.get(actuator)
    return factory(**channel)
