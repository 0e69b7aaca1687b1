"""The packet format between the controller and the drive: fixed-size little-endian records, signed.

Every packet is one UDP datagram: a 28-byte header, a payload whose size is fixed by the packet's
kind, and a 32-byte HMAC-SHA256 tag over header and payload with the key both sides share::

    offset  size  field
    0       4     magic b"ETZD"
    4       1     version (FORMAT_VERSION)
    5       1     kind (KIND_*)
    6       2     payload size in bytes (u16; must equal the kind's)
    8       4     session (u32): chosen at random by the drive for each session (in a HELLO: the
                  controller's random nonce, which the ACK echoes)
    12      8     sequence number (u64): strictly increasing per sender and session
    20      8     time stamp (f64): when it was sent, on the sender's monotonic clock, s
    28      P     payload (PAYLOADS[kind])
    28 + P  32    HMAC-SHA256(key, bytes 0 .. 28 + P)

:func:`decode` rejects a datagram with a :class:`Rejected` naming one of :data:`REASONS` and
never raises anything else; the cheap checks (size, magic, version, kind) run before the tag.
The sequence and session checks belong to the receiver (:class:`Receiver`), which counts every
rejection by its reason.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import struct
from dataclasses import dataclass

__all__ = [
    "FORMAT_VERSION",
    "MAGIC",
    "HEADER",
    "TAG_SIZE",
    "KINDS",
    "PAYLOADS",
    "REASONS",
    "Packet",
    "Rejected",
    "Codec",
    "Receiver",
    "packet_size",
]

MAGIC = b"ETZD"
FORMAT_VERSION = 1
HEADER = struct.Struct("<4sBBHIQd")
TAG_SIZE = 32
FF_ROWS = 16  # rows of leg rates in one FF_CHUNK packet

# Packet kinds: controller -> drive, then drive -> controller.
HELLO, FF_CHUNK, START, UPDATE, HEARTBEAT, STOP, CORRECTION = 1, 2, 3, 4, 5, 6, 7
ACK, TELEMETRY, STATS = 101, 102, 103
KINDS = {
    HELLO: "hello",
    FF_CHUNK: "ff-chunk",
    START: "start",
    UPDATE: "update",
    HEARTBEAT: "heartbeat",
    STOP: "stop",
    CORRECTION: "correction",
    ACK: "ack",
    TELEMETRY: "telemetry",
    STATS: "stats",
}
TO_DRIVE = frozenset({HELLO, FF_CHUNK, START, UPDATE, HEARTBEAT, STOP, CORRECTION})
TO_CONTROLLER = frozenset({ACK, TELEMETRY, STATS})

#: Rejection reasons, in the order of the counters a STATS packet carries.
REASONS = (
    "truncated",  # shorter than its kind's size (or than a header)
    "oversized",  # longer than its kind's size
    "magic",  # not an etzd packet
    "version",  # another FORMAT_VERSION
    "kind",  # an unknown kind, or a kind that does not travel this way
    "length",  # the header's payload size is not the kind's
    "tag",  # wrong key or altered bytes
    "session",  # not the current session
    "replayed",  # a sequence number already accepted
    "reordered",  # a sequence number below the last accepted one
    "nonfinite",  # a NaN or infinite number in the payload
    "state",  # valid, but not expected now (an update before START, a second HELLO, ...)
    "value",  # a field out of range (an FF chunk index past the path, a bad hold code)
    "sender",  # during a session, from another address than its controller's (checked first)
)
_REASON_INDEX = {name: i for i, name in enumerate(REASONS)}

# Payloads (little-endian, fixed size).
PAYLOADS = {
    # tau (s), samples, hold code (HOLD_CODES), 3 pad, platform digest (8 bytes)
    HELLO: struct.Struct("<dIB3x8s"),
    # chunk index, rows used, 2 pad, FF_ROWS x 6 leg rates (m/s)
    FF_CHUNK: struct.Struct(f"<IH2x{6 * FF_ROWS}d"),
    # t_0 on the controller's clock (the clock of the time stamps), s
    START: struct.Struct("<d"),
    # sample k, 4 pad, the command u (6 leg velocities, m/s)
    UPDATE: struct.Struct("<I4x6d"),
    HEARTBEAT: struct.Struct("<I4x"),
    STOP: struct.Struct("<I4x"),
    # sample k, 4 pad, the update of the period-mean feed-forward holds as their sender made it: the held
    # correction c and the decaying one p (6 leg velocities each, m/s; p = 0 without decay), the law's lambda (1/s)
    CORRECTION: struct.Struct("<I4x13d"),
    # status (ACK_*), 3 pad, FF chunks expected, watchdog (s), the HELLO's session field echoed, 4 pad,
    # the drive's plant name (ASCII, NUL-padded)
    ACK: struct.Struct("<B3xIdI4x16s"),
    # step j, drive state (DRIVE_*), flags of step j - 1 (layout.FLAG_*), 2 pad, updates received,
    # packets rejected; pose (6), twist (6), leg lengths (6) at step j; leg velocities applied
    # over step j - 1 (6)
    TELEMETRY: struct.Struct("<IBBxxII24d"),
    # steps, updates received, deadline misses, late updates (applied at a later step than their
    # sample), p99 and max wake-up jitter (s), then one u32 counter per REASONS entry
    STATS: struct.Struct(f"<IIIIdd{len(REASONS)}I"),
}

HOLD_CODES = {"zoh": 0, "ideal": 1, "foh": 2, "feedforward": 3, "feedforward-mean": 4, "feedforward-decay": 5}
#: The holds that upload the path's leg rates at set-up (FF_CHUNK): the feed-forward one ``l_dot_d(t_j)``, the
#: period-mean ones ``(l_d(t_(j+1)) - l_d(t_j)) / tau``.
UPLOAD_HOLDS = frozenset({"feedforward", "feedforward-mean", "feedforward-decay"})
#: The holds whose updates are CORRECTION packets (the rest send UPDATE, the command ``u``).
CORRECTION_HOLDS = frozenset({"feedforward-mean", "feedforward-decay"})
ACK_OK, ACK_BUSY, ACK_PLATFORM, ACK_HOLD, ACK_TAU, ACK_UPLOAD = 0, 1, 2, 3, 4, 5
ACK_MESSAGES = {
    ACK_BUSY: "the drive is busy with another session",
    ACK_PLATFORM: "the drive has another platform (geometry or limits) than the controller",
    ACK_HOLD: "the drive does not know that hold",
    ACK_TAU: "the drive refuses that control period or sample count",
    ACK_UPLOAD: "the drive did not receive the whole feed-forward upload",
}
DRIVE_READY, DRIVE_RUNNING, DRIVE_FINISHED, DRIVE_WATCHDOG, DRIVE_FAULT, DRIVE_SHUTDOWN = 0, 1, 2, 3, 4, 5


def platform_digest(platform) -> bytes:
    """8 bytes of SHA-256 over the platform's model vector and leg speed limit (HELLO's check)."""
    data = struct.pack(f"<{len(platform.model)}dd", *platform.model, float(platform.max_leg_speed))
    return hashlib.sha256(data).digest()[:8]


def packet_size(kind: int) -> int:
    """Bytes on the wire of a packet of ``kind`` (header + payload + tag)."""
    return HEADER.size + PAYLOADS[kind].size + TAG_SIZE


_SIZES = {kind: packet_size(kind) for kind in PAYLOADS}
_MAX_SIZE = max(_SIZES.values())
MAX_DATAGRAM = _MAX_SIZE + 1  # a receive buffer one byte larger than any packet sees oversize


class Rejected(Exception):
    """A datagram that is dropped; ``reason`` is one of :data:`REASONS`."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass(frozen=True, slots=True)
