"""The hardware interface of the real-time loop (the ros2_control shape: read, update, write).

A drive is reached through an object with these methods, called by
:func:`etzd.realtime.run_realtime` in this order::

    open(session)          once: the session's period, samples, hold, the feed-forward upload
    start(t0)              once: the session's t_0 on the runner's clock (ns)
    read(measurement)      every period, at t_k: fill the measurement of the drive's latest step
    write(k, command)      at an update: send the command (6 leg velocities, m/s) of sample k; for the
                           period-mean feed-forward holds the packet their sender made (c, p, lambda)
    idle(k)                at every other sample (a link sends its heartbeats here)
    stop(k)                once, after the last sample: end the session, collect the drive's counts
    close()                always, also after an error

``read`` and ``write`` raise :class:`HardwareError` when the drive is gone or has stopped; the run
then ends with the samples so far.  :class:`SimulatedHexapod` is the in-process drive;
:class:`etzd.realtime.UdpHexapod` the client of ``etzd serve``.  A user's drive implements the same
methods (docs/guide/realtime.md, "Writing an interface for your drive").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._core import layout as L
from ..errors import EtzdError
from .drive import Drive

__all__ = ["Session", "Measurement", "DriveLog", "HardwareInterface", "HardwareError", "SimulatedHexapod"]


class HardwareError(EtzdError):
    """The drive is unreachable, stopped its legs, or reported a fault."""


@dataclass(frozen=True)
class Session:
    """What the controller tells the drive before a run.

    Parameters
    ----------
    platform : StewartPlatform
    tau : float
        Control period, s.
    samples : int
        Samples of the run, ``N``.
    hold : str
        The hold's name (``"zoh"``, ``"ideal"``, ``"foh"``, ``"feedforward"``, ``"feedforward-mean"``,
        ``"feedforward-decay"``).
    leg_rates : ndarray (N * 6,) or None
        The feed-forward holds' upload, row by row, m/s: ``l_dot_d(t_k)`` (``"feedforward"``), the
        period-mean leg rates ``(l_d(t_(k+1)) - l_d(t_k)) / tau`` (the period-mean holds).
    jacobian : int
        Jacobian kind of the run (the ``"pose"`` plant's), ``layout.KIND_*``.
    """

    platform: object
    tau: float
    samples: int
    hold: str
    leg_rates: np.ndarray | None = None
    jacobian: int = L.KIND_EXACT


@dataclass
class Measurement:
    """One reading of the drive, filled in place by ``read``.

    Parameters
    ----------
    out : ndarray (layout.OUT_SIZE,)
        Pose (6; m, rad), twist (6; what the applied velocities produce there) and leg lengths
        (6, m) at the drive's step ``step`` (layout ``OUT_*``, a plant's output).
    applied : ndarray (6,)
        The leg velocities the drive applied over the step before, m/s.
    flags : int
        ``layout.FLAG_SPEED`` / ``FLAG_STROKE`` bits of that step.
    step : int
        The drive's step count: ``out`` is its state at ``t_step``.
    """

    out: np.ndarray = field(default_factory=lambda: np.zeros(L.OUT_SIZE))
    applied: np.ndarray = field(default_factory=lambda: np.zeros(6))
    flags: int = 0
    step: int = 0


class DriveLog:
    """The drive's own record, one row per drive step ``j`` (its state at ``t_j`` on its clock).

    An interface calls :meth:`put` for every step it learns about (every telemetry packet, every
    in-process step), whether or not the runner reads it: the result's true pose, leg lengths and
    applied velocities are these rows, so a late reader does not shift them in time.
    """

    def __init__(self, samples: int) -> None:
        self.pose = np.full((samples + 1, 6), np.nan)
        self.lengths = np.full((samples + 1, 6), np.nan)
        self.applied = np.full((samples, 6), np.nan)  # over [t_j, t_(j+1))
        self.flags = np.zeros(samples, dtype=np.int64)

    def put(self, step: int, out: np.ndarray, applied: np.ndarray, flags: int) -> None:
        """Step ``step``'s output (``OUT_*`` layout) and the velocities applied over the step before."""
        if 0 <= step < self.pose.shape[0]:
            self.pose[step] = out[L.OUT_POSE : L.OUT_POSE + 6]
            self.lengths[step] = out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6]
            if step >= 1:
                self.applied[step - 1] = applied
                self.flags[step - 1] = flags


