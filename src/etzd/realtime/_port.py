"""The drive server's socket: datagrams read, screened and stamped; packets signed and sent.

:class:`DrivePort` owns the UDP socket of ``etzd serve``.  During a session (``peer`` set) a
datagram from another address than the controller's is dropped as it is read (reason
``sender``; no tag check, so a flood costs one ``recvfrom`` a datagram); the rest wait in an
inbox, stamped with the time they were read, until :meth:`DrivePort.packets` checks them
through the :class:`etzd.realtime.codec.Receiver`.  A read takes at most :data:`MAX_PER_PERIOD`
datagrams and the inbox keeps at most as many from the controller, so a flood delays no step by
more than that.
"""

from __future__ import annotations

import socket
import time

from .codec import MAX_DATAGRAM

__all__ = ["DrivePort", "MAX_PER_PERIOD"]

MAX_PER_PERIOD = 512  # datagrams read at a step, and kept from the controller between two
RECEIVE_BUFFER = 8 << 20  # bytes of the socket's receive queue (SO_RCVBUFFORCE where allowed)


def _socket(bind: tuple[str, int]) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for option in (getattr(socket, "SO_RCVBUFFORCE", None), socket.SO_RCVBUF):
        if option is None:
            continue
        try:
            sock.setsockopt(socket.SOL_SOCKET, option, RECEIVE_BUFFER)
            break
        except OSError:
            continue
    sock.bind(bind)
    sock.setblocking(False)
    return sock


class DrivePort:
    """The server's socket, its inbox and its sender.

    Parameters
    ----------
    bind : (str, int)
        Address to listen on (port 0: any free port; :attr:`address` tells which).
    codec : Codec
        Signs what is sent.
    receiver : Receiver
        Checks and counts what is received.
    clock : WallClock
        Stamps the arrivals (ns) and times the waits.
    """

    def __init__(self, bind, codec, receiver, clock) -> None:
        self.codec, self.receiver, self.clock = codec, receiver, clock
        self.sock = _socket(bind)
        self.address = self.sock.getsockname()
        self.peer = None  # the session's controller: datagrams from elsewhere are dropped unread
        self._inbox: list = []

    def close(self) -> None:
        self.sock.close()

    def send(self, session, kind: int, *fields) -> None:
        """Sign and send a packet of ``kind`` to the session's controller (its next sequence number)."""
        session.seq += 1
        data = self.codec.encode(kind, session.number, session.seq, time.perf_counter_ns() * 1e-9, *fields)
        try:
            self.sock.sendto(data, session.peer)
        except OSError:  # the controller's port is gone: the watchdog ends the session
            pass

    def poll(self, limit: int = MAX_PER_PERIOD) -> None:
        """Read up to ``limit`` waiting datagrams into the inbox, stamped with the time they were read
        (ns; never before they arrived, as the clocks' offset needs)."""
        inbox = self._inbox
        now = self.clock.now
        peer = self.peer
        recvfrom = self.sock.recvfrom
        for _ in range(limit):
            try:
                data, sender = recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # an ICMP error of an earlier send
                continue
            if peer is not None and sender != peer:
                self.receiver.reject("sender")
            elif len(inbox) < MAX_PER_PERIOD:
                inbox.append((data, sender, now()))
            else:
                self.receiver.reject("state")  # more than a period can take from the controller itself

    def packets(self, limit: int = MAX_PER_PERIOD):
        """The accepted packets of the inbox and of up to ``limit`` more datagrams, with their
        senders and arrival times (ns)."""
        self.poll(limit)
        inbox, self._inbox = self._inbox, []
        for data, sender, arrival in inbox:
            packet = self.receiver.accept(data)
            if packet is not None:
                yield packet, sender, arrival

    def wait_polling(self, due: int) -> int:
        """Sleep, then spin until ``due`` (ns) taking datagrams as they arrive; the time woken."""
        remaining = due - self.clock.now()
        if remaining > self.clock.spin_ns:
            time.sleep((remaining - self.clock.spin_ns) * 1e-9)
        while True:
            now = self.clock.now()
            if now >= due:
                return now
            self.poll()
