"""The adaptive plant and the continuous-time kernels (``_core/ivp.py``) called directly.

The mutation target of ``_core/ivp.py`` (``mutation/core_ivp.toml``).  The plant ``pose-rk45`` is
scipy's RK45 restarted every period, so ``scipy.integrate.solve_ivp`` is the reference: the same
state to rounding and the same number of steps, rejections and evaluations.  The path's interpolant
is exact on a cubic; the right-hand side, the law, the trigger's signals and the recorded rows are
worked out with the public kinematics.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import etzd
from etzd._core import ivp
from etzd._core import layout as L
from etzd._core.jit import ensure_compiled
from etzd.stages import trigger_kernel

PLATFORM = etzd.StewartPlatform.default()
POSE0 = np.array([0.004, -0.003, 0.006, 0.05, -0.04, 0.03])
LAM = 20.0
TAU = 0.01


def _plant(pose0, u, kind, k, tau, rtol, atol):
    params = np.concatenate([PLATFORM.model, [kind, rtol, atol]])
    state = np.zeros(L.IVP_STATE_SIZE)
    state[L.PST_POSE : L.PST_POSE + 6] = pose0
    state[L.PST_LENGTHS : L.PST_LENGTHS + 6] = PLATFORM.leg_lengths(pose0)
    out = np.zeros(L.OUT_SIZE)
    status = ivp.rk45_plant(params, state, k, np.array(u, dtype=float), tau, out)
    return status, out, state


def _scipy(pose0, u, name, k, tau, rtol, atol):
    def rate(t, y):
        return np.linalg.solve(PLATFORM.jacobian(y, kind=name), u)

    return solve_ivp(rate, (k * tau, k * tau + tau), pose0, method="RK45", rtol=rtol, atol=atol)


@pytest.mark.parametrize(
    ("kind", "name", "rtol", "atol", "tau", "speed"),
    [
        (L.KIND_PAPER, "paper", 1e-3, 1e-6, 5e-4, 0.05),
        (L.KIND_EXACT, "exact", 1e-9, 1e-12, 0.25, 0.3),  # many steps, with rejections
        (L.KIND_EXACT, "exact", 1e-6, 1e-9, 0.05, 0.2),
    ],
)
def test_rk45_period_is_solve_ivp(kind, name, rtol, atol, tau, speed):
    u = speed * np.array([0.3, -0.5, 0.8, -0.2, 0.6, -0.9])
    k = 3
    status, out, state = _plant(POSE0, u, kind, k, tau, rtol, atol)
    assert status == L.STATUS_OK
    sol = _scipy(POSE0, u, name, k, tau, rtol, atol)
    pose = sol.y[:, -1]
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], pose, rtol=0, atol=1e-13)
    np.testing.assert_allclose(state[L.PST_POSE : L.PST_POSE + 6], pose, rtol=0, atol=1e-13)
    np.testing.assert_allclose(out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6], PLATFORM.leg_lengths(pose), atol=1e-13)
    twist = np.linalg.solve(PLATFORM.jacobian(pose, kind=name), u)
    np.testing.assert_allclose(out[L.OUT_TWIST : L.OUT_TWIST + 6], twist, rtol=1e-10, atol=1e-14)
    accepted = sol.t.size - 1
    steps, rejected, nfev = state[L.IVP_STEPS : L.IVP_STEPS + 3]
    assert nfev == sol.nfev
    assert steps == accepted
    assert rejected == (sol.nfev - 2 - 6 * accepted) / 6


def _scipy_initial_step(pose0, u, name, rtol, atol):
    """``(h0, d1, d2)`` of scipy's ``select_initial_step`` (Hairer, Norsett & Wanner II.4), written out."""
    scale = atol + np.abs(pose0) * rtol
    rate = lambda y: np.linalg.solve(PLATFORM.jacobian(y, kind=name), u)  # noqa: E731
    f0 = rate(pose0)
    d0, d1 = np.linalg.norm(pose0 / scale) / 6**0.5, np.linalg.norm(f0 / scale) / 6**0.5
    h0 = 0.01 * d0 / d1
    d2 = np.linalg.norm((rate(pose0 + h0 * f0) - f0) / scale) / 6**0.5 / h0
    return h0, d1, d2


