"""The controller's side of the UDP link: :class:`UdpHexapod`, the client of ``etzd serve``.

``open`` says HELLO (answered by an ACK with the session number and the watchdog time) and
uploads the feed-forward leg rates; ``start`` sends START; ``read`` takes every TELEMETRY packet
waiting (each into the drive's log) and hands the newest to the runner; ``write`` sends one
UPDATE per update (a CORRECTION for the period-mean feed-forward holds) and nothing else; ``idle``
sends a HEARTBEAT when nothing was sent for a fifth of the watchdog time, so that an
event-triggered controller that sends rarely keeps the drive's watchdog fed; ``stop`` sends STOP
and waits for the drive's STATS.
"""

from __future__ import annotations

import secrets
import select
import socket
import time

import numpy as np

from .codec import (
    ACK,
    ACK_MESSAGES,
    ACK_OK,
    CORRECTION,
    CORRECTION_HOLDS,
    DRIVE_FAULT,
    DRIVE_SHUTDOWN,
    DRIVE_WATCHDOG,
    FF_CHUNK,
    FF_ROWS,
    HEARTBEAT,
    HELLO,
    HOLD_CODES,
    MAX_DATAGRAM,
    REASONS,
    START,
    STATS,
    STOP,
    TELEMETRY,
    TO_CONTROLLER,
    UPDATE,
    Codec,
    Receiver,
    platform_digest,
)
from .interface import HardwareError, HardwareInterface, Measurement, Session

__all__ = ["UdpHexapod", "parse_address"]

HELLO_TRIES = 3
HELLO_TIMEOUT = 1.0  # s per try
UPLOAD_BURST = 32  # FF chunks sent between two pauses of a millisecond
_ENDS = {  # drive states that end a session, as the controller's error says them
    DRIVE_WATCHDOG: "its watchdog stopped the legs",
    DRIVE_FAULT: "its plant failed",
    DRIVE_SHUTDOWN: "it was shut down (SIGTERM or SIGINT) and ramped the legs to rest",
}


def parse_address(text: str, what: str = "address") -> tuple[str, int]:
    """``HOST:PORT`` as ``(host, port)``; a one-line error naming ``what`` otherwise."""
    host, sep, port = str(text).rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 <= int(port) <= 65535:
        raise HardwareError(f"{what}: expected HOST:PORT (e.g. 127.0.0.1:5005), got {text!r}")
    return host, int(port)


