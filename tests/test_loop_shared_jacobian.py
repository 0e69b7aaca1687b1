"""The law reuses the Jacobian a built-in kinematic plant keeps (``OPT_PLANT_FACTORS``), and only that one.

The ``pose`` and ``legs`` plants keep ``A(r)`` at the pose they output, of their kind
(``etzd._core.plants._factor``).  With an exact measurement the law needs that very matrix at the next
sample, so the loop takes it instead of computing it again: the numbers must be the same bit for bit
(checked on real runs against the option switched off), and the kept matrix must be taken only when it
is valid, of the law's kind and at the measured pose bit for bit (checked by calling the loop with a
scripted plant that keeps a planted matrix, which the law's command then reveals).
"""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import plan as plan_module
from etzd._core import layout as L
from etzd._core.loop import run_loop
from etzd.calibration import perturbed_platform
from etzd.plants import PLANTS, Plant, kinematic_init

PLATFORM = etzd.StewartPlatform.default()
TAU, LAM, N = 0.01, 20.0, 4
POSES = np.array([[1e-3 * k, -2e-3 * k, 1.5e-3 * k, 5e-4 * k, -1e-3 * k, 2e-3 * k] for k in range(N + 1)])
POSE_D = POSES[:N] + 3e-4
TWIST_D = np.full((N, 6), 1e-2)
PLANTED = np.arange(36.0).reshape(6, 6) / 7.0 + np.eye(6)  # no platform's Jacobian


class KeepingPlant:
    """Plays ``poses`` and keeps, in the built-in plants' state layout, ``PLANTED`` as ``A`` at the pose
    it outputs (``valid``, ``kind``; ``shift(k, kept_pose)`` may change the pose it says it is at)."""

    def __init__(self, valid=1.0, kind=L.KIND_EXACT, shift=None, poses=POSES):
        self.valid, self.kind, self.shift, self.poses = valid, kind, shift, poses

    def __call__(self, params, state, k, u, tau, out):
        out[L.OUT_POSE : L.OUT_POSE + 6] = self.poses[k + 1]
        out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6] = PLATFORM.leg_lengths(self.poses[k + 1])
        kept = state[L.PST_WORK : L.PST_WORK + 216].reshape((6, 6, 6))
        kept[2] = PLANTED
        kept[4, 5] = self.poses[k + 1]
        if self.shift is not None:
            self.shift(k, kept[4, 5])
        kept[5, 0, :2] = (self.valid, self.kind)
        return np.int64(0)


def _commands(plant, shared=True, kind=L.KIND_EXACT):
    """The transmitted commands of a short run of the loop's Python body, every sample an update."""
    law = np.zeros(L.LAW_SIZE)
    law[L.LAW_LAMBDA], law[L.LAW_KIND], law[L.LAW_TAU] = LAM, kind, TAU
    out0 = np.zeros(L.OUT_SIZE)
    out0[L.OUT_LENGTHS : L.OUT_LENGTHS + 6] = PLATFORM.leg_lengths(POSES[0])
    options = np.zeros(L.OPT_SIZE, dtype=np.int64)
    options[L.OPT_MIN_INTERVAL] = 1
    options[L.OPT_PLANT_FACTORS] = shared
    rec = np.zeros((N, L.REC_SIZE))
    flags, status = np.zeros(N, dtype=np.int64), np.zeros(2, dtype=np.int64)
    empty = np.zeros(1)
    stage = (empty, empty, empty, empty, empty, np.zeros(L.PST_SIZE), empty, empty)  # the plant's state kept

    def trigger(params, state, k, sig):
        return 1.0

    def actuator(params, state, k, sig, command, fresh, applied):
        applied[:] = command
        return np.int64(0)

    def estimator(params, state, k, model, sig):
        return np.int64(0)

    setup = (np.array(PLATFORM.model), law, out0, options)
    path = (POSE_D, TWIST_D, np.zeros((N, L.NOISE_SIZE)))
    rows = run_loop.py_func(trigger, actuator, plant, estimator, stage, path, setup, (rec, flags, status))
    assert rows == N
    return rec[:, L.REC_U : L.REC_U + 6]


def _law(A, k, poses=POSES):
    return A @ (TWIST_D[k] + LAM * (POSE_D[k] - poses[k]))


def _own(k, poses=POSES):
    return _law(PLATFORM.jacobian(poses[k], kind="exact"), k, poses)


