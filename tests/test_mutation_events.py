"""The compiled continuous-time run (``_core/events.py``) against ``solve_ivp`` itself, on short runs.

The mutation target of ``_core/events.py`` (``mutation/core_events.toml``).  The compiled run is
scipy's algorithm (RK45, terminal upward events by Brent's method on the dense output, ``t_eval``):
the reference is the same run through ``scipy.integrate.solve_ivp`` (``integrator="scipy"``), which
must give the same updates at the same times and the same states to rounding.  The tests run cheapest
first: under ``-x`` a mutant costs the tests up to the first that fails.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import RK45, solve_ivp
from scipy.optimize import brentq

import etzd
from etzd import defaults, tasks
from etzd._continuous_run import _context, _Record, _run_events, _run_law, _Stop, _System
from etzd._core import events as E
from etzd._core import layout as L
from etzd._core.jit import ensure_compiled
from etzd.continuous import _grid, _run_compiled

PLATFORM = etzd.StewartPlatform.default()
EPS = np.finfo(np.float64).eps
TAU = defaults.TAU
N = 40


OFFSET = np.array([2e-4, -1e-4, 1.5e-4, 1e-3, -2e-3, 1e-3])


def _setup(controller, plant=L.CT_PLANT_POSE, kind=L.KIND_PAPER, n=N, task="rhomboid", offset=OFFSET):
    task = tasks.get(task) if isinstance(task, str) else task
    pose_d, twist_d = task.sample(np.arange(n) * TAU)
    pose0 = pose_d[0] + offset  # off the path: errors to zero
    controller.reset()
    trigger = controller.trigger
    rule = (np.ascontiguousarray(trigger.params, float), controller.state, np.zeros(L.SIG_SIZE))
    ctx = _context(PLATFORM, plant, kind, controller, pose0, TAU)
    system = _System(ctx, _grid(task, TAU, n, pose_d, twist_d), ensure_compiled(trigger.kernel_function), rule)
    y0 = pose0.copy() if plant == L.CT_PLANT_POSE else PLATFORM.leg_lengths(pose0)
    return system, y0, _Record(np.arange(n) * TAU)


OPTS = {"rtol": 1e-6, "atol": 1e-9, "max_step": np.inf}


def _both(make, law=False, min_dwell=0.0, opts=OPTS, n=N, **setup):
    system, y0, compiled = _setup(make(), n=n, **setup)
    _run_compiled(system, y0, compiled, opts, min_dwell, law)
    system, y0, reference = _setup(make(), n=n, **setup)
    if law:
        _run_law(system, y0, reference, dict(opts))
    else:
        _run_events(system, y0, reference, dict(opts), min_dwell, 64)
    return compiled, reference


def _same(compiled, reference, n=N):
    assert compiled.rows == reference.rows == n
    np.testing.assert_allclose(compiled.event_times, reference.event_times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(compiled.states, reference.states, rtol=0, atol=1e-12)
    np.testing.assert_allclose(compiled.u_before, reference.u_before, rtol=0, atol=1e-12)
    np.testing.assert_allclose(compiled.u_after, reference.u_after, rtol=0, atol=1e-12)


def test_the_failures_of_the_integration_have_codes_of_their_own():
    codes = {E.STATUS_STEP, E.STATUS_ZENO, E.STATUS_ROOT}
    layout = {getattr(L, name) for name in dir(L) if name.startswith("STATUS_") and name != "STATUS_MESSAGES"}
    assert len(codes) == 3 and codes.isdisjoint(layout)


def test_the_dense_output_is_scipys():
    np.testing.assert_array_equal(E.RK45_P, RK45.P)
    K = np.random.default_rng(2).normal(size=(7, 6))
    Q = np.zeros((6, 4))
    E._dense_coefficients(K, Q)
    np.testing.assert_allclose(Q, K.T @ E.RK45_P, rtol=1e-14, atol=1e-15)
    y_old, out = np.arange(6.0), np.zeros(6)
    t_old, h = 0.5, 0.01
    for x in (0.0, 0.3, 1.0):
        E._dense(Q, y_old, t_old, h, t_old + x * h, out)
        np.testing.assert_allclose(out, y_old + h * Q @ np.array([x, x**2, x**3, x**4]), rtol=1e-14, atol=1e-15)


BRENT_CASES = {
    "cubic": (lambda t: t**3 - 0.2, 0.0, 1.0),
    "steep": (lambda t: math.tanh(40.0 * (t - 0.731)), 0.0, 1.0),
    "flat": (lambda t: t**9 - 1e-4, 0.0, 1.0),
    "fifth power": (lambda t: t**5 - 0.5, 0.0, 1.0),  # an interpolation step between 3 and 4 half-brackets
    "square root": (lambda t: math.copysign(math.sqrt(abs(t - 0.9)), t - 0.9), 0.0, 1.0),  # ends in steps of -delta
    "downward": (lambda t: 0.4 - t * math.exp(t), 0.0, 1.0),
    "linear": (lambda t: 1e-3 * (t - 0.25), 0.0, 1.0),
    "hit": (lambda t: t - 0.5, 0.0, 1.0),
    "narrow": (lambda t: math.sin(t) - 0.3, 0.3046, 0.3047),
    "away from zero": (lambda t: math.expm1(5.0 * (t - 1.3)), 1.0, 2.0),  # a step xcur - xpre unlike xcur + xpre
    "zero at the start": (lambda t: t - 0.2, 0.2, 1.0),
    "zero at the end": (lambda t: t - 1.0, 0.0, 1.0),
    "zero at the end, downward": (lambda t: 1.0 - t, 0.0, 1.0),
    "minus one at the end": (lambda t: 1.0 - 2.0 * t, 0.0, 1.0),
}


def _brentq_calls(monkeypatch, f, xa, xb, fail_at=None):
    """Brent's method of the module on ``f`` over ``[xa, xb]``: its ``(root, status)`` and every point it tried."""
    calls = []

    def event_at(t, Q, y_old, t_old, h, ctx, grid, work, y, kernel, rule):
        calls.append(t)
        return f(t), (L.STATUS_SINGULAR if len(calls) == fail_at else L.STATUS_OK)

    monkeypatch.setattr(E, "_event_at", event_at)  # the Python function reads the module's name when called
    brentq = getattr(E._brentq, "py_func", E._brentq)
    return brentq(xa, xb, None, None, 0.0, 1.0, None, None, None, None, None, None), calls


