"""The drive side of the loop: the hold and the plant stepped one period at a time.

:class:`Drive` is what the in-process hexapod (:class:`etzd.realtime.SimulatedHexapod`) and the
server (``etzd serve``) both run: at step ``j`` the hold kernel of :mod:`etzd._core.actuators`
turns the last command received into leg velocities within the speed and stroke limits, and the
plant kernel advances one period -- the simulator's actuator and plant stages, called one step
at a time.  The period-mean feed-forward holds (``"feedforward-mean"``, ``"feedforward-decay"``) run
their receiving end alone (:func:`etzd._core.feedforward.received_mean_feedforward`): their update is
the packet their sender's kernel made on the controller, ``(c, p, lambda)``.  The hold sees in its
signals only what a drive knows: ``t_j``, ``tau``, the leg lengths (and the law's ``lambda`` of the
last packet).  :meth:`Drive.stop_step` ramps the leg velocities linearly to zero (the watchdog, and
the end of the path) through the zero-order hold, so the limits still hold while stopping.
"""

from __future__ import annotations

import numpy as np

from .._core import actuators as hold_kernels
from .._core import feedforward as feedforward_kernels
from .._core import layout as L
from .._core.jit import ensure_compiled
from ..actuators import Hold, get_actuator
from ..errors import EtzdError
from ..plants import get_plant
from .codec import CORRECTION_HOLDS, UPLOAD_HOLDS

__all__ = ["Drive"]


