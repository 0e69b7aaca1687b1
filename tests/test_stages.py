"""The public stage API (etzd.stages): a user's compiled trigger, hold and plant in the one loop."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import etzd
from etzd import stages
from etzd.errors import EtzdError, SimulationError

PLATFORM = etzd.StewartPlatform.default()


@stages.trigger_kernel
def lyapunov_again(params, state, k, sig):
    """ETZD's J (eq. 4) written with the public offsets only."""
    v = 0.0
    v_dot = 0.0
    for i in range(6):
        e = sig[stages.SIG_E + i]
        v += 0.5 * e * e
        v_dot += e * sig[stages.SIG_E_DOT + i]
    return v_dot + params[0] * v


class Again(etzd.Trigger):
    name = "lyapunov-again"
    kernel = lyapunov_again

    def __init__(self, gamma):
        super().__init__()
        self.params = np.array([gamma])


@stages.actuator_kernel
def pass_through(params, state, k, sig, command, fresh, applied):
    for i in range(6):
        applied[i] = command[i]
    return 0


class PassThrough(etzd.Actuator):
    name = "pass-through"
    kernel = pass_through


def python_pass_through(params, state, k, sig, command, fresh, applied):
    applied[:] = command
    return 0


class PythonPassThrough(etzd.Actuator):
    name = "python-pass-through"
    kernel = staticmethod(python_pass_through)


@stages.trigger_kernel
def send_on_delta(params, state, k, sig):
    """|e|_inf - epsilon, with the public offsets."""
    largest = 0.0
    for i in range(6):
        largest = max(largest, abs(sig[stages.SIG_E + i]))
    return largest - params[0]


class OnDelta(etzd.Trigger):
    name = "on-delta"
    kernel = send_on_delta

    def __init__(self, epsilon):
        super().__init__()
        self.params = np.array([epsilon])


def test_a_compiled_user_trigger_runs_compiled_and_equals_etzd():
    plan = etzd.plan_run(PLATFORM, "rhomboid", etzd.Controller(50.0, Again(1.0)), duration=0.5)
    assert plan.compilable
    mine = etzd.run_plan(plan, compiled=True)
    builtin = etzd.simulate(PLATFORM, "rhomboid", etzd.ETZD(50.0, 1.0), duration=0.5)
    assert np.array_equal(mine.updated, builtin.updated) and np.array_equal(mine.pose_actual, builtin.pose_actual)
    assert np.array_equal(mine.J, builtin.J)
    assert np.array_equal(etzd.run_plan(plan).u, mine.u)  # a plan runs again the same


def test_a_compiled_user_rule_decides_the_updates():
    mine = etzd.simulate(PLATFORM, "ellipse", etzd.Controller(50.0, OnDelta(2e-6)), duration=2.0,
                         actuator="feedforward", compiled=True)  # fmt: skip
    builtin = etzd.simulate(PLATFORM, "ellipse", etzd.ThresholdZD(50.0, 2e-6), duration=2.0, actuator="feedforward")
    assert np.array_equal(mine.updated, builtin.updated) and np.array_equal(mine.pose_actual, builtin.pose_actual)
    assert 0 < mine.metrics["update_count"] < len(mine) / 10  # the rule decided: few updates


def test_a_compiled_user_hold_equals_the_ideal_hold():
    controller = etzd.ETZD(50.0, 1.0)
    mine = etzd.simulate(PLATFORM, "ellipse", controller, duration=0.5, actuator=PassThrough(), compiled=True)
    ideal = etzd.simulate(PLATFORM, "ellipse", controller, duration=0.5, actuator="ideal")
    assert np.array_equal(mine.u_applied, ideal.u_applied) and np.array_equal(mine.pose_actual, ideal.pose_actual)


