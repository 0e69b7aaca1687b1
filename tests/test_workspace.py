"""Workspace: leg clearance (segment-segment distance) and the one path check (stroke, conditioning, speed).

References are computed here with plain numpy (sampled segments, SVD condition numbers, ``A r_dot``),
never with the kernels under test.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import etzd
from etzd import StewartPlatform, kinematics
from etzd._core import layout as L
from etzd._core import workspace as W

TAU = 5e-4
T = np.arange(16000) * TAU  # the default 8 s task at the default control period


@pytest.fixture(scope="module")
def default() -> StewartPlatform:
    return StewartPlatform.default()


@pytest.fixture(scope="module")
def wide() -> StewartPlatform:
    """Default layout with a +-0.5 m stroke, so that large rotations stay inside the stroke."""
    return StewartPlatform.symmetric(stroke=0.5)


def crossed_joints() -> tuple[np.ndarray, np.ndarray]:
    """The earlier default: base 120k + 15s deg to platform 120k - 45s deg, legs of a base pair crossing."""
    k, s = np.repeat(np.arange(3), 2), np.tile([-1.0, 1.0], 3)

    def ring(radius, deg):
        rad = np.radians(deg)
        return np.column_stack([radius * np.cos(rad), radius * np.sin(rad), np.zeros(6)])

    return ring(0.5, 120 * k + 15 * s), ring(0.3, 120 * k - 45 * s)


def assert_raises(exc_type, pattern, func, *args, **kwargs) -> str:
    with pytest.raises(exc_type) as info:
        func(*args, **kwargs)
    assert isinstance(info.value, etzd.EtzdError)
    message = str(info.value)
    assert "\n" not in message
    assert re.search(pattern, message), message
    return message


# --------------------------------------------------------------------------- segment-segment distance


def distance(p0, p1, q0, q1) -> float:
    p0, p1, q0, q1 = (np.asarray(v, dtype=float) for v in (p0, p1, q0, q1))
    return W.segment_distance(p0, p1 - p0, q0, q1 - q0)


@pytest.mark.parametrize(
    ("p0", "p1", "q0", "q1", "expected"),
    [
        ([-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], 0.0),  # crossing at the origin
        ([0, 0, 0], [2, 2, 2], [2, 0, 0], [0, 2, 2], 0.0),  # crossing at (1, 1, 1)
        ([0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 5, 0], 0.0),  # sharing an end point
        ([0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], 1.0),  # parallel, overlapping
        ([0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], 1.0),  # anti-parallel, overlapping
        ([0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 1, 0], np.sqrt(2.0)),  # parallel, end to end
        ([0, 0, 0], [1, 0, 0], [3, 0, 0], [4, 0, 0], 2.0),  # collinear, disjoint
        ([0, 0, 0], [1, 0, 0], [0.5, 0, 0], [3, 0, 0], 0.0),  # collinear, overlapping
        ([0, 0, 0], [1, 0, 0], [0.5, -1, 2], [0.5, 1, 2], 2.0),  # skew, interior closest points
        ([0, 0, 0], [1, 0, 0], [2, -1, 1], [2, 1, 1], np.sqrt(2.0)),  # skew, closest at an end of one
        ([0, 0, 0], [1, 0, 0], [2, 1, 1], [2, 3, 1], np.sqrt(3.0)),  # skew, closest at ends of both
        ([0, 0, 0], [0, 0, 0], [3, 4, 0], [3, 4, 0], 5.0),  # two points
        ([0, 0, 0], [0, 0, 0], [-1, 2, 0], [1, 2, 0], 2.0),  # a point and a segment
        ([-1, 2, 0], [1, 2, 0], [0, 0, 0], [0, 0, 0], 2.0),  # a segment and a point
    ],
)
def test_segment_distance_by_hand(p0, p1, q0, q1, expected):
    assert distance(p0, p1, q0, q1) == pytest.approx(expected, abs=1e-15)
    assert distance(q0, q1, p0, p1) == pytest.approx(expected, abs=1e-15)  # symmetric
    assert distance(p1, p0, q1, q0) == pytest.approx(expected, abs=1e-15)  # direction-free


@pytest.mark.parametrize("angle", [1e-3, 1e-5, 1e-6, 2e-7, 1.5e-7, 9e-8, 5e-8, 1e-9, 0.0])
def test_segments_crossing_nearly_parallel_within_the_documented_bound(angle):
    # a 0.5 m segment tilted out of the plane by ``angle`` about the middle of a 1 m one: they cross there
    p, u = np.zeros(3), np.array([1.0, 0.0, 0.0])
    q, v = np.array([0.25, 0.0, -0.25 * angle]), np.array([0.5, 0.0, 0.5 * angle])
    got = float(W.segment_distance(p, u, q, v))
    assert got >= 0.0
    if angle > 1e-7:  # the stationary point is formed: exact but for its rounding, larger as the angle shrinks
        assert got <= 1e-9
    else:  # within 1e-7 rad of parallel: an end against the other segment, at most 1e-7 x half of 0.5 m
        assert got == pytest.approx(0.25 * angle, rel=1e-6, abs=1e-18)
        assert got <= 1e-7 * 0.25


def sampled_distance(p, u, q, v, n=401) -> np.ndarray:
    """Minimum over an n x n grid of (s, t) of |p + s u - q - t v|, for rows of (M, 3) arrays."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    out = np.empty(len(p))
    for m in range(len(p)):
        a, b = p[m] + s * u[m], q[m] + s * v[m]  # (n, 3) points on each segment
        out[m] = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=-1).min()
    return out


