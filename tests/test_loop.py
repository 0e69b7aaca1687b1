"""The loop's three stages: custom triggers, actuators and plants, compiled and not; the actuator's limits."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import Actuator, Controller, Hold, Plant, SimulationError, Trigger, simulate, tasks
from etzd._core import kinematics as K
from etzd._core import layout as L
from etzd._core.jit import ACTUATOR_SIG, TRIGGER_SIG, njit
from etzd._core.plants import legs_plant
from etzd.plants import kinematic_init

PLATFORM = etzd.StewartPlatform.default()
OFFSET = np.array([0.01, -0.008, 0.006, 0.02, -0.015, 0.025])


# ----------------------------------------------------------------------------- a trigger on the held command


def _relative_py(params, state, k, sig):
    held = sig[L.SIG_U_HELD : L.SIG_U_HELD + 6]
    new = sig[L.SIG_U_NEW : L.SIG_U_NEW + 6]
    return float(np.sqrt(np.sum((held - new) ** 2)) - params[0] * np.sqrt(np.sum(new**2)))


@njit(TRIGGER_SIG)
def _relative_jit(params, state, k, sig):
    gap = 0.0
    size = 0.0
    for i in range(6):
        d = sig[L.SIG_U_HELD + i] - sig[L.SIG_U_NEW + i]
        gap += d * d
        size += sig[L.SIG_U_NEW + i] ** 2
    return np.sqrt(gap) - params[0] * np.sqrt(size)


class Relative(Trigger):
    name = "relative"
    needs_command = True

    def __init__(self, sigma, kernel):
        self.params = np.array([sigma])
        self.kernel = kernel


def test_trigger_on_the_held_command_compiled_and_python_agree():
    kw = dict(duration=0.5, plant="legs")
    py = simulate(PLATFORM, "ellipse", Controller(50, Relative(0.02, _relative_py)), compiled=False, **kw)
    jit = simulate(PLATFORM, "ellipse", Controller(50, Relative(0.02, _relative_jit)), **kw)
    np.testing.assert_array_equal(py.updated, jit.updated)
    np.testing.assert_allclose(py.pose_actual, jit.pose_actual, rtol=0, atol=1e-15)
    assert 1 < jit.update_count < len(jit) // 2
    assert jit.metrics["MAPE"] < 1e-4  # holds a command within 2% of the law's: tracks, with a larger error


def test_held_command_is_what_the_trigger_sees():
    seen = []

    def spy(params, state, k, sig):
        seen.append(sig[L.SIG_U_HELD : L.SIG_U_HELD + 6].copy())
        return 1.0 if k % 3 == 0 else -1.0

    class Spy(Trigger):
        kernel = staticmethod(spy)

    res = simulate(PLATFORM, "rhomboid", Controller(50, Spy()), duration=0.01)
    np.testing.assert_array_equal(seen[0], np.zeros(6))
    for k in range(1, len(res)):
        np.testing.assert_array_equal(seen[k], res.u[k - 1])
    assert res.update_count == len(range(0, len(res), 3))


# ----------------------------------------------------------------------------- a custom actuator


def _half_py(params, state, k, sig, command, fresh, applied):
    # applies a first-order response to the command: y += a (command - y); counts fresh commands
    if fresh:
        state[6] += 1.0
    for i in range(6):
        state[i] += params[0] * (command[i] - state[i])
        applied[i] = state[i]
    return 0


_half_jit = njit(ACTUATOR_SIG)(_half_py)


class Lag(Actuator):
    name = "lag"
    state_size = 7

    def __init__(self, kernel):
        self.kernel = kernel

    def params(self, platform, tau, pose_desired=None, twist_desired=None):
        return np.array([0.5])


def test_custom_actuator_compiled_and_python_agree():
    kw = dict(duration=0.3, plant="legs", initial_pose=OFFSET / 10)
    py = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator=Lag(_half_py), compiled=False, **kw)
    jit = simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator=Lag(_half_jit), **kw)
    np.testing.assert_array_equal(py.updated, jit.updated)
    np.testing.assert_allclose(py.u_applied, jit.u_applied, rtol=0, atol=1e-15)
    np.testing.assert_allclose(py.pose_actual, jit.pose_actual, rtol=0, atol=1e-15)
    # the applied input is the lagged command, not the command
    expected = np.zeros(6)
    for k in range(5):
        expected = expected + 0.5 * (jit.u[k] - expected)
        np.testing.assert_allclose(jit.u_applied[k], expected, rtol=1e-12, atol=1e-15)


# ----------------------------------------------------------------------------- a custom plant with its own state


def _servo_init(platform, pose0, kind):
    """Legs with a first-order velocity servo: state = [pose 6, lengths 6, leg speeds 6, scratch]."""
    params, state, out = kinematic_init(platform, pose0, kind)
    state = np.concatenate([state[:12], np.zeros(6), state[12:]])
    return params, state, out


def _servo_py(params, state, k, u, tau, out):
    alpha = 0.3
    model = params[: L.MODEL_SIZE]
    for i in range(6):
        state[12 + i] += alpha * (u[i] - state[12 + i])
        state[6 + i] += tau * state[12 + i]
    # the pose by Newton forward kinematics from the new lengths, warm-started at the old pose
    work = state[18:].reshape((6, 6, 6))
    code = fk_step(model, state[6:12], state[0:6], work)
    for i in range(6):
        out[L.OUT_POSE + i] = state[i]
        out[L.OUT_LENGTHS + i] = state[6 + i]
        out[L.OUT_TWIST + i] = 0.0
    return code


def fk_step(model, lengths, pose, work):
    v = work[4]
    it = K.fk_into(model, lengths, pose, work[0], work[1], v[0], work[2], work[3], v[4], v[1], v[2])
    return 0 if it > 0 else L.STATUS_FK


def test_custom_plant_with_its_own_state_size():
    plant = Plant("servo", "legs behind a first-order velocity servo", _servo_py, _servo_init)
    assert not plant.compiled
    res = simulate(PLATFORM, "rhomboid", etzd.ZD(50), plant=plant, duration=0.5)
    legs = simulate(PLATFORM, "rhomboid", etzd.ZD(50), plant="legs", duration=0.5)
    assert res.params["plant"] == "servo"
    assert res.metrics["MAPE"] > legs.metrics["MAPE"]  # the servo lags
    assert res.metrics["MAPE"] < 1e-4  # and the feedback still tracks
    np.testing.assert_allclose(res.leg_lengths, PLATFORM.leg_lengths(res.pose_actual), atol=1e-11)


def test_custom_plant_compiled_and_python_agree():
    def init(platform, pose0, kind):
        params, state, out = kinematic_init(platform, pose0, kind)
        return params, np.concatenate([state, np.zeros(3)]), out

    def legs_py(params, state, k, u, tau, out):
        return legs_plant.py_func(params, state[: L.PST_SIZE], k, u, tau, out)

    compiled = Plant("legs3", "legs with 3 spare state slots", legs_plant, init)
    python = Plant("legs3", "legs with 3 spare state slots", legs_py, init)
    a = simulate(PLATFORM, "ellipse", etzd.ETZD(100, 25), plant=compiled, duration=0.2)
    b = simulate(PLATFORM, "ellipse", etzd.ETZD(100, 25), plant=python, duration=0.2)
    np.testing.assert_array_equal(a.updated, b.updated)
    np.testing.assert_allclose(a.pose_actual, b.pose_actual, rtol=0, atol=1e-15)


# ----------------------------------------------------------------------------- the built-in hold and its limits


def test_speed_saturation_never_exceeds_the_limit_and_is_reported():
    res = simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=0.3, initial_pose=OFFSET)
    vmax = PLATFORM.max_leg_speed
    assert np.abs(res.u).max() > vmax  # the command asks for more than the legs can give
    assert np.abs(res.u_applied).max() <= vmax
    assert res.metrics["max_leg_speed"] <= vmax
    assert res.metrics["max_command_speed"] == pytest.approx(np.abs(res.u).max())
    assert res.metrics["saturated_samples"] == int(np.count_nonzero(res.saturated)) > 0
    saturated = np.abs(res.u) > vmax
    np.testing.assert_array_equal(res.u_applied[saturated], np.sign(res.u[saturated]) * vmax)
    np.testing.assert_array_equal(res.u_applied[~saturated], res.u[~saturated])
    ideal = simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=0.3, initial_pose=OFFSET, actuator="ideal")
    assert ideal.metrics["saturated_samples"] == 0
    np.testing.assert_array_equal(ideal.u_applied, ideal.u)


def test_both_inputs_are_in_the_csv(tmp_path):
    res = simulate(PLATFORM, "rhomboid", etzd.ZD(50), duration=0.05, initial_pose=OFFSET)
    columns = res.to_csv(tmp_path / "run.csv").read_text().splitlines()[0].split(",")
    assert {f"u{i}" for i in range(1, 7)} <= set(columns) and {f"ua{i}" for i in range(1, 7)} <= set(columns)
    table = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(table[:, columns.index("ua1")], res.u_applied[:, 0])
    np.testing.assert_array_equal(table[:, columns.index("saturated")], res.saturated)


def test_stroke_limit_stops_the_leg_instead_of_failing():
    escape = tasks.from_function(
        lambda t: np.outer(t, [0, 0, 1.0, 0, 0, 0]), lambda t: np.tile([0, 0, 1.0, 0, 0, 0], (len(t), 1)), name="escape"
    )
    res = simulate(PLATFORM, escape, etzd.ZD(50), duration=0.5, check_task=False)
    assert len(res) == 1000
    assert res.metrics["stroke_limited_samples"] > 0
    assert np.all(res.leg_lengths <= PLATFORM.max_leg_length)
    assert np.all(res.leg_lengths >= PLATFORM.min_leg_length)
    with pytest.raises(SimulationError, match="a leg left its stroke"):
        simulate(PLATFORM, escape, etzd.ZD(50), duration=0.5, check_task=False, actuator="ideal")


def test_hold_without_limits_is_the_paper_hold():
    a = simulate(PLATFORM, "ellipse", etzd.ETZD(100, 25), duration=0.5, actuator=Hold(limits=False))
    b = simulate(PLATFORM, "ellipse", etzd.ETZD(100, 25), duration=0.5)  # never saturates on the path
    np.testing.assert_array_equal(a.u, b.u)
    assert b.metrics["saturated_samples"] == 0


# ----------------------------------------------------------------------------- inter-event bounds


class Never(Trigger):
    name = "never"

    @staticmethod
    def kernel(params, state, k, sig):
        return -1.0


class Every(Trigger):
    name = "every"

    @staticmethod
    def kernel(params, state, k, sig):
        return 1.0


def test_min_and_max_interval():
    heartbeat = Never()
    heartbeat.max_interval = 7
    res = simulate(PLATFORM, "rhomboid", Controller(50, heartbeat), duration=0.05, compiled=False)
    np.testing.assert_array_equal(np.flatnonzero(res.updated), np.arange(0, len(res), 7))
    guard = Every()
    guard.min_interval = 4
    res = simulate(PLATFORM, "rhomboid", Controller(50, guard), duration=0.05, compiled=False)
    np.testing.assert_array_equal(np.flatnonzero(res.updated), np.arange(0, len(res), 4))


def test_controller_step_uses_the_same_law_as_the_loop():
    res = simulate(PLATFORM, "ellipse", etzd.ZD(50), duration=0.01, initial_pose=OFFSET / 10, actuator="ideal")
    ctrl = etzd.ZD(50)
    k = 5
    A = PLATFORM.jacobian(res.pose_measured[k], "exact")
    e = res.pose_desired[k] - res.pose_measured[k]
    u, fired = ctrl.step(0, e, np.zeros(6), res.twist_desired[k], A)
    assert fired
    np.testing.assert_array_equal(u, res.u[k])


# ----------------------------------------------------------------------------- refused before the run


def test_path_through_a_singular_pose_is_refused_naming_its_time():
    # pitch sweeps through 90 degrees at t = 0.25 s: gimbal lock of the Euler angles, Jacobian singular
    rate = (np.pi / 2) / 0.25
    bad = tasks.from_function(
        lambda t: np.outer(t, [0, 0, 0, 0, rate, 0]), lambda t: np.tile([0, 0, 0, 0, rate, 0], (len(t), 1))
    )
    big = etzd.StewartPlatform.symmetric(stroke=0.5, max_leg_speed=100.0)
    with pytest.raises(etzd.SingularityError, match=r"at t = 0\.[0-9]+ s \(sample \d+\)") as info:
        simulate(big, bad, etzd.ZD(50), duration=0.5)
    t = float(str(info.value).split("t = ")[1].split(" s")[0])
    assert 0 < t <= 0.25


def test_path_too_fast_for_the_legs_is_refused_naming_time_and_leg():
    fast = tasks.from_function(
        lambda t: np.outer(t, [0, 0, 0.8, 0, 0, 0]), lambda t: np.tile([0, 0, 0.8, 0, 0, 0], (len(t), 1))
    )
    with pytest.raises(etzd.LegSpeedError, match=r"at t = 0 s \(sample 0\): leg \d speed .* exceeds the limit 0\.5"):
        simulate(PLATFORM, fast, etzd.ZD(50), duration=0.1)


def test_check_of_a_changed_path_is_not_skipped():
    """The check is cached by the samples' content, so a task whose functions changed is checked again."""
    speed = {"v": 0.01}
    task = tasks.from_function(
        lambda t: np.outer(t, [0, 0, speed["v"], 0, 0, 0]), lambda t: np.tile([0, 0, speed["v"], 0, 0, 0], (len(t), 1))
    )
    simulate(PLATFORM, task, etzd.ZD(50), duration=0.1)
    speed["v"] = 0.8
    with pytest.raises(etzd.LegSpeedError):
        simulate(PLATFORM, task, etzd.ZD(50), duration=0.1)


