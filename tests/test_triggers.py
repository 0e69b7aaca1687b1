"""The further triggers: their rules at the boundary, convergence, inter-event bounds, compiled = Python."""

from __future__ import annotations

import math

import numpy as np
import pytest

import etzd
from etzd import CONTROLLERS, Controller, RunConfig, Trigger, signals, simulate

PLATFORM = etzd.StewartPlatform.default()
OFFSET = np.array([0.001, -0.0008, 0.0006, 0.002, -0.0015, 0.0025])

# every registered controller with parameters it tracks well with (rule parameters by name)
SETTINGS = {
    "zd": {},
    "etzd": {"gamma": 15.0},
    "etzd-floor": {"gamma": 15.0, "epsilon": 2e-6},
    "threshold": {"epsilon": 3e-6},
    "relative": {"sigma": 0.02},
    "mixed": {"sigma": 0.02, "delta": 1e-5},
    "dynamic": {"sigma": 0.02, "delta": 1e-5, "beta": 200.0, "theta": 1.0},
}


def _make(name, **extra):
    params = dict(SETTINGS[name], **extra)
    return CONTROLLERS.get(name)(50.0, **params)


def test_every_registered_rule_has_settings_and_one_trigger():
    assert set(CONTROLLERS.names()) == set(SETTINGS)
    triggers = {name: _make(name).trigger.name for name in CONTROLLERS.names()}  # the one rule registry
    assert set(triggers.values()) == {
        "always",
        "lyapunov",
        "lyapunov-floor",
        "threshold",
        "relative",
        "mixed",
        "dynamic",
    }


# ----------------------------------------------------------------------------- the rules at the boundary


def test_threshold_fires_above_epsilon_only():
    trig = etzd.ThresholdTrigger(0.25)
    at = signals(e=[0.0, -0.25, 0.125, 0, 0, 0])
    above = signals(e=[0.0, -0.25 - 1e-12, 0.125, 0, 0, 0])
    assert trig.value(trig.new_state(), 3, at) == 0.0  # |e|_inf = epsilon: holds
    assert trig.value(trig.new_state(), 3, above) > 0.0


def test_floor_blocks_eq4_below_epsilon():
    trig = etzd.LyapunovFloorTrigger(gamma=15.0, epsilon=0.25)
    growing = dict(e_dot=[1.0] * 6)  # V_dot > 0: eq. 4 alone would fire
    assert trig.value(trig.new_state(), 1, signals(e=[0.25, 0, 0, 0, 0, 0], **growing)) <= 0.0
    assert trig.value(trig.new_state(), 1, signals(e=[0.5, 0, 0, 0, 0, 0], **growing)) > 0.0
    shrinking = signals(e=[0.5, 0, 0, 0, 0, 0], e_dot=[-100.0, 0, 0, 0, 0, 0])  # eq. 4 says hold
    assert trig.value(trig.new_state(), 1, shrinking) <= 0.0
    e, e_dot = np.array([0.5, 0, 0, 0, 0, 0]), np.full(6, 1.0)
    assert trig.value(trig.new_state(), 1, signals(e=e, e_dot=e_dot)) == pytest.approx(
        min(e @ e_dot + 15 * (e @ e) / 2, 0.25)
    )


def test_relative_and_mixed_at_the_boundary():
    new = [2.0, -1.0, 0, 0, 0, 0]
    rel = etzd.RelativeTrigger(0.25)  # |u_new|_inf = 2: band 0.5
    assert rel.needs_command
    assert rel.value(rel.new_state(), 1, signals(u_new=new, u_held=[2.5, -1.0, 0, 0, 0, 0])) == 0.0
    assert rel.value(rel.new_state(), 1, signals(u_new=new, u_held=[2.0, -1.5 - 1e-9, 0, 0, 0, 0])) > 0.0
    mix = etzd.MixedTrigger(0.25, 0.5)  # band 0.5 + 0.5
    assert mix.value(mix.new_state(), 1, signals(u_new=new, u_held=[3.0, -1.0, 0, 0, 0, 0])) == 0.0
    assert mix.value(mix.new_state(), 1, signals(u_new=new, u_held=[3.0, -2.0 - 1e-9, 0, 0, 0, 0])) > 0.0
    assert mix.value(mix.new_state(), 1, signals(u_new=new, u_held=[2.75, -1.0, 0, 0, 0, 0])) < 0.0


