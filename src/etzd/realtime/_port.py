"""The drive server's sockets: datagrams read, screened and stamped; packets signed and sent.

:class:`DrivePort` owns the UDP sockets of ``etzd serve``.  The listening socket takes HELLOs.
A session gets a socket of its own, bound to the same address and connected to its controller,
so that the kernel sorts the datagrams: the controller's go to the session's socket, which a step
reads (at most :data:`MAX_PER_PERIOD` at a time), and everything else to the listening socket,
which the wait before a step drains (at most :data:`DRAIN_PER_POLL` at a time) and counts as
``sender`` without a tag check.  What the listening socket's full queue drops during a session
(the kernel's count, ``/proc/net/udp``) is counted as ``sender`` too.  So a flood from another
address costs a step nothing, and the drive only the spare time of its waits.  Where a second
socket cannot be bound the listening socket serves the session, a datagram from another address
dropped as it is read.
"""

from __future__ import annotations

import os
import select
import socket
import sys
import time

from .codec import MAX_DATAGRAM

__all__ = ["DrivePort", "MAX_PER_PERIOD"]

MAX_PER_PERIOD = 512  # datagrams read at a step, and kept from the controller between two
DRAIN_PER_POLL = 16  # datagrams of the listening socket read at a time while waiting (about 20 us)
RECEIVE_BUFFER = 8 << 20  # bytes of the socket's receive queue (SO_RCVBUFFORCE where allowed)
_SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33 if sys.platform.startswith("linux") else None)


