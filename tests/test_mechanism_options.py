"""The loop options the paper-mechanism experiment varies: the filtered twist, the trigger that sees
the command just computed, and their identity in a run configuration."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import etzd
from etzd import ETZD, ZD, RunConfig, Sensor, simulate, simulate_continuous
from etzd.errors import EtzdError

PLATFORM = etzd.StewartPlatform.default()
OFFSET = np.array([0.004, -0.003, 0.002, 0.01, -0.008, 0.012])


def _differences(measured: np.ndarray, tau: float) -> np.ndarray:
    d = np.zeros_like(measured)
    d[1:] = (measured[1:] - measured[:-1]) / tau
    return d


def _trigger_value(res, twist: np.ndarray, gamma: float) -> np.ndarray:
    e = res.pose_desired - res.pose_measured
    e_dot = res.twist_desired - twist
    return np.einsum("ij,ij->i", e, e_dot) + gamma * 0.5 * np.einsum("ij,ij->i", e, e)


# ----------------------------------------------------------------------------- the filtered twist


def test_filtered_twist_is_the_low_passed_difference_of_the_measured_poses():
    tau, gamma, tc = 5e-4, 15.0, 4e-3
    sensor = Sensor(1e-6, 1e-6, "filtered", seed=5, twist_filter=tc)
    res = simulate(PLATFORM, "rhomboid", ETZD(50, gamma), duration=0.3, sensor=sensor, plant="pose")
    alpha = tau / (tc + tau)
    d = _differences(res.pose_measured, tau)
    v = np.zeros_like(d)
    for k in range(1, len(d)):  # v_k = v_(k-1) + alpha (d_k - v_(k-1)), v_0 = 0, worked out independently
        v[k] = v[k - 1] + alpha * (d[k] - v[k - 1])
    np.testing.assert_allclose(res.J, _trigger_value(res, v, gamma), rtol=1e-9, atol=1e-18)
    # and not the unfiltered difference: the two J differ where the noise dominates
    assert np.abs(res.J - _trigger_value(res, d, gamma)).max() > 1e-3 * np.abs(res.J).max()


def test_filtered_twist_with_a_tiny_time_constant_is_the_difference():
    kw = dict(duration=0.2, plant="pose", initial_pose=OFFSET)
    diff = simulate(PLATFORM, "ellipse", ETZD(50, 15), sensor=Sensor(1e-7, 1e-7, "difference", seed=2), **kw)
    filt = simulate(
        PLATFORM, "ellipse", ETZD(50, 15), sensor=Sensor(1e-7, 1e-7, "filtered", seed=2, twist_filter=1e-15), **kw
    )
    np.testing.assert_array_equal(diff.updated, filt.updated)
    np.testing.assert_allclose(filt.pose_actual, diff.pose_actual, rtol=0, atol=1e-12)


def test_filtered_twist_compiled_and_python_loops_agree():
    sensor = Sensor(1e-6, 1e-6, "filtered", seed=1, twist_filter=2e-3)
    kw = dict(duration=0.1, sensor=sensor, initial_pose=OFFSET / 4)
    a = simulate(PLATFORM, "rhomboid", ETZD(50, 15), **kw)
    b = simulate(PLATFORM, "rhomboid", ETZD(50, 15), compiled=False, **kw)
    np.testing.assert_array_equal(a.updated, b.updated)
    np.testing.assert_allclose(a.J, b.J, rtol=1e-12, atol=1e-20)


def test_twist_filter_is_validated_and_named_in_the_identity():
    with pytest.raises(EtzdError, match="twist_filter"):
        Sensor(twist="filtered", twist_filter=0.0)
    with pytest.raises(EtzdError, match="twist"):
        Sensor(twist="smoothed")
    assert "twist_filter" not in Sensor(1e-6, twist="difference").as_dict()
    assert Sensor(1e-6, twist="filtered", twist_filter=2e-3).as_dict()["twist_filter"] == 2e-3
    a = RunConfig("rhomboid", "etzd", 50, 15, sensor=Sensor(1e-6, twist="filtered", twist_filter=2e-3))
    b = RunConfig("rhomboid", "etzd", 50, 15, sensor=Sensor(1e-6, twist="filtered", twist_filter=3e-3))
    assert a.key() != b.key()
    assert RunConfig.from_dict(a.to_dict()) == a
    assert a.columns()["twist_filter"] == 2e-3


# ----------------------------------------------------------------------------- the trigger's input


def test_trigger_with_the_new_command_sees_minus_lambda_e():
    lam, gamma = 50.0, 15.0
    res = simulate(PLATFORM, "ellipse", ETZD(lam, gamma), duration=0.3, initial_pose=OFFSET, trigger_input="new")
    e = res.pose_desired - res.pose_measured
    # e_dot = r_d_dot - A^-1 u_new = -lambda e, so J = (gamma / 2 - lambda) |e|^2 < 0: one update, at k = 0
    np.testing.assert_allclose(res.J, (gamma / 2 - lam) * np.einsum("ij,ij->i", e, e), rtol=1e-12, atol=0)
    assert res.update_count == 1 and res.updated[0]
    assert res.params["trigger_input"] == "new"


def test_trigger_with_the_new_command_fires_every_sample_when_gamma_exceeds_two_lambda():
    kw = dict(duration=0.2, initial_pose=OFFSET, plant="pose", jacobian="paper")
    new = simulate(PLATFORM, "rhomboid", ETZD(5.0, 11.0), trigger_input="new", **kw)
    zd = simulate(PLATFORM, "rhomboid", ZD(5.0), **kw)
    assert new.update_count == len(new)
    np.testing.assert_array_equal(new.pose_actual, zd.pose_actual)


def test_held_input_is_the_default_and_differs():
    kw = dict(duration=0.3, initial_pose=OFFSET)
    held = simulate(PLATFORM, "ellipse", ETZD(50, 15), **kw)
    assert held.update_count > 1 and held.params["trigger_input"] == "held"
    explicit = simulate(PLATFORM, "ellipse", ETZD(50, 15), trigger_input="held", **kw)
    np.testing.assert_array_equal(held.pose_actual, explicit.pose_actual)


def test_trigger_input_is_validated_and_keyed():
    with pytest.raises(EtzdError, match="trigger_input"):
        simulate(PLATFORM, "ellipse", ETZD(50, 15), duration=0.01, trigger_input="fresh")
    with pytest.raises(EtzdError, match="trigger_input"):
        RunConfig("ellipse", "etzd", 50, 15, trigger_input="fresh")
    held = RunConfig("ellipse", "etzd", 50, 15)
    new = RunConfig("ellipse", "etzd", 50, 15, trigger_input="new")
    assert "trigger_input" not in held.to_dict()  # a run from before the option keeps its key
    assert held.key() != new.key()
    assert RunConfig.from_dict(new.to_dict()) == new
    assert replace(new, duration=0.5).run().update_count == 1


# ----------------------------------------------------------------------------- the discretisation


def test_a_continuous_run_configuration_is_simulate_continuous():
    fields = dict(plant="pose", jacobian="paper", actuator="ideal", duration=0.05)
    config = RunConfig("rhomboid", "etzd", 50, 15, discretisation="continuous-dwell", **fields)
    res = config.run()
    direct = simulate_continuous(PLATFORM, "rhomboid", ETZD(50, 15), plant="pose", jacobian="paper", duration=0.05,
                                 min_dwell=5e-4)  # fmt: skip
    np.testing.assert_array_equal(res.pose_actual, direct.pose_actual)
    assert res.metrics["update_count"] == direct.metrics["update_count"] == res.params["derived"]["events"]
    assert res.config is config and RunConfig.from_dict(config.to_dict()) == config
    assert "discretisation" not in RunConfig("rhomboid", "etzd", 50, 15, **fields).to_dict()
    assert config.key() != RunConfig("rhomboid", "etzd", 50, 15, **fields).key()
    assert config.columns()["discretisation"] == "continuous-dwell"


@pytest.mark.parametrize(
    "change, match",
    [
        ({"discretisation": "smooth"}, "discretisation: expected one of"),
        ({"plant": "mujoco"}, "integrates plant"),
        ({"actuator": "zoh"}, "actuator 'ideal'"),
        ({"sensor": Sensor(1e-6)}, "no sensor"),
        ({"trigger_input": "new"}, "no sensor or channel"),
    ],
)
def test_a_continuous_run_configuration_refuses_what_it_cannot_run(change, match):
    fields = {"plant": "pose", "jacobian": "paper", "actuator": "ideal", "discretisation": "continuous", **change}
    with pytest.raises(EtzdError, match=match):
        RunConfig("rhomboid", "etzd", 50, 15, **fields)
    with pytest.raises(EtzdError, match="continuous form .* not 'relative'"):
        RunConfig("rhomboid", "relative", 50, discretisation="continuous", actuator="ideal", plant="pose")