def test_the_law_takes_the_kept_jacobian_at_the_measured_pose():
    u = _commands(KeepingPlant())
    np.testing.assert_allclose(u[0], _own(0), rtol=1e-12, atol=1e-15)  # nothing kept yet at t_0
    for k in range(1, N):
        np.testing.assert_allclose(u[k], _law(PLANTED, k), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize(
    "case",
    [
        {"shared": False},
        {"valid": 0.0},
        {"kind": L.KIND_PAPER},  # kept of the paper's kind, the law's exact
        {"shift": lambda k, pose: pose.__setitem__(0, np.nan)},
    ],
    ids=["option off", "not valid", "other kind", "nan"],
)
def test_the_law_computes_its_own_jacobian_otherwise(case):
    shared = case.pop("shared", True)
    u = _commands(KeepingPlant(**case), shared=shared)
    for k in range(N):
        np.testing.assert_allclose(u[k], _own(k), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("axis", range(6))
def test_a_kept_pose_one_bit_off_on_any_axis_is_not_the_measured_one(axis):
    def one_bit_off(k, pose):
        pose[axis] = np.nextafter(pose[axis], 1.0)

    u = _commands(KeepingPlant(shift=one_bit_off))
    for k in range(N):
        np.testing.assert_allclose(u[k], _own(k), rtol=1e-12, atol=1e-15)


def test_a_kept_pose_of_minus_zero_is_not_the_measured_zero():
    zero = np.zeros_like(POSES)  # the plant at the zero pose: measured +0.0 (the noise, 0.0, added)

    def minus_zero(k, pose):
        pose[3] = -0.0

    u = _commands(KeepingPlant(shift=minus_zero, poses=zero))
    for k in range(N):
        np.testing.assert_allclose(u[k], _own(k, zero), rtol=1e-12, atol=1e-15)
    u = _commands(KeepingPlant(poses=zero))  # +0.0 kept is the measured pose
    for k in range(1, N):
        np.testing.assert_allclose(u[k], _law(PLANTED, k, zero), rtol=1e-12, atol=1e-15)


def test_only_the_built_in_kinematic_plants_on_the_laws_platform_keep_it():
    def plan(**kw):
        return etzd.plan_run(PLATFORM, "rhomboid", etzd.ZD(50.0), duration=0.01, **kw)

    assert PLANTS.get("pose").keeps_jacobian and PLANTS.get("legs").keeps_jacobian
    assert not PLANTS.get("pose-rk45").keeps_jacobian
    pose, rk45 = PLANTS.get("pose").advance, PLANTS.get("pose-rk45").advance
    assert not Plant("py", "a plant with Python state", pose, start=lambda *a: None).keeps_jacobian
    assert not Plant("copy", "the pose kernel, its own init", pose, init=lambda *a: None).keeps_jacobian
    assert not Plant("other", "another kernel", rk45, init=kinematic_init).keeps_jacobian
    for name in ("pose", "legs"):
        assert plan(plant=name).options()[L.OPT_PLANT_FACTORS] == 1
        other = perturbed_platform(PLATFORM, 1e-4, seed=1)  # calibration error: the plant's A is not the law's
        assert plan(plant=name, plant_platform=other).options()[L.OPT_PLANT_FACTORS] == 0
    assert plan(plant="pose-rk45").options()[L.OPT_PLANT_FACTORS] == 0


MODELS = [("pose", "paper"), ("pose", "exact"), ("legs", "exact"), ("legs", "paper")]


def _arrays(result):
    return [getattr(result, n).tobytes() for n in ("pose_actual", "pose_measured", "u", "u_applied", "J", "flags")]


@pytest.mark.parametrize(("plant", "jacobian"), MODELS)
@pytest.mark.parametrize(
    "sensor",
    [None, etzd.Sensor(0.0, 0.0, "difference", 0), etzd.Sensor(1e-6, 1e-6, "ideal", 1)],
    ids=["exact", "exact, twist difference", "pose noise"],
)
def test_runs_are_the_same_bit_for_bit_with_the_option_off(monkeypatch, plant, jacobian, sensor):
    config = etzd.RunConfig("rhomboid", "etzd", 50.0, 15.0, plant=plant, jacobian=jacobian, sensor=sensor, duration=1.0)
    shared = config.run()
    options = plan_module.RunPlan.options

    def off(self):
        out = options(self)
        out[L.OPT_PLANT_FACTORS] = 0
        return out

    monkeypatch.setattr(plan_module.RunPlan, "options", off)
    assert _arrays(config.run()) == _arrays(shared)