@pytest.mark.parametrize("channel", [{"delay": 3}, {"loss": 0.3, "seed": 7}, {"delay": 2, "loss": 0.2, "seed": 1}])
def test_the_channel_around_a_users_hold_is_the_built_in_holds(channel):
    controller = etzd.ETZD(50.0, 1.0)
    wrapped = stages.Channel(PythonPassThrough(), **channel)
    assert not wrapped.compiled
    mine = etzd.simulate(PLATFORM, "ellipse", controller, duration=0.3, actuator=wrapped)
    builtin = etzd.simulate(PLATFORM, "ellipse", controller, duration=0.3, actuator=etzd.Hold(**channel))
    assert np.array_equal(mine.u_applied, builtin.u_applied) and np.array_equal(mine.pose_actual, builtin.pose_actual)
    assert not np.array_equal(mine.u_applied, mine.u)  # the channel changed what the legs did
    assert mine.params["actuator"] == "python-pass-through+channel"


def test_the_channels_limits_clip_a_users_hold():
    slow = dataclasses.replace(PLATFORM, max_leg_speed=0.25)
    start = [0.01, 0, 0, 0, 0, 0]
    runs = [
        etzd.simulate(slow, "ellipse", etzd.ZD(50.0), duration=0.2, actuator=hold, initial_pose=start, check_task=False)
        for hold in (stages.Channel(PythonPassThrough()), "zoh")
    ]
    assert np.abs(runs[0].u_applied).max() <= 0.25 < np.abs(runs[0].u).max()  # the command asked for more
    assert runs[0].metrics["saturated_samples"] > 0
    assert np.array_equal(runs[0].u_applied, runs[1].u_applied)


STARTED: list = []  # every LegsByPython a run started


class LegsByPython(stages.PythonPlant):
    """The legs plant in Python: l_(k+1) = l_k + tau u, the pose by the platform's forward kinematics."""

    def __init__(self, platform, pose0, jacobian, fail_at=-1, code=stages.STATUS_PLANT):
        super().__init__(platform, pose0, jacobian)
        self.lengths = platform.leg_lengths(self.pose)
        self.fail_at, self.code = fail_at, code
        STARTED.append(self)

    def step(self, k, applied, tau, out):
        if k == self.fail_at:
            return self.code
        self.lengths = self.lengths + tau * applied
        self.pose = self.platform.forward_kinematics(self.lengths, self.pose)
        out[stages.OUT_POSE : stages.OUT_POSE + 6] = self.pose
        twist = np.linalg.solve(self.platform.jacobian(self.pose, "exact"), applied)
        out[stages.OUT_TWIST : stages.OUT_TWIST + 6] = twist
        out[stages.OUT_LENGTHS : stages.OUT_LENGTHS + 6] = self.lengths
        return stages.STATUS_OK


def test_a_python_plant_tracks_like_the_legs_plant():
    plant = stages.python_plant(LegsByPython, "legs-by-python", "the legs plant in Python")
    assert not plant.compiled
    mine = etzd.simulate(PLATFORM, "rhomboid", etzd.ETZD(50.0, 1.0), duration=0.3, plant=plant)
    builtin = etzd.simulate(PLATFORM, "rhomboid", etzd.ETZD(50.0, 1.0), duration=0.3, plant="legs")
    assert mine.params["plant"] == "legs-by-python" and STARTED[-1].closed  # closed after its run
    np.testing.assert_allclose(mine.pose_actual, builtin.pose_actual, rtol=0, atol=1e-10)
    assert np.array_equal(mine.updated, builtin.updated)


class LegsCompiled(LegsByPython):
    """The same plant offering the built-in legs kernel as its compiled step (or a bad one)."""

    def __init__(self, platform, pose0, jacobian, bad=False):
        super().__init__(platform, pose0, jacobian)
        self.bad = bad

    def compiled_step(self, tau):
        if self.bad:
            return self.step, np.zeros(1), np.zeros(1)
        legs = etzd.PLANTS["legs"]
        params, state, _ = legs.init(self.platform, self.pose, 1)
        return legs.advance, params, state