@pytest.mark.parametrize("case", list(BRENT_CASES))
def test_brents_method_tries_the_points_scipys_brentq_tries(monkeypatch, case):
    f, xa, xb = BRENT_CASES[case]
    expected = []
    root = brentq(lambda t: expected.append(t) or f(t), xa, xb, xtol=4 * EPS, rtol=4 * EPS, maxiter=100)
    (x, status), calls = _brentq_calls(monkeypatch, f, xa, xb)
    assert status == L.STATUS_OK and x == root
    assert calls == expected  # the same iterates, bit for bit: the same steps and tests as brentq.c


def test_brents_method_stops_at_a_failing_kernel_or_without_a_sign_change(monkeypatch):
    f, xa, xb = BRENT_CASES["steep"]
    for fail_at in (1, 2, 5):
        (x, status), calls = _brentq_calls(monkeypatch, f, xa, xb, fail_at)
        assert status == L.STATUS_SINGULAR and len(calls) == fail_at and x == calls[-1]
    (x, status), calls = _brentq_calls(monkeypatch, lambda t: t + 1.0, 0.0, 1.0)
    assert status == E.STATUS_ROOT and x == 1.0 and calls == [0.0, 1.0]
    (x, status), _ = _brentq_calls(monkeypatch, lambda t: -t - 1.0, 0.0, 1.0)
    assert status == E.STATUS_ROOT


