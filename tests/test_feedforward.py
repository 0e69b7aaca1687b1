"""The period-mean feed-forward holds: the path's exact leg motion per period, the decaying correction,
what they report to the estimator, and what they do in the realistic conditions."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import DecayingFeedForwardHold, MeanFeedForwardHold, RunConfig, simulate, tasks
from etzd._core import layout as L
from etzd._core.actuators import loss_uniform
from etzd.paper.models import NOISE_SENSOR

PLATFORM = etzd.StewartPlatform.default()
TAU = 5e-4
OFFSET = np.array([2e-5, -1.5e-5, 1e-5, 0.0, 0.0, 0.0])


def _rows(hold, task="ellipse", n=400):
    t = np.arange(n) * TAU
    pose_d, twist_d = tasks.get(task).sample(t)
    params = hold.params(PLATFORM, TAU, pose_d, twist_d)
    return pose_d, twist_d, params[L.MFF_ROWS :].reshape(n, L.MFF_ROW), params


@pytest.mark.parametrize("task", ["ellipse", "rhomboid"])
def test_the_mean_rate_is_the_leg_motion_over_each_period(task):
    pose_d, twist_d, rows, params = _rows(MeanFeedForwardHold(), task)
    lengths = PLATFORM.leg_lengths(pose_d)
    np.testing.assert_allclose(rows[:-1, L.MFF_MEAN : L.MFF_MEAN + 6], np.diff(lengths, axis=0) / TAU, rtol=1e-12)
    tangent = np.einsum("nij,nj->ni", PLATFORM.jacobian(pose_d), twist_d)
    np.testing.assert_allclose(rows[:, L.MFF_TANGENT : L.MFF_TANGENT + 6], tangent, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rows[-1, L.MFF_MEAN : L.MFF_MEAN + 6], tangent[-1], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(rows[:, L.MFF_LEGS : L.MFF_LEGS + 6], lengths, rtol=1e-15)
    assert params[L.MFF_DECAY] == 0.0 and _rows(DecayingFeedForwardHold(), task)[3][L.MFF_DECAY] == 1.0
    # the tangent lags: its integral misses the path's leg lengths by up to tau / 2 of the rate's change
    assert np.abs(np.cumsum(tangent[:-1], axis=0) * TAU - (lengths[1:] - lengths[0])).max() > 1e-6


@pytest.mark.parametrize("task", ["ellipse", "rhomboid"])
def test_on_an_exact_legs_plant_the_mean_feedforward_needs_one_update(task):
    trigger = etzd.ThresholdZD(50, 1e-6)
    mean = simulate(PLATFORM, task, trigger, actuator="feedforward-mean", plant="legs", jacobian="exact")
    tangent = simulate(PLATFORM, task, trigger, actuator="feedforward", plant="legs", jacobian="exact")
    assert mean.update_count == 1 and mean.metrics["MAPE"] < 1e-12
    assert tangent.update_count > 100 and tangent.metrics["MAPE"] > 5e-7


def test_zd_through_the_mean_hold_applies_its_command_plus_the_mean_minus_the_tangent():
    n = 400
    res = simulate(PLATFORM, "ellipse", etzd.ZD(50), actuator="feedforward-mean", plant="legs", duration=n * TAU)
    rows = _rows(MeanFeedForwardHold(), "ellipse", n)[2]
    expected = res.u + rows[:, L.MFF_MEAN : L.MFF_MEAN + 6] - rows[:, L.MFF_TANGENT : L.MFF_TANGENT + 6]
    np.testing.assert_allclose(res.u_applied, expected, rtol=0, atol=1e-15)


def test_the_decaying_part_removes_the_error_it_was_sent_for_where_the_held_one_overshoots():
    kw = dict(plant="legs", jacobian="exact", initial_pose=OFFSET, duration=0.5)
    trigger = etzd.ThresholdZD(50, 1.0)  # one update, at k = 0
    decay = simulate(PLATFORM, "ellipse", trigger, actuator="feedforward-decay", **kw)
    held = simulate(PLATFORM, "ellipse", trigger, actuator="feedforward-mean", **kw)
    assert decay.update_count == held.update_count == 1
    start = np.abs(decay.error[0, :3]).max()
    # sum_n tau lambda (1 - tau lambda)^n = 1: the error goes (to first order in it) and stays gone
    assert np.abs(decay.error[-100:, :3]).max() < 0.01 * start
    # held, lambda e drives it through zero and on: 0.5 s later about 24 times the start, reversed
    assert np.abs(held.error[-1, :3]).max() > 10 * start
    assert np.sign(held.error[-1, 0]) == -np.sign(decay.error[0, 0])


def test_a_decaying_update_sends_twelve_numbers():
    res = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator="feedforward-decay", duration=0.1)
    m = res.metrics
    assert (m["bytes_per_update"], m["upload_bytes"]) == (96, 48 * len(res))
    assert m["bytes_sent"] == 96 * res.update_count + 48 * len(res)


def test_the_estimator_predicts_with_what_the_mean_holds_report():
    hold = MeanFeedForwardHold()
    for actuator, source in ((hold, L.EST_FF_REPORTED), (etzd.FeedForwardHold(), L.EST_FF_PATH), (etzd.Hold(), 0)):
        p = etzd.Estimator("kalman").params(
            PLATFORM, TAU, L.KIND_EXACT, actuator, "difference", np.zeros(6), isinstance(actuator, etzd.FeedForwardHold)
        )
        assert p[L.EST_HAS_FF] == source


def _noisy(hold, bias_gain=5e-4):
    options = (("epsilon", 7e-7),)
    fields = dict(plant="legs", jacobian="exact", sensor=NOISE_SENSOR, estimator="kalman")
    fields["estimator_bias_gain"] = bias_gain
    return RunConfig("rhomboid", "threshold", 50.0, options=options, actuator=hold, **fields)


def test_under_sensor_noise_the_decaying_hold_needs_few_updates():
    """Pose noise 1e-6 on an exact plant: the filter predicts with the reported rates, so its estimate
    stays on the true pose and the trigger fires seldom; the tangent hold's own lag keeps it firing."""
    decay = _noisy("feedforward-decay").run()
    tangent = _noisy("feedforward").run()
    assert decay.update_count < 100 and decay.metrics["MAPE"] < 7e-7
    assert tangent.update_count > 10 * decay.update_count