class UdpHexapod(HardwareInterface):
    """A drive reached over UDP (``etzd serve``).

    Parameters
    ----------
    address : (str, int) or str
        The drive's ``(host, port)`` or ``"HOST:PORT"``.
    key : bytes
        The shared key (:func:`etzd.realtime.read_key`).
    silence : float, optional
        s without telemetry after which the drive counts as gone; the drive's watchdog time by default.
    """

    name = "udp"

    def __init__(self, address, key: bytes, silence: float | None = None) -> None:
        super().__init__()
        self.address = parse_address(address, "--connect") if isinstance(address, str) else tuple(address)
        self.codec = Codec(key)
        self.receiver = Receiver(self.codec, TO_CONTROLLER, open_kinds=frozenset({ACK}))
        self.silence = silence
        self.sock: socket.socket | None = None
        self.session_number = 0
        self.seq = 0
        self.last_sent = 0.0
        self.last_heard = 0.0
        self.watchdog = 0.0
        self.plant_name = "drive"
        self._latest = None
        self._update_kind = UPDATE
        self.last_packet = b""

    def _where(self) -> str:
        return f"the drive at {self.address[0]}:{self.address[1]}"

    def _send(self, kind: int, *fields) -> int:
        self.seq += 1
        data = self.codec.encode(kind, self.session_number, self.seq, time.perf_counter_ns() * 1e-9, *fields)
        try:
            self.sock.send(data)
        except ConnectionRefusedError:
            raise HardwareError(f"{self._where()} refused the packet: it is not running") from None
        except OSError as exc:
            raise HardwareError(f"{self._where()}: {exc.strerror or exc}") from None
        self.last_sent = time.monotonic()
        self.last_packet = data
        self.bytes_sent += len(data)
        return len(data)

    def _receive(self, timeout: float = 0.0):
        """Every accepted packet waiting (waiting up to ``timeout`` s for the first)."""
        if timeout > 0:
            select.select([self.sock], [], [], timeout)
        while True:
            try:
                data = self.sock.recv(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except ConnectionRefusedError:
                raise HardwareError(f"{self._where()} is not running (connection refused)") from None
            packet = self.receiver.accept(data)
            if packet is not None:
                yield packet

    # ------------------------------------------------------------------ the interface

    def open(self, session: Session) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(self.address)
        self.sock.setblocking(False)
        nonce = secrets.randbelow(2**32 - 1) + 1
        ack = None
        for _ in range(HELLO_TRIES):
            self.session_number = nonce
            self._send(HELLO, session.tau, session.samples, HOLD_CODES[session.hold], platform_digest(session.platform))
            self.other_packets += 1
            deadline = time.monotonic() + HELLO_TIMEOUT
            while ack is None and time.monotonic() < deadline:
                for packet in self._receive(deadline - time.monotonic()):
                    if packet.kind == ACK and packet.fields[3] == nonce:
                        ack = packet
            if ack is not None:
                break
        if ack is None:
            raise HardwareError(f"{self._where()} did not answer (not running, busy, or another key)")
        status, _, self.watchdog, _, plant = ack.fields
        self.plant_name = plant.rstrip(b"\0").decode("ascii", "replace") or "drive"
        if status != ACK_OK:
            raise HardwareError(f"{self._where()} refused the session: {ACK_MESSAGES.get(status, status)}")
        self.session_number = ack.session
        self._update_kind = CORRECTION if session.hold in CORRECTION_HOLDS else UPDATE
        self.receiver.reset(ack.session)
        self.seq = 0
        self.silence = self.watchdog if self.silence is None else self.silence
        self.heartbeat = self.watchdog / 5
        if session.leg_rates is not None:
            self._upload(np.asarray(session.leg_rates, float).reshape(-1, 6))

    def _upload(self, rates: np.ndarray) -> None:
        for index, first in enumerate(range(0, rates.shape[0], FF_ROWS)):
            block = np.zeros((FF_ROWS, 6))
            rows = min(FF_ROWS, rates.shape[0] - first)
            block[:rows] = rates[first : first + rows]
            self._send(FF_CHUNK, index, rows, *block.ravel())
            self.other_packets += 1
            if index % UPLOAD_BURST == UPLOAD_BURST - 1:
                time.sleep(1e-3)

    def start(self, t0: int) -> None:
        self._send(START, t0 * 1e-9)
        self.other_packets += 1
        # the drive answers START with its step 0; wait for it until t_0 at most (read waits on)
        lead = max((t0 - time.perf_counter_ns()) * 1e-9, 0.0)
        deadline = time.monotonic() + lead
        while self._latest is None and time.monotonic() < deadline:
            self._take(self._receive(max(deadline - time.monotonic(), 1e-4)))
        # the drive sends nothing between its answer to START and t'_0: the silence counts from t_0
        self.last_heard = max(self.last_heard, deadline)

    def _take(self, packets) -> None:
        for packet in packets:
            if packet.kind == TELEMETRY:
                self.last_heard = time.monotonic()
                step, state, flags, updates, rejected, *values = packet.fields
                out = np.asarray(values[:18])
                self.log.put(step, out, np.asarray(values[18:]), flags)
                if self._latest is None or step >= self._latest[0]:
                    self._latest = (step, state, flags, updates, rejected, out, values[18:])
            elif packet.kind == STATS:
                steps, updates, misses, late, p99, peak, *counts = packet.fields
                self.drive_stats = {
                    "steps": steps,
                    "updates_received": updates,
                    "late_updates": late,
                    "deadline_misses": misses,
                    "jitter_p99_us": p99 * 1e6,
                    "jitter_max_us": peak * 1e6,
                    "rejected": dict(zip(REASONS, counts, strict=True)),
                }

    def read(self, measurement: Measurement) -> None:
        self._take(self._receive())
        while self._latest is None and time.monotonic() - self.last_heard <= self.silence:
            self._take(self._receive(1e-4))
        if self._latest is None:
            raise HardwareError(f"{self._where()} sent no telemetry after START")
        step, state, flags, updates, rejected, out, applied = self._latest
        if state in _ENDS:
            what = _ENDS[state]
            raise HardwareError(f"{self._where()} ended the session at its step {step}: {what}")
        if time.monotonic() - self.last_heard > self.silence:
            raise HardwareError(f"{self._where()} stopped answering: no telemetry for {self.silence * 1e3:g} ms")
        measurement.out[: out.size] = out
        measurement.applied[:] = applied
        measurement.flags = flags
        measurement.step = step

    def write(self, k: int, command: np.ndarray) -> None:
        self._send(self._update_kind, k, *command)
        self.packets_sent += 1

    def idle(self, k: int) -> None:
        if time.monotonic() - self.last_sent > self.heartbeat:
            self._send(HEARTBEAT, k)
            self.other_packets += 1

    def stop(self, k: int) -> None:
        self._send(STOP, k)
        self.other_packets += 1
        deadline = time.monotonic() + max(self.watchdog, 0.05) + 0.5
        while not self.drive_stats and time.monotonic() < deadline:
            self._take(self._receive(max(deadline - time.monotonic(), 1e-3)))
        self.drive_stats = {**self.drive_stats, "controller_rejected": self.receiver.rejection_counts()}

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None