def test_segment_distance_against_sampling():
    """The exact distance is below every sampled one and within the grid's reach of the best."""
    rng = np.random.default_rng(70)
    m = 60
    p, u, q = rng.normal(size=(m, 3)), rng.normal(size=(m, 3)), rng.normal(size=(m, 3))
    v = rng.normal(size=(m, 3))
    v[:20] = u[:20] * rng.uniform(-2, 2, (20, 1))  # parallel and anti-parallel
    v[20:30] = u[20:30] + rng.normal(scale=1e-9, size=(10, 3))  # nearly parallel
    q[30:40] = p[30:40] + rng.uniform(0, 1, (10, 1)) * u[30:40] - 0.5 * v[30:40]  # intersecting
    exact = np.empty(m)
    W.batch_segment_distance(p, u, q, v, exact)
    sampled = sampled_distance(p, u, q, v)
    reach = 0.5 * (np.linalg.norm(u, axis=1) + np.linalg.norm(v, axis=1)) / 400
    assert np.all(exact <= sampled + 1e-12)
    assert np.all(sampled - exact <= reach + 1e-12)
    np.testing.assert_allclose(exact[30:40], 0.0, atol=1e-12)


# --------------------------------------------------------------------------- leg clearance


def sampled_clearance(platform: StewartPlatform, pose: np.ndarray) -> float:
    legs = platform.leg_vectors(pose)
    best = np.inf
    for i in range(6):
        for j in range(i + 1, 6):
            one = sampled_distance(
                platform.base_joints[i : i + 1], legs[i : i + 1], platform.base_joints[j : j + 1], legs[j : j + 1]
            )
            best = min(best, float(one[0]))
    return best


def test_leg_clearance_against_sampling(default):
    rng = np.random.default_rng(71)
    poses = np.concatenate([rng.uniform(-0.08, 0.08, (8, 3)), rng.uniform(-0.3, 0.3, (8, 3))], 1)
    exact = default.leg_clearance(poses)
    reach = default.max_leg_length.max() / 400
    for pose, d in zip(poses, exact, strict=True):
        sampled = sampled_clearance(default, pose)
        assert d <= sampled + 1e-12 and sampled - d <= reach


def test_default_home_clearance_is_the_platform_pair_spacing(default):
    # Legs 2 and 3 end at the platform pair 45 / 75 deg on radius 0.3 and diverge downwards.
    distance, legs = kinematics.closest_legs(default, np.zeros(6))
    assert distance == pytest.approx(2 * 0.3 * np.sin(np.radians(15)), rel=1e-12)
    assert tuple(legs) in {(1, 2), (3, 4), (0, 5)}
    assert default.leg_clearance(np.zeros(6)) == float(distance)


@pytest.mark.parametrize("shape", [(), (5,), (2, 3)], ids=str)
def test_leg_clearance_batches(default, shape):
    rng = np.random.default_rng(72)
    poses = np.concatenate([rng.uniform(-0.05, 0.05, shape + (3,)), rng.uniform(-0.15, 0.15, shape + (3,))], -1)
    out = default.leg_clearance(poses)
    if shape == ():
        assert isinstance(out, float)
        return
    assert out.shape == shape
    for idx in np.ndindex(*shape):
        assert out[idx] == default.leg_clearance(poses[idx])


