"""The adaptive plant "pose-rk45" and the continuous-time simulation (etzd.continuous)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import RK45, solve_ivp

import etzd
import etzd.continuous as continuous
from etzd._core import events, ivp
from etzd._core import layout as L
from etzd._core.jit import ensure_compiled
from etzd.continuous import INTEGRATORS, simulate_continuous
from etzd.plants import rk45_plant

PLATFORM = etzd.StewartPlatform.default()
KINDS = {"paper": L.KIND_PAPER, "exact": L.KIND_EXACT}
TARGET = np.array([0.004, -0.003, 0.002, 0.01, -0.008, 0.012])


def _hold_task(duration: float = 0.5) -> etzd.tasks.Task:
    """A path that stays at ``TARGET``: from the home pose the error only decays."""
    return etzd.tasks.from_function(
        lambda t: np.tile(TARGET, (np.size(t), 1)),
        lambda t: np.zeros((np.size(t), 6)),
        name="hold",
        duration=duration,
    )


def _scipy_period(pose0, u, kind, k, tau, rtol, atol):
    def rate(t, y):
        return np.linalg.solve(PLATFORM.jacobian(y, kind=kind), u)

    return solve_ivp(rate, (k * tau, k * tau + tau), pose0, method="RK45", rtol=rtol, atol=atol)


def _kernel_period(pose0, u, kind, k, tau, rtol, atol):
    params, state, out = rk45_plant(rtol, atol).init(PLATFORM, pose0, KINDS[kind])
    status = ensure_compiled(ivp.rk45_plant)(params, state, k, u, tau, out)
    assert status == L.STATUS_OK
    return out, state[L.IVP_STEPS : L.IVP_STEPS + 3]


def test_tableau_is_scipys():
    assert np.array_equal(ivp.RK45_C, RK45.C)
    assert np.array_equal(ivp.RK45_A, RK45.A)
    assert np.array_equal(ivp.RK45_B, RK45.B)
    assert np.array_equal(ivp.RK45_E, RK45.E)
    assert ivp.ERROR_ORDER == RK45.error_estimator_order
    assert np.array_equal(events.RK45_P, RK45.P)  # the dense output of the compiled continuous-time run


@pytest.mark.parametrize("kind", ["paper", "exact"])
@pytest.mark.parametrize(("rtol", "atol"), [(1e-3, 1e-6), (1e-9, 1e-12)])
@pytest.mark.parametrize(("tau", "speed"), [(5e-4, 0.05), (0.25, 0.3)])
def test_rk45_period_is_solve_ivp(kind, rtol, atol, tau, speed):
    """Same algorithm, same steps: the kernel's period equals solve_ivp's to rounding."""
    rng = np.random.default_rng(7)
    pose0 = np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.1]) + rng.uniform(-0.01, 0.01, 6)
    u = rng.normal(size=6) * speed
    out, counts = _kernel_period(pose0, u, kind, 3, tau, rtol, atol)
    sol = _scipy_period(pose0, u, kind, 3, tau, rtol, atol)
    moved = np.abs(sol.y[:, -1] - pose0).max()
    assert np.abs(out[L.OUT_POSE : L.OUT_POSE + 6] - sol.y[:, -1]).max() <= 1e-12 * moved
    assert counts[0] == sol.t.size - 1  # accepted steps
    assert counts[2] == sol.nfev
    twist = np.linalg.solve(PLATFORM.jacobian(out[:6], kind=kind), u)
    assert np.allclose(out[L.OUT_TWIST : L.OUT_TWIST + 6], twist, rtol=1e-12, atol=1e-15)
    assert np.allclose(out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6], PLATFORM.leg_lengths(out[:6]), rtol=0, atol=1e-15)


def test_rk45_period_rejects_and_converges():
    """A long, fast period: steps are rejected (as scipy's), and the result converges with the tolerance."""
    pose0 = np.zeros(6)
    u = np.array([0.3, -0.2, 0.25, -0.3, 0.2, -0.25])
    tight = _scipy_period(pose0, u, "exact", 0, 0.3, 1e-12, 1e-14).y[:, -1]
    errors = []
    for rtol in (1e-3, 1e-6, 1e-9):
        out, counts = _kernel_period(pose0, u, "exact", 0, 0.3, rtol, rtol * 1e-3)
        sol = _scipy_period(pose0, u, "exact", 0, 0.3, rtol, rtol * 1e-3)
        assert np.abs(out[:6] - sol.y[:, -1]).max() <= 1e-13
        assert counts[2] == sol.nfev
        errors.append(np.abs(out[:6] - tight).max())
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-9


@pytest.mark.parametrize("kind", ["paper", "exact"])
def test_rk45_loop_equals_sample_reference(kind):
    controller = etzd.ETZD(50, 15)
    loop = etzd.simulate(PLATFORM, "rhomboid", controller, plant="pose-rk45", jacobian=kind, actuator="ideal",
                         duration=1.0)  # fmt: skip
    ref = simulate_continuous(PLATFORM, "rhomboid", controller, jacobian=kind, check="sample", duration=1.0)
    assert np.abs(loop.pose_actual - ref.pose_actual).max() < 1e-13
    assert np.abs(loop.u - ref.u).max() < 1e-12
    assert np.array_equal(loop.updated, ref.updated)
    assert loop.update_count == ref.update_count == ref.params["derived"]["events"]
    assert np.allclose(loop.J, ref.J, rtol=1e-9, atol=1e-20)


def test_rk45_plant_honours_the_jacobian_kind():
    runs = {
        kind: etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), plant="pose-rk45", jacobian=kind, duration=0.5)
        for kind in ("paper", "exact")
    }
    gap = np.abs(runs["paper"].pose_actual - runs["exact"].pose_actual).max()
    assert gap > 1e-9
    assert runs["paper"].params["plant"] == "pose-rk45"
    assert etzd.PLANTS["pose-rk45"].compiled
    assert rk45_plant(1e-9, 1e-12).name == "pose-rk45(rtol=1e-09, atol=1e-12)"


