"""The drive side as a UDP server (``etzd serve``): its own clock, the hold, the limits, a watchdog.

One session at a time, in three states:

1. *idle*: a HELLO (period, samples, hold, the platform's digest) is answered by an ACK with a
   fresh random session number and the watchdog time, or refused with the reason;
2. *set-up*: the feed-forward hold's leg rates arrive in FF_CHUNK packets, then START;
3. *running*: every period ``tau`` on its own clock, at ``t'_j``, half a period after the
   controller's ``t_j`` (START names ``t_0`` on the controller's clock; the offset between the two
   clocks is the least ``arrival - stamp`` of the session's packets, so that an update sent at
   ``t_j`` is applied at step ``j``), it takes the packets that arrived, applies the newest update
   through the hold (speed and stroke limits enforced here), steps the plant and sends a TELEMETRY
   packet.  Between steps it sleeps, then spins taking datagrams as they arrive.

Every datagram is checked (the socket, :class:`etzd.realtime._port.DrivePort`, drops one from
another address than the controller's unread) and a bad one is counted by its reason and dropped.
The watchdog: when nothing valid has arrived for half the watchdog time the legs' velocities are
ramped linearly to zero over the other half -- they stand still at most ``watchdog`` after the
last valid packet -- and the session ends (it is not resumed).  The session ends after STOP too,
with a STATS packet (the drive's counts) to the controller.  :meth:`DriveServer.shut_down` (``etzd
serve`` calls it on SIGTERM and SIGINT) ends the server: a running session's legs are ramped to
rest as by the watchdog, its STATS sent and its summary logged, then :meth:`DriveServer.serve`
returns.
"""

from __future__ import annotations

import json
import secrets
import time

import numpy as np

from .._core import layout as L
from ._port import MAX_PER_PERIOD, DrivePort
from .clock import WallClock, collector_paused
from .codec import (
    ACK,
    ACK_HOLD,
    ACK_OK,
    ACK_PLATFORM,
    ACK_TAU,
    ACK_UPLOAD,
    CORRECTION,
    DRIVE_FAULT,
    DRIVE_FINISHED,
    DRIVE_RUNNING,
    DRIVE_SHUTDOWN,
    DRIVE_WATCHDOG,
    FF_CHUNK,
    FF_ROWS,
    HEARTBEAT,
    HELLO,
    HOLD_CODES,
    START,
    STATS,
    STOP,
    TELEMETRY,
    TO_DRIVE,
    UPLOAD_HOLDS,
    Codec,
    Receiver,
    platform_digest,
)
from .drive import Drive
from .session import ACQUIRE_S, MAX_PENDING, MAX_SLEW, OFFSET_LEAK, _Session

__all__ = ["DriveServer", "MAX_PER_PERIOD", "ACQUIRE_S", "MAX_SLEW"]

MAX_SAMPLES = 2_000_000  # 1000 s at 2 kHz
SETUP_TIMEOUT = 5.0  # s without a valid packet in set-up: back to idle
_HOLDS = {code: name for name, code in HOLD_CODES.items()}