class Packet:
    """A decoded packet: its kind, session, sequence number, time stamp (s) and payload fields."""

    kind: int
    session: int
    seq: int
    stamp: float
    fields: tuple


class Codec:
    """Encode and decode signed packets with one shared key.

    Parameters
    ----------
    key : bytes
        The shared secret (at least 16 bytes; :func:`etzd.realtime.keys.read_key`).
    """

    def __init__(self, key: bytes) -> None:
        if not isinstance(key, bytes) or len(key) < 16:
            raise ValueError("key: expected at least 16 bytes")
        self._mac = hmac.new(key, digestmod=hashlib.sha256)

    def _tag(self, body) -> bytes:
        mac = self._mac.copy()
        mac.update(body)
        return mac.digest()

    def encode(self, kind: int, session: int, seq: int, stamp: float, *fields) -> bytes:
        """One packet's bytes: header, ``PAYLOADS[kind]`` packed from ``fields``, tag."""
        payload = PAYLOADS[kind]
        body = HEADER.pack(MAGIC, FORMAT_VERSION, kind, payload.size, session, seq, stamp) + payload.pack(*fields)
        return body + self._tag(body)

    def decode(self, data: bytes, accept: frozenset = TO_DRIVE) -> Packet:
        """The packet in ``data``, of a kind in ``accept``; raise :class:`Rejected` otherwise."""
        size = len(data)
        if size < HEADER.size + TAG_SIZE:
            raise Rejected("truncated")
        if size > _MAX_SIZE:
            raise Rejected("oversized")
        magic, version, kind, length, session, seq, stamp = HEADER.unpack_from(data)
        if magic != MAGIC:
            raise Rejected("magic")
        if version != FORMAT_VERSION:
            raise Rejected("version")
        if kind not in accept:
            raise Rejected("kind")
        expected = _SIZES[kind]
        if size < expected:
            raise Rejected("truncated")
        if size > expected:
            raise Rejected("oversized")
        payload = PAYLOADS[kind]
        if length != payload.size:
            raise Rejected("length")
        body = memoryview(data)[: size - TAG_SIZE]
        if not hmac.compare_digest(self._tag(body), data[size - TAG_SIZE :]):
            raise Rejected("tag")
        fields = payload.unpack_from(data, HEADER.size)
        if not math.isfinite(stamp) or not all(math.isfinite(v) for v in fields if isinstance(v, float)):
            raise Rejected("nonfinite")
        return Packet(kind, session, seq, stamp, fields)


