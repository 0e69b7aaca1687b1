"""Kinematics: rotations, leg vectors, both Jacobians, forward kinematics, batching, errors.

Reference values are built here independently with plain numpy from the formulas of
docs/design.md (``T = Rz(psi) Ry(theta) Rx(phi)``, ``l_i = c + T b'_i - a_i``, eq. 9 rows),
never by calling the code under test.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import etzd
from etzd import kinematics

POS_RANGE = 0.05  # m
ANG_RANGE = 0.15  # rad


@pytest.fixture(scope="module")
def platform() -> etzd.StewartPlatform:
    return etzd.StewartPlatform.default()


@pytest.fixture(scope="module")
def narrow_platform() -> etzd.StewartPlatform:
    """Default layout with the docs/design.md stroke of +-0.15 m stated explicitly (the default may differ)."""
    return etzd.StewartPlatform.symmetric(stroke=0.15)


@pytest.fixture(scope="module")
def wide_platform() -> etzd.StewartPlatform:
    """Default layout with a +-0.5 m stroke, so that large rotations stay inside the stroke."""
    return etzd.StewartPlatform.symmetric(stroke=0.5)


def random_poses(rng: np.random.Generator, n: int) -> np.ndarray:
    """Reachable poses: positions within +-POS_RANGE m, angles within +-ANG_RANGE rad."""
    return np.concatenate([rng.uniform(-POS_RANGE, POS_RANGE, (n, 3)), rng.uniform(-ANG_RANGE, ANG_RANGE, (n, 3))], 1)


def rot_by_hand(phi: float, theta: float, psi: float) -> np.ndarray:
    cf, sf, ct, st_, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cf, -sf], [0.0, sf, cf]])
    ry = np.array([[ct, 0.0, st_], [0.0, 1.0, 0.0], [-st_, 0.0, ct]])
    rz = np.array([[cp, -sp, 0.0], [sp, cp, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def legs_by_hand(platform: etzd.StewartPlatform, pose: np.ndarray) -> np.ndarray:
    """``l_i = c_home + r[:3] + T b'_i - a_i``, shape (6, 3)."""
    c = np.array([0.0, 0.0, platform.home_height]) + pose[:3]
    T = rot_by_hand(*pose[3:])
    return c + platform.platform_joints @ T.T - platform.base_joints


def paper_jacobian_by_hand(platform: etzd.StewartPlatform, pose: np.ndarray) -> np.ndarray:
    """Rows ``[l_i / |l_i|, (T b'_i x l_i) / |l_i|]`` (eq. 9), shape (6, 6)."""
    legs = legs_by_hand(platform, pose)
    lengths = np.linalg.norm(legs, axis=1, keepdims=True)
    tb = platform.platform_joints @ rot_by_hand(*pose[3:]).T
    return np.hstack([legs / lengths, np.cross(tb, legs) / lengths])


def skew_to_vector(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


# --------------------------------------------------------------------------- rotations


def test_rotation_matrix_equals_zyx_product_built_by_hand():
    rng = np.random.default_rng(10)
    angles = rng.uniform(-np.pi, np.pi, (50, 3))
    R = etzd.rotation_matrix(angles)
    for q, Rq in zip(angles, R, strict=True):
        np.testing.assert_allclose(Rq, rot_by_hand(*q), rtol=0, atol=1e-15)


def test_rotation_matrix_is_proper_orthonormal():
    rng = np.random.default_rng(11)
    R = etzd.rotation_matrix(rng.uniform(-np.pi, np.pi, (100, 3)))
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)


@pytest.mark.parametrize(
    ("angles", "source", "image"),
    [
        ([np.pi / 2, 0, 0], [0, 1, 0], [0, 0, 1]),  # phi about x: y -> z
        ([0, np.pi / 2, 0], [0, 0, 1], [1, 0, 0]),  # theta about y: z -> x
        ([0, 0, np.pi / 2], [1, 0, 0], [0, 1, 0]),  # psi about z: x -> y
        ([np.pi / 2, 0, np.pi / 2], [0, 1, 0], [0, 0, 1]),  # Rx acts first: y -> z, then Rz keeps z
        ([np.pi / 2, 0, np.pi / 2], [0, 0, 1], [1, 0, 0]),  # z -> -y (Rx), then Rz: -y -> x
    ],
)
def test_rotation_matrix_is_right_handed_and_applies_x_first(angles, source, image):
    np.testing.assert_allclose(etzd.rotation_matrix(angles) @ source, image, atol=1e-15)