def test_rk45_plant_differs_from_euler_by_the_discretisation():
    euler = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), plant="pose", jacobian="paper", duration=0.5)
    rk45 = etzd.simulate(PLATFORM, "rhomboid", etzd.ZD(50), plant="pose-rk45", jacobian="paper", duration=0.5)
    gap = np.abs(euler.pose_actual - rk45.pose_actual).max()
    assert 1e-10 < gap < 1e-5


@pytest.mark.parametrize("check", ["event", "sample"])
def test_no_event_after_start_is_the_held_input(check):
    """From home towards a fixed target, J stays negative before the overshoot: u0 is held throughout,
    ``l(t) = l0 + u0 t`` and the pose is FK(l(t))."""
    lam = 1.0
    result = simulate_continuous(PLATFORM, _hold_task(0.4), etzd.ETZD(lam, 1e-6), plant="legs", jacobian="exact",
                                 check=check, duration=0.4, rtol=1e-10, atol=1e-13)  # fmt: skip
    assert result.update_count == 1 and result.updated[0] and not result.updated[1:].any()
    assert (result.J[1:] < 0).all()
    u0 = PLATFORM.jacobian(np.zeros(6), kind="exact") @ (lam * TARGET)
    assert np.allclose(result.u, u0, rtol=0, atol=1e-16)
    lengths = PLATFORM.leg_lengths(np.zeros(6)) + result.t[:, None] * u0
    assert np.abs(result.leg_lengths - lengths).max() < 1e-13  # the rounding of ~800 steps' sums
    poses = PLATFORM.forward_kinematics(lengths, guess=np.zeros_like(lengths))
    assert np.abs(result.pose_actual - poses).max() < 1e-11


def test_zd_every_sample_equals_the_sampled_legs_loop():
    zd = etzd.ZD(50)
    ref = simulate_continuous(PLATFORM, "rhomboid", zd, plant="legs", jacobian="exact", check="sample", duration=1.0)
    loop = etzd.simulate(PLATFORM, "rhomboid", zd, plant="legs", jacobian="exact", actuator="ideal", duration=1.0)
    assert ref.update_count == loop.update_count == len(loop)
    assert np.abs(ref.pose_actual - loop.pose_actual).max() < 1e-12
    assert np.abs(ref.u - loop.u).max() < 1e-10


