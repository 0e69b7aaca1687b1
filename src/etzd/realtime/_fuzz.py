"""Bad packets for the drive, for the tests and the benchmark: a fuzzing client and a flood.

:class:`FuzzingHexapod` is a :class:`UdpHexapod` that, besides its own packets, sends one bad
packet every period through its own socket (so that replays and reordered packets come from
the session's address), cycling through :data:`BAD_KINDS`, and counts by the reason the drive
must give.  The flood from other sockets is :mod:`etzd.realtime._flood`'s.
"""

from __future__ import annotations

import math
import os
import struct
import time
from collections import Counter

from . import codec as C
from .client import UdpHexapod

__all__ = ["FuzzingHexapod", "BAD_KINDS"]

#: The kinds of bad packet, each with the reason the drive counts it under.
BAD_KINDS = (
    ("empty", "truncated"),
    ("header only", "truncated"),
    ("one byte short", "truncated"),
    ("one byte long", "oversized"),
    ("jumbo", "oversized"),
    ("magic", "magic"),
    ("random bytes", "magic"),
    ("version 2", "version"),
    ("version 0", "version"),
    ("unknown kind", "kind"),
    ("telemetry to the drive", "kind"),
    ("length field", "length"),
    ("other key", "tag"),
    ("zero tag", "tag"),
    ("flipped tag bit", "tag"),
    ("flipped payload bit", "tag"),
    ("another session", "session"),
    ("replayed", "replayed"),
    ("reordered", "reordered"),
    ("nan command", "nonfinite"),
    ("inf stamp", "nonfinite"),
    ("hello mid-session", "state"),
    ("start mid-session", "state"),
    ("ff chunk mid-session", "state"),
)

_OTHER_KEY = bytes(range(100, 132))


def _resign(codec: C.Codec, body: bytes) -> bytes:
    return body + codec._tag(body)


class FuzzingHexapod(UdpHexapod):
    """A :class:`UdpHexapod` that sends one bad packet of :data:`BAD_KINDS` per period, in turn."""

    name = "udp-fuzzing"

    def __init__(self, address, key: bytes, silence: float | None = None, on_start=None) -> None:
        super().__init__(address, key, silence)
        self.on_start = on_start
        self.expected: Counter = Counter()
        self.bad_sent = 0
        self._next = 0
        self._other = C.Codec(_OTHER_KEY)
        self._accepted = (b"", 0)  # the last packet the drive accepts with a sequence number, and that number

    def _send(self, kind: int, *fields) -> int:
        size = super()._send(kind, *fields)
        self._accepted = (self.last_packet, self.seq)
        return size

    def _fresh(self, kind: int, *fields, session: int | None = None, stamp: float | None = None) -> bytes:
        self.seq += 1
        now = time.perf_counter_ns() * 1e-9 if stamp is None else stamp
        return self.codec.encode(kind, self.session_number if session is None else session, self.seq, now, *fields)

    def _bad(self, name: str, k: int) -> bytes:
        update = self.codec.encode(C.UPDATE, self.session_number, self.seq + 1, 0.0, k, *([0.0] * 6))
        body = update[: -C.TAG_SIZE]
        makers = {
            "empty": lambda: b"",
            "header only": lambda: update[: C.HEADER.size],
            "one byte short": lambda: update[:-1],
            "one byte long": lambda: update + b"\0",
            "jumbo": lambda: update * 12,
            "magic": lambda: _resign(self.codec, b"XTZD" + body[4:]),
            "random bytes": lambda: b"\x00" + os.urandom(99),
            "version 2": lambda: _resign(self.codec, body[:4] + bytes([2]) + body[5:]),
            "version 0": lambda: _resign(self.codec, body[:4] + bytes([0]) + body[5:]),
            "unknown kind": lambda: _resign(self.codec, body[:5] + bytes([77]) + body[6:]),
            "telemetry to the drive": lambda: self.codec.encode(
                C.TELEMETRY, self.session_number, 1, 0.0, *([0] * 5 + [0.0] * 24)
            ),  # fmt: skip
            "length field": lambda: _resign(self.codec, body[:6] + struct.pack("<H", 55) + body[8:]),
            "other key": lambda: _resign(self._other, body),
            "zero tag": lambda: body + bytes(C.TAG_SIZE),
            "flipped tag bit": lambda: body + bytes([update[-32] ^ 1]) + update[-31:],
            "flipped payload bit": lambda: body[:40] + bytes([body[40] ^ 1]) + body[41:] + update[-32:],
            "another session": lambda: self._fresh(C.HEARTBEAT, k, session=(self.session_number + 1) % 2**32 or 1),
            "replayed": lambda: self._accepted[0],
            "reordered": lambda: self.codec.encode(
                C.UPDATE, self.session_number, self._accepted[1] - 1, 0.0, k, *([9.0] * 6)
            ),  # fmt: skip
            "nan command": lambda: self._fresh(C.UPDATE, k, math.nan, 0.0, 0.0, 0.0, 0.0, 0.0),
            "inf stamp": lambda: self._fresh(C.UPDATE, k, *([0.0] * 6), stamp=math.inf),
            "hello mid-session": lambda: self._fresh(C.HELLO, 5e-4, 10, 0, b"\0" * 8),
            "start mid-session": lambda: self._fresh(C.START, 0.0),
            "ff chunk mid-session": lambda: self._fresh(C.FF_CHUNK, 0, 1, *([0.0] * 6 * C.FF_ROWS)),
        }
        return makers[name]()

    def _inject(self, k: int) -> None:
        name, reason = BAD_KINDS[self._next % len(BAD_KINDS)]
        self._next += 1
        data = self._bad(name, k)
        try:
            self.sock.send(data)
        except OSError:
            return
        if name in ("start mid-session", "ff chunk mid-session"):  # accepted, then refused for the state
            self._accepted = (data, self.seq)
        self.expected[reason] += 1
        self.bad_sent += 1

    def start(self, t0: int) -> None:
        super().start(t0)
        if self.on_start is not None:
            self.on_start()

    def write(self, k: int, command) -> None:
        super().write(k, command)
        self._inject(k)

    def idle(self, k: int) -> None:
        super().idle(k)
        self._inject(k)
