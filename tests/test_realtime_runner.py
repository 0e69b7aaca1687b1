"""The real-time runner against the in-process hexapod: on an ideal clock it is the simulator."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd.errors import EtzdError
from etzd.realtime import (
    HardwareError,
    RealtimeError,
    SimulatedClock,
    SimulatedHexapod,
    WallClock,
    run_realtime,
)

PLATFORM = etzd.StewartPlatform.default()
ARRAYS = ("pose_actual", "pose_measured", "u", "u_applied", "updated", "J", "leg_lengths", "flags")
CASES = [
    ("zd", etzd.ZD(50), "zoh", "legs"),
    ("etzd", etzd.ETZD(50, 15), "foh", "legs"),
    ("threshold", etzd.ThresholdZD(50), "feedforward", "legs"),
    ("mixed", etzd.MixedZD(50, 0.05, 1e-4), "zoh", "pose"),
    ("etzd-ideal", etzd.ETZD(100, 25), "ideal", "pose"),
    ("etzd-mean", etzd.ETZD(50, 15), "feedforward-mean", "legs"),
    ("zd-decay", etzd.ZD(50), "feedforward-decay", "pose"),
    ("threshold-decay", etzd.ThresholdZD(50, epsilon=2e-6), "feedforward-decay", "legs"),
]


@pytest.mark.parametrize(("name", "controller", "hold", "plant"), CASES, ids=[c[0] for c in CASES])
def test_ideal_clock_equals_simulate(name, controller, hold, plant):
    task = "ellipse" if hold == "ideal" else "rhomboid"
    ref = etzd.simulate(PLATFORM, task, controller, duration=0.4, plant=plant, actuator=hold)
    clock = SimulatedClock()
    got = run_realtime(PLATFORM, task, controller, SimulatedHexapod(clock, plant), duration=0.4, actuator=hold,
                       clock=clock)  # fmt: skip
    for field in ARRAYS:
        np.testing.assert_array_equal(getattr(got, field), getattr(ref, field), err_msg=field)
    assert got.metrics == ref.metrics
    timing = got.timing.summary()
    assert timing["deadline_misses"] == 0 and timing["jitter_max_us"] == 0.0 and timing["stale_readings"] == 0
    assert timing["packets_sent"] == ref.update_count == timing["drive"]["updates_received"]
    assert timing["drive_rows_unseen"] == 0 and timing["applied_unknown"] == 0


def test_a_wrong_sign_would_show():
    """The comparison above can fail: a drive that applies the negated command differs at once."""
    clock = SimulatedClock()

    class Backwards(SimulatedHexapod):
        def write(self, k, command):
            super().write(k, -command)

    ref = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=0.05, plant="legs")
    got = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), Backwards(clock), duration=0.05, clock=clock)
    assert not np.allclose(got.pose_actual[2:], ref.pose_actual[2:], atol=1e-9)
    assert got.metrics["MAPE"] > 5 * ref.metrics["MAPE"]


def test_wall_clock_run_counts_packets_and_times_periods():
    clock = WallClock()
    result = run_realtime(PLATFORM, "rhomboid", etzd.ETZD(50, 15), SimulatedHexapod(clock), duration=0.1, clock=clock)
    timing = result.timing.summary()
    assert timing["clock"] == "wall" and timing["periods"] == 200 == len(result)
    assert timing["packets_sent"] == result.update_count == timing["drive"]["updates_received"]
    assert timing["compute_p50_us"] > 0.0 and timing["jitter_p50_us"] >= 0.0
    assert result.timing.jitter.shape == result.timing.compute.shape == (200,)
    assert "timing" in result.summary() and result.params["derived"]["hardware"] == "in-process"


def test_a_lost_drive_ends_the_run_with_its_samples():
    clock = SimulatedClock()

    class Dying(SimulatedHexapod):
        def read(self, measurement):
            if self.drive.step_index >= 30:
                raise HardwareError("the drive stopped answering")
            super().read(measurement)

    with pytest.raises(RealtimeError, match="stopped at step 30 .*stopped answering; 30 samples kept") as info:
        run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), Dying(clock), duration=0.1, clock=clock)
    assert len(info.value.result) == 30 and info.value.step == 30


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tau": -1.0}, "tau"),
        ({"actuator": etzd.Hold(delay=2)}, "without a simulated channel"),
        ({"jacobian": "wrong"}, "jacobian"),
        ({"trigger_input": "later"}, "trigger_input"),
        ({"hardware": object()}, "hardware"),
    ],
)
def test_bad_arguments_are_one_line_errors(kwargs, message):
    clock = SimulatedClock()
    args = {"hardware": SimulatedHexapod(clock), "duration": 0.01, "clock": clock, **kwargs}
    hardware = args.pop("hardware")
    with pytest.raises(EtzdError, match=message):
        run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), hardware, **args)


@pytest.mark.parametrize(
    ("estimator", "integral_gain"),
    [(etzd.Estimator("kalman", gain=0.02, bias_gain=5e-4), 0.0), (None, 500.0), (etzd.Estimator("kalman"), 2000.0)],
    ids=["kalman with bias", "integral", "both"],
)
@pytest.mark.parametrize(("hold", "plant", "epsilon"), [("feedforward", "legs", 2.5e-6),
                                                       ("feedforward-decay", "pose", 1e-7)])  # fmt: skip
def test_ideal_clock_equals_simulate_with_the_estimator_and_integral_action(estimator, integral_gain, hold, plant,
                                                                            epsilon):  # fmt: skip
    """The estimator stage and the integration-enhanced law run on the real-time path as in the simulator
    (with the decaying hold the estimator predicts with what the hold's sender believes it applies; on the
    exact legs plant that hold leaves the threshold nothing to send, hence the pose plant)."""
    controller = etzd.ThresholdZD(50, epsilon=epsilon)
    kw = dict(duration=0.4, actuator=hold, estimator=estimator, integral_gain=integral_gain)
    ref = etzd.simulate(PLATFORM, "rhomboid", controller, plant=plant, **kw)
    clock = SimulatedClock()
    got = run_realtime(PLATFORM, "rhomboid", controller, SimulatedHexapod(clock, plant), clock=clock, **kw)
    for field in ARRAYS:
        np.testing.assert_array_equal(getattr(got, field), getattr(ref, field), err_msg=field)
    assert got.metrics == ref.metrics
    plain = etzd.simulate(PLATFORM, "rhomboid", controller, plant=plant, duration=0.4, actuator=hold)
    assert not np.array_equal(plain.u, ref.u)  # the stage did act: the equality above is not the plain run's


def test_the_decaying_hold_on_the_drive_is_not_the_mean_one():
    """The two period-mean holds differ on a plant the controller does not model exactly (the equality
    with the simulator above then tests the decay, not only the mean rates)."""
    runs = {}
    for hold in ("feedforward-mean", "feedforward-decay"):
        clock = SimulatedClock()
        runs[hold] = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), SimulatedHexapod(clock, "pose"), duration=0.2,
                                  actuator=hold, clock=clock)  # fmt: skip
    assert not np.array_equal(runs["feedforward-mean"].u_applied, runs["feedforward-decay"].u_applied)


def test_a_stalled_clock_wakes_late_once_and_the_runner_catches_up():
    clock = SimulatedClock(stalls={0.05: 4e-3})
    result = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), SimulatedHexapod(clock), duration=0.1, clock=clock)
    timing = result.timing.summary()
    assert timing["clock"] == "simulated, with stalls" and len(result) == 200
    assert timing["jitter_max_us"] == pytest.approx(4000.0)  # the stalled wake-up, 4 ms late
    assert 0 < timing["deadline_misses"] <= 8  # the samples run back to back after it
    with pytest.raises(EtzdError, match="stalls"):
        SimulatedClock(stalls={0.05: -1e-3})


class StopCounting(SimulatedHexapod):
    def __init__(self, clock):
        super().__init__(clock)
        self.stopped_at = []

    def stop(self, k):
        self.stopped_at.append(k)
        super().stop(k)


def test_a_stall_longer_than_max_lag_stops_the_run_and_the_drive():
    # the wait for t_100 = 0.05 s wakes 120 ms late: sample 100 reads the drive's step 340, 240 steps
    # (120 ms) ahead, past the 100 ms allowed (the in-process hexapod has no watchdog: the default 0.1 s);
    # the 99 samples recorded whole before it are kept
    clock = SimulatedClock(stalls={0.05: 0.12})
    hexapod = StopCounting(clock)
    with pytest.raises(RealtimeError, match=r"the controller fell 240 steps \(120 ms\) behind the drive "
                       r"\(max_lag 100 ms\): sample 100 read the drive's step 340") as caught:  # fmt: skip
        run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), hexapod, duration=0.3, clock=clock)
    assert len(caught.value.result) == 99 == caught.value.step and hexapod.stopped_at == [99]
    # allowed 200 ms, or by default a drive's watchdog time of 300 ms, the same stall is ridden out:
    # the runner catches up and the run completes
    for max_lag, watchdog in ((0.2, None), (None, 0.3)):
        clock = SimulatedClock(stalls={0.05: 0.12})
        hexapod = StopCounting(clock)
        hexapod.watchdog = watchdog
        result = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), hexapod, duration=0.3, clock=clock, max_lag=max_lag)
        assert len(result) == 600 and hexapod.stopped_at == [599]


@pytest.mark.parametrize("max_lag", [0.0, -0.1, float("nan"), 11.0, True, "0.1"])
def test_a_bad_max_lag_is_refused_before_anything_is_sent(max_lag):
    clock = SimulatedClock()
    with pytest.raises(EtzdError, match=r"max_lag: expected a time in \(0, 10\] s"):
        run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), SimulatedHexapod(clock), duration=0.1, clock=clock,
                     max_lag=max_lag)  # fmt: skip


@pytest.mark.parametrize("task", ["rhomboid", "ellipse"])
def test_the_feedforward_hold_rides_out_a_stall_that_the_zero_order_hold_does_not(task):
    """A 9 ms stall of the controller: with the zero-order hold the legs keep their last velocity for
    it, with the feed-forward hold the drive plays the path on (and the held correction), so ZD's
    tracking stays its offline tracking -- which is the zero-order hold's, updating every period."""
    ratios, offline_poses = {}, {}
    for hold in ("zoh", "feedforward"):
        offline = etzd.simulate(PLATFORM, task, etzd.ZD(50), duration=1.0, actuator=hold, plant="legs")
        clock = SimulatedClock(stalls={0.37: 9e-3})
        got = run_realtime(PLATFORM, task, etzd.ZD(50), SimulatedHexapod(clock), duration=1.0, actuator=hold,
                           clock=clock)  # fmt: skip
        assert got.timing.summary()["deadline_misses"] > 0 and got.update_count == 2000
        ratios[hold] = got.metrics["MAPE"] / offline.metrics["MAPE"]
        offline_poses[hold] = offline.pose_actual
    np.testing.assert_allclose(offline_poses["zoh"], offline_poses["feedforward"], rtol=0, atol=1e-15)
    assert ratios["zoh"] > 3.0
    assert ratios["feedforward"] == pytest.approx(1.0, abs=0.01)