def test_crossed_layout_has_zero_clearance_and_is_refused():
    a, b = crossed_joints()
    home = np.linalg.norm(b + [0.0, 0.0, 0.5] - a, axis=1)
    assert_raises(
        etzd.GeometryError,
        r"^legs 1 and 2 meet at the home pose: their segments are \S+ m apart \(min_leg_clearance 1e-06 m\)$",
        StewartPlatform,
        a,
        b,
        0.5,
        home - 0.16,
        home + 0.16,
    )
    crossed = StewartPlatform(a, b, 0.5, home - 0.16, home + 0.16, min_leg_clearance=0.0)  # the check off
    assert crossed.leg_clearance(np.zeros(6)) < 1e-12
    # Away from home the two legs of a base pair no longer meet.
    assert crossed.leg_clearance([0.02, 0.0, 0.0, 0.0, 0.0, 0.05]) > 1e-4


def test_min_leg_clearance_is_a_platform_setting(tmp_path, default):
    assert default.min_leg_clearance == 1e-6
    strict = StewartPlatform.symmetric(min_leg_clearance=0.15)
    assert StewartPlatform.from_toml(strict.to_toml(tmp_path / "strict.toml")) == strict
    assert strict != StewartPlatform.symmetric()
    assert_raises(
        etzd.GeometryError,
        r"^legs \d and \d meet at the home pose: .* 0\.155 m apart",
        StewartPlatform.symmetric,
        min_leg_clearance=0.16,
    )
    for bad in (-1e-6, float("nan"), float("inf"), "0.1", True):
        assert_raises(
            etzd.GeometryError,
            r"^min_leg_clearance: expected a finite number >= 0",
            StewartPlatform.symmetric,
            min_leg_clearance=bad,
        )


@pytest.mark.parametrize("name", ["rhomboid", "ellipse"])
def test_default_legs_stay_apart_on_both_tasks(default, name):
    pose, _ = etzd.tasks.get(name).sample(T)
    clearance = default.leg_clearance(pose)
    assert clearance.min() >= 0.1  # measured: 0.155291 m, the platform joint pair spacing, on both tasks


# --------------------------------------------------------------------------- the path check


def reference_check(platform: StewartPlatform, poses, twists, limit) -> tuple[type, int] | None:
    """The check by hand: first sample failing, in order, stroke / gimbal / SVD condition / speed."""
    lengths = platform.leg_lengths(poses)
    stroke = np.any((lengths < platform.min_leg_length) | (lengths > platform.max_leg_length), axis=-1)
    cond = np.atleast_1d(platform.condition_number(poses))
    singular = (np.abs(np.cos(poses[:, 4])) < 1e-6) | ~(cond <= limit)
    speed = np.zeros(len(poses), dtype=bool)
    if twists is not None:
        speed = np.any(np.abs(np.einsum("nij,nj->ni", platform.jacobian(poses), twists)) > platform.max_leg_speed, -1)
    for k in range(len(poses)):
        for flag, exc in ((stroke, etzd.UnreachablePoseError), (singular, etzd.SingularityError)):
            if flag[k]:
                return exc, k
        if speed[k]:
            return etzd.LegSpeedError, k
    return None


@pytest.mark.parametrize("name", ["rhomboid", "ellipse"])
def test_both_tasks_pass_and_clear_without_an_svd(default, name):
    pose, twist = etzd.tasks.get(name).sample(T)
    default.check_path(pose, twist, T, what=f"task {name!r}")
    uncertain, index, value = np.empty(len(T), dtype=np.int64), np.empty(3, dtype=np.int64), np.empty(1)
    count = W.check_path(default.model, pose, twist, default.max_condition, 0.5, uncertain, index, value)
    assert count == 0 and index[0] == -1 and index[1] == L.CHECK_OK


def test_exact_fallback_decides_near_the_limit(default):
    """With the limit just above the path's largest condition number the bounds cannot clear every
    sample; the SVD then passes them all, and refuses the first sample above a limit just below."""
    pose, _ = etzd.tasks.rhomboid().sample(T)
    cond = default.condition_number(pose)
    uncertain, index, value = np.empty(len(T), dtype=np.int64), np.empty(3, dtype=np.int64), np.empty(1)
    assert W.check_path(default.model, pose, np.empty((0, 6)), cond.max() * 1.01, 1.0, uncertain, index, value) > 0
    default.check_path(pose, max_condition=cond.max() * (1 + 1e-9))
    limit = cond.max() * (1 - 1e-9)
    first = int(np.argmax(cond > limit))
    msg = assert_raises(etzd.SingularityError, r"^pose at t = ", default.check_path, pose, times=T, max_condition=limit)
    assert msg == (
        f"pose at t = {T[first]:.6g} s (sample {first}): Jacobian condition number {cond[first]:.4g} "
        f"exceeds the limit {limit:.4g}"
    )


