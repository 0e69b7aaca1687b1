"""The holds (zoh, foh, feedforward and the period-mean ones), their limits and channel (delay, loss), and
leg-length sensor noise."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import Actuator, FeedForwardHold, FirstOrderHold, Hold, RunConfig, Sensor, signals, simulate, tasks
from etzd._core import layout as L
from etzd._core.actuators import loss_uniform

PLATFORM = etzd.StewartPlatform.default()
OFFSET = np.array([0.01, -0.008, 0.006, 0.02, -0.015, 0.025])
HOLDS = {
    "zoh": Hold,
    "foh": FirstOrderHold,
    "feedforward": FeedForwardHold,
    "feedforward-mean": etzd.MeanFeedForwardHold,
    "feedforward-decay": etzd.DecayingFeedForwardHold,
}
TAU = 5e-4


def test_foh_reproduces_a_linear_command_between_updates():
    hold = FirstOrderHold(limits=False)
    params = hold.params(PLATFORM, TAU)
    state = hold.new_state()
    a, b = np.array([0.01, -0.02, 0.03, 0.0, 0.005, -0.004]), np.array([0.2, 0.1, -0.3, 0.05, 0.0, 0.7])
    applied = np.zeros(6)
    for k in range(20):
        fresh = k in (0, 4, 11)
        command = a + b * k * TAU if fresh else np.full(6, np.nan)  # only a fresh command is read
        hold.kernel_function(params, state, k, signals(t=k * TAU, tau=TAU), command, fresh, applied)
        if k < 4:
            np.testing.assert_array_equal(applied, a)  # one update: no rate yet
        else:  # the mean of the line over [t_k, t_k + tau)
            np.testing.assert_allclose(applied, a + b * (k + 0.5) * TAU, rtol=1e-13, atol=1e-17)


def test_feedforward_with_an_update_at_every_sample_is_zd():
    for task in ("rhomboid", "ellipse"):
        zd = simulate(PLATFORM, task, etzd.ZD(50), actuator="zoh")
        ff = simulate(PLATFORM, task, etzd.ZD(50), actuator="feedforward")
        np.testing.assert_allclose(ff.u_applied, zd.u_applied, rtol=0, atol=1e-15)
        np.testing.assert_allclose(ff.pose_actual, zd.pose_actual, rtol=0, atol=1e-15)
        assert ff.metrics["MAPE"] == pytest.approx(zd.metrics["MAPE"], rel=1e-9)


def test_feedforward_transmits_the_correction_and_plays_the_path():
    res = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(50, 1e9), actuator="feedforward", duration=0.2)
    assert res.update_count == 1  # only k = 0: the legs play l_dot_d(t) + c_0
    pose_d, twist_d = tasks.get("ellipse").sample(res.t)
    ff = np.einsum("nij,nj->ni", PLATFORM.jacobian(pose_d), twist_d)
    np.testing.assert_allclose(res.u_applied, ff + (res.u[0] - ff[0]), rtol=0, atol=1e-15)


@pytest.mark.parametrize("hold", sorted(HOLDS))
@pytest.mark.parametrize("controller", [etzd.ZD(50), etzd.ThresholdZD(50, 1e-5), etzd.RelativeZD(50, 0.05)])
def test_saturation_never_applies_more_than_the_limit(hold, controller):
    res = simulate(PLATFORM, "rhomboid", controller, actuator=hold, duration=0.3, initial_pose=OFFSET)
    assert np.abs(res.u_applied).max() <= PLATFORM.max_leg_speed
    assert res.metrics["saturated_samples"] > 0


@pytest.mark.parametrize("hold", sorted(HOLDS))
def test_stroke_limit_with_every_hold(hold):
    escape = tasks.from_function(
        lambda t: np.outer(t, [0, 0, 1.0, 0, 0, 0]), lambda t: np.tile([0, 0, 1.0, 0, 0, 0], (len(t), 1)), name="escape"
    )
    res = simulate(PLATFORM, escape, etzd.ThresholdZD(50, 1e-4), actuator=hold, duration=0.5, check_task=False)
    assert len(res) == 1000 and res.metrics["stroke_limited_samples"] > 0
    assert np.all(res.leg_lengths <= PLATFORM.max_leg_length) and np.all(res.leg_lengths >= PLATFORM.min_leg_length)


def test_bytes_sent():
    for name, per_update in (("zoh", 48), ("foh", 96), ("feedforward", 48)):
        res = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator=name, duration=0.1)
        m = res.metrics
        upload = 48 * len(res) if name == "feedforward" else 0
        assert (m["bytes_per_update"], m["upload_bytes"]) == (per_update, upload)
        assert m["bytes_sent"] == per_update * res.update_count + upload


# ----------------------------------------------------------------------------- the channel


@pytest.mark.parametrize("hold", sorted(HOLDS))
def test_no_delay_no_loss_is_the_plain_run_bit_for_bit(hold):
    kw = dict(duration=0.5, initial_pose=OFFSET / 10)
    plain = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator=hold, **kw)
    channel = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator=HOLDS[hold](delay=0, loss=0.0, seed=9), **kw)
    for name in ("u", "u_applied", "pose_actual", "flags"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(channel, name))


def test_delay_shifts_the_applied_command():
    res = simulate(PLATFORM, "ellipse", etzd.ZD(50), actuator=Hold(limits=False, delay=3), duration=0.1)
    np.testing.assert_array_equal(res.u_applied[:3], 0.0)
    np.testing.assert_array_equal(res.u_applied[3:], res.u[:-3])


def test_loss_keeps_the_last_command_and_is_seeded():
    def run(seed, loss=0.3):
        return simulate(PLATFORM, "ellipse", etzd.ZD(50), actuator=Hold(limits=False, loss=loss, seed=seed), duration=1)

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a.u_applied, b.u_applied)
    assert not np.array_equal(a.u_applied, c.u_applied)
    kept = np.all(a.u_applied[1:] == a.u_applied[:-1], axis=1)  # a lost update: the legs keep the last one
    received = np.all(a.u_applied[1:] == a.u[1:], axis=1)
    assert np.all(kept | received)
    assert 0.25 < kept.mean() < 0.35
    lost = np.array([loss_uniform(1, k) < 0.3 for k in range(1, len(a))])
    np.testing.assert_array_equal(kept, lost)
    assert a.metrics["MAPE"] < 3 * run(0, loss=0.0).metrics["MAPE"]


@pytest.mark.parametrize("hold", sorted(HOLDS))
def test_delay_and_loss_are_deterministic_and_track(hold):
    kw = dict(duration=2.0, actuator=HOLDS[hold](delay=2, loss=0.1, seed=5))
    a = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 3e-6), **kw)
    b = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 3e-6), **kw)
    np.testing.assert_array_equal(a.pose_actual, b.pose_actual)
    assert a.metrics["MAPE"] < 1e-4
    assert a.params["delay"] == 2 and a.params["loss"] == 0.1 and a.params["loss_seed"] == 5


def test_run_config_channel_fields():
    plain = RunConfig("ellipse", "zd", duration=0.1)
    assert "delay" not in plain.to_dict()  # identities of runs without a channel are unchanged
    lossy = RunConfig("ellipse", "zd", duration=0.1, actuator="foh", delay=2, loss=0.1, loss_seed=3)
    data = lossy.to_dict()
    assert (data["delay"], data["loss"], data["loss_seed"]) == (2, 0.1, 3)
    assert RunConfig.from_dict(data) == lossy and lossy.key() != RunConfig("ellipse", "zd", duration=0.1).key()
    res = lossy.run()
    direct = simulate(
        PLATFORM, "ellipse", etzd.ZD(50), duration=0.1, actuator=FirstOrderHold(delay=2, loss=0.1, seed=3)
    )
    np.testing.assert_array_equal(res.u_applied, direct.u_applied)
    with pytest.raises(etzd.EtzdError, match="loss"):
        RunConfig("ellipse", "zd", loss=1.0)
    with pytest.raises(etzd.EtzdError, match="delay"):
        RunConfig("ellipse", "zd", delay=-1)


# ----------------------------------------------------------------------------- compiled and Python agree


class _Python(Actuator):
    def __init__(self, hold):
        self.hold = hold
        self.name, self.bytes_per_update = hold.name, hold.bytes_per_update
        self.kernel = hold.kernel_function.py_func
        self.state_size = hold.state_size

    def params(self, platform, tau, pose_desired=None, twist_desired=None):
        return self.hold.params(platform, tau, pose_desired, twist_desired)


@pytest.mark.parametrize("hold", sorted(HOLDS))
def test_compiled_and_python_holds_agree(hold):
    actuator = HOLDS[hold](delay=2, loss=0.2, seed=4)
    kw = dict(duration=0.3, initial_pose=OFFSET / 10)
    py = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(50, 2e-6), actuator=_Python(actuator), compiled=False, **kw)
    jit = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(50, 2e-6), actuator=actuator, **kw)
    np.testing.assert_array_equal(py.updated, jit.updated)
    np.testing.assert_allclose(py.u_applied, jit.u_applied, rtol=0, atol=1e-15)
    np.testing.assert_allclose(py.pose_actual, jit.pose_actual, rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- leg-length noise


def test_leg_length_noise_reaches_the_controller_by_forward_kinematics():
    sensor = Sensor(leg_length_std=1e-6, seed=3)
    res = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), duration=0.5, sensor=sensor)
    assert np.abs(res.pose_measured - res.pose_actual).max() > 1e-7
    noise = sensor.noise(len(res))[:, L.NOISE_LEGS : L.NOISE_LEGS + 6]
    np.testing.assert_allclose(PLATFORM.leg_lengths(res.pose_measured), res.leg_lengths + noise, rtol=0, atol=1e-11)
    again = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), duration=0.5, sensor=sensor)
    other = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), duration=0.5, sensor=Sensor(leg_length_std=1e-6, seed=4))
    np.testing.assert_array_equal(res.pose_measured, again.pose_measured)
    assert not np.array_equal(res.pose_measured, other.pose_measured)
    assert res.params["sensor"]["leg_length_std"] == 1e-6
    assert "leg_length_std" not in Sensor(1e-6).as_dict()


def test_leg_noise_compiled_and_python_loops_agree():
    sensor = Sensor(1e-6, 1e-6, seed=2, leg_length_std=1e-6)
    kw = dict(duration=0.2, sensor=sensor, initial_pose=OFFSET / 10)
    a = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 3e-6), **kw)
    b = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 3e-6), compiled=False, **kw)
    np.testing.assert_array_equal(a.updated, b.updated)
    np.testing.assert_allclose(a.pose_measured, b.pose_measured, rtol=0, atol=1e-15)


def test_pose_noise_stream_is_unchanged_by_leg_noise():
    pose_only = Sensor(1e-6, 2e-6, seed=7).noise(50)
    std = np.array([1e-6] * 3 + [2e-6] * 3)
    np.testing.assert_array_equal(pose_only[:, :6], np.random.default_rng(7).standard_normal((50, 6)) * std)
    np.testing.assert_array_equal(pose_only[:, 6:], 0.0)


def test_feedforward_leg_rates_are_kept_only_for_frozen_paths():
    hold = etzd.actuators.get_actuator("feedforward")
    t = np.arange(200) * 5e-4
    pose, twist = etzd.tasks.ellipse().sample(t)
    pose, twist = np.array(pose), np.array(twist)
    expected = np.einsum("nij,nj->ni", etzd.kinematics.jacobian(PLATFORM, pose, "exact"), twist).ravel()
    writable = hold.params(PLATFORM, 5e-4, pose, twist)
    np.testing.assert_array_equal(writable[L.ACT_FF :], expected)
    twist *= 2.0  # a writable path that changes is recomputed
    np.testing.assert_array_equal(hold.params(PLATFORM, 5e-4, pose, twist)[L.ACT_FF :], 2.0 * expected)
    pose.setflags(write=False)
    twist.setflags(write=False)
    first = hold.params(PLATFORM, 5e-4, pose, twist)
    again = hold.params(PLATFORM, 5e-4, pose, twist)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(again[L.ACT_FF :], 2.0 * expected)
    other = etzd.StewartPlatform.symmetric(base_radius=0.55)
    moved = hold.params(other, 5e-4, pose, twist)[L.ACT_FF :]
    assert not np.array_equal(moved, first[L.ACT_FF :])  # another platform: its own rates
    # a run with the kept rates equals one computed afresh
    kw = dict(duration=0.3, actuator="feedforward")
    a = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 2.5e-6), **kw)
    b = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 2.5e-6), **kw)
    c = simulate(PLATFORM, etzd.tasks.from_function(etzd.tasks.rhomboid().pose_fn, etzd.tasks.rhomboid().twist_fn),
                 etzd.ThresholdZD(50, 2.5e-6), **kw)  # fmt: skip
    np.testing.assert_array_equal(a.u_applied, b.u_applied)
    np.testing.assert_array_equal(a.u_applied, c.u_applied)
