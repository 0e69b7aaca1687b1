"""The built-in plants' kernels (``_core/plants.py``) called directly, against references from the public API.

The mutation target of ``_core/plants.py`` (``mutation/core_plants.toml``).  One period of the pose plant
is forward Euler of ``r_dot = A^-1(r) u`` (with the run's Jacobian kind); one period of the legs plant
moves the legs by ``tau u`` exactly and finds the pose by forward kinematics.  The references are
``StewartPlatform.leg_lengths``, ``jacobian`` and ``forward_kinematics``; each failure has its status.
"""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd._core import layout as L
from etzd._core import plants as P

PLATFORM = etzd.StewartPlatform.default()
TAU = 0.01
POSE0 = np.array([0.004, -0.003, 0.006, 0.05, -0.04, 0.03])
U = np.array([0.02, -0.01, 0.03, -0.025, 0.015, -0.005])  # leg rates, m/s


def _params(kind=L.KIND_EXACT, platform=PLATFORM):
    return np.concatenate([platform.model, [float(kind)]])


def _state(pose=POSE0, platform=PLATFORM):
    state = np.zeros(L.PST_SIZE)
    state[L.PST_POSE : L.PST_POSE + 6] = pose
    state[L.PST_LENGTHS : L.PST_LENGTHS + 6] = platform.leg_lengths(pose)
    return state


def _step(plant, params, state, u=U, k=0, tau=TAU):
    out = np.full(L.OUT_SIZE, -9.0)
    code = plant(params, state, k, np.array(u, dtype=float), tau, out)
    return code, out


def _pose_euler(pose, u, kind):
    return pose + TAU * np.linalg.solve(PLATFORM.jacobian(pose, kind=kind), u)


def _check_out(out, pose, lengths, twist, atol=1e-15):
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], pose, rtol=0, atol=atol)
    np.testing.assert_allclose(out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6], lengths, rtol=0, atol=atol)
    np.testing.assert_allclose(out[L.OUT_TWIST : L.OUT_TWIST + 6], twist, rtol=1e-9, atol=1e-15)


# ----------------------------------------------------------------------------- pose plant


@pytest.mark.parametrize(("kind", "name"), [(L.KIND_EXACT, "exact"), (L.KIND_PAPER, "paper")])
def test_pose_plant_is_forward_euler_with_the_runs_jacobian(kind, name):
    state = _state()
    pose = POSE0
    for k in range(3):
        code, out = _step(P.pose_plant, _params(kind), state, k=k)
        assert code == L.STATUS_OK
        pose = _pose_euler(pose, U, name)
        twist = np.linalg.solve(PLATFORM.jacobian(pose, kind=name), U)
        _check_out(out, pose, PLATFORM.leg_lengths(pose), twist, atol=1e-14)
        np.testing.assert_allclose(state[L.PST_POSE : L.PST_POSE + 6], pose, rtol=0, atol=1e-14)
        np.testing.assert_allclose(state[L.PST_LENGTHS : L.PST_LENGTHS + 6], PLATFORM.leg_lengths(pose), atol=1e-14)
    other = "paper" if name == "exact" else "exact"
    assert np.max(np.abs(pose - _run_pose_by_kind(other))) > 1e-9  # the kind matters


def _run_pose_by_kind(name):
    pose = POSE0
    for _ in range(3):
        pose = _pose_euler(pose, U, name)
    return pose


def test_pose_plant_with_zero_input_stays():
    state = _state()
    code, out = _step(P.pose_plant, _params(), state, u=np.zeros(6))
    assert code == L.STATUS_OK
    _check_out(out, POSE0, PLATFORM.leg_lengths(POSE0), np.zeros(6), atol=1e-15)


