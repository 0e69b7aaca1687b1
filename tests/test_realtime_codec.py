"""The signed packet format: round trips, and every rejection counted by its reason."""

from __future__ import annotations

import math
import os
import struct

import pytest

from etzd.errors import EtzdError
from etzd.realtime import codec as C
from etzd.realtime.keys import new_key, read_key

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))


@pytest.fixture
def codec():
    return C.Codec(KEY)


def _update(codec, seq=1, session=7, u=(0.1, -0.2, 0.3, -0.4, 0.5, -0.6), k=3):
    return codec.encode(C.UPDATE, session, seq, 1.25, k, *u)


def test_sizes_are_fixed_and_little_endian(codec):
    data = _update(codec)
    assert len(data) == C.packet_size(C.UPDATE) == 28 + 56 + 32
    assert data[:4] == b"ETZD" and data[4] == C.FORMAT_VERSION and data[5] == C.UPDATE
    assert struct.unpack_from("<H", data, 6)[0] == 56
    assert struct.unpack_from("<I", data, 8)[0] == 7
    assert struct.unpack_from("<Q", data, 12)[0] == 1
    assert struct.unpack_from("<d", data, 20)[0] == 1.25
    assert struct.unpack_from("<I4x6d", data, 28) == (3, 0.1, -0.2, 0.3, -0.4, 0.5, -0.6)


@pytest.mark.parametrize("kind", sorted(C.PAYLOADS))
def test_round_trip_every_kind(codec, kind):
    fields = _fields(C.PAYLOADS[kind])
    data = codec.encode(kind, 11, 5, -2.0, *fields)
    accept = C.TO_DRIVE if kind in C.TO_DRIVE else C.TO_CONTROLLER
    packet = codec.decode(data, accept)
    assert (packet.kind, packet.session, packet.seq, packet.stamp) == (kind, 11, 5, -2.0)
    assert packet.fields == tuple(fields)


def _fields(payload):
    """A distinct value for every field of ``payload`` (of the field's type)."""
    zeros = payload.unpack(bytes(payload.size))
    return [
        bytes(range(65, 65 + len(z))) if isinstance(z, bytes) else (i + 0.5 if isinstance(z, float) else i + 1)
        for i, z in enumerate(zeros)
    ]


def _resign(data: bytes, key: bytes = KEY) -> bytes:
    """``data``'s header and payload signed again (a forged but well-signed packet)."""
    body = data[: -C.TAG_SIZE]
    return body + C.Codec(key)._tag(body)


def _bad_packets(codec):
    good = _update(codec)
    body = good[: -C.TAG_SIZE]
    return {
        "empty": (b"", "truncated"),
        "header only": (good[:28], "truncated"),
        "one byte short": (good[:-1], "truncated"),
        "one byte long": (good + b"\0", "oversized"),
        "jumbo": (good * 20, "oversized"),
        "magic": (_resign(b"XTZD" + good[4:]), "magic"),
        "version 2": (_resign(good[:4] + bytes([2]) + good[5:]), "version"),
        "version 0": (_resign(good[:4] + bytes([0]) + good[5:]), "version"),
        "unknown kind": (_resign(good[:5] + bytes([77]) + good[6:]), "kind"),
        "telemetry to the drive": (codec.encode(C.TELEMETRY, 7, 1, 0.0, *([0] * 5 + [0.0] * 24)), "kind"),
        "length field": (_resign(good[:6] + struct.pack("<H", 55) + good[8:]), "length"),
        "other key": (_resign(good, OTHER_KEY), "tag"),
        "zero tag": (body + bytes(32), "tag"),
        "flipped tag bit": (body + bytes([good[-32] ^ 1]) + good[-31:], "tag"),
        "flipped payload bit": (body[:40] + bytes([body[40] ^ 1]) + body[41:] + good[-32:], "tag"),
        "nan command": (_update(codec, u=(math.nan, 0, 0, 0, 0, 0)), "nonfinite"),
        "inf command": (_update(codec, u=(0, 0, 0, 0, 0, -math.inf)), "nonfinite"),
        "nan stamp": (codec.encode(C.UPDATE, 7, 1, math.nan, 0, *([0.0] * 6)), "nonfinite"),
    }


@pytest.mark.parametrize("name", list(_bad_packets(C.Codec(KEY))))
def test_every_rejection_has_its_reason(codec, name):
    data, reason = _bad_packets(codec)[name]
    with pytest.raises(C.Rejected) as info:
        codec.decode(data, C.TO_DRIVE)
    assert info.value.reason == reason


def test_receiver_session_replay_reorder_counted(codec):
    rx = C.Receiver(codec, C.TO_DRIVE, open_kinds=frozenset({C.HELLO}))
    assert rx.accept(_update(codec, seq=1)) is None  # no session yet
    rx.reset(7)
    assert rx.accept(_update(codec, seq=5)).seq == 5
    assert rx.accept(_update(codec, seq=5)) is None  # the same packet again
    assert rx.accept(_update(codec, seq=4)) is None  # an older one
    assert rx.accept(_update(codec, seq=6, session=8)) is None  # another session
    assert rx.accept(_update(codec, seq=6)).seq == 6
    assert rx.accept(codec.encode(C.HELLO, 99, 0, 0.0, 5e-4, 10, 0, b"12345678")).kind == C.HELLO
    counts = rx.rejection_counts()
    assert counts["session"] == 2 and counts["replayed"] == 1 and counts["reordered"] == 1
    assert rx.accepted == 3 and rx.rejected == 4


def test_codec_refuses_a_short_key():
    with pytest.raises(ValueError, match="at least 16 bytes"):
        C.Codec(b"short")


def test_key_file_round_trip_and_refusals(tmp_path):
    path = new_key(tmp_path / "k.hex")
    key = read_key(path)
    assert len(key) == 32 and oct(os.stat(path).st_mode & 0o777) == "0o600"
    with pytest.raises(EtzdError, match="exists already"):
        new_key(path)
    os.chmod(path, 0o644)
    with pytest.raises(EtzdError, match="readable by other users"):
        read_key(path)
    bad = tmp_path / "bad.hex"
    bad.write_text("not hex\n")
    os.chmod(bad, 0o600)
    with pytest.raises(EtzdError, match="hexadecimal"):
        read_key(bad)
    short = tmp_path / "short.hex"
    short.write_text("00ff\n")
    os.chmod(short, 0o600)
    with pytest.raises(EtzdError, match="at least 16"):
        read_key(short)
    with pytest.raises(EtzdError, match="missing.hex"):
        read_key(tmp_path / "missing.hex")