class HardwareInterface:
    """The methods a drive implements (see the module); counters of what went on the wire."""

    name = "hardware"
    plant_name = "unknown"

    def __init__(self) -> None:
        self.packets_sent = 0  # update packets
        self.bytes_sent = 0  # every byte sent, updates and the rest
        self.other_packets = 0  # HELLO, upload, START, heartbeats, STOP
        self.drive_stats: dict = {}
        self.log = DriveLog(0)  # set by the runner before open()

    def open(self, session: Session) -> None:
        """Receive the session (once, before :meth:`start`).

        Parameters
        ----------
        session : Session
            The platform, period, samples, hold and the feed-forward holds' upload.
        """
        raise NotImplementedError

    def start(self, t0: int) -> None:
        """Start the session (once).

        Parameters
        ----------
        t0 : int
            The session's ``t_0`` on the runner's clock, ns (a little ahead: the drive's set-up margin).
        """
        raise NotImplementedError

    def read(self, measurement: Measurement) -> None:
        """Fill ``measurement`` with the drive's latest step (every period, at ``t_k``).

        Parameters
        ----------
        measurement : Measurement
            Filled in place: ``out``, ``applied``, ``flags``, ``step``.

        Raises
        ------
        HardwareError
            The drive is gone, stopped its legs, or failed.
        """
        raise NotImplementedError

    def write(self, k: int, command: np.ndarray) -> None:
        """Send sample ``k``'s update.

        Parameters
        ----------
        k : int
            The sample it was computed for.
        command : ndarray (6,) or (13,)
            The command ``u`` (6 leg velocities, m/s); for the period-mean feed-forward holds the packet
            their sender made, the held and the decaying correction (6 + 6, m/s) and the law's ``lambda`` (1/s).

        Raises
        ------
        HardwareError
            The drive is gone.
        """
        raise NotImplementedError

    def idle(self, k: int) -> None:
        """Nothing to send at sample ``k``.

        Parameters
        ----------
        k : int
            The sample.
        """

    def stop(self, k: int) -> None:
        """End the session after sample ``k``; put the drive's counts in ``drive_stats``.

        Parameters
        ----------
        k : int
            The last sample.
        """

    def close(self) -> None:
        """Release what the interface holds; safe to call twice."""


class SimulatedHexapod(HardwareInterface):
    """An in-process drive on the runner's clock: the hold and the plant, stepped as ``etzd serve`` steps them.

    ``read`` first steps the drive to the period the clock is in (every whole period since
    ``t_0``; a late reader finds the legs moved on with the held command), so on a
    :class:`etzd.realtime.SimulatedClock` each sample steps it once, as :func:`etzd.simulate` does.

    Parameters
    ----------
    clock : WallClock or SimulatedClock
        The runner's clock (the same object).
    plant : str or Plant
        The plant (``"legs"`` by default).
    initial_pose : array_like (6,), optional
        The legs' pose at ``t_0`` (m, rad; home by default).
    """

    name = "in-process"

    def __init__(self, clock, plant="legs", initial_pose=None) -> None:
        super().__init__()
        self.clock = clock
        self.plant = plant
        self.initial_pose = initial_pose
        self.drive: Drive | None = None
        self._pending: np.ndarray | None = None
        self._pending_sample = 0
        self._command = np.zeros(6)
        self.updates_received = 0

    def open(self, session: Session) -> None:
        self.session = session
        self.drive = Drive(session.platform, self.plant, session.hold, session.tau, session.samples,
                           session.leg_rates, self.initial_pose, session.jacobian)  # fmt: skip
        self.plant_name = self.drive.plant_name
        self._command = np.zeros(self.drive.update_size)
        self._tau_ns = round(session.tau * 1e9)

    def start(self, t0: int) -> None:
        self.t0 = int(t0)

    def read(self, measurement: Measurement) -> None:
        drive = self.drive
        due = (self.clock.now() - self.t0) // self._tau_ns
        while drive.step_index < due:
            status = drive.step(self._pending, self._pending_sample)
            self._pending = None
            if status != L.STATUS_OK:
                raise HardwareError(f"the drive's plant stopped at step {drive.step_index}: "
                                    f"{L.STATUS_MESSAGES.get(status, 'failure')}")  # fmt: skip
            self.log.put(drive.step_index, drive.out, drive.applied, drive.flags)
        if drive.step_index == 0:
            self.log.put(0, drive.out, drive.applied, drive.flags)
        measurement.out[:] = drive.out
        measurement.applied[:] = drive.applied
        measurement.flags = drive.flags
        measurement.step = drive.step_index

    def write(self, k: int, command: np.ndarray) -> None:
        self._command[:] = command
        self._pending = self._command
        self._pending_sample = k
        self.packets_sent += 1
        self.updates_received += 1

    def stop(self, k: int) -> None:
        self.drive_stats = {"updates_received": self.updates_received, "rejected": 0}