def test_a_python_plant_with_a_compiled_step_runs_the_compiled_loop():
    legs = etzd.simulate(PLATFORM, "rhomboid", etzd.ETZD(50.0, 1.0), duration=0.3, plant="legs")
    mine = etzd.simulate(PLATFORM, "rhomboid", etzd.ETZD(50.0, 1.0), duration=0.3,
                         plant=stages.python_plant(LegsCompiled, "legs-compiled"))  # fmt: skip
    assert np.array_equal(mine.pose_actual, legs.pose_actual) and STARTED[-1].closed  # the kernel's, bit for bit
    bad = stages.python_plant(LegsCompiled, "bad-kernel", bad=True)
    with pytest.raises(EtzdError, match=r"^LegsCompiled.compiled_step: expected \(numba kernel"):
        etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50.0), duration=0.1, plant=bad)
    assert STARTED[-1].closed


def test_a_registered_status_stops_the_run_with_its_message():
    code = stages.register_status(90, "the test rig's interlock opened")
    assert stages.register_status(90, "the test rig's interlock opened") == 90  # the same again: fine
    plant = stages.python_plant(LegsByPython, "interlocked", fail_at=5, code=code)
    with pytest.raises(SimulationError, match=r"step 5 .*the test rig's interlock opened") as info:
        etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50.0), duration=0.1, plant=plant)
    assert len(info.value.result) == 6 and "\n" not in str(info.value)
    assert STARTED[-1].closed  # closed also when the run fails
    unknown = stages.python_plant(LegsByPython, "unknown-code", fail_at=2, code=91)
    with pytest.raises(SimulationError, match="status 91, which no stage registered"):
        etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50.0), duration=0.1, plant=unknown)


@pytest.mark.parametrize(
    ("code", "message", "match"),
    [
        (3, "mine", "expected a whole number >= 32"),
        (True, "mine", "expected a whole number"),
        (95, "two\nlines", "one-line message"),
        (95, "", "one-line message"),
        (90, "another meaning", "already"),
    ],
)
def test_bad_status_registrations_are_refused(code, message, match):
    stages.register_status(90, "the test rig's interlock opened")
    with pytest.raises(EtzdError, match=match):
        stages.register_status(code, message)


def test_the_mujoco_plant_registers_its_codes_above_the_loops():
    pytest.importorskip("mujoco")
    from etzd.mujoco import STATUS_BAD_ACCELERATION, STATUS_BAD_STATE, STATUS_CONSTRAINT

    codes = (STATUS_BAD_ACCELERATION, STATUS_BAD_STATE, STATUS_CONSTRAINT)
    assert min(codes) >= stages.STATUS_USER and len(set(codes)) == 3
    assert "physics engine" in stages.status_message(STATUS_BAD_STATE)


def test_views_name_the_signals():
    sig = stages.signals(e=[1, 2, 3, 4, 5, 6], u_held=np.full(6, 0.5))
    assert np.array_equal(stages.view(sig, "e"), np.arange(1.0, 7.0))
    stages.view(sig, "twist")[:] = 7.0
    assert np.array_equal(sig[stages.SIG_TWIST : stages.SIG_TWIST + 6], np.full(6, 7.0))
    assert np.array_equal(stages.view(sig, "u_held"), np.full(6, 0.5))
    with pytest.raises(EtzdError, match="unknown signal 'u'"):
        stages.view(sig, "u")


def test_decorators_compile_with_the_loops_signatures():
    numba = pytest.importorskip("numba")
    from etzd._core import jit

    @stages.estimator_kernel
    def keep(params, state, k, model, sig):
        return 0

    @stages.plant_kernel
    def still(params, state, k, applied, tau, out):
        return 0

    for kernel, signature in ((keep, jit.ESTIMATOR_SIG), (still, jit.PLANT_SIG), (lyapunov_again, jit.TRIGGER_SIG)):
        assert isinstance(kernel, numba.core.registry.CPUDispatcher) and kernel.signatures == [signature.args]
    with pytest.raises(EtzdError, match="expected a function"):
        stages.trigger_kernel(3)


def test_a_custom_hold_without_an_actuator_is_refused_by_channel():
    with pytest.raises(EtzdError, match="expected an etzd Actuator"):
        stages.Channel(python_pass_through)