def test_a_late_feedforward_update_keeps_the_correction_it_meant():
    """An update of sample k applied at step j > k: ``l_dot_d(t_j) + (u - l_dot_d(t_k))``, not ``u``."""
    from etzd.realtime.drive import Drive

    rates = np.outer(np.arange(1, 5), [1e-3, -2e-3, 3e-3, 1e-3, -1e-3, 2e-3])  # l_dot_d(t_k) for k = 0..3
    u = np.full(6, 4e-3)
    on_time, late = (Drive(PLATFORM, "legs", "feedforward", 5e-4, 4, rates) for _ in range(2))
    for drive in (on_time, late):
        drive.step(u)
        drive.step()
    on_time.step(u)  # its own step: u as sent
    late.step(u, sample=0)  # sample 0's update at step 2
    np.testing.assert_allclose(on_time.applied, u, rtol=1e-12)
    np.testing.assert_allclose(late.applied, rates[2] + u - rates[0], rtol=1e-12)


def test_a_period_mean_hold_applies_the_packet_from_its_arrival_with_the_decay_restarted():
    """The drive's half of the period-mean holds: ``m(t_j) + c + (1 - tau lambda)^n p``, ``n`` the steps
    since the packet arrived, whatever sample it was made for (the packet is a correction already)."""
    from etzd.realtime.drive import Drive

    tau, lam = 5e-4, 50.0
    means = np.outer(np.arange(1, 6), [1e-3, -2e-3, 3e-3, 1e-3, -1e-3, 2e-3])  # m(t_j) for j = 0..4
    c, p = np.full(6, 4e-3), np.array([1e-3, -1e-3, 2e-3, 0.0, 5e-4, -5e-4])
    drive = Drive(PLATFORM, "legs", "feedforward-decay", tau, 5, means)
    assert drive.update_size == 13
    drive.step()
    np.testing.assert_array_equal(drive.applied, means[0])  # nothing received yet: the path's mean rates
    drive.step(np.concatenate([c, p, [lam]]), sample=0)  # sample 0's packet, arriving at step 1
    for n, j in enumerate(range(1, 5)):
        if j > 1:
            drive.step()
        np.testing.assert_allclose(drive.applied, means[j] + c + (1 - tau * lam) ** n * p, rtol=1e-12, atol=0)