def _segment_of(monkeypatch, fun, y0, t1, times, tol, event=None, fail_at=None):
    """The module's ``solve_ivp`` segment on ``y' = fun(t, y)`` (and the upward event ``event(t, y)``).

    Returns ``(status, end, fired)``, the states at ``times``, the end state, the count of evaluations
    and the times of every evaluation; the evaluation numbered ``fail_at`` fails (``STATUS_SINGULAR``).
    """
    calls = []

    def rate(t, y, ctx, grid, work, f):
        calls.append(t)
        f[:] = fun(t, y)
        return L.STATUS_SINGULAR if len(calls) == fail_at else L.STATUS_OK

    monkeypatch.setattr(E, "_rate", rate)
    monkeypatch.setattr(E, "_trigger", lambda t, y, ctx, grid, work, kernel, rule: event(t, y))
    for name in ("_initial_step", "_attempt", "_brentq", "_event_at", "_segment"):
        monkeypatch.setattr(E, name, getattr(getattr(E, name), "py_func", getattr(E, name)))
    K, Q, vec, y_end, nfev = np.zeros((7, 6)), np.zeros((6, 4)), np.zeros((9, 6)), np.zeros(6), np.zeros(1, int)
    states, times = np.full((len(times), 6), np.nan), np.asarray(times, float)
    args = (times, 0, len(times), event is not None, np.asarray(tol, float), np.zeros(L.CT_SIZE), None, None)
    out = E._segment(0.0, t1, np.asarray(y0, float), *args, K, Q, vec, states, y_end, nfev, None, None)
    return out, states, y_end, nfev[0], calls


BLOW_UPS = {  # y' = |y|^p from y0: it blows up at a finite time, before t = 2
    "square": (2, [1.0, 0.5, 0.25, -1.0, 0.8, 0.1], 1e-6, [0.1, 0.3, 0.5, 0.7, 0.9, 0.99]),
    # its last steps fall between 10 and 11 ulp(t) and onto the minimum: the minimum step's factor and test
    "cube": (3, [1.0, 0.5, 0.25, 0.8, 0.6, 0.3], 1e-8, [0.01, 0.1, 0.3, 0.45]),
}


def _swing(t, y):
    return np.array([np.cos(3.0 * t), -y[0], 0.1 * y[2], 1.0, -y[4], t])


@pytest.mark.parametrize("case", list(BLOW_UPS))
def test_a_blow_up_stops_where_solve_ivp_stops(monkeypatch, case):
    # the step falls below 10 ulp(t) just before the blow-up: status -1 in scipy, STATUS_STEP here
    power, y0, rtol, times = BLOW_UPS[case]

    def blow_up(t, y):
        return np.abs(y) ** power

    sol = solve_ivp(blow_up, (0.0, 2.0), y0, method="RK45", t_eval=times, rtol=rtol, atol=1e-9)
    assert sol.status == -1 and sol.t[-1] == times[-1]
    (status, reached, fired), states, _, nfev, _ = _segment_of(
        monkeypatch, blow_up, y0, 2.0, times, [rtol, 1e-9, np.inf]
    )
    assert status == E.STATUS_STEP and reached == times[-1] and not fired
    assert nfev == sol.nfev  # the same steps, rejected ones included, to the last
    np.testing.assert_allclose(states, sol.y.T, rtol=1e-13, atol=0)