def test_lambda_reaches_the_hold():
    seen = []

    def kernel(params, state, k, sig, command, fresh, applied):
        seen.append(sig[L.SIG_LAMBDA])
        applied[:] = command
        return 0

    class Spy(etzd.Hold):
        pass

    Spy.kernel = staticmethod(kernel)
    simulate(PLATFORM, "ellipse", etzd.ZD(37.0), actuator=Spy(limits=False), duration=3 * TAU, compiled=False)
    assert seen == [37.0, 37.0, 37.0]


@pytest.mark.parametrize("delay", [0, 3])
def test_the_sender_believes_what_arrives_after_the_delay_but_not_the_losses(delay):
    n = 60
    hold = DecayingFeedForwardHold(limits=False, delay=delay, loss=0.3, seed=2)
    pose_d, twist_d, _, params = _rows(hold, "ellipse", n)
    state = hold.new_state()
    applied = np.zeros(6)
    believed, actual = [], []
    for k in range(n):
        fresh = k % 4 == 0
        sig = etzd.signals(t=k * TAU, tau=TAU, pose=pose_d[k] + 1e-5, twist_desired=twist_d[k])
        sig[L.SIG_LAMBDA] = 50.0
        command = np.full(6, 0.01 * (k + 1)) if fresh else np.full(6, np.nan)  # only a fresh command is read
        hold.kernel_function(params, state, k, sig, command, fresh, applied)
        believed.append(sig[L.SIG_BELIEVED : L.SIG_BELIEVED + 6].copy())
        actual.append(applied.copy())
    believed, actual = np.array(believed), np.array(actual)
    agree = np.all(np.abs(believed - actual) < 1e-15, axis=1)
    lost = [k for k in range(0, n, 4) if loss_uniform(2, k) < 0.3]
    assert lost and not agree.all()  # a lost update: the legs keep the last one, the sender does not know
    first_lost = lost[0] + delay
    assert agree[:first_lost].all() and not agree[first_lost]
    assert np.abs(actual[delay:] - actual[delay]).max() > 0  # the corrections arrive and change what is applied
