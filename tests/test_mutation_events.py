"""The compiled continuous-time run (``_core/events.py``) against ``solve_ivp`` itself, on short runs.

The mutation target of ``_core/events.py`` (``mutation/core_events.toml``).  The compiled run is
scipy's algorithm (RK45, terminal upward events by Brent's method on the dense output, ``t_eval``):
the reference is the same run through ``scipy.integrate.solve_ivp`` (``integrator="scipy"``), which
must give the same updates at the same times and the same states to rounding.  The tests run cheapest
first: under ``-x`` a mutant costs the tests up to the first that fails.
"""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import defaults, tasks
from etzd._continuous_run import _context, _Record, _run_events, _run_law, _Stop, _System
from etzd._core import events as E
from etzd._core import layout as L
from etzd._core.jit import ensure_compiled
from etzd.continuous import _grid, _run_compiled

PLATFORM = etzd.StewartPlatform.default()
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


def test_the_dense_output_is_scipys():
    K = np.random.default_rng(2).normal(size=(7, 6))
    Q = np.zeros((6, 4))
    E._dense_coefficients(K, Q)
    np.testing.assert_allclose(Q, K.T @ E.RK45_P, rtol=1e-14, atol=1e-15)
    y_old, out = np.arange(6.0), np.zeros(6)
    t_old, h = 0.5, 0.01
    for x in (0.0, 0.3, 1.0):
        E._dense(Q, y_old, t_old, h, t_old + x * h, out)
        np.testing.assert_allclose(out, y_old + h * Q @ np.array([x, x**2, x**3, x**4]), rtol=1e-14, atol=1e-15)


def test_a_failing_kernel_stops_with_its_status_and_time():
    system, y0, record = _setup(etzd.ETZD(50, 15))
    y0[4] = np.pi / 2  # gimbal lock: the exact twist's Jacobian is singular
    system.ctx[L.CT_TWIST_KIND] = L.KIND_EXACT
    with pytest.raises(_Stop, match="singular"):
        _run_compiled(system, y0, record, OPTS, 0.0, False)
    assert record.rows == 1  # the update at t = 0 and its row, then the trigger's twist fails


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


@pytest.mark.parametrize("plant", [L.CT_PLANT_POSE, L.CT_PLANT_LEGS])
def test_continuous_zd_is_solve_ivps(plant):
    compiled, reference = _both(lambda: etzd.ZD(50), law=True, plant=plant)
    _same(compiled, reference)
    assert compiled.events == reference.events > 1  # every evaluation of the law is a recomputation


def test_a_dwell_silences_the_event_after_each_update():
    compiled, reference = _both(lambda: etzd.ThresholdZD(50, 2e-4), min_dwell=2.5 * TAU)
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