def test_euler_rate_matrix_maps_euler_rates_to_angular_velocity():
    """skew(omega) = T_dot T^T with T_dot by central differences equals E(q) q_dot."""
    rng = np.random.default_rng(12)
    h = 1e-6
    for _ in range(50):
        q = np.r_[rng.uniform(-np.pi, np.pi), rng.uniform(-1.2, 1.2), rng.uniform(-np.pi, np.pi)]
        q_dot = rng.normal(size=3)
        T = etzd.rotation_matrix(q)
        T_dot = (etzd.rotation_matrix(q + h * q_dot) - etzd.rotation_matrix(q - h * q_dot)) / (2 * h)
        S = T_dot @ T.T
        np.testing.assert_allclose(S, -S.T, atol=1e-8)
        np.testing.assert_allclose(skew_to_vector(S), etzd.euler_rate_matrix(q) @ q_dot, atol=1e-8)


def test_euler_rate_matrix_columns_and_singularity():
    rng = np.random.default_rng(13)
    q = rng.uniform(-1.0, 1.0, (20, 3))
    E = etzd.euler_rate_matrix(q)
    for qi, Ei in zip(q, E, strict=True):
        rz, ry = rot_by_hand(0, 0, qi[2]), rot_by_hand(0, qi[1], 0)
        np.testing.assert_allclose(Ei[:, 0], rz @ ry @ [1, 0, 0], atol=1e-15)
        np.testing.assert_allclose(Ei[:, 1], rz @ [0, 1, 0], atol=1e-15)
        np.testing.assert_array_equal(Ei[:, 2], [0, 0, 1])
    np.testing.assert_allclose(np.linalg.det(E), np.cos(q[:, 1]), atol=1e-15)
    np.testing.assert_array_equal(etzd.euler_rate_matrix(np.zeros(3)), np.eye(3))
    assert abs(np.linalg.det(etzd.euler_rate_matrix([0.3, np.pi / 2, -0.2]))) < 1e-15


# --------------------------------------------------------------------------- legs, home values


def test_leg_vectors_and_lengths_match_the_formula(platform):
    poses = random_poses(np.random.default_rng(20), 50)
    legs = platform.leg_vectors(poses)
    lengths = platform.leg_lengths(poses)
    for pose, lv, ln in zip(poses, legs, lengths, strict=True):
        expected = legs_by_hand(platform, pose)
        np.testing.assert_allclose(lv, expected, rtol=0, atol=1e-15)
        np.testing.assert_allclose(ln, np.linalg.norm(expected, axis=1), rtol=1e-15)


def test_home_leg_lengths_by_hand(platform):
    # Leg 1: base joint at radius 0.5, angle -15 deg; platform joint at radius 0.3, angle -45 deg: 30 deg apart.
    # Horizontal distance^2 = 0.25 + 0.09 - 2 * 0.5 * 0.3 * cos 30; height^2 = 0.25.
    a1 = 0.5 * np.array([np.cos(np.radians(-15)), np.sin(np.radians(-15)), 0.0])
    b1 = 0.3 * np.array([np.cos(np.radians(-45)), np.sin(np.radians(-45)), 0.0])
    np.testing.assert_allclose(platform.leg_vectors(np.zeros(6))[0], b1 + [0, 0, 0.5] - a1, atol=1e-15)
    home = np.sqrt(0.25 + 0.09 - 0.3 * np.cos(np.radians(30)) + 0.25)
    np.testing.assert_allclose(platform.leg_lengths(np.zeros(6)), np.full(6, home), rtol=1e-15)
    np.testing.assert_allclose(platform.home_leg_lengths, np.full(6, 0.574624), atol=5e-7)


