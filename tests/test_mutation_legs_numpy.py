"""The numpy legs of a batch (``_core/legs_numpy.py``) against the loop's kernel and against numpy references.

The mutation target of ``_core/legs_numpy.py`` (``mutation/core_legs_numpy.toml``).  The platform is an
irregular one written as a model vector by hand (every joint coordinate non-zero and distinct), so a
wrong index, sign or offset gives another number.  Two references: the loop's own per-pose kernel
``legs_into``, which the batch must equal bit for bit (compiled or not), and the formulas written here
with matrix products: ``T = Rz(psi) Ry(theta) Rx(phi)``, ``l_i = c + T b'_i - a_i``, eq. 9's rows and
the exact Jacobian as the paper one times ``diag(I, E(q))``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from etzd._core import kinematics as K
from etzd._core import layout as L
from etzd._core.legs_numpy import legs, rotations
from test_mutation_kinematics import A_JOINTS, B_JOINTS, HOME  # the asymmetric platform of the kernel's tests

#: Seven poses (not 3 or 6, the other axes' sizes), every coordinate non-zero, angles up to about 1 rad.
POSES = np.array(
    [[0.012, -0.021, 0.017, 0.11, -0.07, 0.13], [-0.031, 0.008, -0.012, -0.42, 0.27, -0.35],
     [0.004, 0.027, 0.033, 0.91, -0.63, 0.77], [-0.019, -0.014, -0.026, -0.18, 0.52, 1.04],
     [0.025, 0.031, -0.007, 0.06, -0.95, -0.58], [-0.002, 0.019, 0.041, -0.73, 0.14, 0.29],
     [0.037, -0.033, 0.002, 0.33, 0.38, -0.88]]
)  # fmt: skip
KINDS = [-1, L.KIND_PAPER, L.KIND_EXACT]


def _model() -> np.ndarray:
    model = np.zeros(L.MODEL_SIZE)
    model[L.OFF_A : L.OFF_A + 18] = A_JOINTS.ravel()
    model[L.OFF_B : L.OFF_B + 18] = B_JOINTS.ravel()
    model[L.OFF_C : L.OFF_C + 3] = HOME
    model[L.OFF_LMIN : L.OFF_LMIN + 6] = 0.4
    model[L.OFF_LMAX : L.OFF_LMAX + 6] = 0.9
    return model


def _rot(phi: float, theta: float, psi: float) -> np.ndarray:
    """``Rz(psi) @ Ry(theta) @ Rx(phi)`` as three matrices multiplied."""
    c, s = math.cos, math.sin
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c(phi), -s(phi)], [0.0, s(phi), c(phi)]])
    ry = np.array([[c(theta), 0.0, s(theta)], [0.0, 1.0, 0.0], [-s(theta), 0.0, c(theta)]])
    rz = np.array([[c(psi), -s(psi), 0.0], [s(psi), c(psi), 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def _euler_rate(theta: float, psi: float) -> np.ndarray:
    """``E(q)`` with ``omega = E(q) q_dot``: the columns ``Rz Ry e_x``, ``Rz e_y``, ``e_z``."""
    ct, st, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    return np.array([[cp * ct, -sp, 0.0], [sp * ct, cp, 0.0], [-st, 0.0, 1.0]])


def _kernel(model: np.ndarray, pose: np.ndarray, kind: int):
    R, lv, lens, A = np.empty((3, 3)), np.empty((6, 3)), np.empty(6), np.full((6, 6), np.nan)
    K.legs_into(model, pose, R, lv, lens, A, kind)
    return lv, lens, A


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("count", [1, 7])
def test_the_batch_equals_the_loops_kernel_bit_for_bit(kind, count):
    model, poses = _model(), POSES[:count]
    lv, lens, A = legs(model, poses, kind)
    assert lv.shape == (count, 6, 3) and lens.shape == (count, 6)
    assert (A is None) == (kind < 0)
    for m, pose in enumerate(poses):
        want_lv, want_lens, want_A = _kernel(model, pose, kind)
        np.testing.assert_array_equal(lv[m], want_lv)
        np.testing.assert_array_equal(lens[m], want_lens)
        if kind >= 0:
            assert A.shape == (count, 6, 6)
            np.testing.assert_array_equal(A[m], want_A)


@pytest.mark.parametrize("count", [1, 7])
def test_rotations_are_the_zyx_product_and_return_its_cosines(count):
    R, trig = rotations(POSES[:count, 3:])
    assert R.shape == (count, 3, 3) and len(trig) == 4
    for m, (phi, theta, psi) in enumerate(POSES[:count, 3:]):
        np.testing.assert_allclose(R[m], _rot(phi, theta, psi), rtol=0.0, atol=1e-15)
        got = [t[m] for t in trig]
        assert got == [math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)]


def test_legs_and_jacobians_are_the_papers_formulas():
    model = _model()
    lv, lens, paper = legs(model, POSES, L.KIND_PAPER)
    _, _, exact = legs(model, POSES, L.KIND_EXACT)
    for m, pose in enumerate(POSES):
        R = _rot(*pose[3:])
        turned = B_JOINTS @ R.T  # T b'_i, one row per leg
        legs_ref = HOME + pose[:3] + turned - A_JOINTS
        np.testing.assert_allclose(lv[m], legs_ref, rtol=0.0, atol=1e-15)
        np.testing.assert_allclose(lens[m], np.linalg.norm(legs_ref, axis=1), rtol=0.0, atol=1e-15)
        unit = legs_ref / np.linalg.norm(legs_ref, axis=1)[:, None]
        paper_ref = np.hstack([unit, np.cross(turned, unit)])  # eq. 9
        np.testing.assert_allclose(paper[m], paper_ref, rtol=0.0, atol=1e-14)
        exact_ref = paper_ref.copy()
        exact_ref[:, 3:] = paper_ref[:, 3:] @ _euler_rate(pose[4], pose[5])
        np.testing.assert_allclose(exact[m], exact_ref, rtol=0.0, atol=1e-14)


def test_a_numpy_integer_kind_is_the_same_kind():
    # a kind read from an array (a configuration's column) is a numpy integer, not a Python int
    model = _model()
    for kind in (L.KIND_PAPER, L.KIND_EXACT):
        want = legs(model, POSES, kind)[2]
        np.testing.assert_array_equal(legs(model, POSES, np.int64(kind))[2], want)
