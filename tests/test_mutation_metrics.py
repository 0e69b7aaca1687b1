"""compute_metrics against values worked out by hand on a four-sample run (the mutation target of metrics.py)."""

from __future__ import annotations

import numpy as np
import pytest

from etzd._core.layout import FLAG_SPEED, FLAG_STROKE, FLAG_UPDATED
from etzd.metrics import AXES, compute_metrics

TAU = 0.5
# four samples; the largest position |e| is z's (0.4), the largest orientation |e| phi's (0.5), above it
ERROR = np.array(
    [
        [0.1, -0.2, 0.05, 0.01, -0.03, 0.02],
        [-0.1, 0.1, 0.0, 0.0, 0.06, -0.01],
        [0.0, 0.3, -0.4, -0.5, 0.0, 0.04],
        [0.02, -0.01, 0.03, 0.002, -0.004, 0.001],
    ]
)
UPDATED = np.array([True, False, True, True])  # events at k = 0, 2, 3: gaps 1.0 s and 0.5 s
U = np.zeros((4, 6))
U[1, 2], U[2, 0] = -0.7, 0.3
COMMAND = np.zeros((4, 6))
COMMAND[3, 5], COMMAND[0, 1] = -0.9, 0.8
FLAGS = np.array([FLAG_UPDATED | FLAG_SPEED, FLAG_STROKE, FLAG_SPEED | FLAG_STROKE, FLAG_SPEED])

# by hand: sums of |e| are 1.31 (position) and 0.677 (orientation) over 4 samples x 3 axes
HAND = {
    "update_count": 3,
    "samples": 4,
    "update_ratio": 0.75,
    "MAPE": 0.4,
    "AAPE": 1.31 / 12,
    "MAOE": 0.5,
    "AAOE": 0.677 / 12,
    "max_abs_e_x": 0.1,
    "max_abs_e_y": 0.3,
    "max_abs_e_z": 0.4,
    "max_abs_e_phi": 0.5,
    "max_abs_e_theta": 0.06,
    "max_abs_e_psi": 0.04,
    "min_inter_event_time": 0.5,
    "mean_inter_event_time": 0.75,
    "final_position_error": 0.03,
    "final_orientation_error": 0.004,
    "max_leg_speed": 0.7,
    "max_command_speed": 0.9,
    "saturated_samples": 3,
    "stroke_limited_samples": 2,
    "bytes_per_update": 10,
    "upload_bytes": 7,
    "bytes_sent": 37,
}


def _close(got: dict, want: dict) -> None:
    assert set(got) == set(want)
    for key, value in want.items():
        if value is None or isinstance(value, int):
            assert got[key] == value, key
        else:
            assert got[key] == pytest.approx(value, rel=1e-12, abs=0.0), key


def test_every_metric_of_a_hand_worked_run():
    got = compute_metrics(ERROR, UPDATED, U, TAU, command=COMMAND, flags=FLAGS, bytes_per_update=10, upload_bytes=7)
    _close(got, HAND)
    assert all(type(got[k]) is int for k in ("update_count", "samples", "saturated_samples", "bytes_sent"))


def test_reversing_the_axes_swaps_position_and_orientation_metrics():
    # x y z phi theta psi -> psi theta phi z y x: z (0.4) becomes an orientation axis and phi (0.5) a position one
    swapped = compute_metrics(ERROR[:, ::-1], UPDATED, U, TAU, command=COMMAND, flags=FLAGS)
    for pos, ori in (("MAPE", "MAOE"), ("AAPE", "AAOE"), ("final_position_error", "final_orientation_error")):
        assert swapped[pos] == pytest.approx(HAND[ori], rel=1e-12)
        assert swapped[ori] == pytest.approx(HAND[pos], rel=1e-12)
    for i, axis in enumerate(AXES):
        assert swapped[f"max_abs_e_{axis}"] == HAND[f"max_abs_e_{AXES[5 - i]}"]


def test_defaults_command_is_u_no_flags_and_48_bytes():
    got = compute_metrics(ERROR, UPDATED, U, TAU)
    assert got["max_command_speed"] == pytest.approx(0.7)
    assert got["saturated_samples"] == got["stroke_limited_samples"] == 0
    assert (got["bytes_per_update"], got["upload_bytes"], got["bytes_sent"]) == (48, 0, 3 * 48)


def test_update_count_given_replaces_the_count_not_the_gaps():
    got = compute_metrics(ERROR, UPDATED, U, TAU, bytes_per_update=10, upload_bytes=7, update_count=5)
    assert (got["update_count"], got["bytes_sent"]) == (5, 57)
    assert got["update_ratio"] == pytest.approx(1.25)
    assert (got["min_inter_event_time"], got["mean_inter_event_time"]) == (pytest.approx(0.5), pytest.approx(0.75))


@pytest.mark.parametrize("events", [[], [2]])
def test_fewer_than_two_events_have_no_inter_event_time(events):
    updated = np.zeros(4, dtype=bool)
    updated[events] = True
    got = compute_metrics(ERROR, updated, U, TAU)
    assert got["update_count"] == len(events)
    assert got["min_inter_event_time"] is None and got["mean_inter_event_time"] is None


def test_two_adjacent_events_give_one_period():
    got = compute_metrics(ERROR, np.array([False, True, True, False]), U, TAU)
    assert got["min_inter_event_time"] == got["mean_inter_event_time"] == pytest.approx(TAU)
