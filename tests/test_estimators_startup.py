"""The ``kalman-startup`` estimator: the least-squares fit's gains until the steady-state ones."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import Estimator, RunConfig, simulate
from etzd._core import layout as L
from etzd._core.estimators_startup import kalman_startup, startup_gains
from etzd._core.plants import legs_plant
from etzd.plants import Plant, kinematic_init

PLATFORM = etzd.StewartPlatform.default()
HOME = np.array([0.0, 0.0, PLATFORM.home_height, 0.0, 0.0, 0.0])
#: A constant leg-rate disturbance, m/s, as a sagging or lagging mechanism gives.
BIAS = np.array([2e-3, -1e-3, 1.5e-3, -2e-3, 1e-3, 5e-4])


def _biased_legs(params, state, k, u, tau, out):
    return legs_plant(params, state, k, u + BIAS, tau, out)


BIASED = Plant("biased-legs-startup", "legs with a constant leg-rate disturbance", _biased_legs, kinematic_init)


def test_startup_gains_are_the_least_squares_fits_then_the_steady_ones():
    gains = startup_gains.py_func if hasattr(startup_gains, "py_func") else startup_gains
    assert gains(1, 0.02, 5e-4) == (1.0, 1.0)  # two points: the line through them
    assert gains(2, 0.02, 5e-4) == pytest.approx((10 / 12, 0.5))
    assert gains(10_000, 0.02, 5e-4) == (0.02, 5e-4)
    assert gains(3, 0.02, 0.0) == (0.25, 0.0)  # no bias state: the running mean
    assert gains(10_000, 0.02, 0.0) == (0.02, 0.0)


def _run_kernel(measurements: np.ndarray, gain: float, bias_gain: float, tau: float = 5e-4) -> np.ndarray:
    """The kernel on a platform at rest (no command), fed ``measurements`` (K, 6); the estimates (K, 6)."""
    n = len(measurements)
    params = Estimator("kalman-startup", gain, bias_gain, refresh=0.0).params(
        PLATFORM, tau, L.KIND_EXACT, None, "difference", np.zeros(6 * n), False
    )
    state = np.zeros(L.ESS_SIZE)
    sig = np.zeros(L.SIG_SIZE)
    out = np.empty_like(measurements)
    model = PLATFORM.model.copy()  # writable, as the loop passes it: the kernel's one signature once a run compiled it
    for k in range(n):
        sig[L.SIG_POSE : L.SIG_POSE + 6] = measurements[k]
        sig[L.SIG_SINCE] = k
        assert kalman_startup(params, state, k, model, sig) == L.STATUS_OK
        out[k] = sig[L.SIG_POSE : L.SIG_POSE + 6]
    return out


def test_the_start_is_the_least_squares_line_through_every_measurement():
    """With steady gains far below the fit's, the estimate at ``k`` is the least-squares line through
    the measurements ``0..k`` evaluated at ``k`` (the Kalman filter from a diffuse prior)."""
    rng = np.random.default_rng(5)
    k = np.arange(40)
    truth = HOME + np.outer(k, [1e-6, -2e-6, 3e-7, 1e-6, 0.0, -5e-7])
    measured = truth + rng.normal(0.0, 1e-6, truth.shape)
    estimates = _run_kernel(measured, 1e-9, 1e-12)
    for j in range(1, 40):
        fit = np.polyfit(k[: j + 1], measured[: j + 1] - HOME, 1)
        expected = HOME + fit[0] * j + fit[1]
        np.testing.assert_allclose(estimates[j], expected, rtol=0, atol=1e-12)
    constant = _run_kernel(measured, 1e-9, 0.0)  # no bias state: the running mean
    np.testing.assert_allclose(constant[20], measured[:21].mean(axis=0), rtol=0, atol=1e-12)


def test_startup_learns_a_constant_disturbance_at_once():
    """Under a constant leg-rate disturbance the steady-state filter's bias state learns it at ``g_d``
    per sample, so the estimate lags the pose for the first ~100 ms; started from the least-squares fit
    it has learnt it after a few samples, and the error the law sees is the true one."""
    kw = dict(plant=BIASED, jacobian="exact", duration=0.3)
    truth = simulate(PLATFORM, "rhomboid", etzd.ZD(50), **kw)
    steady = simulate(PLATFORM, "rhomboid", etzd.ZD(50), estimator=Estimator("kalman", 0.02, 5e-4), **kw)
    start = simulate(PLATFORM, "rhomboid", etzd.ZD(50), estimator=Estimator("kalman-startup", 0.02, 5e-4), **kw)
    window = slice(10, 200)  # 5-100 ms
    off = {
        name: np.abs(r.error[window] - truth.error[window]).max() for name, r in (("steady", steady), ("start", start))
    }
    assert off["steady"] > 5e-6  # the steady gains lag the disturbance: the law sees another error
    assert off["start"] < 0.02 * off["steady"]  # learnt from the first samples
    assert start.params["estimator"] == "kalman-startup"


def test_startup_estimator_through_the_config_and_its_json():
    config = RunConfig(
        "ellipse",
        "threshold",
        100.0,
        options=(("epsilon", 3e-6), ("min_interval", 4)),
        actuator="feedforward-mean",
        jacobian="exact",
        duration=0.5,
        sensor=(1e-6, 1e-6, "difference", 0),
        estimator="kalman-startup",
        estimator_gain=0.05,
        estimator_bias_gain=2e-3,
    )
    again = RunConfig.from_dict(config.to_dict())
    assert again == config
    first, second = config.run(), again.run()
    assert first.metrics == second.metrics
    assert np.all(np.diff(np.flatnonzero(first.updated)) >= 4)  # the firing rule's guard holds


def test_startup_estimator_refuses_unstable_gains():
    with pytest.raises(etzd.EtzdError, match="2 g \\+ g_d"):
        Estimator("kalman-startup", 1.0, 2.5)