def test_an_event_and_the_end_of_a_segment_are_solve_ivps(monkeypatch):
    tol, times = [1e-6, 1e-9, 0.3], np.linspace(0.0, 2.0, 41)[1:]

    def event(t, y):
        return y[0] - 0.2

    event.terminal, event.direction = True, 1.0
    sol = solve_ivp(_swing, (0.0, 2.0), np.zeros(6), "RK45", times, events=event, rtol=1e-6, atol=1e-9, max_step=0.3)
    (status, end, fired), states, y_end, nfev, _ = _segment_of(monkeypatch, _swing, np.zeros(6), 2.0, times, tol, event)
    assert status == L.STATUS_OK and fired and nfev == sol.nfev
    np.testing.assert_allclose(end, sol.t_events[0][0], rtol=1e-15, atol=0)
    np.testing.assert_allclose(y_end, sol.y_events[0][0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(states[: sol.t.size], sol.y.T, rtol=0, atol=1e-15)
    assert sol.t.size == 4 and np.isnan(states[sol.t.size :]).all()  # nothing written past the event
    for max_step in (0.3, 0.01):  # 0.01: shorter than the steps the tolerance allows, at every step
        sol = solve_ivp(_swing, (0.0, 2.0), np.zeros(6), "RK45", times, rtol=1e-6, atol=1e-9, max_step=max_step)
        tol[2] = max_step
        (status, end, fired), states, y_end, nfev, _ = _segment_of(monkeypatch, _swing, np.zeros(6), 2.0, times, tol)
        assert status == L.STATUS_OK and end == 2.0 and not fired and nfev == sol.nfev
        np.testing.assert_allclose(states, sol.y.T, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(y_end, states[-1])  # the last sample is the end


def test_a_failing_evaluation_stops_the_segment_at_its_time(monkeypatch):
    # the first rate, the initial step's, then each stage of the first steps
    for fail_at in range(1, 16):
        (status, end, fired), *_, calls = _segment_of(
            monkeypatch, _swing, np.zeros(6), 2.0, [1.0], [1e-6, 1e-9, 0.3], fail_at=fail_at
        )
        assert status == L.STATUS_SINGULAR and len(calls) == fail_at and end == calls[-1]


def test_a_failing_kernel_stops_with_its_status_and_time():
    system, y0, record = _setup(etzd.ETZD(50, 15))
    y0[4] = np.pi / 2  # gimbal lock: the exact twist's Jacobian is singular
    system.ctx[L.CT_TWIST_KIND] = L.KIND_EXACT
    with pytest.raises(_Stop, match="singular"):
        _run_compiled(system, y0, record, OPTS, 0.0, False)
    assert record.rows == 1  # the update at t = 0 and its row, then the trigger's twist fails


def test_a_failing_command_stops_before_its_row():
    # leg lengths of 1 mm have no pose: the law's command at t = 0 fails in forward kinematics
    rows = []
    for run, last in ((_run_compiled, False), (_run_events, 64)):  # not the law; at most 64 events a sample
        system, _, record = _setup(etzd.ETZD(50, 15), plant=L.CT_PLANT_LEGS)
        with pytest.raises(_Stop, match="forward kinematics") as stop:
            run(system, np.full(6, 1e-3), record, dict(OPTS), 0.0, last)
        assert stop.value.t == 0.0
        rows.append(record.rows)
    assert rows == [0, 0]


REST = np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.03])
RESTING = tasks.from_function(lambda t: REST, lambda t: np.zeros(6), name="resting", duration=N * TAU)


def test_a_nearly_resting_start_takes_scipys_initial_step():
    # Continuous ZD 1e-9 off a resting pose: its rate lambda e is so small against atol + |y| rtol that
    # scipy's d1 lies in [1e-5, 1), where the first trial step is 0.01 d0 / d1, not 1e-6.
    opts = {"rtol": 1e-3, "atol": 1e-6, "max_step": np.inf}
    offset = 1e-9 * np.array([1.0, -2.0, 1.5, 3.0, -1.0, 2.0])
    scale = opts["atol"] + np.abs(REST + offset) * opts["rtol"]
    d1 = np.linalg.norm(50.0 * offset / scale) / 6**0.5  # the paper's A = J: the rate is -lambda offset
    assert 1e-5 <= d1 < 1.0
    compiled, reference = _both(lambda: etzd.ZD(50), law=True, opts=opts, task=RESTING, offset=offset)
    _same(compiled, reference)
    assert compiled.events == reference.events > 2  # as many evaluations: the same steps


def test_a_run_of_one_sample_is_its_start():
    # no integration at all: the start and the law's command at it
    compiled, reference = _both(lambda: etzd.ZD(50), law=True, n=1)
    _same(compiled, reference, n=1)
    assert compiled.events == reference.events == 1


HOME = tasks.from_function(lambda t: np.zeros(6), lambda t: np.zeros(6), name="home", duration=N * TAU)


@pytest.mark.parametrize("task", [HOME, RESTING], ids=["home", "resting"])
def test_a_start_at_rest_takes_scipys_first_step(task):
    # at rest the law's rate is zero at the start (d1 = 0): scipy's first trial step is 1e-6.  On the
    # home pose it stays exactly zero (d2 = 0 too: the first step is max(1e-6, 1e-3 h0)); on another
    # pose the path between the samples moves by rounding (d2 > 0: (0.01 / d2)^(1/5))
    compiled, reference = _both(lambda: etzd.ZD(50), law=True, task=task, offset=np.zeros(6))
    _same(compiled, reference)
    np.testing.assert_array_equal(compiled.states[:, 0], task.sample(np.zeros(1))[0][0, 0])
    assert compiled.events == reference.events > 2  # as many evaluations: the same steps


@pytest.mark.parametrize("plant", [L.CT_PLANT_POSE, L.CT_PLANT_LEGS])
def test_continuous_zd_is_solve_ivps(plant):
    compiled, reference = _both(lambda: etzd.ZD(50), law=True, plant=plant)
    _same(compiled, reference)
    assert compiled.events == reference.events > 1  # every evaluation of the law is a recomputation


@pytest.mark.parametrize(
    "make", [lambda: etzd.ThresholdZD(50, 2e-4), lambda: etzd.ETZD(200, 300)], ids=["threshold", "etzd"]
)
def test_a_dwell_silences_the_event_after_each_update(make):
    # ETZD's J falls below zero at an update (the new command), the threshold's does not: only the
    # first tells a dwell from none right after an update
    compiled, reference = _both(make, min_dwell=2.5 * TAU)
    _same(compiled, reference)
    gaps = np.diff(compiled.event_times)
    assert gaps.size >= 3 and gaps[:-1].min() >= 2.5 * TAU - 1e-15  # the last: the run's end cuts a dwell short


@pytest.mark.parametrize("setup", [{"kind": L.KIND_EXACT}, {"plant": L.CT_PLANT_LEGS}], ids=["exact", "legs"])
def test_threshold_updates_are_solve_ivps(setup):
    compiled, reference = _both(lambda: etzd.ThresholdZD(50, 2e-4), **setup)
    _same(compiled, reference)
    assert len(compiled.event_times) >= 3


def test_a_maximum_step_is_honoured_as_solve_ivps():
    compiled, reference = _both(lambda: etzd.ETZD(50, 15), opts={"rtol": 1e-3, "atol": 1e-6, "max_step": TAU / 3})
    _same(compiled, reference)


def test_events_between_the_samples_are_solve_ivps():
    compiled, reference = _both(lambda: etzd.ETZD(200, 300), n=24)
    _same(compiled, reference, n=24)
    between = [t for t in compiled.event_times if t / TAU % 1.0 > 1e-6]
    assert len(between) >= 3  # events located inside the periods, not only at the samples


def _events_call(controller, max_per_sample=64, n=N):
    system, y0, record = _setup(controller, n=n)
    y0 = np.ascontiguousarray(y0)
    tol = np.array([1e-6, 1e-9, np.inf])
    event_times = np.empty(max_per_sample * (n + 1) + 2)
    run = ensure_compiled(E.run_events)
    return run(system.ctx, system.grid, system.work, y0, record.times, tol, 0.0, max_per_sample,
               record.states, record.u_before, record.u_after, event_times, system.kernel, system.rule)  # fmt: skip


def test_too_many_events_per_sample_is_zeno():
    rows, events, status, t = _events_call(etzd.ETZD(500, 500), max_per_sample=4)
    assert status == E.STATUS_ZENO
    assert events == 4 * (rows + 1) + 1 and 0.0 < t < N * TAU
    rows, events, status, _ = _events_call(etzd.ETZD(200, 300), n=24)
    assert status == L.STATUS_OK and rows == 24 and events > 3