@pytest.mark.parametrize(
    ("speed", "atol", "by_d2", "steps", "rejected"),
    [
        (1.0, 1e-9, True, 2, 0),  # the first step is (0.01 / d2)^(1/5), below 100 h0 and the period
        (3.0, 1e-6, False, 3, 1),  # the second step is rejected, as scipy's is
    ],
    ids=["fast-start", "rejected-step"],
)
def test_a_fast_rotation_is_solve_ivps_step_by_step(speed, atol, by_d2, steps, rejected):
    u, tau, rtol = speed * np.array([0.3, -0.5, 0.8, -0.2, 0.6, -0.9]), 0.05, 1e-6
    h0, d1, d2 = _scipy_initial_step(POSE0, u, "paper", rtol, atol)
    assert d2 > d1  # the rate changes faster than it is large
    assert ((0.01 / d2) ** 0.2 < min(100 * h0, tau)) == by_d2  # whether the rule's d2 sets the first step
    status, out, state = _plant(POSE0, u, L.KIND_PAPER, 0, tau, rtol, atol)
    assert status == L.STATUS_OK
    sol = _scipy(POSE0, u, "paper", 0, tau, rtol, atol)
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], sol.y[:, -1], rtol=0, atol=1e-13)
    assert state[L.IVP_STEPS] == sol.t.size - 1 == steps
    assert state[L.IVP_NFEV] == sol.nfev == 2 + 6 * (steps + rejected)  # f(r_k), the initial step's, six per try
    assert state[L.IVP_REJECTED] == rejected


def test_a_zero_input_stays_in_steps_growing_tenfold():
    status, out, state = _plant(POSE0, np.zeros(6), L.KIND_EXACT, 0, TAU, 1e-3, 1e-6)
    assert status == L.STATUS_OK
    np.testing.assert_array_equal(out[L.OUT_POSE : L.OUT_POSE + 6], POSE0)
    # f = 0: scipy's initial step is 1e-6, and a zero error grows it tenfold: 1e-6 ... 1e-3, then the rest
    assert state[L.IVP_STEPS] == 5 and state[L.IVP_REJECTED] == 0 and state[L.IVP_NFEV] == 1 + 1 + 5 * 6


def test_the_tableau_is_scipys():
    from scipy.integrate import RK45

    for ours, scipys in ((ivp.RK45_C, RK45.C), (ivp.RK45_A, RK45.A), (ivp.RK45_B, RK45.B), (ivp.RK45_E, RK45.E)):
        np.testing.assert_array_equal(ours, scipys)
    assert ivp.ERROR_ORDER == RK45.error_estimator_order
    assert (ivp.SAFETY, ivp.MIN_FACTOR, ivp.MAX_FACTOR) == (0.9, 0.2, 10.0)  # scipy's step control


def test_step_factor_and_initial_step():
    assert ivp._step_factor(0.0) == ivp.MAX_FACTOR
    assert ivp._step_factor(1.0) == pytest.approx(0.9)
    assert ivp._step_factor(32.0) == pytest.approx(0.9 / 2.0)
    assert ivp._step_factor(1 / 32) == pytest.approx(0.9 * 2.0)


def test_failures_of_the_period():
    gimbal = np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0])
    assert _plant(gimbal, np.ones(6), L.KIND_EXACT, 0, TAU, 1e-3, 1e-6)[0] == L.STATUS_SINGULAR
    assert _plant(POSE0, np.full(6, np.nan), L.KIND_EXACT, 0, TAU, 1e-3, 1e-6)[0] != L.STATUS_OK


# ----------------------------------------------------------------------------- the desired path


def _grid(times, f, df):
    grid = np.zeros((len(times), L.GRID_SIZE))
    grid[:, L.GRID_T] = times
    for j, t in enumerate(times):
        grid[j, L.GRID_POSE : L.GRID_POSE + 6] = f(t)
        grid[j, L.GRID_TWIST : L.GRID_TWIST + 6] = df(t)
    return grid


