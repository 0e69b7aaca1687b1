"""The drive server's sockets: the controller's datagrams on the session's own socket, everyone
else's on the listening one, read or dropped by the kernel, and every one counted as ``sender``."""

from __future__ import annotations

import socket
import sys

import pytest

from etzd.realtime import codec as C
from etzd.realtime._flood import flood, flood_pool
from etzd.realtime._port import DrivePort, kernel_drops
from etzd.realtime.clock import WallClock

KEY = bytes(range(32))
linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the kernel's sorting and drop counts")


@pytest.fixture
def port():
    codec = C.Codec(KEY)
    port = DrivePort(("127.0.0.1", 0), codec, C.Receiver(codec, C.TO_DRIVE, frozenset({C.HELLO})), WallClock())
    yield port
    port.close()


def _client(port) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.connect(port.address)
    return sock


def _counts(port) -> dict:
    return {k: v for k, v in port.receiver.rejection_counts().items() if v}


@linux_only
def test_a_session_reads_its_controller_on_its_own_socket(port):
    controller, stranger = _client(port), _client(port)
    try:
        port.open_session(controller.getsockname())
        assert port.session_sock is not None and port.readable() == [port.sock, port.session_sock]
        port.receiver.reset(9)
        update = C.Codec(KEY).encode(C.UPDATE, 9, 1, 0.0, 0, *([0.1] * 6))
        controller.send(update)
        for data in flood_pool(5):
            stranger.send(data)
        got = list(port.packets())
        assert [(p.kind, sender) for p, sender, _ in got] == [(C.UPDATE, controller.getsockname())]
        assert _counts(port) == {}  # the strangers' datagrams wait on the listening socket, unread
        port.drain()
        assert _counts(port) == {"sender": 5} and port.drained == 5
        port.close_session()
        assert port.session_sock is None and port.peer is None
    finally:
        controller.close()
        stranger.close()


@linux_only
def test_what_the_full_queue_drops_is_counted_as_sender(port):
    controller = _client(port)
    try:
        port.open_session(controller.getsockname())
        port.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # a queue of a few datagrams
        sent, _ = flood(port.address, 1e6, 2000, 10.0)
        assert sent == 2000
        assert kernel_drops(port.sock) > 0
        port.drain(10_000)
        assert 0 < port.drained < 2000
        port.count_drops()
        assert _counts(port) == {"sender": 2000}  # read and dropped, or dropped by the kernel: all counted
    finally:
        controller.close()


def test_outside_a_session_the_listening_socket_takes_everyone(port):
    hello = C.Codec(KEY).encode(C.HELLO, 5, 1, 0.0, 5e-4, 10, 0, b"\0" * 8)
    stranger = _client(port)
    try:
        stranger.send(hello)
        stranger.send(flood_pool(1)[0])
        got = list(port.packets())
        assert [p.kind for p, _, _ in got] == [C.HELLO]
        assert _counts(port) == {"tag": 1}  # no session: no sender to screen by, so the tag decides
    finally:
        stranger.close()


def test_a_second_server_on_the_port_is_refused(port):
    codec = C.Codec(KEY)
    with pytest.raises(OSError):
        DrivePort(port.address, codec, C.Receiver(codec, C.TO_DRIVE), WallClock())


@linux_only
@pytest.mark.parametrize(("spin_ns", "window"), [(0, 0), (0, 1_000_000), (200_000, 0)],
                         ids=["waiting on the socket", "listening window", "clock's spin"])  # fmt: skip
def test_the_wait_before_a_step_takes_the_controller_and_drains_the_strangers(port, spin_ns, window):
    """Whether it spins (a real-time policy) or blocks on the session's socket (a clock that only sleeps),
    the wait returns at its deadline or after, with the controller's datagrams read and the strangers' drained."""
    controller, stranger = _client(port), _client(port)
    try:
        port.clock = WallClock(spin_ns)
        port.open_session(controller.getsockname())
        port.receiver.reset(9)
        controller.send(C.Codec(KEY).encode(C.UPDATE, 9, 1, 0.0, 0, *([0.1] * 6)))
        for data in flood_pool(5):
            stranger.send(data)
        due = port.clock.now() + 2_000_000
        assert port.wait_polling(due, window) >= due
        assert port.drained == 5 and _counts(port) == {"sender": 5}
        assert [p.kind for p, _, _ in port.packets()] == [C.UPDATE]
    finally:
        controller.close()
        stranger.close()
