"""The sampled-data loop: the paper's theorems, the semantics of docs/design.md, determinism, failures."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from _reference import reference_simulate
from etzd import ETZD, ZD, Sensor, simulate, tasks
from etzd._core import layout as L
from etzd._core.jit import TRIGGER_SIG, njit
from etzd.controllers import Controller
from etzd.errors import EtzdError, SimulationError, SingularityError, UnreachablePoseError
from etzd.triggers import Trigger

PLATFORM = etzd.StewartPlatform.default()
OFFSET = np.array([0.01, -0.008, 0.006, 0.02, -0.015, 0.025])


IDEAL = {"actuator": "ideal"}


def ramp_task(velocity=(0.01, 0.005, -0.004, 0.003, -0.002, 0.004)):
    """A straight line in pose space: forward Euler integrates it exactly."""
    v = np.asarray(velocity, dtype=float)
    return tasks.from_function(lambda t: np.outer(t, v), lambda t: np.tile(v, (len(t), 1)), name="ramp")


def hold_task():
    return tasks.from_function(lambda t: np.zeros((len(t), 6)), lambda t: np.zeros((len(t), 6)), name="hold")


# ----------------------------------------------------------------------------- Theorem 1 (ZD)


@pytest.mark.parametrize("jacobian", ["paper", "exact"])
@pytest.mark.parametrize("task", [hold_task(), ramp_task()], ids=["hold", "ramp"])
def test_theorem1_pose_plant_geometric_decay(jacobian, task):
    lam, tau = 50.0, 5e-4
    # Theorem 1 is about the unconstrained law: the ideal hold (the offset's first command exceeds 0.5 m/s)
    res = simulate(
        PLATFORM, task, ZD(lam), tau=tau, duration=0.3, plant="pose", jacobian=jacobian, initial_pose=OFFSET, **IDEAL
    )
    k = np.arange(len(res))
    expected = res.error[0] * (1 - tau * lam) ** k[:, None]
    np.testing.assert_allclose(res.error, expected, rtol=1e-9, atol=1e-15 * np.abs(res.error[0]).max())
    assert res.update_count == len(res)


def test_theorem1_rate_is_lambda_within_one_percent():
    lam, tau = 20.0, 5e-4  # tau * lam = 0.01: the sampled rate -ln(1 - tau lam)/tau is lam (1 + 0.5%)
    res = simulate(PLATFORM, hold_task(), ZD(lam), tau=tau, duration=0.5, plant="pose", initial_pose=OFFSET, **IDEAL)
    norm = np.linalg.norm(res.error, axis=1)
    rate = -np.polyfit(res.t, np.log(norm), 1)[0]
    assert rate == pytest.approx(lam, rel=0.01)
    early = res.t <= 1.5 / lam  # pointwise within 1% over 1.5 time constants (the rate error compounds)
    np.testing.assert_allclose(norm[early], norm[0] * np.exp(-lam * res.t[early]), rtol=0.01)


def test_theorem1_legs_plant_exact_jacobian():
    """On the physical plant the decay is (1 - tau lam)^k up to the curvature of one step: 2e-4 relative.

    (The default zig-zag layout plateaus at 1.395e-4; the earlier crossed layout at below 1e-4.)
    """
    lam, tau = 50.0, 5e-4
    res = simulate(PLATFORM, hold_task(), ZD(lam), tau=tau, duration=0.2, plant="legs", initial_pose=OFFSET, **IDEAL)
    norm = np.linalg.norm(res.error, axis=1)
    expected = norm[0] * (1 - tau * lam) ** np.arange(len(res))
    np.testing.assert_allclose(norm, expected, rtol=2e-4)


def test_paper_jacobian_on_the_real_plant_is_not_exponential():
    """The paper's Jacobian mis-maps Euler rates: on plant 'legs' the orientation decay deviates."""
    lam, tau = 50.0, 5e-4
    offset = np.array([0, 0, 0, 0.1, 0.1, 0.1])
    res = simulate(
        PLATFORM,
        hold_task(),
        ZD(lam),
        tau=tau,
        duration=0.05,
        plant="legs",
        jacobian="paper",
        initial_pose=offset,
        **IDEAL,
    )
    expected = res.error[0] * (1 - tau * lam) ** np.arange(len(res))[:, None]
    assert np.abs(res.error - expected).max() > 1e-4