def _socket(bind: tuple[str, int], share: bool) -> socket.socket:
    """A non-blocking UDP socket bound to ``bind``: the listening one binds alone (a second server on
    its port is refused), then lets a session's socket (``share``) bind beside it."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for option in (_SO_RCVBUFFORCE, socket.SO_RCVBUF):
        if option is None:
            continue
        try:
            sock.setsockopt(socket.SOL_SOCKET, option, RECEIVE_BUFFER)
            break
        except OSError:
            continue
    try:
        if share:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(bind)
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    except OSError:
        sock.close()
        raise
    sock.setblocking(False)
    return sock


def kernel_drops(sock: socket.socket) -> int:
    """Datagrams the kernel dropped for ``sock`` because its queue was full (Linux; 0 elsewhere)."""
    try:
        inode = str(os.fstat(sock.fileno()).st_ino)
        with open("/proc/net/udp", encoding="ascii") as table:
            for line in table:
                fields = line.split()
                if len(fields) > 12 and fields[9] == inode:
                    return int(fields[12])
    except (OSError, ValueError):
        pass
    return 0


class DrivePort:
    """The server's sockets, its inbox and its sender.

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
        self.sock = _socket(bind, share=False)
        self.address = self.sock.getsockname()
        self.peer = None  # the session's controller
        self.session_sock: socket.socket | None = None  # bound to ``address``, connected to ``peer``
        self.drained = 0  # datagrams of the listening socket read and dropped in this session
        self._drops = 0  # the listening socket's kernel drops when last counted
        self._inbox: list = []

    def close(self) -> None:
        self.close_session()
        self.sock.close()

    def open_session(self, peer) -> None:
        """Take ``peer``'s datagrams on a socket of the session's own (the listening one where it cannot be bound)."""
        self.close_session()
        self.peer = peer
        self.drained = 0
        self._drops = kernel_drops(self.sock)
        try:
            sock = _socket(self.address, share=True)
        except OSError:
            return
        try:
            sock.connect(peer)
        except OSError:
            sock.close()
            return
        self.session_sock = sock

    def close_session(self) -> None:
        """Count the listening socket's kernel drops, then read from one socket for everyone again."""
        if self.peer is not None:
            self.count_drops()
        if self.session_sock is not None:
            self.session_sock.close()
        self.session_sock, self.peer = None, None

    def count_drops(self) -> None:
        """Count what the listening socket's full queue dropped since the last count as ``sender``."""
        drops = kernel_drops(self.sock)
        for _ in range(max(drops - self._drops, 0) if self.peer is not None else 0):
            self.receiver.reject("sender")
        self._drops = drops

    def send(self, session, kind: int, *fields) -> None:
        """Sign and send a packet of ``kind`` to the session's controller (its next sequence number)."""
        session.seq += 1
        data = self.codec.encode(kind, session.number, session.seq, time.perf_counter_ns() * 1e-9, *fields)
        try:
            if self.session_sock is not None and session.peer == self.peer:
                self.session_sock.send(data)
            else:
                self.sock.sendto(data, session.peer)
        except OSError:  # the controller's port is gone: the watchdog ends the session
            pass

    def _read_session(self, limit: int) -> None:
        """Up to ``limit`` datagrams of the session's socket (the controller's only) into the inbox."""
        inbox, now, peer, recv = self._inbox, self.clock.now, self.peer, self.session_sock.recv
        for _ in range(limit):
            try:
                data = recv(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # an ICMP error of an earlier send
                continue
            if len(inbox) < MAX_PER_PERIOD:
                inbox.append((data, peer, now()))
            else:
                self.receiver.reject("state")  # more than a period can take from the controller itself

    def _read_listening(self, limit: int) -> None:
        """Up to ``limit`` datagrams of the listening socket: during a session one from another address
        is dropped as ``sender``, the rest go to the inbox stamped with the time they were read (ns;
        never before they arrived, as the clocks' offset needs)."""
        inbox, now, peer, recvfrom = self._inbox, self.clock.now, self.peer, self.sock.recvfrom
        for _ in range(limit):
            try:
                data, sender = recvfrom(MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue
            if peer is not None and sender != peer:
                self.receiver.reject("sender")
                self.drained += 1
            elif len(inbox) < MAX_PER_PERIOD:
                inbox.append((data, sender, now()))
            else:
                self.receiver.reject("state")

    def readable(self) -> list:
        """The sockets to wait on."""
        return [self.sock] if self.session_sock is None else [self.sock, self.session_sock]

    def drain(self, limit: int = MAX_PER_PERIOD) -> None:
        """During a session on its own socket: read up to ``limit`` datagrams of the listening socket."""
        if self.session_sock is not None:
            self._read_listening(limit)

    def poll(self, limit: int = MAX_PER_PERIOD) -> None:
        """Read up to ``limit`` waiting datagrams of the controller (and, before a session, anyone's)."""
        if self.session_sock is not None:
            self._read_session(limit)
        else:
            self._read_listening(limit)

    def packets(self, limit: int = MAX_PER_PERIOD):
        """The accepted packets of the inbox and of up to ``limit`` more datagrams, with their
        senders and arrival times (ns)."""
        self.poll(limit)
        inbox, self._inbox = self._inbox, []
        for data, sender, arrival in inbox:
            packet = self.receiver.accept(data)
            if packet is not None:
                yield packet, sender, arrival

    def wait_polling(self, due: int, window: int = 0) -> int:
        """Sleep, then spin until ``due`` (ns) taking datagrams as they arrive (and draining the
        listening socket, :data:`DRAIN_PER_POLL` at a time); the time woken.  It spins the clock's
        spin or ``window`` ns, whichever is longer: a datagram read while spinning is stamped when
        it arrived, one that arrives during the sleep only when the sleep ends.  With neither (a
        clock that only sleeps: the normal scheduler, where spinning costs the process its share)
        it waits on the session's socket instead, woken by each datagram of the controller (stamped
        then), and drains the listening socket once a wake-up."""
        remaining = due - self.clock.now()
        spin = max(self.clock.spin_ns, window)
        if spin == 0 and self.session_sock is not None:
            return self._wait_selecting(due)
        if remaining > spin:
            time.sleep((remaining - spin) * 1e-9)
        while True:  # what arrived is taken at least once, also when the sleep ended late
            self.poll()
            self.drain(DRAIN_PER_POLL)
            now = self.clock.now()
            if now >= due:
                return now

    def _wait_selecting(self, due: int) -> int:
        """Block on the session's socket until ``due`` (ns), reading what arrives; the time woken."""
        sock = [self.session_sock]
        while True:
            self.poll()
            self.drain(DRAIN_PER_POLL)
            now = self.clock.now()
            if now >= due:
                return now
            select.select(sock, [], [], (due - now) * 1e-9)