def test_pose_plant_reuses_the_factors_of_an_unchanged_pose_and_kind():
    params, state = _params(), _state()
    assert _step(P.pose_plant, params, state)[0] == L.STATUS_OK
    work = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    pose1 = state[L.PST_POSE : L.PST_POSE + 6].copy()
    np.testing.assert_array_equal(work[4, 5], pose1)  # the factors belong to r_(k+1)
    assert work[5, 0, 0] == 1.0 and work[5, 0, 1] == L.KIND_EXACT
    # a second period starts from those factors: doubled factors halve the rate of that period's step
    twin = state.copy()
    twin_work = twin[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    twin_work[3, np.triu_indices(6)[0], np.triu_indices(6)[1]] *= 2.0  # U of LU doubled: A^-1 u halved
    _step(P.pose_plant, params, twin)
    expected_half = pose1 + 0.5 * TAU * np.linalg.solve(PLATFORM.jacobian(pose1), U)
    np.testing.assert_allclose(twin[L.PST_POSE : L.PST_POSE + 6], expected_half, rtol=0, atol=1e-14)
    # a paper kind's factors are not an exact kind's
    paper = _state()
    _step(P.pose_plant, _params(L.KIND_PAPER), paper)
    start = paper[L.PST_POSE : L.PST_POSE + 6].copy()
    _step(P.pose_plant, _params(L.KIND_EXACT), paper)
    np.testing.assert_allclose(paper[L.PST_POSE : L.PST_POSE + 6], _pose_euler(start, U, "exact"), rtol=0, atol=1e-14)
    # another kind, or another pose, refactors
    for change in ("kind", "pose"):
        other = state.copy()
        w = other[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
        w[3, np.triu_indices(6)[0], np.triu_indices(6)[1]] *= 2.0
        if change == "pose":
            other[L.PST_POSE + 5] += 1e-9
            start = other[L.PST_POSE : L.PST_POSE + 6].copy()
            _step(P.pose_plant, params, other)
            np.testing.assert_allclose(
                other[L.PST_POSE : L.PST_POSE + 6], _pose_euler(start, U, "exact"), rtol=0, atol=1e-14
            )
        else:
            _step(P.pose_plant, _params(L.KIND_PAPER), other)
            expected = _pose_euler(pose1, U, "paper")
            np.testing.assert_allclose(other[L.PST_POSE : L.PST_POSE + 6], expected, rtol=0, atol=1e-14)


def test_pose_plant_stops_at_the_stroke():
    state = _state()
    u = np.full(6, 1.0)  # every leg 1 m/s: out of a 0.1 m stroke in one long period
    code, _ = _step(P.pose_plant, _params(), state, u=u, tau=1.0)
    assert code == L.STATUS_STROKE


def test_pose_plant_stops_on_a_runaway_pose():
    state = _state()
    code, _ = _step(P.pose_plant, _params(), state, u=np.full(6, 1e9))
    assert code == L.STATUS_NONFINITE
    code, _ = _step(P.pose_plant, _params(), _state(), u=np.full(6, np.nan))
    assert code == L.STATUS_NONFINITE
    far = _state()
    far[L.PST_POSE] = 999.5  # finite, below the runaway bound: a stroke exit
    assert _step(P.pose_plant, _params(), far, u=np.zeros(6))[0] == L.STATUS_STROKE


def test_pose_plant_reports_a_singular_jacobian():
    state = _state()
    assert _step(P.pose_plant, _params(L.KIND_EXACT), state)[0] == L.STATUS_OK
    assert state[L.PST_WORK + 5 * 36] == 1.0  # work[5, 0, 0]: the cached factors are valid
    state[L.PST_POSE : L.PST_POSE + 6] = [0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0]
    code, _ = _step(P.pose_plant, _params(L.KIND_EXACT), state)
    assert code == L.STATUS_SINGULAR
    assert state[L.PST_WORK + 5 * 36] == 0.0  # and now marked invalid


def test_a_stroke_check_of_each_leg():
    model = PLATFORM.model
    lengths = PLATFORM.leg_lengths(POSE0)
    assert P._stroke_status(model, lengths) == L.STATUS_OK
    for i in range(6):
        for limit, off in ((model[L.OFF_LMIN + i], -1e-9), (model[L.OFF_LMAX + i], 1e-9)):
            bad = lengths.copy()
            bad[i] = limit + off
            assert P._stroke_status(model, bad) == L.STATUS_STROKE
            edge = lengths.copy()
            edge[i] = limit  # the limits themselves are inside
            assert P._stroke_status(model, edge) == L.STATUS_OK


# ----------------------------------------------------------------------------- legs plant


def test_legs_plant_moves_the_legs_exactly_and_the_pose_by_forward_kinematics():
    state = _state()
    lengths = PLATFORM.leg_lengths(POSE0)
    for k in range(3):
        code, out = _step(P.legs_plant, _params(L.KIND_PAPER), state, k=k)  # the legs plant is exact whatever kind
        assert code == L.STATUS_OK
        lengths = lengths + TAU * U
        pose = PLATFORM.forward_kinematics(lengths, guess=POSE0)
        twist = np.linalg.solve(PLATFORM.jacobian(pose, kind="exact"), U)
        _check_out(out, pose, lengths, twist, atol=1e-12)
        np.testing.assert_array_equal(out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6], state[L.PST_LENGTHS : L.PST_LENGTHS + 6])


def test_legs_plant_large_steps_fall_back_to_newton():
    state = _state()
    u = np.array([3.0, -2.0, 4.0, -3.0, 2.5, -1.5])  # 2-4 cm a period: the chord iteration does not contract
    code, out = _step(P.legs_plant, _params(), state, u=u)
    assert code == L.STATUS_OK
    lengths = PLATFORM.leg_lengths(POSE0) + TAU * u
    pose = PLATFORM.forward_kinematics(lengths, guess=POSE0)
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], pose, rtol=0, atol=1e-12)
    np.testing.assert_allclose(PLATFORM.leg_lengths(out[:6]), lengths, rtol=0, atol=1e-12)