# ----------------------------------------------------------------------------- Theorem 2 (ETZD)


@pytest.mark.parametrize("plant", ["pose", "legs"])
@pytest.mark.parametrize("lam,gamma", [(20, 5), (50, 15), (100, 25), (200, 500)])
def test_theorem2_etzd_converges(plant, lam, gamma):
    res = simulate(PLATFORM, hold_task(), ETZD(lam, gamma), duration=1.0, plant=plant, initial_pose=OFFSET)
    norm = np.linalg.norm(res.error, axis=1)
    assert norm[-1] < 1e-6 * norm[0]
    assert 1 <= res.update_count <= len(res)
    assert res.updated[0]
    # V never grows between events by more than the trigger allows: the error is non-increasing overall
    assert np.max(norm[len(norm) // 2 :]) < 1e-2 * norm[0]


def test_zd_updates_every_sample_and_etzd_never_more():
    zd = simulate(PLATFORM, "rhomboid", ZD(50), duration=1.0)
    et = simulate(PLATFORM, "rhomboid", ETZD(50, 15), duration=1.0)
    assert zd.update_count == len(zd) == 2000
    assert 1 <= et.update_count <= len(et)


def test_held_input_is_held_between_events():
    res = simulate(PLATFORM, hold_task(), ETZD(50, 15), duration=0.5, plant="pose", initial_pose=OFFSET)
    held = ~res.updated
    assert held.any()
    idx = np.flatnonzero(held)
    np.testing.assert_array_equal(res.u[idx], res.u[idx - 1])
    # at an event the trigger value is positive (or k = 0); at a hold it is not
    assert np.all(res.J[held] <= 0)
    assert np.all(res.J[1:][res.updated[1:]] > 0)


# ----------------------------------------------------------------------------- semantics and oracles


@pytest.mark.parametrize("plant,jacobian", [("pose", "paper"), ("pose", "exact"), ("legs", "exact"), ("legs", "paper")])
@pytest.mark.parametrize("make", [lambda: ZD(50), lambda: ETZD(50, 15)], ids=["ZD", "ETZD"])
def test_matches_reference_numpy_loop(plant, jacobian, make):
    task = tasks.get("ellipse")
    res = simulate(PLATFORM, task, make(), duration=0.1, plant=plant, jacobian=jacobian, initial_pose=OFFSET / 10)
    ref = reference_simulate(
        PLATFORM, task, make(), duration=0.1, plant=plant, jacobian=jacobian, initial_pose=OFFSET / 10
    )
    np.testing.assert_array_equal(res.updated, ref["updated"])
    np.testing.assert_allclose(res.pose_actual, ref["pose_actual"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.u, ref["u"], rtol=0, atol=1e-11)


def test_row_k_is_before_the_input_of_sample_k_acts():
    res = simulate(PLATFORM, hold_task(), ZD(50), duration=0.01, plant="pose", initial_pose=OFFSET)
    np.testing.assert_array_equal(res.pose_actual[0], OFFSET)
    np.testing.assert_allclose(res.error[0], -OFFSET)
    np.testing.assert_allclose(res.u[0], PLATFORM.jacobian(OFFSET) @ (50 * -OFFSET))
    np.testing.assert_allclose(res.t, np.arange(20) * 5e-4)


def test_compiled_and_python_loops_are_the_same_definition():
    kw = dict(duration=0.03, plant="legs", initial_pose=OFFSET)
    fast = simulate(PLATFORM, "rhomboid", ETZD(50, 15), **kw)
    slow = simulate(PLATFORM, "rhomboid", ETZD(50, 15), compiled=False, **kw)
    np.testing.assert_array_equal(fast.updated, slow.updated)
    np.testing.assert_allclose(fast.pose_actual, slow.pose_actual, rtol=0, atol=1e-15)
    np.testing.assert_allclose(fast.u, slow.u, rtol=0, atol=1e-14)


def _threshold_py(params, state, k, sig):
    return float(np.max(np.abs(sig[L.SIG_E : L.SIG_E + 6])) - params[0])


@njit(TRIGGER_SIG)
def threshold_kernel(params, state, k, sig):
    worst = 0.0
    for i in range(6):
        worst = max(worst, abs(sig[L.SIG_E + i]))
    return worst - params[0]


class Threshold(Trigger):
    name = "threshold"

    def __init__(self, eps, kernel):
        self.params = np.array([eps])
        self.kernel = kernel


def test_custom_trigger_python_and_compiled_agree():
    kw = dict(duration=0.5, plant="pose", initial_pose=OFFSET / 5)
    py = simulate(PLATFORM, "ellipse", Controller(50, Threshold(1e-5, _threshold_py)), **kw)
    jit = simulate(PLATFORM, "ellipse", Controller(50, Threshold(1e-5, threshold_kernel)), **kw)
    np.testing.assert_array_equal(py.updated, jit.updated)
    np.testing.assert_allclose(py.pose_actual, jit.pose_actual, rtol=0, atol=1e-15)
    assert py.update_count < len(py)


def test_deterministic_with_seeded_noise():
    sensor = Sensor(1e-6, 1e-6, twist="difference", seed=3)
    a = simulate(PLATFORM, "ellipse", ETZD(100, 25), duration=0.5, sensor=sensor)
    b = simulate(PLATFORM, "ellipse", ETZD(100, 25), duration=0.5, sensor=sensor)
    c = simulate(PLATFORM, "ellipse", ETZD(100, 25), duration=0.5, sensor=sensor, rng=np.random.default_rng(4))
    for name in ("pose_actual", "pose_measured", "u", "updated", "J", "leg_lengths"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert not np.array_equal(a.pose_measured, c.pose_measured)
    assert np.abs(a.pose_measured - a.pose_actual).max() > 1e-7


def test_noise_reaches_the_controller():
    clean = simulate(PLATFORM, "rhomboid", ETZD(50, 15), duration=1.0)
    noisy = simulate(PLATFORM, "rhomboid", ETZD(50, 15), duration=1.0, sensor=Sensor(1e-6, 1e-6))
    assert noisy.metrics["MAPE"] > clean.metrics["MAPE"]
    assert noisy.update_count != clean.update_count


# ----------------------------------------------------------------------------- metrics, export


def test_metrics_definitions():
    res = simulate(PLATFORM, "rhomboid", ETZD(50, 15), duration=0.5)
    m, e = res.metrics, np.abs(res.error)
    assert m["MAPE"] == e[:, :3].max() and m["MAOE"] == e[:, 3:].max()
    assert m["AAPE"] == pytest.approx(e[:, :3].mean()) and m["AAOE"] == pytest.approx(e[:, 3:].mean())
    assert m["AAPE"] <= m["MAPE"] and m["AAOE"] <= m["MAOE"]
    assert m["update_count"] == res.update_count == int(res.updated.sum())
    assert m["min_inter_event_time"] >= 5e-4


def test_export_csv_json(tmp_path):
    import json

    res = simulate(PLATFORM, "ellipse", ETZD(100, 25), duration=0.05)
    path = res.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    assert data.shape == (100, len(header))
    np.testing.assert_array_equal(data[:, header.index("e_x")], res.error[:, 0])
    np.testing.assert_array_equal(data[:, header.index("updated")], res.updated)
    summary = json.loads(res.to_json(tmp_path / "run.json"))
    assert summary["metrics"]["update_count"] == res.update_count
    assert summary["params"]["gamma"] == 25
    assert (tmp_path / "run.json").read_text() == res.to_json()
    res.to_csv(tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == path.read_bytes()


# ----------------------------------------------------------------------------- bad input, failures


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(tau=-1e-3), "tau"),
        (dict(tau=float("nan")), "tau"),
        (dict(duration=0.0), "duration"),
        (dict(plant="rigid"), "unknown plant 'rigid'"),
        (dict(jacobian="approx"), "jacobian"),
        (dict(initial_pose=[0, 0, 0]), "initial_pose"),
        (dict(initial_pose=[0, 0, np.nan, 0, 0, 0]), "initial_pose"),
        (dict(tau=0.05), "tau \\* lambda"),
        (dict(sensor="noisy"), "sensor"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(EtzdError, match=match):
        simulate(PLATFORM, "rhomboid", ZD(50), **kwargs)


def test_bad_controller_values():
    with pytest.raises(EtzdError, match="lambda"):
        ZD(-1)
    with pytest.raises(EtzdError, match="gamma"):
        ETZD(50, 0)
    with pytest.raises(EtzdError, match="unknown task"):
        simulate(PLATFORM, "square", ZD(50))


def test_initial_pose_outside_stroke():
    with pytest.raises(UnreachablePoseError, match="initial_pose.*leg"):
        simulate(PLATFORM, "rhomboid", ZD(50), initial_pose=[0, 0, 0.3, 0, 0, 0])


def test_task_outside_workspace_reported_with_time_before_running():
    narrow = etzd.StewartPlatform.symmetric(stroke=0.05)
    with pytest.raises(UnreachablePoseError, match=r"task 'ellipse' at t = [0-9.]+ s \(sample \d+\): leg \d"):
        simulate(narrow, "ellipse", ZD(50))
    touchy = etzd.StewartPlatform.symmetric(max_condition=7.0)  # home 6.667, the rhomboid reaches 7.501
    with pytest.raises(SingularityError, match=r"task 'rhomboid' at t = .* condition number"):
        simulate(touchy, "rhomboid", ZD(50))


def test_failure_mid_run_keeps_the_samples():
    escape = tasks.from_function(
        lambda t: np.outer(t, [0, 0, 1.0, 0, 0, 0]), lambda t: np.tile([0, 0, 1.0, 0, 0, 0], (len(t), 1)), name="escape"
    )
    with pytest.raises(SimulationError, match=r"step \d+ \(t = .* s\): a leg left its stroke \(leg \d reaches") as info:
        simulate(PLATFORM, escape, ZD(50), duration=0.5, check_task=False, actuator="ideal")
    partial = info.value.result
    assert 0 < len(partial) < 1000
    assert np.all(np.isfinite(partial.pose_actual))
    assert partial.metrics["update_count"] == len(partial)


def test_to_dataframe_or_clear_error():
    res = simulate(PLATFORM, "rhomboid", ZD(50), duration=0.01)
    try:
        import pandas  # noqa: F401
    except ImportError:
        with pytest.raises(EtzdError, match="pandas"):
            res.to_dataframe()
    else:
        frame = res.to_dataframe()
        assert len(frame) == 20 and "e_x" in frame.columns


def test_tasks_with_equal_names_are_not_confused():
    """Sampled tasks are cached per object: two user tasks named alike must give their own paths."""
    up = tasks.from_function(
        lambda t: np.outer(t, [0, 0, 0.01, 0, 0, 0]), lambda t: np.tile([0, 0, 0.01, 0, 0, 0], (len(t), 1))
    )
    down = tasks.from_function(
        lambda t: np.outer(t, [0, 0, -0.01, 0, 0, 0]), lambda t: np.tile([0, 0, -0.01, 0, 0, 0], (len(t), 1))
    )
    assert up.name == down.name
    a = simulate(PLATFORM, up, ZD(50), duration=0.1)
    b = simulate(PLATFORM, down, ZD(50), duration=0.1)
    assert a.pose_desired[-1, 2] > 0 > b.pose_desired[-1, 2]


def test_core_works_without_numba():
    """Without numba (or with NUMBA_DISABLE_JIT=1) the same loop runs in Python and gives the same run."""
    import json
    import os
    import subprocess
    import sys

    code = (
        "import sys, json; sys.modules['numba'] = None\n"
        "import etzd, etzd._core.jit\n"
        "assert not etzd._core.jit.HAVE_NUMBA\n"
        "r = etzd.simulate(etzd.StewartPlatform.default(), 'rhomboid', etzd.ETZD(50, 15), duration=0.05)\n"
        "print(json.dumps({'u': r.u[-1].tolist(), 'n': r.update_count}))\n"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "0"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout
    ref = simulate(PLATFORM, "rhomboid", ETZD(50, 15), duration=0.05)
    data = json.loads(out)
    assert data["n"] == ref.update_count
    np.testing.assert_allclose(data["u"], ref.u[-1], rtol=0, atol=1e-14)