class Drive:
    """A hold and a plant at the pose ``pose0``, stepped by :meth:`step`.

    Parameters
    ----------
    platform : StewartPlatform
    plant : str or Plant
        ``"legs"``, ``"pose"``, ``"mujoco"`` or a :class:`etzd.plants.Plant`.
    hold : str
        ``"zoh"``, ``"ideal"``, ``"foh"``, ``"feedforward"``, ``"feedforward-mean"`` or ``"feedforward-decay"``.
    tau : float
        The period, s.
    samples : int
        Steps of the session; the feed-forward holds play ``leg_rates`` for these.
    leg_rates : ndarray (samples * 6,), optional
        The upload, m/s: the path's leg rates ``l_dot_d(t_j)`` (``"feedforward"``) or its period-mean
        leg rates ``(l_d(t_(j+1)) - l_d(t_j)) / tau`` (the period-mean holds).
    pose0 : ndarray (6,), optional
        The initial pose (home by default).
    jacobian : int
        The ``"pose"`` plant's Jacobian kind (``layout.KIND_*``).
    ramp_steps : int
        Periods over which :meth:`stop_step` ramps the leg velocities to zero.
    """

    def __init__(self, platform, plant, hold: str, tau: float, samples: int, leg_rates=None, pose0=None,
                 jacobian: int = L.KIND_EXACT, ramp_steps: int = 1) -> None:  # fmt: skip
        self.ramp_steps = max(int(ramp_steps), 1)
        self.tau = float(tau)
        self.samples = int(samples)
        self.actuator = get_actuator(hold)
        limits = Hold.params(self.actuator, platform, self.tau)
        name = self.actuator.name
        self.corrections = name in CORRECTION_HOLDS
        if name == "feedforward":
            self.params = np.concatenate([limits, np.zeros(6 * self.samples)])
        elif self.corrections:  # the sender's layout (layout.MFF_*), of which the receiver reads the limits and m
            self.params = np.concatenate([limits, np.zeros(L.MFF_ROWS - L.ACT_SIZE + L.MFF_ROW * self.samples)])
        else:
            self.params = limits
        if leg_rates is not None and name in UPLOAD_HOLDS:
            self.set_leg_rates(leg_rates)
        self.stop_params = limits.copy()
        kernel = feedforward_kernels.received_mean_feedforward if self.corrections else self.actuator.kernel_function
        self.kernel = ensure_compiled(kernel)
        #: floats in an update: the command ``u`` (6), or a period-mean hold's packet ``(c, p, lambda)`` (13)
        self.update_size = 13 if self.corrections else 6
        self.stop_kernel = ensure_compiled(hold_kernels.hold)
        self.state = self.actuator.new_state()
        self.stop_state = np.zeros(L.AST_LINE)
        plant = get_plant(plant)
        self.plant_name = plant.name
        pp, ps, out = plant.init(platform, np.zeros(6) if pose0 is None else np.asarray(pose0, float), jacobian)
        self.plant_params = np.ascontiguousarray(pp, float)
        self.plant_state = np.ascontiguousarray(ps, float)
        self.advance = ensure_compiled(plant.advance)
        self.out = np.ascontiguousarray(out, float)
        self.sig = np.zeros(L.SIG_SIZE)
        self.sig[L.SIG_TAU] = self.tau
        self.command = np.zeros(self.update_size)
        self.applied = np.zeros(6)
        self.flags = 0
        self.step_index = 0  # steps taken: the output is the state at t_(step_index)
        self._stop_from = None

    def set_leg_rates(self, leg_rates) -> None:
        """The feed-forward holds' upload for every step (``leg_rates`` above): (samples * 6,) or (samples, 6), m/s."""
        rates = np.ascontiguousarray(leg_rates, float).ravel()
        if rates.size != 6 * self.samples:
            raise EtzdError(f"{self.actuator.name}: {rates.size // 6} rows of leg rates for {self.samples} samples")
        if self.corrections:
            rows = self.params[L.MFF_ROWS :].reshape(self.samples, L.MFF_ROW)
            rows[:, L.MFF_MEAN : L.MFF_MEAN + 6] = rates.reshape(self.samples, 6)
        else:
            self.params[L.ACT_FF :] = rates

    def _signals(self) -> None:
        self.sig[L.SIG_T] = self.step_index * self.tau
        self.sig[L.SIG_LENGTHS : L.SIG_LENGTHS + 6] = self.out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6]

    def _advance(self) -> int:
        status = self.advance(self.plant_params, self.plant_state, self.step_index, self.applied, self.tau, self.out)
        self.step_index += 1
        return int(status)

    def step(self, command=None, sample: int | None = None) -> int:
        """One period with the hold: ``command`` (:attr:`update_size`,) is a new update (None: hold the
        last); a status.

        ``sample`` is the sample ``k`` the update was computed for (this step by default).  The
        feed-forward hold keeps the correction the update meant, ``c = u_k - l_dot_d(t_k)``, also
        when it arrives at a later step ``j`` (as the simulator's delayed channel does), and plays
        ``l_dot_d(t_j) + c``; a period-mean hold's packet is that correction already, held from its
        arrival on.  Past the session's samples, or once :meth:`stop_step` ran, the drive stops instead.
        """
        if self.step_index >= self.samples or self._stop_from is not None:
            return self.stop_step()
        self._signals()
        fresh = command is not None
        if fresh:
            self.command[:] = command
            if self.corrections:
                self.sig[L.SIG_LAMBDA] = self.command[12]
            late = sample is not None and 0 <= sample < self.step_index
            if late and self.actuator.name == "feedforward":  # the kernel subtracts l_dot_d(t_j)
                ff = L.ACT_FF
                self.command += self.params[ff + 6 * self.step_index : ff + 6 * self.step_index + 6]
                self.command -= self.params[ff + 6 * sample : ff + 6 * sample + 6]
        flags = int(self.kernel(self.params, self.state, self.step_index, self.sig, self.command, fresh, self.applied))
        if flags < 0:
            return L.STATUS_ACTUATOR
        self.flags = flags
        return self._advance()

    def stop_step(self) -> int:
        """One period of stopping: at the ``i``-th step since stopping began, the velocities the legs
        had then, scaled by ``1 - i / ramp_steps`` (zero from ``ramp_steps`` on), within the limits."""
        if self._stop_from is None:
            self._stop_from = (self.step_index, self.applied.copy())
        start, velocities = self._stop_from
        self._signals()
        i = self.step_index - start + 1
        command = velocities * max(0.0, 1.0 - i / self.ramp_steps)
        self.flags = int(self.stop_kernel(self.stop_params, self.stop_state, self.step_index, self.sig, command, True,
                                          self.applied))  # fmt: skip
        return self._advance()

    @property
    def stopping(self) -> bool:
        """Stopping began (the watchdog, the end of the path): no command is applied any more."""
        return self._stop_from is not None

    @property
    def stop_began(self) -> int | None:
        """The step at which stopping began (None: not stopping)."""
        return None if self._stop_from is None else self._stop_from[0]

    @property
    def stopped(self) -> bool:
        """The legs stand still: the last applied velocities are all zero."""
        return not np.any(self.applied)