def test_condition_number_at_home(platform):
    A = paper_jacobian_by_hand(platform, np.zeros(6))
    np.testing.assert_allclose(platform.jacobian(np.zeros(6), "exact"), A, atol=1e-15)
    np.testing.assert_allclose(platform.jacobian(np.zeros(6), "paper"), A, atol=1e-15)
    expected = np.linalg.cond(A)
    assert round(expected, 4) == 6.6667
    assert platform.condition_number(np.zeros(6)) == pytest.approx(expected, rel=1e-12)
    assert platform.condition_number(np.zeros(6), kind="paper") == pytest.approx(expected, rel=1e-12)


# --------------------------------------------------------------------------- Jacobians


def fd_jacobian(platform: etzd.StewartPlatform, poses: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of leg_lengths, shape (n, 6, 6); one batched call."""
    steps = h * np.eye(6)
    plus = platform.leg_lengths(poses[:, None, :] + steps)  # (n, 6 columns, 6 legs)
    minus = platform.leg_lengths(poses[:, None, :] - steps)
    return np.swapaxes((plus - minus) / (2 * h), -1, -2)


def test_paper_jacobian_matches_eq9_rows(platform):
    poses = random_poses(np.random.default_rng(29), 50)
    A = platform.jacobian(poses, "paper")
    for pose, Ap in zip(poses, A, strict=True):
        np.testing.assert_allclose(Ap, paper_jacobian_by_hand(platform, pose), rtol=0, atol=1e-14)


def test_exact_jacobian_matches_finite_differences(platform):
    poses = random_poses(np.random.default_rng(30), 250)
    for pose in poses:
        platform.check_pose(pose)
    A = platform.jacobian(poses, "exact")
    A_fd = fd_jacobian(platform, poses)
    rel = np.abs(A_fd - A).max(axis=(-2, -1)) / np.linalg.norm(A, 2, axis=(-2, -1))
    assert rel.max() <= 1e-7, f"worst relative error {rel.max():.3e} at pose {poses[rel.argmax()]}"
    # The check discriminates: the paper's Jacobian, wrong away from zero angles, fails it.
    rel_paper = np.abs(A_fd - platform.jacobian(poses, "paper")).max(axis=(-2, -1)) / np.linalg.norm(
        A, 2, axis=(-2, -1)
    )
    assert np.median(rel_paper) > 1e-3


def test_paper_equals_exact_at_zero_angles(platform):
    rng = np.random.default_rng(31)
    poses = np.concatenate([rng.uniform(-0.1, 0.1, (100, 3)), np.zeros((100, 3))], 1)
    np.testing.assert_allclose(platform.jacobian(poses, "paper"), platform.jacobian(poses, "exact"), rtol=0, atol=1e-15)


def test_paper_minus_exact_is_angular_block_times_i_minus_e(platform):
    poses = random_poses(np.random.default_rng(32), 200)
    A_paper = platform.jacobian(poses, "paper")
    diff = A_paper - platform.jacobian(poses, "exact")
    np.testing.assert_array_equal(diff[..., :3], 0.0)
    expected = A_paper[..., 3:] @ (np.eye(3) - etzd.euler_rate_matrix(poses[:, 3:]))
    np.testing.assert_allclose(diff[..., 3:], expected, rtol=0, atol=1e-15)
    # Not trivially zero: the two Jacobians do differ away from zero angles.
    assert np.median(np.abs(diff).max(axis=(-2, -1))) > 1e-2


def _angles_away_from_zero(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(0.05, ANG_RANGE, (n, 3)) * rng.choice([-1.0, 1.0], (n, 3))


def test_jacobian_difference_is_first_order_in_the_angles(platform):
    rng = np.random.default_rng(33)
    c, q = rng.uniform(-POS_RANGE, POS_RANGE, (100, 3)), _angles_away_from_zero(rng, 100)

    def diff_norm(angles):
        poses = np.concatenate([c, angles], 1)
        return np.linalg.norm(platform.jacobian(poses, "paper") - platform.jacobian(poses, "exact"), axis=(-2, -1))

    ratio = diff_norm(q) / diff_norm(q / 10)
    assert np.all((ratio > 9.0) & (ratio < 11.0)), (ratio.min(), ratio.max())


def test_leg_rate_difference_is_bilinear_in_angle_and_rate(platform):
    rng = np.random.default_rng(34)
    n = 100
    c, q = rng.uniform(-POS_RANGE, POS_RANGE, (n, 3)), _angles_away_from_zero(rng, n)
    c_dot, q_dot = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))

    def rate_difference(scale):
        poses = np.concatenate([c, scale * q], 1)
        twist = np.concatenate([c_dot, scale * q_dot], 1)
        diff = platform.jacobian(poses, "paper") - platform.jacobian(poses, "exact")
        return np.einsum("nij,nj->ni", diff, twist)

    ratio = np.linalg.norm(rate_difference(1.0), axis=1) / np.linalg.norm(rate_difference(0.1), axis=1)
    assert np.all((ratio > 80.0) & (ratio < 120.0)), (ratio.min(), ratio.max())
    # A pure translation rate is mapped identically by both.
    poses = np.concatenate([c, q], 1)
    twist = np.concatenate([c_dot, np.zeros((n, 3))], 1)
    diff = platform.jacobian(poses, "paper") - platform.jacobian(poses, "exact")
    np.testing.assert_array_equal(np.einsum("nij,nj->ni", diff, twist), 0.0)


# --------------------------------------------------------------------------- forward kinematics


def test_forward_kinematics_cold_start_round_trip(platform):
    poses = random_poses(np.random.default_rng(40), 200)
    lengths = platform.leg_lengths(poses)
    solved = platform.forward_kinematics(lengths)
    np.testing.assert_allclose(solved, poses, rtol=0, atol=1e-10)
    np.testing.assert_allclose(platform.leg_lengths(solved), lengths, rtol=0, atol=1e-12)


def test_forward_kinematics_warm_start_round_trip(platform):
    rng = np.random.default_rng(41)
    poses = random_poses(rng, 200)
    guesses = poses + rng.uniform(-1e-3, 1e-3, poses.shape)
    solved = platform.forward_kinematics(platform.leg_lengths(poses), guess=guesses)
    np.testing.assert_allclose(solved, poses, rtol=0, atol=1e-10)


def test_forward_kinematics_tracks_a_path_from_the_previous_pose(platform):
    t = np.linspace(0.0, 8.0, 400)
    s = np.pi * t / 2
    path = np.column_stack(
        [
            0.05 * (np.cos(s) - 1),
            0.04 * np.sin(s),
            0.02 * np.sin(2 * s),
            0.05 * np.sin(s),
            0.03 * (1 - np.cos(s)),
            0.08 * np.sin(s),
        ]
    )
    lengths = platform.leg_lengths(path)
    pose = np.zeros(6)
    for target, expected in zip(lengths, path, strict=True):
        pose = platform.forward_kinematics(target, guess=pose)
        np.testing.assert_allclose(pose, expected, rtol=0, atol=1e-10)


def test_forward_kinematics_batch_equals_loop(platform):
    rng = np.random.default_rng(42)
    poses = random_poses(rng, 6).reshape(2, 3, 6)
    lengths = platform.leg_lengths(poses)
    guesses = poses + rng.uniform(-1e-2, 1e-2, poses.shape)
    cold = platform.forward_kinematics(lengths)
    warm = platform.forward_kinematics(lengths, guess=guesses)
    shared = platform.forward_kinematics(lengths, guess=guesses[0, 0])  # one guess broadcast to all
    assert cold.shape == warm.shape == shared.shape == (2, 3, 6)
    for idx in np.ndindex(2, 3):
        np.testing.assert_array_equal(cold[idx], platform.forward_kinematics(lengths[idx]))
        np.testing.assert_array_equal(warm[idx], platform.forward_kinematics(lengths[idx], guess=guesses[idx]))
        np.testing.assert_array_equal(shared[idx], platform.forward_kinematics(lengths[idx], guess=guesses[0, 0]))


def test_forward_kinematics_does_not_modify_its_inputs(platform):
    pose = np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.1])
    lengths = platform.leg_lengths(pose)
    guess = np.zeros(6)
    before = lengths.copy()
    platform.forward_kinematics(lengths, guess=guess)
    np.testing.assert_array_equal(lengths, before)
    np.testing.assert_array_equal(guess, 0.0)


# --------------------------------------------------------------------------- batching


BATCH_SHAPES = [(), (5,), (2, 3)]
FUNCTIONS = {
    "leg_lengths": lambda p, r: p.leg_lengths(r),
    "leg_vectors": lambda p, r: p.leg_vectors(r),
    "jacobian_exact": lambda p, r: p.jacobian(r, "exact"),
    "jacobian_paper": lambda p, r: p.jacobian(r, "paper"),
    "condition_number": lambda p, r: p.condition_number(r),
    "condition_number_paper": lambda p, r: p.condition_number(r, "paper"),
    "forward_kinematics": lambda p, r: p.forward_kinematics(p.leg_lengths(r)),
}
TAIL = {
    "leg_lengths": (6,),
    "leg_vectors": (6, 3),
    "jacobian_exact": (6, 6),
    "jacobian_paper": (6, 6),
    "condition_number": (),
    "condition_number_paper": (),
    "forward_kinematics": (6,),
}


@pytest.mark.parametrize("shape", BATCH_SHAPES, ids=str)
@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_batched_call_equals_loop_of_single_calls(platform, name, shape):
    func = FUNCTIONS[name]
    poses = random_poses(np.random.default_rng(50), int(np.prod(shape))).reshape(shape + (6,))
    out = np.asarray(func(platform, poses))
    assert out.shape == shape + TAIL[name]
    for idx in np.ndindex(*shape):
        single = func(platform, poses[idx])
        if name.startswith("condition_number"):
            assert isinstance(single, float)
        np.testing.assert_allclose(out[idx], single, rtol=1e-13, atol=0)


def test_functional_api_equals_methods(platform):
    pose = random_poses(np.random.default_rng(51), 1)[0]
    np.testing.assert_array_equal(kinematics.leg_lengths(platform, pose), platform.leg_lengths(pose))
    np.testing.assert_array_equal(kinematics.jacobian(platform, pose, "paper"), platform.jacobian(pose, "paper"))
    assert kinematics.JACOBIAN_KINDS.keys() == {"paper", "exact"}


def test_accepts_lists_and_integer_arrays(platform):
    np.testing.assert_array_equal(platform.leg_lengths([0, 0, 0, 0, 0, 0]), platform.home_leg_lengths)
    np.testing.assert_array_equal(platform.jacobian(np.zeros(6, dtype=int)), platform.jacobian(np.zeros(6)))


# --------------------------------------------------------------------------- errors


def assert_raises(exc_type, pattern, func, *args, **kwargs):
    with pytest.raises(exc_type) as info:
        func(*args, **kwargs)
    assert isinstance(info.value, etzd.EtzdError)
    assert isinstance(info.value, ValueError)
    assert re.search(pattern, str(info.value)), str(info.value)
    return str(info.value)


@pytest.mark.parametrize(
    ("pose", "pattern"),
    [
        (np.zeros(5), r"pose: expected shape \(\.\.\., 6\), got \(5,\)"),
        (np.zeros((6, 5)), r"pose: expected shape \(\.\.\., 6\), got \(6, 5\)"),
        (0.0, r"pose: expected shape \(\.\.\., 6\), got \(\)"),
        ("abcdef", r"pose: expected numbers"),
        ([[0, 0, 0], [0, 0]], r"pose: expected numbers"),
        ([0, 0, np.nan, 0, 0, 0], r"pose: non-finite value nan at index \(2,\)"),
        ([[0] * 6, [0, 0, 0, 0, np.inf, 0]], r"pose: non-finite value inf at index \(1, 4\)"),
        ([0, 0, 0, -np.inf, 0, 0], r"pose: non-finite value -inf at index \(3,\)"),
    ],
)
@pytest.mark.parametrize("method", ["leg_lengths", "leg_vectors", "jacobian", "condition_number", "check_pose"])
def test_bad_pose_is_rejected(platform, method, pose, pattern):
    assert_raises(etzd.EtzdError, pattern, getattr(platform, method), pose)


@pytest.mark.parametrize("q", [np.zeros(2), np.zeros((3, 4)), [np.nan, 0, 0]])
@pytest.mark.parametrize("func", [etzd.rotation_matrix, etzd.euler_rate_matrix])
def test_bad_angles_are_rejected(func, q):
    assert_raises(etzd.EtzdError, r"^q: ", func, q)


@pytest.mark.parametrize("kind", ["Exact", "analytic", None, 1])
def test_unknown_jacobian_kind(platform, kind):
    msg = assert_raises(
        etzd.EtzdError, r"jacobian kind: expected one of \['exact', 'paper'\]", platform.jacobian, np.zeros(6), kind
    )
    assert repr(kind) in msg
    assert_raises(etzd.EtzdError, r"jacobian kind", platform.condition_number, np.zeros(6), kind)


@pytest.mark.parametrize(
    ("lengths", "guess", "pattern"),
    [
        (np.full(5, 0.66), None, r"lengths: expected shape \(\.\.\., 6\), got \(5,\)"),
        ([0.66, 0.66, np.nan, 0.66, 0.66, 0.66], None, r"lengths: non-finite value nan at index \(2,\)"),
        ([0.66, 0.66, 0.66, 0.66, 0.66, np.inf], None, r"lengths: non-finite value inf at index \(5,\)"),
        ([0.66, 0.66, 0.66, 0.0, 0.66, 0.66], None, r"lengths: leg 4 length 0\.0 is not positive"),
        ([[0.66] * 6, [0.66] * 5 + [-0.1]], None, r"lengths at index \(1,\): leg 6 length -0\.1 is not positive"),
        (np.full(6, 0.66), [0, np.nan, 0, 0, 0, 0], r"guess: non-finite value nan at index \(1,\)"),
        (np.full(6, 0.66), [0, 0, 0, 0, 0, np.inf], r"guess: non-finite value inf"),
        (np.full(6, 0.66), np.zeros(3), r"guess: expected shape \(\.\.\., 6\), got \(3,\)"),
        (np.full(6, 0.66), np.zeros((2, 6)), r"guess: shape \(2, 6\) does not match lengths \(6,\)"),
        (np.full((3, 6), 0.66), np.zeros((2, 6)), r"guess: shape \(2, 6\) does not match lengths \(3, 6\)"),
    ],
)
def test_bad_forward_kinematics_input_is_rejected(platform, lengths, guess, pattern):
    assert_raises(etzd.EtzdError, pattern, platform.forward_kinematics, lengths, guess)


def test_check_pose_accepts_home_and_batches(platform):
    platform.check_pose(np.zeros(6))
    platform.check_pose(random_poses(np.random.default_rng(60), 20).reshape(4, 5, 6))


def test_check_pose_names_the_leg_and_its_length(narrow_platform):
    platform = narrow_platform
    pose = np.array([0.0, 0.25, 0.0, 0.0, 0.0, 0.0])  # only leg 5 leaves its stroke (too long)
    lengths = platform.leg_lengths(pose)
    outside = (lengths < platform.min_leg_length) | (lengths > platform.max_leg_length)
    assert np.flatnonzero(outside).tolist() == [4]
    msg = assert_raises(etzd.UnreachablePoseError, r"leg 5 length", platform.check_pose, pose)
    assert f"leg 5 length {lengths[4]:.6f} m is outside its stroke" in msg
    assert f"[{platform.min_leg_length[4]:.6f}, {platform.max_leg_length[4]:.6f}] m" in msg
    short = np.array([0.0, 0.0, -0.25, 0.0, 0.0, 0.0])  # every leg too short; the first is named
    msg = assert_raises(etzd.UnreachablePoseError, r"^pose: leg 1 length", platform.check_pose, short)
    assert f"{platform.leg_lengths(short)[0]:.6f} m" in msg


def test_check_pose_names_the_batch_index(narrow_platform):
    poses = np.zeros((2, 3, 6))
    poses[1, 2, 2] = 0.2
    assert_raises(
        etzd.UnreachablePoseError, r"^pose at index \(1, 2\): leg 1 length", narrow_platform.check_pose, poses
    )


def test_check_pose_singularity_from_max_condition(platform):
    cond = platform.condition_number(np.zeros(6))
    msg = assert_raises(etzd.SingularityError, r"condition number", platform.check_pose, np.zeros(6), max_condition=2.0)
    assert f"condition number {cond:.4g} exceeds the limit 2" in msg
    platform.check_pose(np.zeros(6), max_condition=cond * 1.001)


@pytest.mark.parametrize("offset", [0.0, 1e-9, 1e-4])
def test_check_pose_singularity_near_gimbal_lock(wide_platform, offset):
    pose = np.array([0.0, 0.0, 0.0, 0.1, np.pi / 2 - offset, 0.2])
    lengths = wide_platform.leg_lengths(pose)
    assert np.all((lengths > wide_platform.min_leg_length) & (lengths < wide_platform.max_leg_length))
    msg = assert_raises(
        etzd.SingularityError,
        r"^pose: Jacobian condition number .* exceeds the limit 1000$",
        wide_platform.check_pose,
        pose,
    )
    if offset == 1e-4:
        cond = wide_platform.condition_number(pose)
        assert 1e3 < cond < np.inf
        assert f"condition number {cond:.4g}" in msg
    else:
        assert "condition number inf" in msg


def test_check_pose_singularity_names_the_batch_index(wide_platform):
    poses = np.zeros((3, 6))
    poses[2, 4] = np.pi / 2
    assert_raises(
        etzd.SingularityError, r"^pose at index \(2,\): Jacobian condition number inf", wide_platform.check_pose, poses
    )


def _residual(message: str) -> float:
    match = re.search(r"leg-length residual (\S+) m$", message)
    assert match, message
    return float(match.group(1))


def test_forward_kinematics_error_for_unreachable_lengths(platform):
    msg = assert_raises(
        etzd.ForwardKinematicsError,
        r"^forward kinematics: .* within 50 iterations, leg-length residual",
        platform.forward_kinematics,
        np.full(6, 0.1),
    )
    assert _residual(msg) > 0.01


def test_forward_kinematics_error_names_the_batch_index(platform):
    lengths = np.stack([platform.home_leg_lengths, np.full(6, 0.1), platform.home_leg_lengths])
    assert_raises(
        etzd.ForwardKinematicsError, r"^forward kinematics at index \(1,\): ", platform.forward_kinematics, lengths
    )


def test_forward_kinematics_error_when_iterations_run_out():
    platform = etzd.StewartPlatform.symmetric(fk_max_iterations=1)
    far = np.array([0.05, -0.05, 0.05, 0.15, -0.15, 0.15])
    lengths = platform.leg_lengths(far)
    msg = assert_raises(
        etzd.ForwardKinematicsError,
        r"no convergence within 1 iterations, leg-length residual",
        platform.forward_kinematics,
        lengths,
    )
    assert 1e-9 < _residual(msg) < 1.0
    # From a warm start at the answer one iteration suffices.
    np.testing.assert_allclose(platform.forward_kinematics(lengths, guess=far), far, atol=1e-12)


# --------------------------------------------------------------------------- properties

pose_strategy = st.tuples(
    *[st.floats(-POS_RANGE, POS_RANGE) for _ in range(3)], *[st.floats(-ANG_RANGE, ANG_RANGE) for _ in range(3)]
).map(np.array)


@settings(max_examples=60, deadline=None)
@given(pose=pose_strategy)
def test_property_forward_kinematics_inverts_leg_lengths(platform, pose):
    platform.check_pose(pose)
    solved = platform.forward_kinematics(platform.leg_lengths(pose))
    np.testing.assert_allclose(solved, pose, rtol=0, atol=1e-10)


@settings(max_examples=60, deadline=None)
@given(pose=pose_strategy, direction=st.tuples(*[st.floats(-1, 1) for _ in range(6)]).map(np.array))
def test_property_exact_jacobian_is_the_directional_derivative(platform, pose, direction):
    h = 1e-6
    fd = (platform.leg_lengths(pose + h * direction) - platform.leg_lengths(pose - h * direction)) / (2 * h)
    A = platform.jacobian(pose)
    assert np.max(np.abs(fd - A @ direction)) <= 1e-7 * np.linalg.norm(A, 2) * max(1.0, np.linalg.norm(direction))