@pytest.mark.parametrize("task", ["rhomboid", "hold"])
def test_continuous_zd_decays_at_rate_lambda(task):
    lam = 20.0
    pose0 = np.array([0.002, -0.001, 0.0015, 0.004, -0.003, 0.002])
    path = _hold_task(0.3) if task == "hold" else task
    result = simulate_continuous(PLATFORM, path, etzd.ZD(lam), plant="pose", jacobian="paper", duration=0.3,
                                 initial_pose=pose0, rtol=1e-10, atol=1e-14)  # fmt: skip
    e0 = result.error[0]
    expected = e0 * np.exp(-lam * result.t)[:, None]
    assert np.abs(result.error - expected).max() < 1e-9 * np.abs(e0).max()
    rate = -np.polyfit(result.t, np.log(np.abs(result.error[:, 0])), 1)[0]
    assert rate == pytest.approx(lam, rel=1e-6)
    assert result.update_count == result.params["derived"]["events"] > len(result)  # every evaluation recomputes u


def _events_run(monkeypatch=None, **kwargs):
    after = []
    if monkeypatch is not None:
        command = continuous._System.command

        def spy(self, t, y):
            command(self, t, y)
            after.append((t, self.trigger(t, y)))

        monkeypatch.setattr(continuous._System, "command", spy)
    options = {"plant": "pose", "jacobian": "paper", "duration": 0.3, "initial_pose": np.zeros(6)} | kwargs
    if monkeypatch is not None:
        options.setdefault("integrator", "scipy")  # the spy watches the Python calls of solve_ivp's run
    return simulate_continuous(PLATFORM, _hold_task(0.3), etzd.ETZD(50, 15), check="event", **options), after


def test_etzd_events(monkeypatch):
    result, after = _events_run(monkeypatch)
    times = result.event_times
    assert times[0] == 0.0 and np.all(np.diff(times) > 0)
    assert 3 < result.update_count == times.size == result.params["derived"]["events"] == len(after)
    assert result.metrics["update_count"] == times.size
    assert all(J < 0 for _, J in after[1:])  # each update makes J negative at once
    scale = (np.abs(result.error).max(axis=1) ** 2).max()
    assert result.J[1:].max() <= 1e-9 * scale  # J never above zero at a sample: no event was missed
    k = np.searchsorted(result.t, times, side="right") - 1
    assert np.array_equal(np.flatnonzero(result.updated), np.unique(k))
    changed = np.flatnonzero(np.any(result.u[1:] != result.u[:-1], axis=1)) + 1
    assert set(changed) <= set(k + 1)
    again, _ = _events_run(integrator="scipy")
    for name in ("pose_actual", "u", "J", "updated", "event_times"):
        assert np.array_equal(getattr(result, name), getattr(again, name)), name


LEGS = {"plant": "legs", "jacobian": "exact"}
# (task, controller, options) of the comparisons of the compiled integrator with solve_ivp
COMPILED_CASES = {
    # 50 ms, three events: the error falls from 1e-2 m to 1e-10 m by the fourth event (t = 0.06 s) and to
    # rounding soon after, where J's zero crossings depend on the last bits of the arithmetic: on a new
    # machine and installation the two integrators put the fourth 2e-12 s apart and the fifth 3 ms
    "hold, events": (_hold_task(0.3), etzd.ETZD(50, 15), {"initial_pose": np.zeros(6), "duration": 0.05}),
    "rhomboid, dwell": ("rhomboid", etzd.ETZD(50, 15), {"min_dwell": 5e-4}),
    "ellipse, dwell, lambda 1000": ("ellipse", etzd.ETZD(1000, 25), {"min_dwell": 5e-4}),
    "ellipse, dwell of 2.5 periods": ("ellipse", etzd.ETZD(100, 25), {"min_dwell": 1.25e-3}),
    "rhomboid, legs plant, dwell": ("rhomboid", etzd.ETZD(50, 15), {"min_dwell": 5e-4, **LEGS}),
    "rhomboid, ZD law": ("rhomboid", etzd.ZD(50), {}),
    "ellipse, ZD law, legs plant": ("ellipse", etzd.ZD(100), LEGS),
    "tight tolerances": ("rhomboid", etzd.ETZD(50, 15), {"min_dwell": 5e-4, "rtol": 1e-8, "atol": 1e-11}),
    "no maximum step": ("rhomboid", etzd.ETZD(50, 15), {"min_dwell": 5e-4, "max_step": np.inf}),
}
#: events at least, per case (every other case: 6)
_FEW_EVENTS = {"hold, events": 3}


