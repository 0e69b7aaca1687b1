"""The "kalman" estimator's kernel (``_core/estimators.py``) called directly, against its equations in numpy.

The mutation target of ``_core/estimators.py`` (``mutation/core_estimators.toml``).  The reference is the
filter as its documentation states it, written here with numpy::

    predict:  r- = r_hat + tau (A^-1(r_hat) v + d_hat)
    correct:  r_hat = r- + g (y - r-),   d_hat = d_hat + (g_d / tau) (y - r-)

with ``v`` the clipped believed leg velocity (the held command; plus the path's feed-forward change
since the last update; or the hold's report), and with ``refresh > 0`` the rate linearised about the path.
"""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd._core import estimators as E
from etzd._core import layout as L

PLATFORM = etzd.StewartPlatform.default()
MODEL = np.array(PLATFORM.model)  # writable, as the loop passes it: the kernel's signature is the loop's
TAU = 0.01
N = 6
GAIN, BIAS_GAIN = 0.3, 0.05
RNG = np.random.default_rng(5)
Y = RNG.uniform(-1, 1, (N, 6)) * 1e-3  # measured poses
POSE_D = Y + RNG.uniform(-1, 1, (N, 6)) * 1e-4
TWIST_D = RNG.uniform(-1, 1, (N, 6)) * 1e-2
U_HELD = RNG.uniform(-1, 1, (N, 6)) * 2e-2
BELIEVED = RNG.uniform(-1, 1, (N, 6)) * 2e-2
FF = RNG.uniform(-1, 1, (N, 6)) * 1e-2  # the path's leg rates l_dot_d(t_k)
SINCE = [0, 1, 2, 3, 1, 2]  # updates at k = 0, 3 (and 4)


def _params(source=L.EST_FF_NONE, vmax=np.inf, refresh=0.0, kind=L.KIND_EXACT, twist=False):
    p = np.zeros(L.EST_SIZE + 6 * N)
    p[L.EST_GAIN], p[L.EST_BIAS_GAIN], p[L.EST_MAX_SPEED] = GAIN, BIAS_GAIN, vmax
    p[L.EST_HAS_FF], p[L.EST_REFRESH], p[L.EST_KIND] = source, refresh, kind
    p[L.EST_TAU], p[L.EST_TWIST] = TAU, twist
    p[L.EST_FF :] = FF.ravel()
    return p


def _sig(k, twist=None, y=Y):
    sig = np.zeros(L.SIG_SIZE)
    sig[L.SIG_POSE : L.SIG_POSE + 6] = y[k]
    sig[L.SIG_POSE_D : L.SIG_POSE_D + 6] = POSE_D[k]
    sig[L.SIG_TWIST_D : L.SIG_TWIST_D + 6] = TWIST_D[k]
    sig[L.SIG_E : L.SIG_E + 6] = POSE_D[k] - y[k]
    sig[L.SIG_TWIST : L.SIG_TWIST + 6] = 0.5 if twist is None else twist
    sig[L.SIG_E_DOT : L.SIG_E_DOT + 6] = -0.5
    sig[L.SIG_U_HELD : L.SIG_U_HELD + 6] = U_HELD[k]
    sig[L.SIG_BELIEVED : L.SIG_BELIEVED + 6] = BELIEVED[k]
    sig[L.SIG_SINCE] = SINCE[k]
    sig[L.SIG_TAU] = TAU
    return sig


def _run(params, kernel=E.kalman, y=Y):
    state = np.zeros(L.ESS_SIZE)
    sigs = []
    for k in range(N):
        sig = _sig(k, y=y)
        assert kernel(params, state, k, MODEL, sig) == L.STATUS_OK
        sigs.append(sig)
    return sigs, state


