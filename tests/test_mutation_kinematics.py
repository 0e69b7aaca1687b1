"""The kinematics kernels (``_core/kinematics.py``) called directly, against references built here with numpy.

The mutation target of ``_core/kinematics.py`` (``mutation/core_kinematics.toml``).  The platform is an
irregular one written as a model vector by hand (every joint coordinate non-zero and distinct), so a
wrong index, sign or offset gives another number.  References: ``T = Rz(psi) Ry(theta) Rx(phi)``,
``l_i = c + T b'_i - a_i`` and eq. 9's rows; the exact Jacobian is the leg lengths' derivative by
central differences.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import etzd
from etzd._core import kinematics as K
from etzd._core import layout as L

A_JOINTS = np.array(
    [[0.51, 0.12, 0.011], [0.14, 0.53, -0.012], [-0.37, 0.41, 0.013], [-0.52, -0.15, -0.014], [-0.11, -0.49, 0.015],
     [0.38, -0.36, -0.016]]
)  # fmt: skip
B_JOINTS = np.array(
    [[0.21, 0.07, -0.021], [0.04, 0.23, 0.022], [-0.19, 0.13, -0.023], [-0.22, -0.06, 0.024], [-0.03, -0.18, -0.025],
     [0.16, -0.17, 0.026]]
)  # fmt: skip
HOME = np.array([0.003, -0.004, 0.61])
LMIN, LMAX = 0.40, 0.90
TOL, MAXIT = 1e-12, 30
POSE = np.array([0.012, -0.021, 0.017, 0.11, -0.07, 0.13])


def _model(tol=TOL, maxit=MAXIT):
    model = np.zeros(L.MODEL_SIZE)
    model[L.OFF_A : L.OFF_A + 18] = A_JOINTS.ravel()
    model[L.OFF_B : L.OFF_B + 18] = B_JOINTS.ravel()
    model[L.OFF_C : L.OFF_C + 3] = HOME
    model[L.OFF_LMIN : L.OFF_LMIN + 6] = LMIN
    model[L.OFF_LMAX : L.OFF_LMAX + 6] = LMAX
    model[L.OFF_TOL], model[L.OFF_MAXIT] = tol, maxit
    return model


def _rot(phi, theta, psi):
    c, s = math.cos, math.sin
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c(phi), -s(phi)], [0.0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0.0, s(theta)], [0.0, 1.0, 0.0], [-s(theta), 0.0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0.0], [s(psi), c(psi), 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def _legs_ref(pose):
    return HOME + pose[:3] + B_JOINTS @ _rot(*pose[3:]).T - A_JOINTS  # (6, 3)


def _lengths_ref(pose):
    return np.linalg.norm(_legs_ref(pose), axis=1)


def _paper_ref(pose):
    lv = _legs_ref(pose)
    n = np.linalg.norm(lv, axis=1)[:, None]
    arm = B_JOINTS @ _rot(*pose[3:]).T
    return np.hstack([lv / n, np.cross(arm, lv) / n])


def _exact_ref(pose, h=1e-6):
    cols = []
    for j in range(6):
        d = np.zeros(6)
        d[j] = h
        cols.append((_lengths_ref(pose + d) - _lengths_ref(pose - d)) / (2 * h))
    return np.array(cols).T


def _legs(pose, kind):
    R, lv, lens, A = np.zeros((3, 3)), np.zeros((6, 3)), np.zeros(6), np.full((6, 6), 7.0)
    K.legs_into(_model(), np.array(pose, dtype=float), R, lv, lens, A, kind)
    return R, lv, lens, A


# ----------------------------------------------------------------------------- rotation and E(q)


def test_rotation_is_the_zyx_product_and_returns_its_cosines():
    for angles in [(0.3, -0.2, 0.5), (-1.1, 0.7, -2.3), (0.0, 0.0, 0.0), (2.0, -1.4, 0.9)]:
        R = np.zeros((3, 3))
        got = K.rotation_into(*angles, R)
        np.testing.assert_allclose(R, _rot(*angles), rtol=0, atol=1e-15)
        _, theta, psi = angles
        assert got == pytest.approx((math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)), abs=1e-15)


def test_euler_rate_matrix_maps_the_rates_to_the_angular_velocity():
    theta, psi = -0.4, 0.9
    E = np.full((3, 3), 5.0)
    K.euler_rate_into(theta, psi, E)
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    np.testing.assert_allclose(E, [[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]], rtol=0, atol=1e-15)
    # omega = E q_dot: the angular velocity of R(q(t)) by a finite difference, omega^ = R_dot R^T
    q, q_dot, h = np.array([0.25, theta, psi]), np.array([0.3, -0.5, 0.7]), 1e-6
    W = (_rot(*(q + h * q_dot)) - _rot(*(q - h * q_dot))) / (2 * h) @ _rot(*q).T
    np.testing.assert_allclose(E @ q_dot, [W[2, 1], W[0, 2], W[1, 0]], rtol=0, atol=1e-8)


def test_batch_rotation_and_euler_rate():
    angles = np.array([[0.3, -0.2, 0.5], [-1.1, 0.7, -2.3]])
    R, E = np.zeros((2, 3, 3)), np.zeros((2, 3, 3))
    K.batch_rotation(angles, R)
    K.batch_euler_rate(angles, E)
    for m in range(2):
        np.testing.assert_allclose(R[m], _rot(*angles[m]), rtol=0, atol=1e-15)
        one = np.zeros((3, 3))
        K.euler_rate_into(angles[m, 1], angles[m, 2], one)
        np.testing.assert_array_equal(E[m], one)
    assert not np.allclose(E[0], E[1])


# ----------------------------------------------------------------------------- legs and Jacobians


def test_leg_vectors_and_lengths():
    for pose in (POSE, np.zeros(6), -POSE[::-1]):
        R, lv, lens, A = _legs(pose, -1)
        np.testing.assert_allclose(R, _rot(*pose[3:]), rtol=0, atol=1e-15)
        np.testing.assert_allclose(lv, _legs_ref(pose), rtol=0, atol=1e-15)
        np.testing.assert_allclose(lens, _lengths_ref(pose), rtol=0, atol=1e-15)
        np.testing.assert_array_equal(A, 7.0)  # kind < 0: no Jacobian


def test_paper_jacobian_is_eq9():
    _, _, _, A = _legs(POSE, L.KIND_PAPER)
    np.testing.assert_allclose(A, _paper_ref(POSE), rtol=0, atol=1e-14)


def test_exact_jacobian_is_the_derivative_of_the_leg_lengths():
    for pose in (POSE, np.array([-0.02, 0.01, -0.015, -0.2, 0.25, -0.3])):
        _, _, _, A = _legs(pose, L.KIND_EXACT)
        np.testing.assert_allclose(A, _exact_ref(pose), rtol=0, atol=1e-8)
        assert np.max(np.abs(A - _paper_ref(pose))) > 1e-3  # the two kinds differ away from zero angles


def test_batch_legs_equals_one_pose_at_a_time():
    poses = np.array([POSE, np.zeros(6), -POSE])
    lv, lens, A = np.zeros((3, 6, 3)), np.zeros((3, 6)), np.zeros((3, 6, 6))
    K.batch_legs(_model(), poses, L.KIND_EXACT, lv, lens, A)
    for m in range(3):
        _, lv1, lens1, A1 = _legs(poses[m], L.KIND_EXACT)
        np.testing.assert_array_equal(lv[m], lv1)
        np.testing.assert_array_equal(lens[m], lens1)
        np.testing.assert_array_equal(A[m], A1)


# ----------------------------------------------------------------------------- LU and solve

M6 = np.array(
    [
        [0.0, 2.0, 1.0, -1.0, 0.5, 3.0],
        [4.0, -1.0, 0.0, 2.0, 1.0, 0.0],
        [1.0, 3.0, -2.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 5.0, 1.0, -3.0, 2.0],
        [2.0, 1.0, 1.0, 6.0, 0.0, -1.0],
        [-1.0, 0.0, 2.0, 1.0, 7.0, 0.5],
    ]
)  # fmt: skip  (a zero first pivot: partial pivoting must swap rows)


def _solve(A, b):
    x, M, piv = np.zeros(6), np.zeros((6, 6)), np.zeros(6)
    return K.solve6_into(np.array(A, dtype=float), np.array(b, dtype=float), x, M, piv), x


@pytest.mark.parametrize("matrix", ["M6", "M6 transposed", "diagonal", "jacobian"])
def test_solve_matches_numpy(matrix):
    A = {
        "M6": M6,
        "M6 transposed": M6.T,
        "diagonal": np.diag([3.0, -2.0, 0.5, 4.0, -1.5, 2.5]),
        "jacobian": _exact_ref(POSE),
    }[matrix]
    b = np.array([1.0, -2.0, 3.0, 0.5, -1.5, 2.0])
    b_in = b.copy()
    code, x = _solve(A, b)
    assert code == 0
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(b, b_in)


def test_lu_factors_with_row_swaps():
    LU, piv = np.zeros((6, 6)), np.zeros(6)
    assert K.lu6_into(M6.copy(), LU, piv) == 0
    P = np.eye(6)
    for col in range(6):  # the swaps in order
        p = int(piv[col])
        P[[col, p]] = P[[p, col]]
    lower = np.tril(LU, -1) + np.eye(6)
    np.testing.assert_allclose(lower @ np.triu(LU), P @ M6, rtol=0, atol=1e-13)
    assert piv[0] == 1  # the largest |entry| of column 0 is row 1's 4
    assert np.all(np.abs(np.tril(LU, -1)) <= 1.0 + 1e-15)  # partial pivoting: multipliers at most 1


def test_singular_matrices_are_reported():
    for A in (np.zeros((6, 6)), np.vstack([M6[:5], M6[0] + M6[1]]), np.ones((6, 6))):
        code, _ = _solve(A, np.ones(6))
        assert code == 1
    nearly = M6.copy()
    nearly[5] = M6[0] + M6[1] + 1e-16 * M6[5]  # below 1e-14 of the scale: singular to working precision
    assert _solve(nearly, np.ones(6))[0] == 1
    fine = M6.copy()
    fine[5] = M6[0] + M6[1] + 1e-6 * M6[5]
    assert _solve(fine, np.ones(6))[0] == 0
    assert _solve(np.diag([1e-20] * 6), np.ones(6))[0] == 0  # scale-relative: a small but regular matrix


# ----------------------------------------------------------------------------- forward kinematics


def _fk(target, guess, model=None):
    pose = np.array(guess, dtype=float)
    scratch = (np.zeros((3, 3)), np.zeros((6, 3)), np.zeros(6), np.zeros((6, 6)), np.zeros((6, 6)))
    it = K.fk_into(_model() if model is None else model, target, pose, *scratch, np.zeros(6), np.zeros(6), np.zeros(6))
    return it, pose


def test_forward_kinematics_inverts_the_leg_lengths():
    target = _lengths_ref(POSE)
    it, pose = _fk(target, np.zeros(6))
    assert 2 <= it <= 8
    np.testing.assert_allclose(pose, POSE, rtol=0, atol=1e-12)
    it_warm, pose_warm = _fk(target, POSE + 1e-7)
    assert 1 <= it_warm < it
    np.testing.assert_allclose(pose_warm, POSE, rtol=0, atol=1e-13)


def test_forward_kinematics_at_the_solution_takes_one_step():
    target = _lengths_ref(POSE)
    it, pose = _fk(target, POSE)
    assert it == 1
    np.testing.assert_allclose(pose, POSE, rtol=0, atol=1e-15)


def test_forward_kinematics_stops_at_its_tolerance_and_its_limit():
    target = _lengths_ref(POSE)
    loose = _fk(target, np.zeros(6), _model(tol=1e-3))[0]
    tight = _fk(target, np.zeros(6))[0]
    assert 1 <= loose < tight
    assert _fk(target, np.zeros(6), _model(maxit=1))[0] == L.FK_NOT_CONVERGED
    assert _fk(target, np.zeros(6), _model(maxit=tight))[0] == tight
    assert _fk(target, np.zeros(6), _model(maxit=tight - 1))[0] == L.FK_NOT_CONVERGED


def test_forward_kinematics_failures():
    assert _fk(np.full(6, np.nan), np.zeros(6))[0] in (L.FK_NOT_CONVERGED, L.FK_SINGULAR)
    assert _fk(_lengths_ref(POSE), np.full(6, np.nan))[0] in (L.FK_NOT_CONVERGED, L.FK_SINGULAR)
    assert _fk(np.full(6, 50.0), np.zeros(6))[0] == L.FK_NOT_CONVERGED  # unreachable: the steps blow up
    # gimbal lock: theta = pi/2 makes the exact Jacobian singular
    assert _fk(_lengths_ref(POSE), np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0]))[0] == L.FK_SINGULAR


def test_batch_forward_kinematics():
    poses = np.array([POSE, -POSE, np.zeros(6)])
    lengths = np.array([_lengths_ref(p) for p in poses])
    out, its = np.zeros((3, 6)), np.zeros(3, dtype=np.int64)
    guesses = np.zeros((3, 6))
    K.batch_fk(_model(), lengths, guesses, out, its)
    np.testing.assert_allclose(out, poses, rtol=0, atol=1e-12)
    assert its[2] == 1 and its[0] > 1 and its[1] > 1
    np.testing.assert_array_equal(guesses, np.zeros((3, 6)))


def test_a_pure_heave_converges_in_every_coordinate():
    # the symmetric default platform heaving from home: every Newton step but z's is zero to rounding
    # from the first iteration on, so stopping on any one coordinate's step would stop 1e-4 m short
    platform = etzd.StewartPlatform.default()
    heave = np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.0])
    it, pose = _fk(platform.leg_lengths(heave), np.zeros(6), np.array(platform.model))
    assert it >= 3
    np.testing.assert_allclose(pose, heave, rtol=0, atol=1e-12)


def test_batch_forward_kinematics_starts_from_the_guesses_whatever_the_output_held():
    poses = np.array([POSE, -POSE])
    lengths = np.array([_lengths_ref(p) for p in poses])
    guesses = poses + np.array([1e-3, -2e-3, 1.5e-3, 2e-3, -1e-3, 3e-3])  # every coordinate off, the yaw too
    out, its = np.full((2, 6), np.nan), np.zeros(2, dtype=np.int64)
    K.batch_fk(_model(), lengths, guesses, out, its)
    np.testing.assert_allclose(out, poses, rtol=0, atol=1e-12)
    assert its.tolist() == [_fk(lengths[m], guesses[m])[0] for m in range(2)]


def test_lu_returns_1_for_a_singular_matrix_and_a_pivot_at_its_threshold():
    LU, piv = np.zeros((6, 6)), np.zeros(6)
    assert K.lu6_into(np.zeros((6, 6)), LU, piv) == 1  # no scale at all
    assert K.lu6_into(np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 1e-14]), LU, piv) == 1  # a pivot of 1e-14 scale: singular
    assert K.lu6_into(np.diag([1.0, 1.0, 1.0, 1.0, 1.0, 2e-14]), LU, piv) == 0  # just above it: regular


@pytest.mark.parametrize("change", ["last entry zero", "a tie of opposite sign"])
def test_solve_an_irregular_pattern(change):
    A = M6.copy()
    if change == "last entry zero":
        A[5, 5] = 0.0  # the scale is the largest |entry|, wherever it is, not the last one
    else:
        A[5, 0] = -4.0  # column 0 is [0, 4, 1, 0, 2, -4]: row 1 pivots, row 5's multiplier is exactly -1
    b = np.array([1.0, -2.0, 3.0, 0.5, -1.5, 2.0])
    code, x = _solve(A, b)
    assert code == 0
    np.testing.assert_allclose(x, np.linalg.solve(A, b), rtol=1e-12, atol=1e-14)
