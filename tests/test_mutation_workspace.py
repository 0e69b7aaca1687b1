"""The workspace kernels (``_core/workspace.py``) called directly, against values worked out by hand.

The mutation target of ``_core/workspace.py`` (``mutation/core_workspace.toml``): the norms behind the
sufficient conditioning test, the path check (stroke, gimbal lock, conditioning, leg speed, in that
order, with the failing sample, leg and value) and the distances between leg segments.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import etzd
from etzd._core import layout as L
from etzd._core import workspace as W

PLATFORM = etzd.StewartPlatform.default()
M6 = np.array(
    [[0.0, 2.0, 1.0, -1.0, 0.5, 3.0], [4.0, -1.0, 0.0, 2.0, 1.0, 0.0], [1.0, 3.0, -2.0, 0.0, 0.0, 1.0],
     [0.0, 0.0, 5.0, 1.0, -3.0, 2.0], [2.0, 1.0, 1.0, 6.0, 0.0, -1.0], [-1.0, 0.0, 2.0, 1.0, 7.0, 0.5]]
)  # fmt: skip


# ----------------------------------------------------------------------------- norms


def test_frobenius_norms():
    assert W.frobenius(M6) == pytest.approx(math.sqrt(np.sum(M6**2)), rel=1e-15)
    assert W.frobenius(np.diag([3.0, 4.0, 0.0, 0.0, 0.0, 0.0])) == 5.0
    assert W.inverse_frobenius(M6) == pytest.approx(np.linalg.norm(np.linalg.inv(M6)), rel=1e-12)
    d = np.array([1.0, 2.0, 4.0, 0.5, 0.25, 8.0])
    assert W.inverse_frobenius(np.diag(d)) == pytest.approx(math.sqrt(np.sum(1 / d**2)), rel=1e-15)
    assert W.inverse_frobenius(np.zeros((6, 6))) == math.inf


def test_bound_margin():
    assert W.bound_margin(0.0) == 1.0 - 1e-9
    assert W.bound_margin(1e4) == pytest.approx(1.0 - 1e-9 - 1e-9, rel=0, abs=1e-16)


def test_reference_bound_is_a_lower_bound_of_the_smallest_singular_value():
    s = W.reference_bound(M6)
    assert s == pytest.approx(1.0 / np.linalg.norm(np.linalg.inv(M6)), rel=1e-12)
    assert s <= np.linalg.svd(M6, compute_uv=False).min()
    assert W.reference_bound(np.zeros((6, 6))) == 0.0


def test_near_reference_is_weyls_bound():
    A_ref = np.eye(6) * 2.0
    s_ref = 2.0
    A = A_ref.copy()
    A[0, 1] = 0.6  # ||A - A_ref||_F = 0.6, gap 1.4; ||A||_F = sqrt(24.36)
    bound = math.sqrt(24.36) / 1.4
    assert W.near_reference(A, A_ref, s_ref, bound * 1.0001)
    assert not W.near_reference(A, A_ref, s_ref, bound * 0.9999)
    assert not W.near_reference(A, A_ref, 0.0, 1e300)  # no reference yet
    assert not W.near_reference(A, A_ref, -1.0, 1e300)
    far = A_ref.copy()
    far[0, 1] = 2.0  # distance 2 = s_ref: no gap
    assert not W.near_reference(far, A_ref, s_ref, 1e300)
    assert W.near_reference(A_ref, A_ref, s_ref, math.sqrt(24.0) / 2.0)  # equal: the bound itself passes


# ----------------------------------------------------------------------------- the path check


def _check(poses, twists=None, max_condition=1e3, max_speed=math.inf, model=PLATFORM.model):
    poses = np.atleast_2d(np.asarray(poses, dtype=float))
    twists = np.zeros((0, 6)) if twists is None else np.atleast_2d(np.asarray(twists, dtype=float))
    uncertain = np.full(len(poses), -5, dtype=np.int64)
    index, value = np.full(3, 9, dtype=np.int64), np.full(1, 9.0)
    n = W.check_path(model, poses, twists, max_condition, max_speed, uncertain, index, value)
    return index.tolist(), value[0], uncertain[:n].tolist()


POSES = np.array([np.zeros(6), [0.01, -0.01, 0.02, 0.05, -0.04, 0.03], [-0.02, 0.01, -0.01, -0.03, 0.06, -0.05]])


def test_a_path_inside_the_workspace_passes():
    assert _check(POSES) == ([-1, L.CHECK_OK, -1], 0.0, [])
    assert _check(POSES, np.full((3, 6), 0.01), max_speed=1.0) == ([-1, L.CHECK_OK, -1], 0.0, [])


def test_stroke_names_the_first_sample_and_leg_with_its_length():
    lo, hi = PLATFORM.min_leg_length, PLATFORM.max_leg_length
    home = PLATFORM.home_leg_lengths
    up = np.array([0.0, 0.0, (hi[0] - home[0]) * 1.5, 0.0, 0.0, 0.0])  # straight up: every leg too long
    index, value, _ = _check(np.vstack([POSES, up, -up]))
    assert index == [3, L.CHECK_STROKE, 0]
    assert value == pytest.approx(PLATFORM.leg_lengths(up)[0], rel=1e-15) and value > hi[0]
    down = np.array([0.0, 0.0, -(home[0] - lo[0]) * 1.5, 0.0, 0.0, 0.0])
    index, value, _ = _check(np.vstack([POSES[:1], down]))
    assert index == [1, L.CHECK_STROKE, 0] and value < lo[0]
    # a yaw lengthens some legs and shortens others: the first leg out of its stroke is named
    yaw = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    lengths = PLATFORM.leg_lengths(yaw)
    first = int(np.flatnonzero((lengths < lo) | (lengths > hi))[0])
    assert _check(yaw)[0] == [0, L.CHECK_STROKE, first]


def test_gimbal_lock_is_singular_with_an_infinite_value():
    wide = np.array(PLATFORM.model)
    wide[L.OFF_LMIN : L.OFF_LMIN + 6], wide[L.OFF_LMAX : L.OFF_LMAX + 6] = 1e-3, 1e3  # no stroke to speak of
    pitch = np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2 - 1e-7, 0.0])  # |cos theta| = 1e-7 < 1e-6
    index, value, _ = _check(np.vstack([np.zeros(6), pitch]), model=wide)
    assert index == [1, L.CHECK_SINGULAR, -1] and value == math.inf
    near = np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2 - 1e-5, 0.0])  # 1e-5: not gimbal lock by this test
    assert _check(near, model=wide, max_condition=1e30)[0][1] != L.CHECK_SINGULAR


def test_speed_names_the_leg_and_its_signed_speed():
    twists = np.zeros((3, 6))
    twists[2] = [0.0, 0.0, -0.5, 0.0, 0.0, 0.0]  # straight down: every leg shortens
    speeds = PLATFORM.jacobian(POSES[2], kind="exact") @ twists[2]
    limit = 0.99 * np.min(np.abs(speeds))
    index, value, _ = _check(POSES, twists, max_speed=limit)
    assert index == [2, L.CHECK_SPEED, 0]
    assert value == pytest.approx(speeds[0], rel=1e-12) and value < 0
    assert _check(POSES, twists, max_speed=1.01 * np.max(np.abs(speeds)))[0] == [-1, L.CHECK_OK, -1]
    exact = np.max(np.abs(speeds))
    assert _check(POSES, twists, max_speed=exact * (1 + 1e-12))[0][1] == L.CHECK_OK


def test_stroke_comes_before_speed():
    up = np.array([0.0, 0.0, 0.2, 0.0, 0.0, 0.0])
    index, _, _ = _check(np.vstack([up]), np.full((1, 6), 10.0), max_speed=1e-6)
    assert index[1] == L.CHECK_STROKE


def test_a_sample_the_sufficient_test_cannot_clear_is_uncertain_not_failed():
    cond = np.linalg.cond(PLATFORM.jacobian(POSES, kind="exact"))  # 2-norm condition numbers
    tight = 0.999 * cond.min()
    index, _, uncertain = _check(POSES, max_condition=tight)
    assert index == [-1, L.CHECK_OK, -1]
    assert uncertain == [0, 1, 2]
    assert _check(POSES, max_condition=1e3)[2] == []
    # speeds are still checked for an uncertain sample
    twists = np.full((3, 6), 1.0)
    index, _, uncertain = _check(POSES, twists, max_condition=tight, max_speed=1e-3)
    assert index[:2] == [0, L.CHECK_SPEED] and uncertain == [0]


def test_the_reference_clears_nearby_samples_without_a_new_factorisation():
    # samples within a hair of the first: the first needs its own bound, the others pass by Weyl's.
    # A limit just above the first's own bound leaves no room for a new reference that is looser.
    poses = np.array([POSES[1], POSES[1] + 1e-9, POSES[1] - 1e-9])
    A = PLATFORM.jacobian(POSES[1], kind="exact")
    own = np.linalg.norm(A) * np.linalg.norm(np.linalg.inv(A))
    index, _, uncertain = _check(poses, max_condition=own * 1.001)
    assert index == [-1, L.CHECK_OK, -1] and uncertain == []
    index, _, uncertain = _check(poses, max_condition=own * 0.999)
    assert uncertain == [0, 1, 2]


# ----------------------------------------------------------------------------- leg clearance


def _p(*xs):
    return np.array(xs, dtype=float)


def test_point_segment_distance():
    q, v = _p(0, 0, 0), _p(2, 0, 0)
    assert W.point_segment_squared(1.0, 3.0, 4.0, q, v) == 25.0  # above the middle
    assert W.point_segment_squared(-3.0, 4.0, 0.0, q, v) == 25.0  # beyond the start: to q
    assert W.point_segment_squared(5.0, 0.0, 4.0, q, v) == 25.0  # beyond the end: to q + v
    assert W.point_segment_squared(1.0, 2.0, 0.0, q, _p(0, 0, 0)) == 5.0  # a degenerate segment is a point


@pytest.mark.parametrize(
    ("p", "u", "q", "v", "distance"),
    [
        ((0, 0, 0), (2, 0, 0), (1, -1, 1), (0, 2, 0), 1.0),  # skew, crossing over the middles
        ((0, 0, 0), (2, 0, 0), (1, -1.5, 1), (0, 3, 0), 1.0),  # the same, a longer second segment
        ((0, 0, 0), (2, 0, 0), (0, -1, 1), (2, 2, 0), 1.0),  # skew at 45 degrees: s = t = 1/2
        ((0, 0, 0), (2, 0, 0), (1, -1, 0), (0, 2, 0), 0.0),  # crossing
        ((0, 0, 0), (2, 0, 0), (0, 3, 0), (2, 0, 0), 3.0),  # parallel, side by side
        ((0, 0, 0), (2, 0, 0), (5, 0, 0), (1, 0, 0), 3.0),  # collinear, apart
        ((0, 0, 0), (2, 0, 0), (3, 1, 2), (0, 5, 0), math.sqrt(6.0)),  # the stationary point is off the square
        ((0, 0, 0), (0, 0, 0), (0, 3, 4), (0, 0, 0), 5.0),  # two points
        ((1, 1, 1), (1, 2, 3), (1, 1, 1), (3, 2, 1), 0.0),  # sharing an end
    ],
)
def test_segment_distance(p, u, q, v, distance):
    got = W.segment_distance(_p(*p), _p(*u), _p(*q), _p(*v))
    assert got == pytest.approx(distance, abs=1e-12)
    assert W.segment_distance(_p(*q), _p(*v), _p(*p), _p(*u)) == pytest.approx(distance, abs=1e-12)


def test_segment_distance_is_invariant_under_a_rotation():
    R = np.linalg.qr(np.random.default_rng(8).normal(size=(3, 3)))[0]  # every component of every vector non-zero
    p, u, q, v = (R @ _p(*x) for x in ((0, 0, 0), (2, 0, 0), (0, -1, 1), (2, 2, 0)))
    assert W.segment_distance(p + 0.3, u, q + 0.3, v) == pytest.approx(1.0, abs=1e-12)
    p, u, q, v = (R @ _p(*x) for x in ((0, 0, 0), (2, 0, 0), (1, -1.5, 1), (0, 3, 0)))
    assert W.segment_distance(p, u, q, v) == pytest.approx(1.0, abs=1e-12)


def test_segment_distance_against_a_dense_grid():
    rng = np.random.default_rng(3)
    s = np.linspace(0.0, 1.0, 401)
    for _ in range(5):
        p, u, q, v = rng.normal(size=(4, 3))
        grid = np.linalg.norm((p + s[:, None, None] * u) - (q + s[None, :, None] * v), axis=2).min()
        got = W.segment_distance(p, u, q, v)
        assert got <= grid + 1e-12 and got > grid - 0.02


def test_batch_segment_distance():
    p = np.array([[0.0, 0, 0], [0, 0, 0]])
    u = np.array([[2.0, 0, 0], [2, 0, 0]])
    q = np.array([[1.0, -1, 1], [0, 3, 0]])
    v = np.array([[0.0, 2, 0], [2, 0, 0]])
    out = np.zeros(2)
    W.batch_segment_distance(p, u, q, v, out)
    np.testing.assert_allclose(out, [1.0, 3.0], atol=1e-12)


def test_leg_clearance_is_the_closest_pair_of_legs():
    poses = np.vstack([POSES, [0.0, 0.0, 0.0, 0.0, 0.0, 0.4]])
    distance, pairs = np.zeros(len(poses)), np.zeros((len(poses), 2), dtype=np.int64)
    W.batch_leg_clearance(PLATFORM.model, poses, distance, pairs)
    a = PLATFORM.base_joints
    for m, pose in enumerate(poses):
        legs = PLATFORM.leg_vectors(pose)
        table = {(i, j): W.segment_distance(a[i], legs[i], a[j], legs[j]) for i in range(6) for j in range(i + 1, 6)}
        best = min(table, key=table.get)
        assert tuple(pairs[m]) == best and distance[m] == table[best]
        s = np.linspace(0.0, 1.0, 201)
        i, j = best
        grid = np.linalg.norm((a[i] + s[:, None, None] * legs[i]) - (a[j] + s[None, :, None] * legs[j]), axis=2)
        assert distance[m] <= grid.min() + 1e-12


# ------------------------------------------------------- the edges of each test, small scales, long paths


def test_near_reference_below_unit_scale():
    # s_ref and the gap below 1: Weyl's bound holds at any scale
    A_ref = np.eye(6) * 0.5
    A = A_ref.copy()
    A[0, 1] = 0.1  # ||A - A_ref||_F = 0.1, gap 0.4; ||A||_F = sqrt(1.51)
    bound = math.sqrt(1.51) / 0.4
    assert W.near_reference(A, A_ref, 0.5, bound * 1.0001)
    assert not W.near_reference(A, A_ref, 0.5, bound * 0.9999)


def test_a_sample_far_from_its_reference_is_cleared_by_its_own_bound():
    far = np.array([0.05, -0.05, 0.03, 0.3, -0.2, 0.4])
    A0, A1 = PLATFORM.jacobian(np.zeros(6), kind="exact"), PLATFORM.jacobian(far, kind="exact")
    assert not W.near_reference(A1, A0, W.reference_bound(A0), 1e3)  # Weyl's bound clears nothing here
    own = np.linalg.norm(A1) * np.linalg.norm(np.linalg.inv(A1))
    assert own < 20.0
    assert _check([np.zeros(6), far], max_condition=1e3) == ([-1, L.CHECK_OK, -1], 0.0, [])
    assert _check([np.zeros(6), far], max_condition=own * 0.999)[2] == [1]


def test_a_bound_within_the_rounding_margin_of_the_limit_is_uncertain():
    A = PLATFORM.jacobian(POSES[1], kind="exact")
    own = np.linalg.norm(A) * np.linalg.norm(np.linalg.inv(A))  # the sample's own bound, to rounding
    assert _check(POSES[1], max_condition=own)[2] == [0]
    assert _check(POSES[1], max_condition=own * (1 + 1e-10))[2] == [0]  # inside the margin of 1e-9
    assert _check(POSES[1], max_condition=own * (1 + 1e-8))[2] == []


def test_the_failing_sample_is_not_tested_for_conditioning_when_its_stroke_or_pitch_fails():
    # max_condition 1 clears no sample (||A||_F ||A^-1||_F >= 6), so every tested sample is uncertain
    up = np.array([0.0, 0.0, 0.2, 0.0, 0.0, 0.0])
    index, _, uncertain = _check([POSES[1], up], max_condition=1.0)
    assert index[:2] == [1, L.CHECK_STROKE] and uncertain == [0]
    wide = np.array(PLATFORM.model)
    wide[L.OFF_LMIN : L.OFF_LMIN + 6], wide[L.OFF_LMAX : L.OFF_LMAX + 6] = 1e-3, 1e3
    pitch = np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2 - 1e-7, 0.0])
    index, _, uncertain = _check([POSES[1], pitch], max_condition=1.0, model=wide)
    assert index[:2] == [1, L.CHECK_SINGULAR] and uncertain == [0]
    # a sample failing by its speed only is tested
    twists = np.array([np.zeros(6), np.full(6, 1.0)])
    index, _, uncertain = _check([POSES[1], POSES[2]], twists, max_condition=1.0, max_speed=1e-3)
    assert index[:2] == [1, L.CHECK_SPEED] and uncertain == [0, 1]


def test_a_leg_exactly_at_its_stroke_limits_is_within_the_stroke():
    # inclusive at both ends, as the plants' stroke test (lmin <= l <= lmax)
    lens = PLATFORM.leg_lengths(POSES[1])
    at = np.array(PLATFORM.model)
    at[L.OFF_LMIN : L.OFF_LMIN + 6] = lens
    assert _check(POSES[1], model=at)[0] == [-1, L.CHECK_OK, -1]
    at[L.OFF_LMIN : L.OFF_LMIN + 6], at[L.OFF_LMAX : L.OFF_LMAX + 6] = PLATFORM.min_leg_length, lens
    assert _check(POSES[1], model=at)[0] == [-1, L.CHECK_OK, -1]
    at[L.OFF_LMAX + 2] = np.nextafter(lens[2], 0.0)
    assert _check(POSES[1], model=at)[0] == [0, L.CHECK_STROKE, 2]


def test_a_speed_exactly_at_the_limit_passes():
    # one non-zero twist component: each leg speed is one product, exact, whatever the order of the sum
    twist = np.array([0.0, 0.0, -0.5, 0.0, 0.0, 0.0])
    speeds = PLATFORM.jacobian(POSES[1], kind="exact")[:, 2] * -0.5
    exact = np.max(np.abs(speeds))
    assert _check(POSES[1], twist, max_speed=exact)[0] == [-1, L.CHECK_OK, -1]
    assert _check(POSES[1], twist, max_speed=np.nextafter(exact, 0.0))[0][1] == L.CHECK_SPEED


def test_every_twist_component_counts_in_the_leg_speeds():
    twist = np.array([0.31, -0.17, 0.23, 0.41, -0.29, 0.37])  # distinct, none zero
    speeds = PLATFORM.jacobian(POSES[2], kind="exact") @ twist
    order = np.argsort(np.abs(speeds))
    limit = 0.5 * (abs(speeds[order[-1]]) + abs(speeds[order[-2]]))  # the fastest leg alone is too fast
    index, value, _ = _check(POSES, np.vstack([np.zeros((2, 6)), twist]), max_speed=limit)
    assert index == [2, L.CHECK_SPEED, int(order[-1])]
    assert value == pytest.approx(speeds[order[-1]], rel=1e-12)


def test_a_long_path_is_checked_for_speed():
    # 300 samples, more than the small integers an interpreter may share, so sizes compare by value
    poses, twists = np.zeros((300, 6)), np.zeros((300, 6))
    twists[-1, 2] = -0.5
    assert _check(poses, twists, max_speed=1e-3)[0] == [299, L.CHECK_SPEED, 0]
    assert _check(poses, twists, max_speed=1.0) == ([-1, L.CHECK_OK, -1], 0.0, [])


def test_point_segment_distance_to_a_short_segment():
    q, v = _p(0, 0, 0), _p(0.5, 0, 0)  # |v|^2 = 0.25 < 1
    assert W.point_segment_squared(0.25, 0.3, 0.4, q, v) == pytest.approx(0.25, abs=1e-15)  # above the middle


@pytest.mark.parametrize(
    ("p", "u", "q", "v", "distance"),
    [
        ((0, 0, 0), (0.5, 0, 0), (0.25, -0.25, 0.1), (0, 0.5, 0), 0.1),  # short legs crossing over the middles
        ((-0.0005, 0, 0), (0.001, 0, 0), (-1, -0.05, 0), (2, 0.1, 0), 0.0),  # 1 mm crossing 2 m at 0.05 rad
        ((0, 0, 0), (1, 0.5, 0), (2, 0, -1), (0, 0, 2), math.sqrt(1.25)),  # from the end p + u (s = 1, t = 1/2)
        ((1, 0.5, 0), (-1, -0.5, 0), (2, 0, -1), (0, 0, 2), math.sqrt(1.25)),  # from the end p
    ],
)
def test_segment_distance_at_the_scales_of_legs(p, u, q, v, distance):
    got = W.segment_distance(_p(*p), _p(*u), _p(*q), _p(*v))
    assert got == pytest.approx(distance, abs=1e-12)
    assert W.segment_distance(_p(*q), _p(*v), _p(*p), _p(*u)) == pytest.approx(distance, abs=1e-12)


def test_leg_clearance_names_a_pair_with_the_last_leg():
    close = np.array(PLATFORM.model)
    a = PLATFORM.base_joints
    close[L.OFF_A + 15 : L.OFF_A + 18] = a[4] + 0.5 * (a[5] - a[4])  # base joint 6 moved halfway to joint 5
    distance, pairs = np.zeros(1), np.zeros((1, 2), dtype=np.int64)
    W.batch_leg_clearance(close, np.zeros((1, 6)), distance, pairs)
    assert pairs[0].tolist() == [4, 5]
    assert distance[0] == pytest.approx(0.5 * np.linalg.norm(a[5] - a[4]), rel=1e-12)


def test_a_sample_whose_own_bound_is_the_limit_itself_is_cleared():
    A = np.stack([np.eye(6), 3.0 * np.eye(6)])  # the second far from the first: Weyl's bound clears nothing
    F, f = W.frobenius(A[1]), W.reference_bound(A[1])
    limit = F / f  # 6 to rounding: ||A||_F ||A^-1||_F of a multiple of the identity
    assert limit * f == F  # the bound itself, to the bit
    assert not W.near_reference(A[1], A[0], W.reference_bound(A[0]), limit)
    assert W._cleared(A, limit).tolist() == [True, True]  # <=, as Weyl's test