def _reference(source=L.EST_FF_NONE, vmax=np.inf, refresh=0.0, kind="exact", y=Y):
    """The estimates, biases and rates ``A^-1 v`` of each sample, from the equations."""
    r, d = y[0].copy(), np.zeros(6)
    factored = None
    out = [(r.copy(), d.copy(), np.zeros(6))]
    for k in range(1, N):
        if source == L.EST_FF_REPORTED:
            v = BELIEVED[k]
        else:
            v = U_HELD[k] + (FF[k - 1] - FF[k - SINCE[k]] if source == L.EST_FF_PATH else 0.0)
        v = np.clip(v, -vmax, vmax)
        if refresh == 0.0:
            rate = np.linalg.solve(PLATFORM.jacobian(r, kind=kind), v)
        else:
            if factored is None or k == 1 or np.max(np.abs(r - factored)) > refresh:
                factored = r.copy()
            rate = TWIST_D[k - 1] + np.linalg.solve(PLATFORM.jacobian(factored, kind=kind), v - FF[k - 1])
        predicted = r + TAU * (rate + d)
        innovation = y[k] - predicted
        r = predicted + GAIN * innovation
        d = d + BIAS_GAIN / TAU * innovation
        out.append((r.copy(), d.copy(), rate))
    return out


def _check(sigs, state, reference, twist=False):
    for k, (r, _d, rate) in enumerate(reference):
        sig = sigs[k]
        np.testing.assert_allclose(sig[L.SIG_POSE : L.SIG_POSE + 6], r, rtol=1e-11, atol=1e-17)
        np.testing.assert_allclose(sig[L.SIG_E : L.SIG_E + 6], POSE_D[k] - r, rtol=1e-9, atol=1e-16)
        if twist and k > 0:
            d_before = reference[k - 1][1]
            np.testing.assert_allclose(sig[L.SIG_TWIST : L.SIG_TWIST + 6], rate + d_before, rtol=1e-10, atol=1e-16)
            np.testing.assert_allclose(
                sig[L.SIG_E_DOT : L.SIG_E_DOT + 6], TWIST_D[k] - rate - d_before, rtol=1e-10, atol=1e-16
            )
        else:
            np.testing.assert_array_equal(sig[L.SIG_TWIST : L.SIG_TWIST + 6], 0.5)  # the measured twist kept
            np.testing.assert_array_equal(sig[L.SIG_E_DOT : L.SIG_E_DOT + 6], -0.5)
    r, d, _ = reference[-1]
    np.testing.assert_allclose(state[L.ESS_POSE : L.ESS_POSE + 6], r, rtol=1e-11, atol=1e-17)
    np.testing.assert_allclose(state[L.ESS_BIAS : L.ESS_BIAS + 6], d, rtol=1e-9, atol=1e-15)
    np.testing.assert_array_equal(state[L.ESS_TWIST_D : L.ESS_TWIST_D + 6], TWIST_D[-1])


def test_the_first_estimate_is_the_measurement():
    state = np.full(L.ESS_SIZE, 3.0)  # whatever a previous run left: k = 0 starts afresh
    sig = _sig(0)
    before = sig.copy()
    assert E.kalman(_params(), state, 0, MODEL, sig) == L.STATUS_OK
    np.testing.assert_array_equal(sig, before)
    np.testing.assert_array_equal(state[L.ESS_POSE : L.ESS_POSE + 6], Y[0])
    np.testing.assert_array_equal(state[L.ESS_BIAS : L.ESS_BIAS + 6], 0.0)
    np.testing.assert_array_equal(state[L.ESS_TWIST_D : L.ESS_TWIST_D + 6], TWIST_D[0])


@pytest.mark.parametrize(("kind", "name"), [(L.KIND_EXACT, "exact"), (L.KIND_PAPER, "paper")])
def test_predict_with_the_held_command_and_correct(kind, name):
    sigs, state = _run(_params(kind=kind))
    _check(sigs, state, _reference(kind=name))


def test_the_bias_state_learns():
    _, state = _run(_params())
    assert np.max(np.abs(state[L.ESS_BIAS : L.ESS_BIAS + 6])) > 1e-3


def test_the_estimators_twist_replaces_a_measured_one():
    sigs, state = _run(_params(twist=True))
    _check(sigs, state, _reference(), twist=True)


def test_the_feed_forward_change_since_the_last_update():
    sigs, state = _run(_params(source=L.EST_FF_PATH))
    _check(sigs, state, _reference(source=L.EST_FF_PATH))