class Receiver:
    """One side's acceptance of packets: the codec's checks, then session and sequence, all counted.

    ``accept(data)`` returns the :class:`Packet` or None; ``counts`` (one per :data:`REASONS`) and
    ``accepted`` count what it saw.  A packet is accepted only with the current ``session`` and a
    sequence number above the last accepted one (``replayed``: equal; ``reordered``: below); the
    kinds in ``open_kinds`` (a HELLO, an ACK: they make a session) are checked by the codec only.
    """

    def __init__(self, codec: Codec, accept: frozenset, open_kinds: frozenset = frozenset()) -> None:
        self.codec = codec
        self.kinds = accept
        self.open_kinds = open_kinds
        self.session = 0
        self.last_seq = -1
        self.counts = [0] * len(REASONS)
        self.accepted = 0

    def reset(self, session: int) -> None:
        """Start a session: only its packets, with sequence numbers from anew."""
        self.session = session
        self.last_seq = -1

    def reject(self, reason: str) -> None:
        self.counts[_REASON_INDEX[reason]] += 1

    def refuse(self, reason: str) -> None:
        """Count a packet :meth:`accept` let through as rejected after all (its content is wrong)."""
        self.accepted -= 1
        self.reject(reason)

    @property
    def rejected(self) -> int:
        return sum(self.counts)

    def accept(self, data: bytes) -> Packet | None:
        try:
            packet = self.codec.decode(data, self.kinds)
        except Rejected as exc:
            self.reject(exc.reason)
            return None
        if packet.kind not in self.open_kinds:
            if packet.session != self.session or self.session == 0:
                self.reject("session")
                return None
            if packet.seq <= self.last_seq:
                self.reject("replayed" if packet.seq == self.last_seq else "reordered")
                return None
            self.last_seq = packet.seq
        self.accepted += 1
        return packet

    def rejection_counts(self) -> dict[str, int]:
        return dict(zip(REASONS, self.counts, strict=True))