def test_path_through_gimbal_lock_is_refused_naming_its_time(wide):
    t = np.arange(2001) * 1e-3
    poses = np.zeros((t.size, 6))
    poses[:, 4] = 2.0 * t  # theta passes pi/2 at t = 0.785 s
    poses[:, 3] = 0.1
    assert np.all(wide.leg_lengths(poses[t < 0.9]) > wide.min_leg_length)
    assert np.all(wide.leg_lengths(poses[t < 0.9]) < wide.max_leg_length)
    cond = wide.condition_number(poses)
    first = int(np.argmax(~(cond <= wide.max_condition)))
    assert 0.7 < t[first] < np.pi / 4
    msg = assert_raises(etzd.SingularityError, r"^path at t = ", wide.check_path, poses, times=t, what="path")
    assert msg.startswith(f"path at t = {t[first]:.6g} s (sample {first}): Jacobian condition number ")
    assert f"{cond[first]:.4g} exceeds the limit 1000" in msg


def test_exact_gimbal_lock_reports_infinity(wide):
    poses = np.zeros((3, 6))
    poses[2, 4] = -np.pi / 2
    assert_raises(
        etzd.SingularityError,
        r"^pose at index \(2,\): Jacobian condition number inf exceeds the limit 1000$",
        wide.check_path,
        poses,
    )


def test_too_fast_path_is_refused_naming_time_and_leg(default):
    pose, twist = etzd.tasks.rhomboid().sample(T)
    fast = 5.0 * twist  # the rhomboid's legs peak at 0.1108 m/s: five times that is over 0.5 m/s
    speeds = np.einsum("nij,nj->ni", default.jacobian(pose), fast)
    over = np.abs(speeds) > default.max_leg_speed
    k = int(np.argmax(over.any(axis=1)))
    leg = int(np.argmax(over[k]))
    msg = assert_raises(etzd.LegSpeedError, r"speed", default.check_path, pose, fast, T, what="task 'rhomboid'")
    assert msg == (
        f"task 'rhomboid' at t = {T[k]:.6g} s (sample {k}): leg {leg + 1} speed {speeds[k, leg]:+.6f} m/s "
        f"exceeds the limit 0.5 m/s"
    )
    default.check_path(pose, 4.0 * twist, T)  # 0.443 m/s: within the limit


def test_stroke_exit_is_named():
    narrow = StewartPlatform.symmetric(stroke=0.05)
    pose, twist = etzd.tasks.ellipse().sample(T)
    lengths = narrow.leg_lengths(pose)
    out = (lengths < narrow.min_leg_length) | (lengths > narrow.max_leg_length)
    k = int(np.argmax(out.any(axis=1)))
    leg = int(np.argmax(out[k]))
    msg = assert_raises(etzd.UnreachablePoseError, r"stroke", narrow.check_path, pose, twist, T, what="task 'ellipse'")
    assert msg == (
        f"task 'ellipse' at t = {T[k]:.6g} s (sample {k}): leg {leg + 1} length {lengths[k, leg]:.6f} m is outside "
        f"its stroke [{narrow.min_leg_length[leg]:.6f}, {narrow.max_leg_length[leg]:.6f}] m"
    )


def test_first_bad_sample_wins_whatever_the_reason(wide):
    poses = np.zeros((4, 6))
    twists = np.zeros((4, 6))
    twists[1, 2] = 1.0  # sample 1: too fast (leg speed 1 m/s * 0.5 / 0.574624 m)
    poses[2, 4] = np.pi / 2  # sample 2: singular
    poses[3, 2] = 0.6  # sample 3: out of the stroke
    assert_raises(
        etzd.LegSpeedError, r"^pose at index \(1,\): leg 1 speed \+0\.870135 m/s", wide.check_path, poses, twists
    )
    assert_raises(etzd.SingularityError, r"^pose at index \(2,\)", wide.check_path, poses)
    assert_raises(
        etzd.UnreachablePoseError,
        r"^pose at t = 7 s \(sample 0\): leg 1 length",
        wide.check_path,
        poses[3:],
        twists[3:],
        [7.0],
    )