C = np.array([[0.1, -0.2, 0.3, 0.05, -0.4, 0.7], [1.0, 0.5, -0.5, 2.0, 0.0, -1.0], [0.2, -3.0, 1.0, 0.0, 4.0, 2.0],
              [-5.0, 1.0, 2.0, 3.0, -1.0, 0.5]])  # fmt: skip


def _cubic(t):
    return C[0] + C[1] * t + C[2] * t**2 + C[3] * t**3


def _cubic_rate(t):
    return C[1] + 2 * C[2] * t + 3 * C[3] * t**2


def test_the_hermite_interpolant_is_exact_on_a_cubic():
    times = np.arange(6) * 0.1 + 0.2
    grid = _grid(times, _cubic, _cubic_rate)
    pose, twist = np.zeros(6), np.zeros(6)
    for t in (0.2, 0.2137, 0.29, 0.3, 0.4 + 1e-12, 0.555, 0.7, 0.1, 0.75):  # before and after extrapolate
        ivp.desired_into(grid, t, pose, twist)
        np.testing.assert_allclose(pose, _cubic(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(twist, _cubic_rate(t), rtol=0, atol=1e-10)


def test_a_one_point_grid_is_constant():
    grid = _grid([0.0], _cubic, _cubic_rate)
    pose, twist = np.zeros(6), np.zeros(6)
    ivp.desired_into(grid, 5.0, pose, twist)
    np.testing.assert_array_equal(pose, C[0])
    np.testing.assert_array_equal(twist, C[1])


def test_an_uneven_grid_finds_its_interval():
    times = np.array([0.0, 0.1, 0.15, 0.4, 0.41, 1.0])  # the index guess from the first spacing is off
    grid = _grid(times, _cubic, _cubic_rate)
    pose, twist = np.zeros(6), np.zeros(6)
    for t in (0.05, 0.12, 0.3, 0.405, 0.9, 0.41, 0.15):
        ivp.desired_into(grid, t, pose, twist)
        np.testing.assert_allclose(pose, _cubic(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(twist, _cubic_rate(t), rtol=0, atol=1e-10)


# ----------------------------------------------------------------------------- right-hand side, law, trigger

R_D = lambda t: np.array([0.01, -0.02, 0.015, 0.03, -0.02, 0.01]) * (1 + t)  # noqa: E731
R_D_DOT = lambda t: np.array([0.01, -0.02, 0.015, 0.03, -0.02, 0.01])  # noqa: E731
GRID = _grid(np.arange(5) * TAU, R_D, R_D_DOT)


def _ctx(plant=L.CT_PLANT_POSE, kind=L.KIND_PAPER, law=False, u=None, guess=POSE0):
    ctx = np.zeros(L.CT_SIZE)
    ctx[: L.MODEL_SIZE] = PLATFORM.model
    ctx[L.CT_PLANT], ctx[L.CT_KIND] = plant, kind
    ctx[L.CT_TWIST_KIND] = kind if plant == L.CT_PLANT_POSE else L.KIND_EXACT
    ctx[L.CT_LAMBDA], ctx[L.CT_LAW], ctx[L.CT_TAU] = LAM, law, TAU
    ctx[L.CT_U : L.CT_U + 6] = [0.01, -0.02, 0.03, -0.01, 0.02, -0.03] if u is None else u
    ctx[L.CT_GUESS : L.CT_GUESS + 6] = guess
    ctx[L.CT_STATUS] = 9.0
    return ctx


def _u_law(pose, t, kind):
    return PLATFORM.jacobian(pose, kind=kind) @ (R_D_DOT(t) + LAM * (R_D(t) - pose))


@pytest.mark.parametrize(("kind", "name"), [(L.KIND_PAPER, "paper"), (L.KIND_EXACT, "exact")])
def test_the_pose_plants_rate_is_the_held_input_through_A(kind, name):
    ctx = _ctx(kind=kind)
    u = ctx[L.CT_U : L.CT_U + 6].copy()
    f = ivp.rhs(0.013, POSE0, ctx, GRID, np.zeros((6, 6, 6)))
    np.testing.assert_allclose(f, np.linalg.solve(PLATFORM.jacobian(POSE0, kind=name), u))
    np.testing.assert_array_equal(ctx[L.CT_U : L.CT_U + 6], u)  # held: no law without the law's flag
    assert ctx[L.CT_STATUS] == 0.0


def test_the_legs_plants_rate_is_the_held_input():
    ctx = _ctx(plant=L.CT_PLANT_LEGS)
    f = ivp.rhs(0.0, PLATFORM.leg_lengths(POSE0), ctx, GRID, np.zeros((6, 6, 6)))
    np.testing.assert_array_equal(f, ctx[L.CT_U : L.CT_U + 6])


@pytest.mark.parametrize("plant", [L.CT_PLANT_POSE, L.CT_PLANT_LEGS])
def test_continuous_zd_computes_the_law_inside_the_rate(plant):
    ctx = _ctx(plant=plant, kind=L.KIND_EXACT, law=True, guess=np.zeros(6))
    y = POSE0 if plant == L.CT_PLANT_POSE else PLATFORM.leg_lengths(POSE0)
    t = 0.017
    f = ivp.rhs(t, y, ctx, GRID, np.zeros((6, 6, 6)))
    u = _u_law(POSE0, t, "exact")
    np.testing.assert_allclose(ctx[L.CT_U : L.CT_U + 6], u, rtol=1e-9, atol=1e-15)
    expected = np.linalg.solve(PLATFORM.jacobian(POSE0, kind="exact"), u) if plant == L.CT_PLANT_POSE else u
    np.testing.assert_allclose(f, expected, rtol=1e-9, atol=1e-15)
    assert ctx[L.CT_STATUS] == 0.0
    if plant == L.CT_PLANT_LEGS:  # the forward kinematics' warm start follows the pose
        np.testing.assert_allclose(ctx[L.CT_GUESS : L.CT_GUESS + 6], POSE0, rtol=0, atol=1e-12)


def test_command_into_is_the_law_at_the_state():
    ctx = _ctx(kind=L.KIND_PAPER)
    assert ivp.command_into(0.02, POSE0, ctx, GRID, np.zeros((6, 6, 6))) == L.STATUS_OK
    np.testing.assert_allclose(ctx[L.CT_U : L.CT_U + 6], _u_law(POSE0, 0.02, "paper"), rtol=1e-12, atol=1e-16)
    assert ctx[L.CT_STATUS] == 0.0


def test_failures_reach_the_status():
    work = np.zeros((6, 6, 6))
    ctx = _ctx(plant=L.CT_PLANT_LEGS, law=True)
    ivp.rhs(0.0, np.full(6, np.nan), ctx, GRID, work)  # no pose has these lengths
    assert ctx[L.CT_STATUS] == L.STATUS_FK
    ctx = _ctx(plant=L.CT_PLANT_POSE, kind=L.KIND_EXACT)
    ivp.rhs(0.0, np.array([0.0, 0.0, 0.0, 0.0, math.pi / 2, 0.0]), ctx, GRID, work)
    assert ctx[L.CT_STATUS] == L.STATUS_SINGULAR
    ctx = _ctx()
    assert ivp.command_into(0.0, np.full(6, np.nan), ctx, GRID, work) == L.STATUS_NONFINITE
    assert ctx[L.CT_STATUS] == L.STATUS_NONFINITE


@trigger_kernel
def _spy(params, state, k, sig):
    """Keeps the ``k`` it saw in ``state[k % 4]``; ``J`` from ``e_0`` and ``k``."""
    state[k % 4] = k
    return sig[L.SIG_E] * 1000.0 + k


TRIGGER_VALUE = ensure_compiled(ivp.trigger_value)  # typed for a call from Python (the kernel a first-class function)
ROWS_INTO = ensure_compiled(ivp.rows_into)


def _rule():
    return (np.zeros(1), np.full(4, -1.0), np.zeros(L.SIG_SIZE))


@pytest.mark.parametrize("plant", [L.CT_PLANT_POSE, L.CT_PLANT_LEGS])
def test_the_trigger_sees_the_sampled_loops_signals(plant):
    ctx = _ctx(plant=plant, kind=L.KIND_PAPER, guess=np.zeros(6))
    y = POSE0 if plant == L.CT_PLANT_POSE else PLATFORM.leg_lengths(POSE0)
    rule = _rule()
    t = 0.0371
    J = TRIGGER_VALUE(t, y, ctx, GRID, np.zeros((6, 6, 6)), _spy, rule)
    sig = rule[2]
    assert rule[1].tolist() == [-1.0, -1.0, -1.0, 3.0] and ctx[L.CT_STATUS] == 0.0  # k = floor(t / tau)
    u = ctx[L.CT_U : L.CT_U + 6]
    twist = np.linalg.solve(PLATFORM.jacobian(POSE0, kind="paper" if plant == L.CT_PLANT_POSE else "exact"), u)
    np.testing.assert_allclose(sig[L.SIG_POSE : L.SIG_POSE + 6], POSE0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sig[L.SIG_E : L.SIG_E + 6], R_D(t) - POSE0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(sig[L.SIG_TWIST : L.SIG_TWIST + 6], twist, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(sig[L.SIG_E_DOT : L.SIG_E_DOT + 6], R_D_DOT(t) - twist, rtol=1e-9, atol=1e-14)
    np.testing.assert_array_equal(sig[L.SIG_U_HELD : L.SIG_U_HELD + 6], u)
    np.testing.assert_allclose(sig[L.SIG_LENGTHS : L.SIG_LENGTHS + 6], PLATFORM.leg_lengths(POSE0), atol=1e-12)
    np.testing.assert_allclose(sig[L.SIG_POSE_D : L.SIG_POSE_D + 6], R_D(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sig[L.SIG_TWIST_D : L.SIG_TWIST_D + 6], R_D_DOT(t), rtol=0, atol=1e-12)
    assert sig[L.SIG_T] == t and sig[L.SIG_TAU] == TAU
    assert J == pytest.approx((R_D(t)[0] - POSE0[0]) * 1000.0 + 3, abs=1e-9)


def test_rows_are_measured_with_the_input_before_each_decision():
    ctx = _ctx(kind=L.KIND_EXACT)
    times = np.array([0.0, 0.01, 0.02])
    states = np.array([POSE0, POSE0 * 0.5, POSE0 * 0.25])
    u_before = np.array([[0.01] * 6, [0.02] * 6, [-0.01] * 6])
    poses, lengths, J = np.zeros((3, 6)), np.zeros((3, 6)), np.zeros(3)
    rule = _rule()
    rows = ROWS_INTO(times, states, u_before, ctx, GRID, np.zeros((6, 6, 6)), poses, lengths, J, _spy, rule)
    assert rows == 3 and ctx[L.CT_STATUS] == 0.0
    np.testing.assert_array_equal(poses, states)
    np.testing.assert_allclose(lengths, PLATFORM.leg_lengths(states), rtol=0, atol=1e-12)
    assert rule[1].tolist() == [0.0, 1.0, 2.0, -1.0]
    np.testing.assert_array_equal(rule[2][L.SIG_U_HELD : L.SIG_U_HELD + 6], u_before[2])  # the last row's
    for m in range(3):
        assert J[m] == pytest.approx((R_D(times[m])[0] - states[m, 0]) * 1000.0 + m, abs=1e-9)
    states[1, 4] = math.pi / 2
    rows = ROWS_INTO(times, states, u_before, ctx, GRID, np.zeros((6, 6, 6)), poses, lengths, J, _spy, rule)
    assert rows == 1 and ctx[L.CT_STATUS] == L.STATUS_SINGULAR


def test_the_interpolant_is_scipys_cubic_hermite_spline_on_an_uneven_grid():
    from scipy.interpolate import CubicHermiteSpline

    times = np.array([0.0, 0.1, 0.15, 0.4, 0.41, 1.0])
    rng = np.random.default_rng(4)
    values, slopes = rng.normal(size=(6, 6)), rng.normal(size=(6, 6))
    grid = np.zeros((6, L.GRID_SIZE))
    grid[:, L.GRID_T], grid[:, L.GRID_POSE : L.GRID_POSE + 6], grid[:, L.GRID_TWIST : L.GRID_TWIST + 6] = (
        times,
        values,
        slopes,
    )
    spline = CubicHermiteSpline(times, values, slopes)
    pose, twist = np.zeros(6), np.zeros(6)
    for t in (0.05, 0.12, 0.3, 0.399, 0.405, 0.9, 0.41, 0.15):
        ivp.desired_into(grid, t, pose, twist)
        np.testing.assert_allclose(pose, spline(t), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(twist, spline(t, 1), rtol=1e-10, atol=1e-10)


def test_a_zero_input_period_ending_within_the_fourth_step_takes_five():
    # steps 1e-6, 1e-5, 1e-4, 1e-3 end at 1.111e-3, before the period's end: a fifth step ends it, as scipy's does
    tau = 1.1115e-3
    status, out, state = _plant(POSE0, np.zeros(6), L.KIND_EXACT, 0, tau, 1e-3, 1e-6)
    assert status == L.STATUS_OK
    sol = _scipy(POSE0, np.zeros(6), "exact", 0, tau, 1e-3, 1e-6)
    np.testing.assert_allclose(np.diff(sol.t)[:4], [1e-6, 1e-5, 1e-4, 1e-3], rtol=1e-12)
    assert state[L.IVP_STEPS] == sol.t.size - 1 == 5 and state[L.IVP_NFEV] == sol.nfev == 1 + 1 + 5 * 6


def test_a_start_near_home_takes_scipys_initial_step():
    pose0, u, rtol, atol, tau = 0.01 * POSE0, 0.05 * np.array([0.3, -0.5, 0.8, -0.2, 0.6, -0.9]), 1e-3, 1e-3, 5e-4
    d0 = np.linalg.norm(pose0 / (atol + np.abs(pose0) * rtol)) / 6**0.5
    h0, d1, _ = _scipy_initial_step(pose0, u, "exact", rtol, atol)
    assert 1e-5 <= d0 < 1.0 and d1 >= 1e-5 and 100 * h0 > tau  # scipy's h0 = 0.01 d0 / d1: one step of the period
    status, out, state = _plant(pose0, u, L.KIND_EXACT, 0, tau, rtol, atol)
    assert status == L.STATUS_OK
    sol = _scipy(pose0, u, "exact", 0, tau, rtol, atol)
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], sol.y[:, -1], rtol=0, atol=1e-13)
    assert state[L.IVP_STEPS] == sol.t.size - 1 == 1 and state[L.IVP_NFEV] == sol.nfev == 8


def test_the_law_leaves_no_stale_factors_for_the_trigger():
    # the law writes A(r) and the leg lengths at its pose into the scratch the trigger's factors were cached with
    ctx, work, rule = _ctx(kind=L.KIND_EXACT), np.zeros((6, 6, 6)), _rule()
    other = POSE0 * 0.5
    TRIGGER_VALUE(0.02, POSE0, ctx, GRID, work, _spy, rule)  # factors at POSE0
    assert ivp.command_into(0.02, other, ctx, GRID, work) == L.STATUS_OK  # the law at another pose
    twist = np.linalg.solve(PLATFORM.jacobian(POSE0, kind="exact"), ctx[L.CT_U : L.CT_U + 6])
    for _ in range(2):  # the second at the same pose reuses the factors: the first left them intact
        TRIGGER_VALUE(0.02, POSE0, ctx, GRID, work, _spy, rule)
        sig = rule[2]
        np.testing.assert_allclose(sig[L.SIG_LENGTHS : L.SIG_LENGTHS + 6], PLATFORM.leg_lengths(POSE0), atol=1e-12)
        np.testing.assert_allclose(sig[L.SIG_TWIST : L.SIG_TWIST + 6], twist, rtol=1e-9, atol=1e-14)


def test_a_grid_whose_first_spacing_is_the_longest_walks_forward():
    from scipy.interpolate import CubicHermiteSpline

    times = np.array([0.0, 0.5, 0.6, 0.7, 0.8, 0.9])  # the guess from the first spacing is low: the walk goes up
    rng = np.random.default_rng(5)
    values, slopes = rng.normal(size=(6, 6)), rng.normal(size=(6, 6))
    grid = np.zeros((6, L.GRID_SIZE))
    grid[:, L.GRID_T] = times
    grid[:, L.GRID_POSE : L.GRID_POSE + 6], grid[:, L.GRID_TWIST : L.GRID_TWIST + 6] = values, slopes
    spline = CubicHermiteSpline(times, values, slopes)
    pose, twist = np.zeros(6), np.zeros(6)
    for t in (0.55, 0.65, 0.75, 0.85, 0.7, 0.25, -0.1, -0.6):  # and before the start: the first interval's cubic
        ivp.desired_into(grid, t, pose, twist)
        np.testing.assert_allclose(pose, spline(t), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(twist, spline(t, 1), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize(
    ("pose0", "scale"),
    [(np.zeros(6), 0.05), (POSE0, 1e-12), (POSE0, 1e-6)],
    # d0 = 0 (scipy's h0 = 1e-6); d1 < 1e-5 with d2 < 1e-15 but d1 > 1e-15; 1e-5 < d1 < 1 (h0 = 0.01 d0 / d1)
    ids=["at-home", "tiny-input", "slow-input"],
)
def test_a_start_at_home_or_a_tiny_input_is_solve_ivps_step_by_step(pose0, scale):
    u, rtol, atol, tau = scale * np.array([0.3, -0.5, 0.8, -0.2, 0.6, -0.9]), 1e-3, 1e-6, TAU
    status, out, state = _plant(pose0, u, L.KIND_EXACT, 0, tau, rtol, atol)
    assert status == L.STATUS_OK
    sol = _scipy(pose0, u, "exact", 0, tau, rtol, atol)
    np.testing.assert_allclose(out[L.OUT_POSE : L.OUT_POSE + 6], sol.y[:, -1], rtol=0, atol=1e-13)
    assert state[L.IVP_STEPS] == sol.t.size - 1 and state[L.IVP_NFEV] == sol.nfev
    assert state[L.IVP_REJECTED] == (sol.nfev - 2 - 6 * (sol.t.size - 1)) / 6


def test_a_forward_kinematics_failure_of_the_law_and_a_stroke_failure_of_the_period():
    ctx = _ctx(plant=L.CT_PLANT_LEGS)
    assert ivp.command_into(0.0, np.full(6, np.nan), ctx, GRID, np.zeros((6, 6, 6))) == L.STATUS_FK
    assert ctx[L.CT_STATUS] == L.STATUS_FK
    far = np.array([0.0, 0.0, 0.4, 0.0, 0.0, 0.0])  # 0.4 m up: every leg beyond its stroke
    lengths = PLATFORM.leg_lengths(far)
    assert np.all(lengths > PLATFORM.model[L.OFF_LMAX : L.OFF_LMAX + 6])
    status, _, _ = _plant(far, 1e-3 * np.ones(6), L.KIND_EXACT, 0, TAU, 1e-3, 1e-6)
    assert status == L.STATUS_STROKE


def test_a_300_point_grid_at_its_last_time():
    grid = _grid(np.arange(300) * 0.01, _cubic, _cubic_rate)  # indices beyond 256: not Python's cached ints
    pose, twist = np.zeros(6), np.zeros(6)
    for t in (2.99, 3.5, 1.234):
        ivp.desired_into(grid, t, pose, twist)
        np.testing.assert_allclose(pose, _cubic(t), rtol=1e-9)  # values of up to 200: rounding near 1e-11


def test_a_nan_input_fails_at_the_initial_steps_trial_evaluation():
    status, _, state = _plant(POSE0, np.full(6, np.nan), L.KIND_EXACT, 0, TAU, 1e-3, 1e-6)
    # f(r_k) is NaN, so is h0 and the trial pose r_k + h0 f: singular there, before any step is tried
    assert status == L.STATUS_SINGULAR
    assert state[L.IVP_NFEV] == 2 and state[L.IVP_STEPS] == 0 and state[L.IVP_REJECTED] == 0