@pytest.mark.parametrize("case", sorted(COMPILED_CASES))
def test_compiled_integrator_is_solve_ivp(case):
    """The compiled run is scipy's algorithm: the same events, and the same states to rounding."""
    task, controller, options = COMPILED_CASES[case]
    options = {"duration": 0.25} | options
    fast = simulate_continuous(PLATFORM, task, controller, **options)
    ref = simulate_continuous(PLATFORM, task, controller, integrator="scipy", **options)
    assert len(fast) == len(ref) == round(options["duration"] / 5e-4)
    assert fast.params["derived"]["events"] == ref.params["derived"]["events"] >= _FEW_EVENTS.get(case, 6)
    assert np.array_equal(fast.updated, ref.updated)
    if fast.event_times is not None or ref.event_times is not None:
        assert np.allclose(fast.event_times, ref.event_times, rtol=0, atol=1e-15)
    scale = np.abs(ref.pose_actual).max()
    assert np.abs(fast.pose_actual - ref.pose_actual).max() <= 1e-12 * scale
    assert np.abs(fast.u - ref.u).max() <= 1e-10 * np.abs(ref.u).max()
    assert np.abs(fast.J - ref.J).max() <= 1e-9 * np.abs(ref.J).max()
    assert fast.params == ref.params
    again = simulate_continuous(PLATFORM, task, controller, **options)
    for name in ("pose_actual", "u", "J", "updated"):
        assert np.array_equal(getattr(fast, name), getattr(again, name)), name


def test_compiled_integrator_fails_as_solve_ivp():
    """A failure (the Zeno guard): the same one-line message and the same rows kept."""
    errors = []
    for integrator in INTEGRATORS:
        with pytest.raises(etzd.SimulationError, match="Zeno") as info:
            simulate_continuous(PLATFORM, "rhomboid", etzd.ETZD(50, 15), integrator=integrator, duration=0.1)
        assert "\n" not in str(info.value)
        errors.append(info.value)
    fast, ref = errors
    assert str(fast) == str(ref)
    assert len(fast.result) == len(ref.result) > 0
    assert np.allclose(fast.result.pose_actual, ref.result.pose_actual, rtol=0, atol=1e-15)


def test_etzd_events_on_the_paper_path_are_zeno():
    """On a moving path the continuous trigger fires ever faster (intervals ~ |e|): the guard stops it."""
    with pytest.raises(etzd.SimulationError, match="Zeno") as info:
        simulate_continuous(PLATFORM, "rhomboid", etzd.ETZD(50, 15), duration=0.1)
    assert "\n" not in str(info.value)
    assert info.value.result is not None and len(info.value.result) < 200


def test_min_dwell_bounds_the_events():
    result = simulate_continuous(PLATFORM, "rhomboid", etzd.ETZD(50, 15), duration=0.1, min_dwell=5e-4)
    assert result.update_count <= len(result)
    assert np.diff(result.event_times).min() >= 5e-4 * (1 - 1e-12)