def test_a_custom_kernel_leaves_the_disk_cache_usable(tmp_path):
    """Running the loop with a test's kernel must not cache a loop typed on it (a fresh process would fail)."""
    import subprocess
    import sys

    simulate(PLATFORM, "ellipse", Controller(50, Relative(0.02, _relative_jit)), duration=0.01)
    simulate(PLATFORM, "ellipse", etzd.ETZD(50, 15), actuator=Lag(_half_jit), duration=0.01)
    code = (
        "import etzd; print(etzd.simulate(etzd.StewartPlatform.default(), 'rhomboid', etzd.ETZD(50, 15)).update_count)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout) > 0


# ----------------------------------------------------------------------------- a stage that raises


class Raising(Trigger):
    """Raises at sample 50 (a user's bug)."""

    name = "raising"

    @staticmethod
    def kernel(params, state, k, sig):
        if k == 50:
            raise ZeroDivisionError("boom")
        return 1.0


def _raising_plant(params, state, k, u, tau, out):
    if k == 30:
        raise RuntimeError("the engine fell over\nsecond line")
    return legs_plant.py_func(params, state, k, u, tau, out)


def test_a_stage_that_raises_is_a_typed_error_with_the_samples_kept():
    with pytest.raises(SimulationError, match=r"^simulation stopped at step 50 \(t = 0\.025 s\): a stage raised "
                       r"ZeroDivisionError: boom; 50 samples kept in exc\.result$") as info:  # fmt: skip
        simulate(PLATFORM, "rhomboid", Controller(50, Raising()), duration=0.1)
    partial = info.value.result
    assert len(partial) == 50 and info.value.step == 50
    assert isinstance(info.value.__cause__, ZeroDivisionError)
    np.testing.assert_array_equal(partial.updated, np.ones(50, bool))
    plant = Plant("fragile", "raises at sample 30", _raising_plant, kinematic_init)
    with pytest.raises(SimulationError, match=r"step 30 .* RuntimeError: the engine fell over; 30 samples") as info:
        simulate(PLATFORM, "rhomboid", etzd.ZD(50), plant=plant, duration=0.1)
    assert len(info.value.result) == 30 and "\n" not in str(info.value)