def test_chord_iteration_converges_from_a_nearby_pose_and_gives_up_far_away():
    params, state = _params(), _state()
    _step(P.legs_plant, params, state, u=np.zeros(6))  # factors of A(POSE0) in the scratch
    work = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
    target = PLATFORM.leg_lengths(POSE0 + 1e-5)
    pose = POSE0.copy()
    it = P._chord_fk(PLATFORM.model, target, pose, work)
    assert 1 <= it <= 8
    np.testing.assert_allclose(pose, POSE0 + 1e-5, rtol=0, atol=1e-12)
    far = POSE0.copy()
    assert P._chord_fk(PLATFORM.model, PLATFORM.leg_lengths(POSE0 + 0.05), far, work) == -1
    exact = POSE0.copy()
    assert P._chord_fk(PLATFORM.model, PLATFORM.leg_lengths(POSE0), exact, work) == 1


def test_legs_plant_stops_at_the_stroke_before_moving():
    state = _state()
    before = state.copy()
    code, _ = _step(P.legs_plant, _params(), state, u=np.full(6, 1.0), tau=1.0)
    assert code == L.STATUS_STROKE
    np.testing.assert_array_equal(state[L.PST_POSE : L.PST_POSE + 6], before[L.PST_POSE : L.PST_POSE + 6])


def test_legs_plant_stops_on_runaway_lengths():
    code, _ = _step(P.legs_plant, _params(), _state(), u=np.full(6, 1e9))
    assert code == L.STATUS_NONFINITE
    long = (999.5 - PLATFORM.leg_lengths(POSE0)) / TAU  # finite lengths beyond every stroke: out of stroke
    assert _step(P.legs_plant, _params(), _state(), u=long)[0] == L.STATUS_STROKE
    code, _ = _step(P.legs_plant, _params(), _state(), u=np.full(6, np.nan))
    assert code == L.STATUS_NONFINITE


def test_legs_plant_reports_a_singular_start_and_failed_forward_kinematics():
    state = _state(pose=np.array([0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0]))
    state[L.PST_LENGTHS : L.PST_LENGTHS + 6] = PLATFORM.home_leg_lengths
    assert _step(P.legs_plant, _params(), state)[0] == L.STATUS_SINGULAR
    # lengths no pose has (one leg far from the others, within its stroke): the iterations fail
    wide = etzd.StewartPlatform.symmetric(stroke=0.5)
    state = _state(platform=wide)
    state[L.PST_LENGTHS] += 0.45
    state[L.PST_LENGTHS + 3] -= 0.45
    assert _step(P.legs_plant, _params(platform=wide), state, u=np.zeros(6))[0] == L.STATUS_FK


# ------------------------------------------------------------------ the edges: bounds, directions, symmetry


def test_pose_plant_refactors_when_every_coordinate_decreased():
    # a rate negative in every coordinate: the new pose is below the factored one in each, and still another pose
    params, state = _params(), _state()
    u = PLATFORM.jacobian(POSE0, kind="exact") @ np.full(6, -0.5)  # r_dot = -0.5 in every coordinate
    assert _step(P.pose_plant, params, state, u=u)[0] == L.STATUS_OK
    pose1 = POSE0 - 0.5 * TAU
    np.testing.assert_allclose(state[L.PST_POSE : L.PST_POSE + 6], pose1, rtol=0, atol=1e-14)
    np.testing.assert_allclose(state[L.PST_LENGTHS : L.PST_LENGTHS + 6], PLATFORM.leg_lengths(pose1), atol=1e-15)


def test_lengths_at_a_singular_pose_report_it():
    work = np.zeros((6, 6, 6))
    lengths = np.zeros(6)
    lock = np.array([0.0, 0.0, 0.0, 0.0, np.pi / 2, 0.0])  # gimbal lock: the exact Jacobian is singular
    assert P._lengths_at(PLATFORM.model, lock, lengths, work, L.KIND_EXACT) == L.STATUS_SINGULAR


@pytest.mark.parametrize("far", [1000.0, 1000.5])
def test_the_runaway_bound_is_1000_itself(far):
    # at 1000 m and beyond, a runaway: not a stroke exit (999.5 m is one, above)
    state = _state()
    state[L.PST_POSE] = far
    assert _step(P.pose_plant, _params(), state, u=np.zeros(6))[0] == L.STATUS_NONFINITE
    state = _state()
    state[L.PST_LENGTHS + 2] = far
    assert _step(P.legs_plant, _params(), state, u=np.zeros(6))[0] == L.STATUS_NONFINITE


def test_legs_plant_heaving_the_symmetric_platform_converges_in_every_coordinate():
    # equal leg rates from home: every chord step but z's is zero to rounding, so the stop must take the largest
    params, state = _params(), _state(pose=np.zeros(6))
    u = np.full(6, 0.5)
    code, out = _step(P.legs_plant, params, state, u=u)
    assert code == L.STATUS_OK
    lengths = PLATFORM.home_leg_lengths + TAU * u
    np.testing.assert_allclose(PLATFORM.leg_lengths(out[L.OUT_POSE : L.OUT_POSE + 6]), lengths, rtol=0, atol=1e-12)
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], PLATFORM.forward_kinematics(lengths), atol=1e-12)