def test_dynamic_filter_is_the_stated_discrete_form():
    sigma, delta, beta, theta, eta0, tau = 0.25, 0.5, 100.0, 2.0, 0.125, 5e-4
    trig = etzd.DynamicTrigger(sigma, delta, beta, theta, eta0)
    state = trig.new_state()
    new = np.array([2.0, 0, 0, 0, 0, 0])
    held = np.array([2.75, 0, 0, 0, 0, 0])  # gap 0.75, margin 1.0, g = 0.25
    J0 = trig.value(state, 0, signals(u_new=new, u_held=held, tau=tau))
    assert J0 == pytest.approx(-(eta0 + theta * 0.25))
    a = math.exp(-beta * tau)
    b = (1 - a) / beta
    # sample 1, no update at 0 (since = 2): eta integrates g_0 = 0.25; here the gap is 2 (g_1 = -1)
    held1 = np.array([4.0, 0, 0, 0, 0, 0])
    J1 = trig.value(state, 1, signals(u_new=new, u_held=held1, tau=tau, since=2))
    eta1 = a * eta0 + b * 0.25
    assert state[0] == pytest.approx(eta1, rel=1e-14)
    assert J1 == pytest.approx(-(eta1 + theta * (1.0 - 2.0)), rel=1e-14) and J1 > 0
    # sample 2 after an update at 1 (since = 1): the held gap over that period was 0, g = margin 1.0
    trig.value(state, 2, signals(u_new=new, u_held=new, tau=tau, since=1))
    assert state[0] == pytest.approx(a * eta1 + b * 1.0, rel=1e-14)


# ----------------------------------------------------------------------------- closed loop


@pytest.mark.parametrize("name", sorted(SETTINGS))
def test_converges_from_an_offset(name):
    res = simulate(PLATFORM, "ellipse", _make(name), duration=1.0, initial_pose=OFFSET)
    assert 1 <= res.update_count <= len(res)
    e0 = np.abs(res.error[0]).max()
    tail = np.abs(res.error[-200:]).max()
    assert tail < 0.05 * e0, (name, e0, tail)  # the command rules hold the error in a band about sigma |u| / lambda


@pytest.mark.parametrize("hold", ["zoh", "foh", "feedforward"])
def test_threshold_keeps_the_error_within_epsilon_plus_one_period(hold):
    eps = 4e-6
    for task in ("rhomboid", "ellipse"):
        res = simulate(PLATFORM, task, etzd.ThresholdZD(50, eps), actuator=hold, duration=4.0)
        abs_e = np.abs(res.error).max(axis=1)
        growth = np.abs(np.diff(res.error, axis=0)).max()
        assert abs_e.max() <= eps + growth, (task, abs_e.max(), growth)
        assert res.update_count < len(res)


@pytest.mark.parametrize("name", sorted(SETTINGS))
def test_zeno_guard_and_heartbeat(name):
    res = simulate(PLATFORM, "rhomboid", _make(name, min_interval=3, max_interval=40), duration=0.5)
    gaps = np.diff(np.flatnonzero(res.updated))
    assert gaps.min() >= 3 and gaps.max() <= 40
    assert res.params["options"]["min_interval"] == 3 and res.params["options"]["max_interval"] == 40


def test_heartbeat_alone_and_guard_alone():
    beat = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 1.0, max_interval=25), duration=0.2)
    np.testing.assert_array_equal(np.flatnonzero(beat.updated), np.arange(0, len(beat), 25))
    guard = simulate(PLATFORM, "rhomboid", etzd.ZD(50, min_interval=4), duration=0.2)
    np.testing.assert_array_equal(np.flatnonzero(guard.updated), np.arange(0, len(guard), 4))


def test_run_config_names_the_triggers_and_bounds():
    cfg = RunConfig("ellipse", "threshold", 50, options={"epsilon": 3e-6, "max_interval": 100}, duration=0.5)
    res = cfg.run()
    assert res.params["controller"] == "threshold" and res.params["options"]["epsilon"] == 3e-6
    assert np.diff(np.flatnonzero(res.updated)).max() <= 100
    assert RunConfig.from_dict(cfg.to_dict()) == cfg
    floor = RunConfig("ellipse", "etzd-floor", 50, 15, options={"epsilon": 1e-6}, duration=0.2).run()
    assert floor.params["derived"]["trigger"] == "lyapunov-floor" and floor.params["controller"] == "etzd-floor"
    with pytest.raises(etzd.EtzdError, match="min_interval"):
        etzd.ThresholdZD(50, 1e-6, min_interval=0.5)


# ----------------------------------------------------------------------------- compiled and Python agree


class _Python(Trigger):
    """A built-in trigger with its kernel's Python definition."""

    def __init__(self, trigger):
        self.__dict__.update(trigger.__dict__)
        self.name, self.state_size, self.needs_command = trigger.name, trigger.state_size, trigger.needs_command
        self.kernel = trigger.kernel_function.py_func


@pytest.mark.parametrize("name", ["etzd-floor", "threshold", "relative", "mixed", "dynamic"])
def test_compiled_and_python_kernels_agree(name):
    ctrl = _make(name)
    kw = dict(duration=0.4, initial_pose=OFFSET / 4, actuator="foh")
    py = simulate(PLATFORM, "ellipse", Controller(50, _Python(ctrl.trigger)), compiled=False, **kw)
    jit = simulate(PLATFORM, "ellipse", ctrl, **kw)
    assert ctrl.trigger.compiled and not _Python(ctrl.trigger).compiled  # the two paths really differ
    np.testing.assert_array_equal(py.updated, jit.updated)
    np.testing.assert_allclose(py.J, jit.J, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(py.pose_actual, jit.pose_actual, rtol=0, atol=1e-15)
