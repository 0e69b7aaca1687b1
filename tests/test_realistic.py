"""The estimator stage, the integral action and the calibration error."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import Estimator, RunConfig, kalman_gains, perturbed_platform, simulate
from etzd._core import layout as L
from etzd._core.plants import legs_plant
from etzd.errors import ConfigError, EtzdError
from etzd.plants import Plant, kinematic_init

PLATFORM = etzd.StewartPlatform.default()
NOISY = etzd.Sensor(1e-6, 1e-6, "difference", 0)
LEGS = dict(plant="legs", jacobian="exact")
#: A constant leg-rate disturbance, m/s (the biased plant below).
BIAS = np.array([2e-3, -1e-3, 1.5e-3, -2e-3, 1e-3, 5e-4])


def _biased_legs(params, state, k, u, tau, out):
    """The legs plant with ``BIAS`` added to every applied leg velocity."""
    return legs_plant(params, state, k, u + BIAS, tau, out)


BIASED = Plant("biased-legs", "legs with a constant leg-rate disturbance", _biased_legs, kinematic_init)


# ----------------------------------------------------------------------------------- the estimator


def test_estimator_none_is_the_plain_run_bit_for_bit():
    plain = simulate(PLATFORM, "rhomboid", etzd.ETZD(50, 15), sensor=NOISY, duration=1.0, **LEGS)
    none = simulate(PLATFORM, "rhomboid", etzd.ETZD(50, 15), sensor=NOISY, duration=1.0, estimator="none", **LEGS)
    np.testing.assert_array_equal(plain.pose_actual, none.pose_actual)
    np.testing.assert_array_equal(plain.u, none.u)
    assert none.params["estimator"] == "none" and none.params["integral_gain"] == 0.0


def test_kalman_with_gain_one_is_the_measurement():
    """``g = 1`` and no bias state: the estimate is the measurement (to rounding), whatever the prediction."""
    sensor = etzd.Sensor(1e-6, 1e-6, "ideal", 3)
    kw = dict(sensor=sensor, duration=1.0, actuator="feedforward", **LEGS)
    plain = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(100, epsilon=3e-6), **kw)
    unit = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(100, epsilon=3e-6), estimator=Estimator("kalman", 1.0), **kw)
    np.testing.assert_array_equal(plain.updated, unit.updated)
    np.testing.assert_allclose(plain.pose_actual, unit.pose_actual, rtol=0, atol=1e-12)


@pytest.mark.parametrize("refresh", [0.0, etzd.estimators.REFRESH])
@pytest.mark.parametrize("hold", ["zoh", "feedforward"])
def test_kalman_prediction_follows_the_sent_command(hold, refresh):
    """Exact sensor, small gain: the estimate rides on the prediction ``r_hat + tau A^-1(r_hat) v``;
    were ``v`` not what the legs did (a wrong sign, the feed-forward left out), the estimate would
    drift from the true pose and the error the law sees with it."""
    kw = dict(duration=2.0, actuator=hold, **LEGS)
    plain = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(100, epsilon=5e-6), **kw)
    estimator = Estimator("kalman", 0.02, refresh=refresh)
    est = simulate(PLATFORM, "ellipse", etzd.ThresholdZD(100, epsilon=5e-6), estimator=estimator, **kw)
    assert est.metrics["MAPE"] == pytest.approx(plain.metrics["MAPE"], rel=0.05)
    assert est.metrics["update_count"] <= 1.2 * plain.metrics["update_count"]


def test_kalman_keeps_a_sparse_trigger_sparse_under_sensor_noise():
    kw = dict(sensor=NOISY, actuator="feedforward", **LEGS)
    raw = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, epsilon=2.5e-6), **kw)
    est = simulate(PLATFORM, "rhomboid", etzd.ThresholdZD(50, epsilon=2.5e-6), estimator=Estimator("kalman"), **kw)
    assert est.metrics["update_count"] < raw.metrics["update_count"] / 5  # noise no longer crosses epsilon
    assert est.metrics["MAPE"] < 1.25 * raw.metrics["MAPE"]
    assert (est.params["estimator"], est.params["estimator_gain"], est.params["estimator_bias_gain"]) == (
        "kalman",
        0.02,
        0.0,
    )


def test_bias_state_learns_a_constant_disturbance():
    """Under a constant leg-rate disturbance the prediction misses ``A^-1 BIAS`` every period; with the
    bias state the estimate stops lagging the true pose, so the error the law sees is the true one."""
    kw = dict(plant=BIASED, jacobian="exact", duration=1.5)
    truth = simulate(PLATFORM, "rhomboid", etzd.ZD(50), **kw)
    lag = simulate(PLATFORM, "rhomboid", etzd.ZD(50), estimator=Estimator("kalman", 0.02), **kw)
    bias = simulate(PLATFORM, "rhomboid", etzd.ZD(50), estimator=Estimator("kalman", 0.02, 5e-3), **kw)
    last = slice(-500, None)
    error = {name: np.abs(r.error[last]).max() for name, r in (("truth", truth), ("lag", lag), ("bias", bias))}
    assert error["bias"] == pytest.approx(error["truth"], rel=0.05)
    assert error["lag"] > 1.5 * error["truth"]  # without it the estimate lags the pose it predicts


def test_kalman_gains_from_noise_settings():
    g, g_d = kalman_gains(1e-6, 2e-8)
    assert g_d == 0.0
    assert g == pytest.approx(0.0198, rel=1e-2)  # p^2 - q p - q r = 0, g = p / (p + r)
    g2, g_d2 = kalman_gains(1e-6, 2e-8, 1e-10)
    assert g2 > g and 0 < g_d2 < g2
    assert kalman_gains(1e-6, 1e-6)[0] > kalman_gains(1e-6, 1e-8)[0]  # trust the model less, the sensor more
    Estimator("kalman", g2, g_d2)  # stable gains


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(kind="kalman", gain=0.0), "estimator gain"),
        (dict(kind="kalman", gain=1.5), "estimator gain"),
        (dict(kind="kalman", gain=1.0, bias_gain=2.5), "2 g \\+ g_d"),
        (dict(kind="kalman", bias_gain=-1.0), "estimator bias_gain"),
        (dict(kind="kalmann"), "unknown estimator 'kalmann'"),
    ],
)
def test_bad_estimator_settings_are_one_line_errors(kwargs, message):
    with pytest.raises(EtzdError, match=message) as info:
        Estimator(**kwargs)
    assert "\n" not in str(info.value)


# ----------------------------------------------------------------------------------- integral action


def test_integral_action_removes_the_steady_error_of_a_constant_disturbance():
    kw = dict(plant=BIASED, jacobian="exact", actuator="ideal", duration=1.5)
    plain = simulate(PLATFORM, "rhomboid", etzd.ZD(50), **kw)
    integral = simulate(PLATFORM, "rhomboid", etzd.ZD(50), integral_gain=2000.0, **kw)
    # without it: e_dot = -lambda e - A^-1 BIAS, so e settles at -A^-1(r) BIAS / lambda
    pose = plain.pose_actual[-1]
    expected = -np.linalg.solve(PLATFORM.jacobian(pose), BIAS) / 50.0
    np.testing.assert_allclose(plain.error[-1], expected, rtol=0.05, atol=1e-9)  # the path moves: a small lag
    assert np.abs(expected).max() > 1e-5
    assert np.abs(integral.error[-1]).max() < 1e-2 * np.abs(expected).max()
    assert integral.params["integral_gain"] == 2000.0


def test_integral_gain_zero_is_the_plain_run():
    plain = simulate(PLATFORM, "ellipse", etzd.ZD(100), duration=1.0, **LEGS)
    zero = simulate(PLATFORM, "ellipse", etzd.ZD(100), duration=1.0, integral_gain=0.0, **LEGS)
    np.testing.assert_array_equal(plain.pose_actual, zero.pose_actual)


def test_integral_holds_while_the_legs_saturate():
    """Start far off: the legs saturate at the speed limit for a while.  The law's integral adds
    ``tau e_k`` only at samples whose previous period did not saturate (anti-windup): the command at
    every sample is the law with exactly that integral, not with the wound-up sum."""
    start = np.array([0.03, -0.02, 0.02, 0.0, 0.0, 0.0])
    lam, lam_i, tau = 50.0, 2000.0, 5e-4
    run = simulate(PLATFORM, "rhomboid", etzd.ZD(lam), initial_pose=start, duration=0.2, integral_gain=lam_i, **LEGS)
    saturated = (run.flags & (L.FLAG_SPEED | L.FLAG_STROKE)) != 0
    assert saturated[:10].all() and not saturated[-50:].any()
    counted = np.concatenate([[True], ~saturated[:-1]])
    held = tau * np.cumsum(run.error * counted[:, None], axis=0)
    wound = tau * np.cumsum(run.error, axis=0)
    for k in (5, int(np.argmin(saturated)) + 1, len(run) - 1):
        A = PLATFORM.jacobian(run.pose_actual[k], "exact")
        law = A @ (run.twist_desired[k] + lam * run.error[k] + lam_i * held[k])
        np.testing.assert_allclose(run.u[k], law, rtol=1e-9, atol=1e-12)
        assert not np.allclose(run.u[k], A @ (run.twist_desired[k] + lam * run.error[k] + lam_i * wound[k]))


def test_integral_gain_beyond_the_sampled_bound_is_refused():
    with pytest.raises(EtzdError, match=r"tau\^2 lambda_I \+ 2 tau lambda = .* >= 4") as info:
        simulate(PLATFORM, "rhomboid", etzd.ZD(50), integral_gain=1.6e7, duration=0.01)
    assert "\n" not in str(info.value)
    simulate(PLATFORM, "rhomboid", etzd.ZD(50), integral_gain=1.5e7, duration=0.01)  # inside it
    with pytest.raises(EtzdError, match="integral_gain"):
        simulate(PLATFORM, "rhomboid", etzd.ZD(50), integral_gain=-1.0, duration=0.01)
    with pytest.raises(EtzdError, match="integral_gain 1.6e\\+07"):
        RunConfig("rhomboid", "zd", integral_gain=1.6e7)


# ----------------------------------------------------------------------------------- calibration error


def test_perturbed_platform_is_seeded_and_moves_every_joint():
    a = perturbed_platform(PLATFORM, 5e-4, 123)
    b = perturbed_platform(PLATFORM, 5e-4, 123)
    c = perturbed_platform(PLATFORM, 5e-4, 124)
    np.testing.assert_array_equal(a.base_joints, b.base_joints)
    assert not np.array_equal(a.base_joints, c.base_joints)
    moved = np.concatenate([a.base_joints - PLATFORM.base_joints, a.platform_joints - PLATFORM.platform_joints])
    assert np.all(moved != 0) and 1e-4 < moved.std() < 1e-3
    assert perturbed_platform(PLATFORM, 0.0, 5) is PLATFORM
    with pytest.raises(EtzdError, match="calibration_error"):
        perturbed_platform(PLATFORM, -1e-3)


def test_the_plant_moves_the_perturbed_geometry_and_the_law_the_nominal_one():
    config = RunConfig("rhomboid", "zd", 50.0, duration=1.0, calibration_error=5e-4, calibration_seed=123, **LEGS)
    run = config.run()
    real = perturbed_platform(PLATFORM, 5e-4, 123)
    np.testing.assert_allclose(run.leg_lengths, real.leg_lengths(run.pose_actual), atol=1e-11)
    assert np.abs(run.leg_lengths - PLATFORM.leg_lengths(run.pose_actual)).max() > 1e-4
    assert run.params["calibration_error"] == 5e-4 and run.params["calibration_seed"] == 123
    assert run.params["plant_platform"] is None  # the nominal geometry's, perturbed
    direct = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50.0), duration=0.05, plant_platform=real, **LEGS)
    assert direct.params["plant_platform"] == real.name and direct.params["calibration_error"] is None
    # the feed-forward holds the nominal leg rates: a sparse trigger leans on the integral to correct them
    ff = dict(actuator="feedforward", calibration_error=5e-4, calibration_seed=123, **LEGS)
    plain = RunConfig("rhomboid", "threshold", 50.0, options=(("epsilon", 1e-5),), **ff).run().metrics
    integral = RunConfig("rhomboid", "threshold", 50.0, options=(("epsilon", 1e-5),), integral_gain=500.0, **ff)
    integral = integral.run().metrics
    assert integral["update_count"] < plain["update_count"] / 5


def test_new_config_fields_are_left_out_at_their_defaults_and_read_back():
    plain = RunConfig("rhomboid", "zd")
    assert set(plain.to_dict()) == set(RunConfig("rhomboid", "zd", integral_gain=0.0).to_dict())
    for name in ("estimator", "integral_gain", "calibration_error", "plant_platform", "calibration_seed"):
        assert name not in plain.to_dict()
    full = RunConfig(
        "rhomboid",
        "threshold",
        options=(("epsilon", 5e-6),),
        estimator="kalman",
        estimator_gain=0.05,
        estimator_bias_gain=1e-3,
        integral_gain=500.0,
        calibration_error=5e-4,
        calibration_seed=7,
    )
    assert RunConfig.from_dict(full.to_dict()) == full
    assert full.key() != plain.key()
    with pytest.raises(ConfigError, match="estimator gain"):
        RunConfig.from_dict({**full.to_dict(), "estimator_gain": 3.0})
    with pytest.raises(EtzdError, match="takes no estimator"):
        RunConfig("rhomboid", "zd", actuator="ideal", discretisation="continuous", integral_gain=1.0)


# ----------------------------------------------------------------------------------- MuJoCo at rest


def test_mujoco_hold_gravity_starts_in_static_equilibrium():
    pytest.importorskip("mujoco")
    from etzd.mujoco import HexapodSim

    sinks = HexapodSim(PLATFORM)
    held = HexapodSim(PLATFORM, hold_gravity=True)
    forces = held.static_leg_forces()
    assert np.all(forces > 0)  # the legs push the payload up
    for sim in (sinks, held):
        sim.reset()
        for _ in range(1000):  # 0.5 s with the legs commanded to stand still
            assert sim.step(np.zeros(6)) == 0
    # a velocity servo alone holds the load only while its legs sink at F / kv
    assert sinks.output()[2] < -1e-4
    assert abs(held.output()[2]) < 1e-7 and np.abs(held.leg_velocities).max() < 1e-9
    with pytest.raises(EtzdError, match="hold_gravity"):
        HexapodSim(PLATFORM, hold_gravity=1)
