"""The one loop (``_core/loop.py``) called directly with scripted Python stages, against hand-worked values.

The mutation target of ``_core/loop.py`` (``mutation/core_loop.toml``).  The plant here plays a fixed
table of poses, twists and leg lengths whatever its input, so what the loop measures, feeds the
trigger, transmits and records at each sample is known by hand: ``e = r_d - r_m``, the law's command
``A(r_m) (r_d_dot + lambda e + lambda_I z)`` (eq. 2; ``A`` from the public ``StewartPlatform.jacobian``),
the measured twist of each mode, the integral and its anti-windup, and every stop with its status.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import etzd
from etzd._core import layout as L
from etzd._core.loop import run_loop

LOOP = run_loop.py_func  # the loop's Python body (it calls the compiled helpers when numba is on)
PLATFORM = etzd.StewartPlatform.default()
TAU = 0.01
LAM = 20.0
N = 6
STEP = np.array([1.0, -2.0, 1.5, 0.5, -1.0, 2.0]) * 1e-3
POSES = np.array([k * STEP + (0.3e-3 if k % 2 else 0.0) for k in range(N + 1)])  # the plant's pose at t_k
TWISTS = np.array([np.roll(STEP, k) * 0.1 for k in range(N + 1)])  # the plant's twist at t_k
LENGTHS = PLATFORM.leg_lengths(POSES)
POSE_D = np.array([(k + 0.5) * STEP * 1.1 for k in range(N)])
TWIST_D = np.array([np.roll(STEP, -k) * 0.7 for k in range(N)])


class Stages:
    """Scripted stages that record what they were given."""

    def __init__(self, J=None, codes=None, plant_codes=None, applied_scale=1.0, estimate=None, est_codes=None):
        self.J = [1.0] * N if J is None else J
        self.codes = [0] * N if codes is None else codes
        self.plant_codes = [0] * N if plant_codes is None else plant_codes
        self.applied_scale = applied_scale
        self.estimate = estimate
        self.est_codes = [0] * N if est_codes is None else est_codes
        self.sigs, self.fresh, self.commands, self.inputs, self.est_sigs = [], [], [], [], []

    def trigger(self, params, state, k, sig):
        self.sigs.append(sig.copy())
        return self.J[k]

    def actuator(self, params, state, k, sig, command, fresh, applied):
        self.fresh.append(bool(fresh))
        self.commands.append(command.copy())
        for i in range(6):
            applied[i] = self.applied_scale * command[i]
        return np.int64(self.codes[k])

    def plant(self, params, state, k, u, tau, out):
        assert tau == TAU
        self.inputs.append(u.copy())
        out[L.OUT_POSE : L.OUT_POSE + 6] = POSES[k + 1]
        out[L.OUT_TWIST : L.OUT_TWIST + 6] = TWISTS[k + 1]
        out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6] = LENGTHS[k + 1]
        return np.int64(self.plant_codes[k])  # a numpy integer, as a Python stage may well return

    def estimator(self, params, state, k, model, sig):
        self.est_sigs.append(sig.copy())
        if self.estimate is not None:
            for i in range(6):
                sig[L.SIG_POSE + i] = self.estimate[k, i]
                sig[L.SIG_E + i] = sig[L.SIG_POSE_D + i] - self.estimate[k, i]
        return np.int64(self.est_codes[k])


def _run(
    stages,
    *,
    twist=L.TWIST_IDEAL,
    needs_u_new=False,
    min_interval=1,
    max_interval=0,
    leg_noise=False,
    trigger_new=False,
    estimator=False,
    lam_i=0.0,
    alpha=0.25,
    kind=L.KIND_EXACT,
    noise=None,
    n=N,
    status=None,
):
    model = np.array(PLATFORM.model)  # writable, as the loop's
    law = np.zeros(L.LAW_SIZE)
    law[L.LAW_LAMBDA], law[L.LAW_KIND], law[L.LAW_TAU] = LAM, kind, TAU
    law[L.LAW_TWIST_ALPHA], law[L.LAW_LAMBDA_I] = alpha, lam_i
    out0 = np.zeros(L.OUT_SIZE)
    out0[L.OUT_POSE : L.OUT_POSE + 6] = POSES[0]
    out0[L.OUT_TWIST : L.OUT_TWIST + 6] = TWISTS[0]
    out0[L.OUT_LENGTHS : L.OUT_LENGTHS + 6] = LENGTHS[0]
    options = np.zeros(L.OPT_SIZE, dtype=np.int64)
    options[L.OPT_TWIST] = twist
    options[L.OPT_NEEDS_U_NEW] = needs_u_new
    options[L.OPT_MIN_INTERVAL] = min_interval
    options[L.OPT_MAX_INTERVAL] = max_interval
    options[L.OPT_LEG_NOISE] = leg_noise
    options[L.OPT_TRIGGER_NEW] = trigger_new
    options[L.OPT_ESTIMATOR] = estimator
    noise = np.zeros((n, L.NOISE_SIZE)) if noise is None else noise
    rec = np.full((n, L.REC_SIZE), -7.0)
    flags = np.full(n, -1, dtype=np.int64)  # every bit set: the loop writes a sample's flags before it reads them
    status = np.full(2, -1, dtype=np.int64) if status is None else status
    empty = np.zeros(1)
    stage = (empty, empty, empty, empty, empty, empty, empty, empty)
    path = (POSE_D[:n], TWIST_D[:n], noise)
    rows = LOOP(
        stages.trigger,
        stages.actuator,
        stages.plant,
        stages.estimator,
        stage,
        path,
        (model, law, out0, options),
        (rec, flags, status),
    )
    return rows, rec, flags, status


def _law(pose_m, k, e=None, z=None, lam_i=0.0, kind="exact"):
    e = POSE_D[k] - pose_m if e is None else e
    extra = 0.0 if z is None else lam_i * z
    return PLATFORM.jacobian(pose_m, kind=kind) @ (TWIST_D[k] + LAM * e + extra)


# ----------------------------------------------------------------------------- one ordinary run


def test_every_sample_measures_commands_and_records():
    stages = Stages()
    rows, rec, flags, status = _run(stages)
    assert rows == N and status.tolist() == [L.STATUS_OK, N]
    for k in range(N):
        sig = stages.sigs[k]
        e = POSE_D[k] - POSES[k]
        np.testing.assert_array_equal(sig[L.SIG_POSE : L.SIG_POSE + 6], POSES[k])
        np.testing.assert_array_equal(sig[L.SIG_TWIST : L.SIG_TWIST + 6], TWISTS[k])
        np.testing.assert_array_equal(sig[L.SIG_E : L.SIG_E + 6], e)
        np.testing.assert_array_equal(sig[L.SIG_E_DOT : L.SIG_E_DOT + 6], TWIST_D[k] - TWISTS[k])
        np.testing.assert_array_equal(sig[L.SIG_POSE_D : L.SIG_POSE_D + 6], POSE_D[k])
        np.testing.assert_array_equal(sig[L.SIG_TWIST_D : L.SIG_TWIST_D + 6], TWIST_D[k])
        np.testing.assert_array_equal(sig[L.SIG_LENGTHS : L.SIG_LENGTHS + 6], LENGTHS[k])
        assert sig[L.SIG_T] == pytest.approx(k * TAU, abs=1e-15)
        assert sig[L.SIG_TAU] == TAU and sig[L.SIG_LAMBDA] == LAM
        assert sig[L.SIG_SINCE] == (0.0 if k == 0 else 1.0)
        held = np.zeros(6) if k == 0 else rec[k - 1, L.REC_U : L.REC_U + 6]
        np.testing.assert_array_equal(sig[L.SIG_U_HELD : L.SIG_U_HELD + 6], held)
        np.testing.assert_array_equal(sig[L.SIG_INTEGRAL : L.SIG_INTEGRAL + 6], np.zeros(6))
        u = _law(POSES[k], k)
        np.testing.assert_allclose(rec[k, L.REC_U : L.REC_U + 6], u, rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(stages.commands[k], rec[k, L.REC_U : L.REC_U + 6])
        np.testing.assert_array_equal(rec[k, L.REC_U_APPLIED : L.REC_U_APPLIED + 6], stages.inputs[k])
        np.testing.assert_array_equal(rec[k, L.REC_POSE : L.REC_POSE + 6], POSES[k])
        np.testing.assert_array_equal(rec[k, L.REC_POSE_M : L.REC_POSE_M + 6], POSES[k])
        np.testing.assert_array_equal(rec[k, L.REC_LENGTHS : L.REC_LENGTHS + 6], LENGTHS[k])
        assert rec[k, L.REC_J] == 1.0
    assert stages.fresh == [True] * N
    assert flags.tolist() == [L.FLAG_UPDATED] * N
    assert stages.est_sigs == []  # no estimator without the option


def test_the_paper_jacobian_kind_is_the_laws():
    stages = Stages()
    _run(stages, kind=L.KIND_PAPER)
    for k in range(N):
        np.testing.assert_allclose(stages.commands[k], _law(POSES[k], k, kind="paper"), rtol=1e-12, atol=1e-15)
        if k > 0:  # at the zero pose both kinds agree
            assert not np.allclose(stages.commands[k], _law(POSES[k], k), rtol=1e-9, atol=0)


def test_the_held_command_between_updates_and_samples_since():
    stages = Stages(J=[-1.0, -1.0, 2.0, 0.0, -3.0, 5.0])
    rows, rec, flags, _ = _run(stages)
    assert rows == N
    assert stages.fresh == [True, False, True, False, False, True]
    assert flags.tolist() == [1, 0, 1, 0, 0, 1]
    assert [s[L.SIG_SINCE] for s in stages.sigs] == [0.0, 1.0, 2.0, 1.0, 2.0, 3.0]
    u0, u2, u5 = _law(POSES[0], 0), _law(POSES[2], 2), _law(POSES[5], 5)
    for k, u in enumerate([u0, u0, u2, u2, u2, u5]):
        np.testing.assert_allclose(rec[k, L.REC_U : L.REC_U + 6], u, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(rec[:, L.REC_J], stages.J)
    # without OPT_NEEDS_U_NEW the trigger sees the command of the last update
    np.testing.assert_allclose(stages.sigs[4][L.SIG_U_NEW : L.SIG_U_NEW + 6], u2, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(stages.sigs[0][L.SIG_U_NEW : L.SIG_U_NEW + 6], np.zeros(6))


def test_needs_u_new_computes_the_law_before_the_trigger():
    stages = Stages(J=[-1.0, -1.0, 2.0, -1.0, -1.0, -1.0])
    _, rec, _, _ = _run(stages, needs_u_new=True)
    for k in range(N):
        np.testing.assert_allclose(stages.sigs[k][L.SIG_U_NEW : L.SIG_U_NEW + 6], _law(POSES[k], k), rtol=1e-12)
    np.testing.assert_allclose(rec[4, L.REC_U : L.REC_U + 6], _law(POSES[2], 2), rtol=1e-12)


def test_the_guards_reach_the_firing_rule():
    stages = Stages(J=[1.0, 1.0, 1.0, -1.0, -1.0, -1.0])
    _, _, flags, _ = _run(stages, min_interval=2, max_interval=3)
    assert flags.tolist() == [1, 0, 1, 0, 0, 1]  # 1 too soon; 2 two after 0; heartbeat at 5


def test_actuator_flags_enter_the_record_with_the_update_bit():
    stages = Stages(J=[1.0, -1.0, 1.0, -1.0, 1.0, 1.0], codes=[0, L.FLAG_SPEED, L.FLAG_STROKE, 6, 0, 0])
    _, _, flags, status = _run(stages)
    assert flags.tolist() == [1, 2, 5, 6, 1, 1]
    assert status.tolist() == [L.STATUS_OK, N]


def test_the_applied_input_is_the_actuators_not_the_command():
    stages = Stages(applied_scale=0.5)
    _, rec, _, _ = _run(stages)
    np.testing.assert_array_equal(rec[:, L.REC_U_APPLIED : L.REC_U_APPLIED + 6], 0.5 * rec[:, L.REC_U : L.REC_U + 6])
    np.testing.assert_array_equal(np.array(stages.inputs), 0.5 * rec[:, L.REC_U : L.REC_U + 6])


# ----------------------------------------------------------------------------- measurement


def test_pose_noise_is_measured_not_applied():
    noise = np.zeros((N, L.NOISE_SIZE))
    noise[:, L.NOISE_POSE : L.NOISE_POSE + 6] = np.arange(N * 6).reshape(N, 6) * 1e-5
    noise[:, L.NOISE_LEGS : L.NOISE_LEGS + 6] = 1.0  # read only with leg-length noise
    stages = Stages()
    _, rec, _, _ = _run(stages, noise=noise)
    for k in range(N):
        measured = POSES[k] + noise[k, :6]
        np.testing.assert_array_equal(rec[k, L.REC_POSE_M : L.REC_POSE_M + 6], measured)
        np.testing.assert_array_equal(rec[k, L.REC_POSE : L.REC_POSE + 6], POSES[k])
        np.testing.assert_array_equal(stages.sigs[k][L.SIG_E : L.SIG_E + 6], POSE_D[k] - measured)
        np.testing.assert_allclose(rec[k, L.REC_U : L.REC_U + 6], _law(measured, k), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("mode", [L.TWIST_DIFFERENCE, L.TWIST_FILTERED])
def test_measured_twist_by_difference_and_filter(mode):
    noise = np.zeros((N, L.NOISE_SIZE))
    noise[:, :6] = np.linspace(0.0, 1.0, N * 6).reshape(N, 6) * 1e-4
    stages = Stages()
    alpha = 0.25
    _run(stages, twist=mode, alpha=alpha, noise=noise)
    measured = POSES[:N] + noise[:, :6]
    v = np.zeros(6)
    for k in range(N):
        d = np.zeros(6) if k == 0 else (measured[k] - measured[k - 1]) / TAU
        v = d if mode == L.TWIST_DIFFERENCE or k == 0 else v + alpha * (d - v)
        sig = stages.sigs[k]
        np.testing.assert_allclose(sig[L.SIG_TWIST : L.SIG_TWIST + 6], v, rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(sig[L.SIG_E_DOT : L.SIG_E_DOT + 6], TWIST_D[k] - v, rtol=1e-12, atol=1e-18)


def test_leg_noise_measures_by_forward_kinematics():
    noise = np.zeros((N, L.NOISE_SIZE))
    noise[:, L.NOISE_LEGS : L.NOISE_LEGS + 6] = np.array([1.0, -1.0, 2.0, -2.0, 0.5, 3.0]) * 1e-5
    noise[:, L.NOISE_POSE : L.NOISE_POSE + 6] = 1e-6
    stages = Stages()
    rows, rec, _, status = _run(stages, leg_noise=True, noise=noise, n=3)
    assert rows == 3 and status.tolist() == [L.STATUS_OK, 3]
    for k in range(3):
        fk = PLATFORM.forward_kinematics(LENGTHS[k] + noise[k, 6:])
        assert np.max(np.abs(fk - POSES[k])) > 1e-6  # the noise moved the pose
        np.testing.assert_allclose(rec[k, L.REC_POSE_M : L.REC_POSE_M + 6], fk + 1e-6, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(rec[k, L.REC_POSE : L.REC_POSE + 6], POSES[k])
        np.testing.assert_array_equal(rec[k, L.REC_LENGTHS : L.REC_LENGTHS + 6], LENGTHS[k])


def test_leg_noise_that_forward_kinematics_cannot_follow_stops_the_run():
    noise = np.zeros((N, L.NOISE_SIZE))
    noise[1, L.NOISE_LEGS] = math.nan
    stages = Stages()
    rows, _, _, status = _run(stages, leg_noise=True, noise=noise)
    assert rows == 1 and status.tolist() == [L.STATUS_FK, 1]
    assert len(stages.sigs) == 1


# ----------------------------------------------------------------------------- integral action


@pytest.mark.parametrize("lam_i", [300.0, 1.0])
def test_integral_of_the_error_enters_the_law(lam_i):
    stages = Stages()
    _run(stages, lam_i=lam_i)
    z = np.zeros(6)
    for k in range(N):
        e = POSE_D[k] - POSES[k]
        z = z + TAU * e
        np.testing.assert_allclose(stages.sigs[k][L.SIG_INTEGRAL : L.SIG_INTEGRAL + 6], z, rtol=1e-12)
        np.testing.assert_array_equal(stages.sigs[k][L.SIG_BELIEVED : L.SIG_BELIEVED + 6], 0.0)  # a hold's slot
        u = _law(POSES[k], k, z=z, lam_i=lam_i)
        np.testing.assert_allclose(stages.commands[k], u, rtol=1e-12, atol=1e-15)


def test_the_integral_is_held_after_a_saturated_period():
    lam_i = 300.0
    # windup after k = 0 and k = 3; bit 8 (no limit) and the update bit are not windup
    codes = [L.FLAG_SPEED, 8, 0, L.FLAG_STROKE, L.FLAG_UPDATED, 0]
    stages = Stages(codes=codes)
    _run(stages, lam_i=lam_i)
    z = np.zeros(6)
    for k in range(N):
        if not (k > 0 and codes[k - 1] & (L.FLAG_SPEED | L.FLAG_STROKE)):
            z = z + TAU * (POSE_D[k] - POSES[k])
        np.testing.assert_allclose(stages.sigs[k][L.SIG_INTEGRAL : L.SIG_INTEGRAL + 6], z, rtol=1e-12)


def test_trigger_new_sees_the_twist_of_the_command_just_computed():
    lam_i = 300.0
    stages = Stages()
    _run(stages, trigger_new=True, lam_i=lam_i)
    z = np.zeros(6)
    for k in range(N):
        e = POSE_D[k] - POSES[k]
        z = z + TAU * e
        sig = stages.sigs[k]
        np.testing.assert_allclose(sig[L.SIG_E_DOT : L.SIG_E_DOT + 6], -LAM * e - lam_i * z, rtol=1e-12)
        np.testing.assert_array_equal(sig[L.SIG_TWIST : L.SIG_TWIST + 6], TWISTS[k])  # left as measured
        np.testing.assert_array_equal(sig[L.SIG_POSE : L.SIG_POSE + 6], POSES[k])
        np.testing.assert_allclose(sig[L.SIG_U_NEW : L.SIG_U_NEW + 6], _law(POSES[k], k, z=z, lam_i=lam_i), rtol=1e-12)


# ----------------------------------------------------------------------------- the estimator stage


def test_the_estimate_replaces_the_measurement():
    estimate = POSES[:N] + 2e-4
    stages = Stages(estimate=estimate)
    _, rec, _, _ = _run(stages, estimator=True)
    assert len(stages.est_sigs) == N
    for k in range(N):
        np.testing.assert_array_equal(stages.est_sigs[k][L.SIG_POSE : L.SIG_POSE + 6], POSES[k])
        np.testing.assert_array_equal(stages.sigs[k][L.SIG_POSE : L.SIG_POSE + 6], estimate[k])
        np.testing.assert_allclose(rec[k, L.REC_U : L.REC_U + 6], _law(estimate[k], k), rtol=1e-12, atol=1e-15)
        np.testing.assert_array_equal(rec[k, L.REC_POSE_M : L.REC_POSE_M + 6], POSES[k])  # as measured


# ----------------------------------------------------------------------------- stops


def test_a_failing_estimator_stops_before_the_trigger():
    stages = Stages(est_codes=[0, 0, 9, 0, 0, 0])
    rows, _, _, status = _run(stages, estimator=True)
    assert rows == 2 and status.tolist() == [9, 2] and len(stages.sigs) == 2


def test_a_non_finite_J_stops_the_run_at_its_sample():
    stages = Stages(J=[1.0, 1.0, 1.0, math.nan, 1.0, 1.0])
    rows, rec, _, status = _run(stages)
    assert rows == 3 and status.tolist() == [L.STATUS_TRIGGER, 3]
    assert math.isnan(rec[3, L.REC_J]) and len(stages.commands) == 3
    stages = Stages(J=[1.0, -math.inf, 1.0, 1.0, 1.0, 1.0])
    assert _run(stages)[3].tolist() == [L.STATUS_TRIGGER, 1]


def test_an_actuator_failure_stops_the_run():
    stages = Stages(codes=[0, 0, -1, 0, 0, 0])
    rows, _, flags, status = _run(stages)
    assert rows == 2 and status.tolist() == [L.STATUS_ACTUATOR, 2] and len(stages.inputs) == 2
    assert flags[2] == L.FLAG_UPDATED  # a failure code sets no flag bits


def test_a_non_finite_command_stops_the_run():
    stages = Stages(applied_scale=math.inf)
    rows, _, _, status = _run(stages)
    assert rows == 0 and status.tolist() == [L.STATUS_NONFINITE, 0] and stages.inputs == []
    stages = Stages(applied_scale=math.nan)
    assert _run(stages)[3].tolist() == [L.STATUS_NONFINITE, 0]
    stages = Stages(applied_scale=math.nan, codes=[L.FLAG_SPEED] * N)  # a flag is not a failure of the actuator
    assert _run(stages)[3].tolist() == [L.STATUS_NONFINITE, 0]


def test_a_stage_that_raises_leaves_its_sample_in_the_status():
    class Raising(Stages):
        def plant(self, params, state, k, u, tau, out):
            if k == 3:
                raise RuntimeError("plant failed")
            return super().plant(params, state, k, u, tau, out)

    status = np.full(2, -1, dtype=np.int64)
    stages = Raising()
    with pytest.raises(RuntimeError, match="plant failed"):
        _run(stages, status=status)
    assert status[1] == 3  # the samples before it are complete


def test_a_plant_failure_keeps_its_row():
    stages = Stages(plant_codes=[0, 0, 0, 0, L.STATUS_STROKE, 0])
    rows, _, _, status = _run(stages)
    assert rows == 5 and status.tolist() == [L.STATUS_STROKE, 4] and len(stages.inputs) == 5


def test_every_status_but_zero_stops_the_run():
    # 0 is success; any other code, a negative one too, stops the loop and is reported as given
    rows, _, _, status = _run(Stages(plant_codes=[0, -1, 0, 0, 0, 0]))
    assert rows == 2 and status.tolist() == [-1, 1]
    rows, _, _, status = _run(Stages(est_codes=[0, 0, -3, 0, 0, 0]), estimator=True)
    assert rows == 2 and status.tolist() == [-3, 2]