class DriveServer:
    """A drive served over UDP.

    Parameters
    ----------
    platform : StewartPlatform
        The drive's platform: its limits are enforced here, and a controller with another one is refused.
    key : bytes
        The shared key (:func:`etzd.realtime.read_key`).
    bind : (str, int)
        Address to listen on (port 0: any free port; the attribute ``address`` tells which).
    plant : str
        ``"legs"`` or ``"mujoco"`` (or any registered plant).
    watchdog : float
        s: the legs stand still at most this long after the last valid packet.
    clock : WallClock, optional
    log : callable, optional
        Called with one line of text per event (``print`` by default).
    """

    def __init__(self, platform, key: bytes, bind=("127.0.0.1", 0), plant: str = "legs", watchdog: float = 0.05,
                 clock=None, log=print) -> None:  # fmt: skip
        self.platform = platform
        self.codec = Codec(key)
        self.receiver = Receiver(self.codec, TO_DRIVE, open_kinds=frozenset({HELLO}))
        self.plant = plant
        self.plant_name = str(getattr(plant, "name", plant)).encode("ascii", "replace")[:16]
        self.watchdog = float(watchdog)
        self.clock = WallClock() if clock is None else clock
        self.log = log
        self.digest = platform_digest(platform)
        self.port = DrivePort(bind, self.codec, self.receiver, self.clock)
        self.address = self.port.address
        self._session: _Session | None = None
        self.summaries: list[dict] = []
        self.shutdown: str | None = None  # why the server is ending (a signal's name), once it is
        self._warm_up()

    def _warm_up(self) -> None:
        """Load every hold's kernels and the plant's before the first session's first period."""
        for hold in HOLD_CODES:
            drive = Drive(self.platform, self.plant, hold, 5e-4, 2, np.zeros(12))
            drive.step(np.zeros(drive.update_size))
            drive.step()
            drive.stop_step()

    def close(self) -> None:
        self.port.close()

    def shut_down(self, reason: str = "shut down") -> None:
        """End the server: the running session's legs ramped to rest first (safe in a signal handler).

        Parameters
        ----------
        reason : str
            Why, as the session's summary and the log say it (``etzd serve``: ``"terminated"``, ``"interrupted"``).
        """
        if self.shutdown is None:
            self.shutdown = reason

    @property
    def session(self) -> _Session | None:
        """The current session (None: idle); its controller's address is the only one the socket reads."""
        return self._session

    @session.setter
    def session(self, session: _Session | None) -> None:
        self._session = session
        if session is None:
            self.port.close_session()
        else:
            self.port.open_session(session.peer)

    # ------------------------------------------------------------------ packets

    def _send(self, kind: int, *fields) -> None:
        self.port.send(self.session, kind, *fields)

    def _hello(self, packet, sender) -> None:
        tau, samples, hold_code, digest = packet.fields
        if self.session is not None:
            self.receiver.refuse("state")
            return
        status = ACK_OK
        if digest != self.digest:
            status = ACK_PLATFORM
        elif hold_code not in _HOLDS:
            status = ACK_HOLD
        elif not (1e-5 <= tau <= 1.0 and 1 <= samples <= MAX_SAMPLES):
            status = ACK_TAU
        number = secrets.randbelow(2**32 - 1) + 1
        session = _Session(number, sender, tau, samples, _HOLDS.get(hold_code, "zoh"))
        self.session = session
        if status == ACK_OK:  # built before the ACK, so that the drive waits for START idle
            half = max(int(round(self.watchdog / 2 / tau)), 1)
            session.drive = Drive(self.platform, self.plant, session.hold, tau, samples, ramp_steps=half)
        self._send(ACK, status, session.chunks, self.watchdog, packet.session, self.plant_name)
        if status != ACK_OK:
            self.log(f"refused a session from {sender[0]}:{sender[1]}: ACK status {status}")
            self.session = None
            return
        self.receiver.reset(number)
        self.log(f"session {number:08x} from {sender[0]}:{sender[1]}: tau {tau:g} s, {samples} samples, "
                 f"hold {session.hold}")  # fmt: skip

    def _chunk(self, packet) -> None:
        index, rows, *values = packet.fields
        session = self.session
        first = index * FF_ROWS
        if session.hold not in UPLOAD_HOLDS or index >= session.chunks or rows != min(FF_ROWS, session.samples - first):
            self.receiver.refuse("value")
            return
        session.leg_rates[6 * first : 6 * (first + rows)] = values[: 6 * rows]
        session.have[index] = True

    # ------------------------------------------------------------------ states

    def serve(self, sessions: int = 0) -> None:
        """Serve sessions until ``sessions`` have run or :meth:`shut_down` is called.

        Parameters
        ----------
        sessions : int
            Sessions to serve (0: until shut down).
        """
        done = 0
        while (sessions <= 0 or done < sessions) and self.shutdown is None:
            with collector_paused():  # collected before a session, not in one
                start = self._wait_for_start()
                if start is not None:
                    self._run(start)
                    done += 1

    def _wait_for_start(self):
        """Idle and set-up: the controller's t_0 on this clock (ns) from START, or None when the set-up lapsed."""
        import select

        while self.shutdown is None:
            select.select(self.port.readable(), [], [], 0.2)
            self.port.drain()
            now = time.monotonic()
            for packet, sender, arrival in self.port.packets():
                if packet.kind == HELLO:
                    self._hello(packet, sender)
                    continue
                self.session.last_valid = now
                if packet.kind == FF_CHUNK:
                    self._chunk(packet)
                elif packet.kind == START:
                    missing = int((~self.session.have).sum())
                    if missing:
                        self._send(ACK, ACK_UPLOAD, missing, self.watchdog, 0, self.plant_name)
                        self.log(f"session {self.session.number:08x}: START with {missing} chunks missing")
                        self.session = None
                        return None
                    # the controller's t_0 on this clock: its own, plus the offset this packet shows
                    self.session.stamp_offset = arrival - round(packet.stamp * 1e9)
                    return packet.fields[0] * 1e9 + self.session.stamp_offset
                else:
                    self.receiver.refuse("state")
            if self.session is not None and now - self.session.last_valid > SETUP_TIMEOUT:
                self.log(f"session {self.session.number:08x}: no START; back to idle")
                self.session = None
        if self.session is not None:  # shut down in set-up: the legs never moved
            self.log(f"session {self.session.number:08x}: {self.shutdown} before START")
            self.session = None
        return None

    def _run(self, start: float) -> None:
        session = self.session
        tau_ns = round(session.tau * 1e9)
        drive = session.drive
        half = drive.ramp_steps
        if session.hold in UPLOAD_HOLDS:
            drive.set_leg_rates(session.leg_rates)
        # t'_j = t_j + tau / 2 on this clock; the offset between the clocks (plus the least transit
        # time) is the least of (arrival - stamp) over the session's packets, let rise by OFFSET_LEAK
        # per period so that it follows a clock running at another rate
        session.t0 = round(start) - session.stamp_offset
        # under a real-time policy the drive listens (spins) from t_j + tau / 10 on, when the controller's
        # update arrives; a clock that only sleeps waits on the socket instead (DrivePort.wait_polling)
        listen = tau_ns * 2 // 5 if self.clock.spin_ns else 0
        self._telemetry(drive, DRIVE_RUNNING)
        jitter = []
        misses = 0
        state = DRIVE_RUNNING
        stop_at = None  # the step by which the legs stand still, once stopping began
        j = 0
        previous = -(1 << 62)
        while stop_at is None or drive.step_index < stop_at:
            due = max(session.t0 + session.stamp_offset + j * tau_ns + tau_ns // 2, previous + tau_ns // 2)
            previous = due
            woke = self.port.wait_polling(due, listen)
            jitter.append(woke - due)
            if j == 0:  # the watchdog counts from t'_0
                session.last_valid = time.monotonic()
            state, command = self._take(session, state, j)
            if state == DRIVE_RUNNING and self.shutdown is not None:
                state = DRIVE_SHUTDOWN
                self.log(f"session {session.number:08x}: {self.shutdown} at step {j}; ramping the legs to rest")
            session.stamp_offset += OFFSET_LEAK
            if state != DRIVE_RUNNING or drive.stopping:
                stop_at = drive.step_index + half if stop_at is None else stop_at
                status = drive.stop_step()
            elif command is None:
                status = drive.step()
            else:
                status = drive.step(np.asarray(command[1:]), sample=command[0])
            if status != L.STATUS_OK:
                self.log(f"session {session.number:08x}: plant stopped at step {j}: {L.STATUS_MESSAGES[status]}")
                state, stop_at = DRIVE_FAULT, drive.step_index
            self._telemetry(drive, state)
            if drive.stopping and session.still_at is None and not np.any(drive.applied):
                session.still_at = time.monotonic()
                session.still_after = drive.step_index - drive.stop_began
            if self.clock.now() > due + tau_ns:
                misses += 1
            j += 1
            if state == DRIVE_RUNNING and stop_at is not None:
                stop_at = max(stop_at, drive.step_index + 1)  # past the path: still until STOP or the watchdog
        self._finish(drive, state, np.asarray(jitter) * 1e-9, misses)

    def _take(self, session: _Session, state: int, j: int):
        """This period's packets: the newest update, STOP, the watchdog; the drive's state and the update
        to apply, ``(k, u...)`` (None: none)."""
        pending = session.pending
        offset = session.stamp_offset
        for packet, _, arrival in self.port.packets():
            if packet.kind == CORRECTION and not 0.0 <= session.tau * packet.fields[13] < 2.0:
                self.receiver.refuse("value")  # a decay ratio 1 - tau lambda outside (-1, 1]: it would grow
                continue
            if packet.kind == session.update_kind and state == DRIVE_RUNNING:
                pending.append(packet.fields)
                if len(pending) > MAX_PENDING:
                    del pending[0]
                session.updates += 1
                session.late += packet.fields[0] < j
            elif packet.kind == STOP and state == DRIVE_RUNNING:
                state = DRIVE_FINISHED
            elif packet.kind != HEARTBEAT:
                self.receiver.refuse("state")
                continue
            # a packet taken (not one refused) feeds the watchdog and the clocks' offset
            session.last_valid = time.monotonic()
            offset = min(offset, arrival - round(packet.stamp * 1e9))
        session.offset_falls_to(offset, j)
        # the newest update meant for this step or an earlier one; one for a later step (this drive
        # is catching up after a stall) waits for its own step -- unless the drive is more than
        # MAX_PENDING steps behind, when the newest is applied at once
        command = None
        if pending:
            due = [fields for fields in pending if fields[0] <= j]
            if due:
                command = max(due, key=lambda fields: fields[0])
                pending[:] = [fields for fields in pending if fields[0] > j]
            elif pending[0][0] > j + MAX_PENDING:
                command = pending[-1]
                pending.clear()
        silent = time.monotonic() - session.last_valid
        if state == DRIVE_RUNNING and silent > self.watchdog / 2:
            state = DRIVE_WATCHDOG
            self.log(f"session {session.number:08x}: watchdog at step {j} ({silent * 1e3:.1f} ms silent)")
        return state, command

    def _telemetry(self, drive: Drive, state: int) -> None:
        out = drive.out
        self._send(TELEMETRY, drive.step_index, state, drive.flags, self.session.updates, self.receiver.rejected,
                   *out[L.OUT_POSE : L.OUT_POSE + 6], *out[L.OUT_TWIST : L.OUT_TWIST + 6],
                   *out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6], *drive.applied)  # fmt: skip

    def _finish(self, drive: Drive, state: int, jitter: np.ndarray, misses: int) -> None:
        session = self.session
        self.port.drain()
        self.port.count_drops()
        p99 = float(np.percentile(jitter, 99)) if jitter.size else 0.0
        peak = float(jitter.max()) if jitter.size else 0.0
        self._send(STATS, drive.step_index, session.updates, misses, session.late, p99, peak, *self.receiver.counts)
        lengths = drive.out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6]
        summary = {
            "session": f"{session.number:08x}",
            "end": {DRIVE_WATCHDOG: "watchdog", DRIVE_SHUTDOWN: self.shutdown, DRIVE_FAULT: "fault"}.get(state, "stop"),
            "steps": drive.step_index,
            "updates_received": session.updates,
            "late_updates": session.late,
            "deadline_misses": misses,
            "jitter_p99_us": p99 * 1e6,
            "jitter_max_us": peak * 1e6,
            "legs_still": bool(not np.any(drive.applied)),
            "still_steps_after_stopping": session.still_after,
            "still_ms_after_last_valid": None
            if session.still_at is None
            else max(session.still_at - session.last_valid, 0.0) * 1e3,
            "within_stroke": bool(
                np.all(lengths >= self.platform.min_leg_length) and np.all(lengths <= self.platform.max_leg_length)
            ),  # fmt: skip
            "rejected": self.receiver.rejection_counts(),
            "sender_read": self.port.drained,  # of the "sender" rejections, those read (the rest the kernel dropped)
        }
        self.summaries.append(summary)
        self.log("session summary " + json.dumps(summary))
        self.session = None
        self.receiver.reset(0)
