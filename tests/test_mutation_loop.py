"""The loop's firing rule with a scheduled trigger: an event exactly where ``J > 0`` and the Zeno guard allow.

``J`` is +1 at chosen samples and -1 elsewhere, so the samples that update are known by hand: ``k = 0``,
then every positive sample at least ``min_interval`` samples after the last update, however long ago
that was, and every ``max_interval`` samples without one.
"""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import Controller, Trigger, simulate

PLATFORM = etzd.StewartPlatform.default()


class Scheduled(Trigger):
    """``J = 1`` at samples 2, 5, 6, 9, 10 and 11 (of 20), ``J = -1`` elsewhere."""

    name = "scheduled"

    @staticmethod
    def kernel(params, state, k, sig):
        return 1.0 if k in (2, 5, 6, 9, 10, 11) else -1.0


def _updates(min_interval: int, max_interval: int) -> list[int]:
    trigger = Scheduled()
    trigger.set_intervals(min_interval, max_interval)
    result = simulate(PLATFORM, "rhomboid", Controller(50.0, trigger), plant="pose", duration=0.01, compiled=False)
    assert len(result) == 20
    return np.flatnonzero(result.updated).tolist()


@pytest.mark.parametrize(
    ("min_interval", "max_interval", "updates"),
    [
        (1, 0, [0, 2, 5, 6, 9, 10, 11]),  # every positive sample
        (3, 0, [0, 5, 9]),  # 2 is too soon after 0; 6 after 5; 10, 11 after 9
        (4, 0, [0, 5, 9]),  # 9 is exactly 4 after 5
        (5, 0, [0, 5, 10]),  # positive at 10, 5 after 5: a guard that has long passed still lets J decide
        (1, 7, [0, 2, 5, 6, 9, 10, 11, 18]),  # the heartbeat 7 samples after 11
        (1, 1, list(range(20))),  # a heartbeat every sample, whatever J
        # heartbeats 4 after each update (4, 8, 15, 19); J fires at 11, 3 after 8; 2, 5, 6, 9, 10 come too soon
        (3, 4, [0, 4, 8, 11, 15, 19]),
    ],
)
def test_updates_are_the_hand_worked_samples(min_interval, max_interval, updates):
    assert _updates(min_interval, max_interval) == updates
