"""Clocks of the real-time loop: the wall clock (sleep, then spin) and an ideal simulated one.

Both count integer nanoseconds.  :meth:`WallClock.wait_until` sleeps until ``spin`` before the
deadline and spins on :func:`time.perf_counter_ns` (``CLOCK_MONOTONIC`` on Linux) for the rest:
under a real-time policy (SCHED_FIFO, SCHED_RR) a sleep alone wakes tens of microseconds late,
and spinning costs nobody else.  Under the normal scheduler spinning costs the process its
share of the CPU, so that a loaded machine preempts it for milliseconds: there the default is
to sleep only (:func:`default_spin_ns`).  :class:`SimulatedClock` returns at every deadline
exactly, so a run on it has no jitter and no misses (the clock of the tests that compare a
real-time run with :func:`etzd.simulate`), unless it is given stalls: then it wakes that much
late at the chosen times, as a loaded machine does, deterministically.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import os
import sys
import time

from ..errors import EtzdError

__all__ = ["WallClock", "SimulatedClock", "DEFAULT_SPIN_NS", "default_spin_ns", "collector_paused"]

DEFAULT_SPIN_NS = 50_000  # under a real-time policy
_PR_SET_TIMERSLACK = 29


def _tighten_timer_slack() -> None:
    """Ask Linux for 1 ns of timer slack (default 50 us), so that a sleep wakes closer to its time."""
    if not sys.platform.startswith("linux"):
        return
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_TIMERSLACK, 1, 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - no prctl in this libc
        pass


def default_spin_ns() -> int:
    """The spin for this process's scheduling policy, ns: :data:`DEFAULT_SPIN_NS` under SCHED_FIFO or
    SCHED_RR, 0 (sleep only) otherwise."""
    try:
        policy = os.sched_getscheduler(0)
    except (AttributeError, OSError):  # pragma: no cover - no POSIX scheduling here
        return 0
    return DEFAULT_SPIN_NS if policy in (os.SCHED_FIFO, os.SCHED_RR) else 0


class WallClock:
    """The monotonic wall clock, in ns.

    Parameters
    ----------
    spin_ns : int, optional
        How long before a deadline :meth:`wait_until` stops sleeping and spins, ns
        (by default 50 us under a real-time policy, SCHED_FIFO or SCHED_RR, and 0 otherwise: the
        process's policy when the clock is made).
    """

    ideal = False
    name = "wall"

    def __init__(self, spin_ns: int | None = None) -> None:
        self.spin_ns = default_spin_ns() if spin_ns is None else int(spin_ns)
        _tighten_timer_slack()

    @staticmethod
    def now() -> int:
        return time.perf_counter_ns()

    def wait_until(self, deadline: int) -> int:
        """Return at ``deadline`` or as soon after it as the machine allows.

        Parameters
        ----------
        deadline : int
            ns on this clock.

        Returns
        -------
        int
            The time woken, ns.
        """
        now = time.perf_counter_ns()
        remaining = deadline - now
        if remaining > self.spin_ns:
            time.sleep((remaining - self.spin_ns) * 1e-9)
        while now < deadline:
            now = time.perf_counter_ns()
        return now


class SimulatedClock:
    """An ideal clock: :meth:`~etzd.realtime.SimulatedClock.wait_until` advances it to the deadline at once.

    Parameters
    ----------
    start : int
        The time it starts at, ns.
    stalls : dict of float to float, optional
        ``{at: length}``, s: the first wait for a deadline ``at`` or more after the first deadline
        waited for wakes ``length`` late (the runner then runs its late samples back to back, and
        an in-process drive steps on with what it holds).  None: no stall.
    """

    def __init__(self, start: int = 0, stalls: dict | None = None) -> None:
        self._now = int(start)
        self._first: int | None = None
        self._stalls = sorted((round(at * 1e9), round(length * 1e9)) for at, length in (stalls or {}).items())
        if any(at < 0 or length < 0 for at, length in self._stalls):
            raise EtzdError(f"stalls: expected times and lengths >= 0 s, got {stalls}")
        self.ideal = not self._stalls
        self.name = "ideal" if self.ideal else "simulated, with stalls"

    def now(self) -> int:
        return self._now

    def wait_until(self, deadline: int) -> int:
        """Advance to ``deadline`` at once (and by a stall's length, when one is due).

        Parameters
        ----------
        deadline : int
            ns on this clock.

        Returns
        -------
        int
            The time woken, ns.
        """
        self._now = max(self._now, int(deadline))
        if self._first is None:
            self._first = int(deadline)
        while self._stalls and deadline - self._first >= self._stalls[0][0]:
            self._now += self._stalls.pop(0)[1]
        return self._now


@contextlib.contextmanager
def collector_paused():
    """Python's cyclic garbage collector off for the block (a full collection can take milliseconds,
    a period's worth several times over); what is alive before it is frozen out of later collections,
    and one collection runs after it."""
    was_enabled = gc.isenabled()
    gc.collect()
    gc.freeze()
    gc.disable()
    try:
        yield
    finally:
        gc.unfreeze()
        if was_enabled:
            gc.enable()
        gc.collect()