def test_a_refused_real_time_policy_is_one_line_naming_the_limit(monkeypatch):
    """``--rt-priority`` without the privilege: the error says what would grant it (no traceback)."""
    import argparse
    import os

    from etzd.realtime.cli import _scheduling

    def refuse(*args):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    with pytest.raises(EtzdError, match=r"--rt-priority 20: SCHED_FIFO refused .*RLIMIT_RTPRIO of 20 or more"):
        _scheduling(argparse.Namespace(rt_priority=20, spin=None))
    with pytest.raises(EtzdError, match="--rt-priority: expected 1 to 99, got 120"):
        _scheduling(argparse.Namespace(rt_priority=120, spin=None))


@pytest.mark.parametrize("value", ["0", "-5", "20000", "nan"])
def test_a_bad_max_lag_flag_is_one_line_before_the_key_is_read(tmp_path, capsys, value):
    from etzd.cli import main

    missing = tmp_path / "no.key"  # never read: the flag is checked first
    code = main(["control", "--connect", "127.0.0.1:9", "--key", str(missing), "--task", "rhomboid",
                 "--controller", "zd", "--max-lag", value])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    expected = f"etzd control: error: --max-lag: expected more than 0 and at most 10000 ms, got {value}"
    assert code == 2 and err == [expected]


def test_the_timing_figure_refuses_a_fifo_and_replaces_a_file(tmp_path):
    import os
    import stat

    from etzd.errors import OutputError

    clock = SimulatedClock()
    result = run_realtime(PLATFORM, "rhomboid", etzd.ZD(50), SimulatedHexapod(clock), duration=0.05, clock=clock)
    fifo = tmp_path / "timing.png"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match=f"{fifo}: is a FIFO"):
        result.timing.plot(fifo, result.tau)  # refused before anything opens it (no hang)
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and sorted(p.name for p in tmp_path.iterdir()) == ["timing.png"]
    done = tmp_path / "done.png"
    done.write_text("old")
    assert result.timing.plot(done, result.tau) == done and done.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