def test_check_path_batches_and_labels(default):
    poses = np.zeros((2, 3, 6))
    poses[1, 2, 2] = 0.2
    assert_raises(etzd.UnreachablePoseError, r"^pose at index \(1, 2\): leg 1 length", default.check_path, poses)
    times = np.arange(6.0).reshape(2, 3)
    assert_raises(
        etzd.UnreachablePoseError,
        r"^pose at t = 5 s \(sample \(1, 2\)\): leg 1",
        default.check_path,
        poses,
        None,
        times,
    )
    assert kinematics.check_path(default, np.zeros(6)) is None


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        (dict(poses=np.zeros((3, 5))), r"^pose: expected shape \(\.\.\., 6\), got \(3, 5\)"),
        (
            dict(poses=np.zeros((3, 6)), twists=np.zeros((2, 6))),
            r"^twists: shape \(2, 6\) does not match pose \(3, 6\)",
        ),
        (dict(poses=np.zeros((3, 6)), twists=[[0, 0, 0, np.nan, 0, 0]] * 3), r"^twists: non-finite value nan"),
        (dict(poses=np.zeros((3, 6)), times=[0.0, 1.0]), r"^times: shape \(2,\) does not match pose \(3, 6\)"),
        (dict(poses=np.zeros((3, 6)), times=["a", "b", "c"]), r"^times: expected numbers"),
        (dict(poses=np.zeros((3, 6)), times=[0.0, np.inf, 1.0]), r"^times: non-finite value inf"),
        (
            dict(poses=np.zeros((3, 6)), max_condition=0.0),
            r"^max_condition: expected a positive finite number, got 0\.0",
        ),
        (dict(poses=np.zeros(6), what="initial_pose", twists=np.zeros(5)), r"^twists: expected shape"),
        (dict(poses=[0, 0, np.nan, 0, 0, 0], what="initial_pose"), r"^initial_pose: non-finite value nan"),
    ],
)
def test_bad_check_path_arguments(default, kwargs, pattern):
    assert_raises(etzd.EtzdError, pattern, default.check_path, **kwargs)


def test_leg_speed_error_is_an_etzd_error():
    assert issubclass(etzd.LegSpeedError, etzd.EtzdError) and issubclass(etzd.LegSpeedError, ValueError)
    assert "LegSpeedError" in etzd.__all__


path_strategy = st.integers(0, 2**32 - 1).flatmap(
    lambda seed: st.tuples(st.just(seed), st.integers(1, 40), st.floats(-1.0, 1.0), st.sampled_from([0.0, 0.01, 1.0]))
)


@settings(max_examples=150, deadline=None)
@given(case=path_strategy)
def test_property_check_path_equals_the_svd_decision(wide, case):
    """Over random walks and jumps through large rotations, with the limit placed at (within +-1e-9 of)
    one sample's own condition number, the check fails exactly where the SVD reference does: the
    sufficient test never clears a pose the SVD refuses, and the fallback refuses nothing else."""
    seed, n, where, step = case
    rng = np.random.default_rng(seed)
    start = np.concatenate([rng.uniform(-0.1, 0.1, 3), rng.uniform(-1.4, 1.4, 3)])
    moves = np.concatenate([rng.uniform(-0.1, 0.1, (n, 3)), rng.uniform(-1.4, 1.4, (n, 3))], 1)
    poses = start + np.cumsum(step * moves, axis=0) if step else np.tile(start, (n, 1))
    if step == 1.0:
        poses = moves  # independent poses: the reference rarely helps
    poses[:, 4] = np.clip(poses[:, 4], -1.55, 1.55)
    twists = rng.normal(scale=0.05, size=(n, 6))
    cond = np.atleast_1d(wide.condition_number(poses))
    limit = float(cond[rng.integers(n)] * (1.0 + 1e-9 * where))
    expected = reference_check(wide, poses, twists, limit)
    if expected is None:
        wide.check_path(poses, twists, max_condition=limit)
        return
    exc, k = expected
    assert_raises(exc, rf"^pose at index \({k},\): ", wide.check_path, poses, twists, max_condition=limit)


def test_check_pose_is_the_path_check_without_twists(default):
    narrow = StewartPlatform.symmetric(stroke=0.05)
    pose = np.zeros((2, 6))
    pose[1, 2] = 0.06
    with pytest.raises(etzd.UnreachablePoseError) as a:
        narrow.check_pose(pose)
    with pytest.raises(etzd.UnreachablePoseError) as b:
        narrow.check_path(pose)
    assert (
        str(a.value)
        == str(b.value)
        == (
            f"pose at index (1,): leg 1 length {narrow.leg_lengths(pose[1])[0]:.6f} m is outside its stroke "
            f"[{narrow.min_leg_length[0]:.6f}, {narrow.max_leg_length[0]:.6f}] m"
        )
    )