def test_result_params():
    result = simulate_continuous(PLATFORM, "rhomboid", etzd.ETZD(50, 15), check="sample", duration=0.05)
    params = result.params
    assert params["discretisation"] == "continuous-sample"
    derived = params["derived"]
    assert (derived["rtol"], derived["atol"], derived["max_step"]) == (1e-3, 1e-6, None)
    assert derived["events"] == result.update_count == np.count_nonzero(result.updated)
    for key in ("task", "controller", "plant", "jacobian", "tau", "gamma"):
        assert key in params
    assert {"label", "samples", "trigger"} <= set(derived) and params["controller"] == "etzd"
    result.to_json()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"check": "often"}, "check"),
        ({"plant": "mujoco"}, "plant"),
        ({"plant": "pose-rk45"}, "plant"),
        ({"jacobian": "true"}, "jacobian"),
        ({"rtol": 0.0}, "rtol"),
        ({"atol": -1e-6}, "atol"),
        ({"rtol": float("nan")}, "rtol"),
        ({"max_step": 0.0}, "max_step"),
        ({"min_dwell": -1.0}, "min_dwell"),
        ({"tau": 0.0}, "tau"),
        ({"integrator": "euler"}, "integrator"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(etzd.EtzdError, match=match) as info:
        simulate_continuous(PLATFORM, "rhomboid", etzd.ETZD(50, 15), duration=0.01, **kwargs)
    assert "\n" not in str(info.value)


def test_bad_controller_and_factory_tolerances():
    with pytest.raises(etzd.EtzdError, match="continuous form .* not 'relative'"):
        simulate_continuous(PLATFORM, "rhomboid", etzd.RelativeZD(50), duration=0.01)
    python_rule = etzd.Controller(50, _PythonThreshold())
    with pytest.raises(etzd.EtzdError, match="compiled trigger with a continuous form"):
        simulate_continuous(PLATFORM, "rhomboid", python_rule, duration=0.01)
    with pytest.raises(etzd.EtzdError, match="min_interval"):
        simulate_continuous(PLATFORM, "rhomboid", etzd.ETZD(50, 15, min_interval=2), duration=0.01)
    for bad in (0.0, -1.0, float("inf")):
        with pytest.raises(etzd.EtzdError, match="rtol"):
            rk45_plant(rtol=bad)
        with pytest.raises(etzd.EtzdError, match="atol"):
            rk45_plant(atol=bad)


def test_singular_start_is_one_line():
    far = np.array([0.0, 0.0, 0.0, 0.0, 1.5707963, 0.0])
    with pytest.raises(etzd.EtzdError) as info:
        simulate_continuous(PLATFORM, "rhomboid", etzd.ZD(50), duration=0.01, initial_pose=far)
    assert "\n" not in str(info.value)


class _PythonThreshold(etzd.ThresholdTrigger):
    """Send-on-delta as a plain Python kernel: a continuous form, but not compiled."""

    def __init__(self):
        super().__init__(1e-6)

    @staticmethod
    def kernel(params, state, k, sig):
        return float(np.max(np.abs(sig[:6])) - params[0])


@pytest.mark.parametrize("plant", ["pose", "legs"])
def test_any_trigger_with_a_continuous_form_is_an_event_of_continuous_time(plant):
    """Send-on-delta and the floored ETZD run as events of continuous time through their own kernels:
    the compiled integrator equals scipy's, a floor above every error leaves the first update alone,
    and a finer threshold fires more often."""
    kwargs = {"plant": plant, "jacobian": "exact", "duration": 0.3, "min_dwell": 5e-4}
    fine = simulate_continuous(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 1e-6), **kwargs)
    scipy = simulate_continuous(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 1e-6), integrator="scipy", **kwargs)
    coarse = simulate_continuous(PLATFORM, "rhomboid", etzd.ThresholdZD(50, 1e-5), **kwargs)
    assert fine.update_count == scipy.update_count and np.allclose(fine.pose_actual, scipy.pose_actual, atol=1e-12)
    assert 1 < coarse.update_count < fine.update_count
    np.testing.assert_allclose(fine.J, np.abs(fine.error).max(axis=1) - 1e-6, rtol=0, atol=1e-15)  # its own kernel
    floor = simulate_continuous(PLATFORM, "rhomboid", etzd.ETZDFloor(50, 15, 1.0), **kwargs)
    assert floor.update_count == 1 and np.all(floor.J < 0)  # |e| never reaches 1: only t = 0 updates
