"""A flood of bad packets from other sockets, for the tests and the benchmark.

:func:`flood` sends a pool of prebuilt packets (well-formed UPDATEs signed with a key nobody has,
:func:`flood_pool`) to an address at a given rate, bounded in count and time, in batches: one
``sendmmsg(2)`` system call a batch where libc has it (Linux, through :mod:`ctypes`; Python's
:mod:`socket` has no ``sendmmsg``), one ``send`` a packet otherwise.  :func:`flood_main` runs it
from several processes, each with its own socket, for the rate one process cannot reach.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import socket
import sys
import time

from . import codec as C

__all__ = ["flood", "flood_main", "flood_pool", "BATCH"]

BATCH = 64  # packets a system call
POOL = 256  # distinct packets, sent in turn
_OTHER_KEY = bytes(range(100, 132))


def flood_pool(size: int = POOL) -> list[bytes]:
    """``size`` UPDATEs (sequence numbers 1 to ``size``) signed with a key nobody has: the drive
    must check the tag of each to drop it, unless it drops them by their sender first."""
    codec = C.Codec(_OTHER_KEY)
    return [codec.encode(C.UPDATE, 1, seq, 0.0, seq, *([0.5] * 6)) for seq in range(1, size + 1)]


class _Iovec(ctypes.Structure):
    _fields_ = [("iov_base", ctypes.c_void_p), ("iov_len", ctypes.c_size_t)]


class _Msghdr(ctypes.Structure):
    _fields_ = [
        ("msg_name", ctypes.c_void_p),
        ("msg_namelen", ctypes.c_uint32),
        ("msg_iov", ctypes.POINTER(_Iovec)),
        ("msg_iovlen", ctypes.c_size_t),
        ("msg_control", ctypes.c_void_p),
        ("msg_controllen", ctypes.c_size_t),
        ("msg_flags", ctypes.c_int),
    ]


class _Mmsghdr(ctypes.Structure):
    _fields_ = [("msg_hdr", _Msghdr), ("msg_len", ctypes.c_uint)]


def _sendmmsg():
    """libc's ``sendmmsg``, or None where there is none."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        function = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True).sendmmsg
    except (OSError, AttributeError):
        return None
    function.argtypes = [ctypes.c_int, ctypes.POINTER(_Mmsghdr), ctypes.c_uint, ctypes.c_int]
    function.restype = ctypes.c_int
    return function


class _Batches:
    """A connected socket sending the pool ``BATCH`` packets at a time (sendmmsg, or send in a loop)."""

    def __init__(self, address, pool: list[bytes]) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect(address)
        self.pool = pool
        self.next = 0
        self.call = _sendmmsg()
        if self.call is not None:  # every window of BATCH consecutive pool entries, prebuilt
            self._buffers = [ctypes.create_string_buffer(data, len(data)) for data in pool]
            iov = (_Iovec * len(pool))()
            for i, data in enumerate(pool):
                iov[i].iov_base, iov[i].iov_len = ctypes.addressof(self._buffers[i]), len(data)
            self._iov = iov
            self._messages = (_Mmsghdr * (len(pool) + BATCH))()
            for i in range(len(pool) + BATCH):
                self._messages[i].msg_hdr.msg_iov = ctypes.pointer(iov[i % len(pool)])
                self._messages[i].msg_hdr.msg_iovlen = 1

    def send(self, n: int) -> int:
        """Send the next ``n`` (at most BATCH) packets of the pool; how many went."""
        start = self.next
        if self.call is not None:
            sent = self.call(self.sock.fileno(), ctypes.byref(self._messages[start]), n, 0)
            sent = max(sent, 0)
        else:
            sent = 0
            for i in range(n):
                try:
                    self.sock.send(self.pool[(start + i) % len(self.pool)])
                except OSError:
                    break
                sent += 1
        self.next = (start + sent) % len(self.pool)
        return sent

    def close(self) -> None:
        self.sock.close()


def flood(address: tuple[str, int], rate: float, count: int, seconds: float) -> tuple[int, float]:
    """Send the pool to ``address`` at ``rate`` packets per second, ``count`` at most, for ``seconds``
    at most; return (packets sent, seconds taken).  Between batches it sleeps while it is ahead."""
    batches = _Batches(address, flood_pool())
    sent = 0
    start = time.perf_counter()
    end = start + seconds
    try:
        while sent < count:
            now = time.perf_counter()
            if now >= end:
                break
            ahead = sent / rate - (now - start)
            if ahead > 0:
                time.sleep(ahead)
                continue
            sent += batches.send(min(BATCH, count - sent))
    finally:
        batches.close()
    return sent, time.perf_counter() - start


def flood_main(host: str, port: int, rate: float, count: int, seconds: float, processes: int = 1,
               priority: int = 0) -> None:  # fmt: skip
    """Print ``ready``, wait for a line on stdin, flood from ``processes`` processes (each a share of
    ``rate`` and ``count``), print the count sent and the seconds taken.  ``priority``: 0, normal
    scheduling (a child of a SCHED_FIFO process inherits it otherwise); N, SCHED_FIFO at N, so that
    the flood keeps its rate on a loaded machine."""
    if hasattr(os, "sched_setscheduler"):
        policy = os.SCHED_FIFO if priority else os.SCHED_OTHER
        os.sched_setscheduler(0, policy, os.sched_param(priority))
    print("ready", flush=True)
    sys.stdin.readline()
    shares = [count // processes + (i < count % processes) for i in range(processes)]
    children = []
    for share in shares[1:]:
        read_end, write_end = os.pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover - the child's report reaches the parent through the pipe
            os.close(read_end)
            result = flood((host, port), rate / processes, share, seconds)
            os.write(write_end, f"{result[0]} {result[1]}".encode())
            os._exit(0)
        os.close(write_end)
        children.append((pid, read_end))
    sent, taken = flood((host, port), rate / processes, shares[0], seconds)
    for pid, read_end in children:
        with os.fdopen(read_end) as pipe:
            fields = pipe.read().split()
        os.waitpid(pid, 0)
        if len(fields) == 2:
            sent += int(fields[0])
            taken = max(taken, float(fields[1]))
    print(sent, taken, flush=True)