def test_the_holds_reported_velocities():
    sigs, state = _run(_params(source=L.EST_FF_REPORTED))
    _check(sigs, state, _reference(source=L.EST_FF_REPORTED))


def test_the_believed_velocity_is_clipped_at_the_speed_limit():
    vmax = 0.01  # below half of the held commands
    sigs, state = _run(_params(vmax=vmax))
    _check(sigs, state, _reference(vmax=vmax))
    assert np.any(np.abs(U_HELD[1:]) > vmax)


@pytest.mark.parametrize("refresh", [1e-9, 5e-4, 1.0])
def test_the_rate_linearised_about_the_path(refresh):
    sigs, state = _run(_params(refresh=refresh))
    _check(sigs, state, _reference(refresh=refresh))


def test_refresh_compares_every_coordinate_with_the_factored_pose():
    # the yaw far from 0 but within the refresh distance of the pose last factored: no refactoring
    y = Y + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 3e-3])
    sigs, _ = _run(_params(refresh=5e-4), y=y)
    for k, (r, _d, _rate) in enumerate(_reference(refresh=5e-4, y=y)):
        np.testing.assert_allclose(sigs[k][L.SIG_POSE : L.SIG_POSE + 6], r, rtol=1e-11, atol=1e-17)


def test_refresh_stale_factors_differ_from_fresh_ones():
    fresh = _reference(refresh=1e-9)[-1][0]
    stale = _reference(refresh=1.0)[-1][0]
    assert np.max(np.abs(fresh - stale)) > 1e-12  # so the refresh cases above tell the factors apart


@pytest.mark.parametrize("axis", range(6))
@pytest.mark.parametrize(("moved", "refactored"), [(1.0, False), (2.0, True)], ids=["by-refresh", "beyond"])
def test_refresh_refactors_only_beyond_its_distance_in_any_coordinate(axis, moved, refactored):
    # r_hat moved from the factored pose along one coordinate by exactly refresh (dyadic: no rounding) or by
    # twice it; "refactored when r_hat moved more than refresh" in that coordinate alone.
    refresh = 2.0**-10
    params, state = _params(refresh=refresh), np.zeros(L.ESS_SIZE)
    work = state[L.ESS_WORK : L.ESS_WORK + 216].reshape((6, 6, 6))
    first = np.zeros(6)
    state[L.ESS_POSE : L.ESS_POSE + 6] = first
    assert E._believed_rate(params, state, 1, MODEL, _sig(1), work) == L.STATUS_OK  # k = 1 always factors
    np.testing.assert_array_equal(state[L.ESS_FACTORED : L.ESS_FACTORED + 6], first)
    pose = first.copy()
    pose[axis] += moved * refresh
    state[L.ESS_POSE : L.ESS_POSE + 6] = pose
    state[L.ESS_TWIST_D : L.ESS_TWIST_D + 6] = TWIST_D[1]
    assert E._believed_rate(params, state, 2, MODEL, _sig(2), work) == L.STATUS_OK
    factored = pose if refactored else first
    np.testing.assert_array_equal(state[L.ESS_FACTORED : L.ESS_FACTORED + 6], factored)
    rate = TWIST_D[1] + np.linalg.solve(PLATFORM.jacobian(factored, kind="exact"), U_HELD[2] - FF[1])
    np.testing.assert_allclose(work[4, 3], rate, rtol=1e-11, atol=1e-16)


def test_a_singular_jacobian_is_reported():
    state = np.zeros(L.ESS_SIZE)
    sig = _sig(0)
    sig[L.SIG_POSE + 4] = np.pi / 2  # gimbal lock
    params = _params()
    assert E.kalman(params, state, 0, MODEL, sig) == L.STATUS_OK
    assert E.kalman(params, state, 1, MODEL, _sig(1)) == L.STATUS_SINGULAR


def test_no_estimator_changes_nothing():
    sig, state = _sig(2), np.zeros(L.ESS_SIZE)
    before = sig.copy()
    assert E.no_estimator(_params(), state, 2, MODEL, sig) == L.STATUS_OK
    np.testing.assert_array_equal(sig, before)
    np.testing.assert_array_equal(state, 0.0)
