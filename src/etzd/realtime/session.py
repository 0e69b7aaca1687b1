"""One session's state on the drive (:class:`etzd.realtime.server.DriveServer`) and its reading of the
controller's clock: the offset between the two clocks, how fast it may fall, the updates kept for later steps."""

from __future__ import annotations

import time

import numpy as np

from .codec import CORRECTION, CORRECTION_HOLDS, FF_ROWS, UPDATE, UPLOAD_HOLDS
from .drive import Drive

__all__ = ["ACQUIRE_S", "MAX_PENDING", "MAX_SLEW", "OFFSET_LEAK"]

MAX_PENDING = 64  # updates kept for later steps; steps behind past which the newest applies at once
OFFSET_LEAK = 10  # ns per period (20 ppm at 2 kHz)
MAX_SLEW = 0.05  # the share of a period by which the clocks' offset may fall in one period
# s from t'_0 during which the offset falls to the least (arrival - stamp) at once: START's own reading may be
# late by however long the drive took to read it, and the first packets of the run correct it
ACQUIRE_S = 0.05


class _Session:
    """One session's state on the drive."""

    def __init__(self, number: int, peer, tau: float, samples: int, hold: str) -> None:
        self.number, self.peer, self.tau, self.samples, self.hold = number, peer, tau, samples, hold
        self.leg_rates = np.zeros(samples * 6) if hold in UPLOAD_HOLDS else None
        self.chunks = -(-samples // FF_ROWS) if hold in UPLOAD_HOLDS else 0
        self.have = np.zeros(self.chunks, dtype=bool)
        self.seq = 0
        self.updates = 0
        self.late = 0  # updates of sample k applied at a step after k
        self.stamp_offset = 0  # ns: this clock minus the controller's, plus the least transit time
        self.t0 = 0  # the controller's t_0 on the controller's clock, ns
        self.pending: list[tuple] = []  # updates received for later steps (sample k, u... or c, p, lambda)
        self.update_kind = CORRECTION if hold in CORRECTION_HOLDS else UPDATE  # the hold's kind of update
        self.still_at = None  # when the legs stood still after stopping began (time.monotonic)
        self.still_after = None  # steps from the start of stopping to legs standing still
        self.drive: Drive | None = None
        self.last_valid = time.monotonic()

    def offset_falls_to(self, least: int, j: int) -> None:
        """Take ``least``, the least ``arrival - stamp`` (ns) of step ``j``'s packets and the offset so far.

        In the run's first :data:`ACQUIRE_S` the offset falls to it at once; after that by at most
        :data:`MAX_SLEW` of a period a period, so that a packet stamped far ahead moves the drive's
        steps by that much, not by its error.
        """
        if j * self.tau >= ACQUIRE_S:
            least = max(least, self.stamp_offset - int(self.tau * 1e9 * MAX_SLEW))
        self.stamp_offset = least
