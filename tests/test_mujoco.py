"""The MuJoCo hexapod: model text, assembly, measurement conventions, tracking, blow-up detection."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from etzd import StewartPlatform  # noqa: E402
from etzd.errors import EtzdError, UnreachablePoseError  # noqa: E402
from etzd.mujoco import (  # noqa: E402
    STATUS_BAD_ACCELERATION,
    STATUS_MESSAGES,
    STATUS_OK,
    HexapodSim,
    model_xml,
)

TAU = 5e-4


def zigzag_platform() -> StewartPlatform:
    """docs/design.md's default: base joint ``120k + 15s`` deg joins platform joint ``120k + 45s`` deg."""
    k, s = np.repeat(np.arange(3), 2), np.tile([-1.0, 1.0], 3)

    def ring(radius, deg):
        rad = np.radians(deg)
        return np.column_stack([radius * np.cos(rad), radius * np.sin(rad), np.zeros(6)])

    a, b = ring(0.5, 120.0 * k + 15.0 * s), ring(0.3, 120.0 * k + 45.0 * s)
    home = np.linalg.norm(b + [0.0, 0.0, 0.5] - a, axis=1)
    return StewartPlatform(a, b, 0.5, home - 0.16, home + 0.16, name="zigzag")


PLATFORMS = {"zigzag": zigzag_platform, "default": StewartPlatform.default}


@pytest.fixture(params=sorted(PLATFORMS))
def platform(request) -> StewartPlatform:
    return PLATFORMS[request.param]()


def random_poses(n: int, rng: np.random.Generator) -> np.ndarray:
    return np.column_stack([rng.uniform(-0.05, 0.05, (n, 3)), rng.uniform(-0.1, 0.1, (n, 3))])


def test_zigzag_home_length():
    assert np.allclose(zigzag_platform().home_leg_lengths, 0.574624, atol=1e-6)


def test_model_loads_with_stroke_speed_and_force_limits(platform):
    xml = model_xml(platform, force_range=500.0, gravity=False)
    model = mujoco.MjModel.from_xml_string(xml)
    assert (model.nq, model.nv, model.nu, model.neq) == (7 + 18, 6 + 18, 6, 6)
    home = platform.home_leg_lengths
    for i in range(6):
        slide = model.joint(f"slide{i}")
        assert np.allclose(slide.range, [platform.min_leg_length[i] - home[i], platform.max_leg_length[i] - home[i]])
        servo = model.actuator(f"servo{i}")
        assert np.allclose(servo.ctrlrange, [-platform.max_leg_speed, platform.max_leg_speed])
        assert np.allclose(servo.forcerange, [-500.0, 500.0])
        assert servo.gainprm[0] == pytest.approx(2e4)
    assert np.allclose(model.opt.gravity, 0.0)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_constraints_hold_at_home_in_qpos0(platform):
    model = mujoco.MjModel.from_xml_string(model_xml(platform))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    tips = np.array([data.site(f"tip{i}").xpos for i in range(6)])
    anchors = np.array([data.site(f"anchor{i}").xpos for i in range(6)])
    assert np.max(np.linalg.norm(tips - anchors, axis=1)) < 1e-6
    assert HexapodSim(platform).constraint_violation() < 1e-6


def test_reset_reproduces_pose_and_leg_lengths(platform):
    sim = HexapodSim(platform)
    out = np.empty(18)
    for pose in random_poses(20, np.random.default_rng(7)):
        sim.reset(pose)
        sim.output(out)
        assert sim.constraint_violation() < 1e-6
        assert np.allclose(out[:6], pose, atol=1e-6, rtol=0)
        assert np.allclose(out[12:], platform.leg_lengths(pose), atol=1e-6, rtol=0)
        assert np.allclose(out[6:12], 0.0)


def test_reset_rejects_bad_poses(platform):
    sim = HexapodSim(platform)
    with pytest.raises(EtzdError):
        sim.reset(np.zeros(5))
    with pytest.raises(UnreachablePoseError):
        sim.reset([0.0, 0.0, 0.3, 0.0, 0.0, 0.0])


def _straight_move(sim: HexapodSim, platform: StewartPlatform, rate: np.ndarray, steps: int) -> np.ndarray:
    """Drive ``u = A_exact(r) r_dot`` from home; return the actual minus the kinematic pose, per period."""
    sim.reset()
    out = np.empty(18)
    deviation = np.empty((steps, 6))
    sim.output(out)
    for k in range(steps):
        assert sim.step(platform.jacobian(out[:6], "exact") @ rate) == STATUS_OK
        sim.output(out)
        deviation[k] = out[:6] - rate * (k + 1) * TAU
    return deviation


RATE = np.array([0.08, -0.05, 0.02, 0.1, -0.05, 0.15])  # m/s, rad/s


def test_straight_move_tracks_the_kinematics_without_gravity(platform):
    # What remains is the servo lag: each leg answers a command with the time constant
    # (armature + its share of the load) / kv = 0.55 ms, so the pose runs ~0.75 ms behind
    # (with the held-input discretisation), 6e-5 m at 0.08 m/s.
    deviation = _straight_move(HexapodSim(platform, gravity=False), platform, RATE, 1000)
    assert np.max(np.abs(deviation[:, :3])) < 1e-4  # m; measured 4.9e-5 (default), 6.0e-5 (zigzag)
    assert np.max(np.abs(deviation[:, 3:])) < 2e-4  # rad; measured 8.3e-5, 9.0e-5


def test_straight_move_sags_under_gravity(platform):
    # A velocity servo holds the weight with a constant velocity error F / kv: with no position
    # feedback the platform sinks at a constant rate (0.38 mm/s zigzag, 0.49 mm/s default), which
    # the legs plant does not. The closed ZD loop corrects it through lambda e.
    deviation = _straight_move(HexapodSim(platform), platform, RATE, 1000)
    sag = deviation[:, 2]
    assert sag[-1] < -1e-4  # m; measured -2.0e-4 (zigzag), -2.6e-4 (default) after 0.5 s
    assert np.max(np.abs(deviation[:, :3])) < 5e-4
    rate = (sag[-1] - sag[499]) / (500 * TAU)
    assert -1e-3 < rate < -2e-4  # m/s, steady sinking


def test_twist_is_the_derivative_of_the_pose(platform):
    sim = HexapodSim(platform)
    rate = np.array([0.05, -0.03, 0.02, 0.2, -0.1, 0.3])
    rows, out = [], np.empty(18)
    sim.reset([0.01, 0.0, -0.01, 0.05, 0.03, -0.04])
    sim.output(out)
    for _ in range(300):
        sim.step(platform.jacobian(out[:6], "exact") @ rate)
        rows.append(sim.output(out).copy())
    rows = np.array(rows)
    central = (rows[2:, :6] - rows[:-2, :6]) / (2 * TAU)
    # Skip the start-up transient of the servos (a velocity step at t = 0).
    assert np.allclose(central[20:], rows[1:-1, 6:12][20:], atol=2e-4, rtol=0)
    assert np.allclose(rows[-1, 6:12], rate, atol=2e-3, rtol=0)


def test_unstable_setting_returns_a_failure_status(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to MUJOCO_LOG.TXT in the working folder
    sim = HexapodSim(zigzag_platform(), armature=0.0, gain=1e9)
    statuses = [sim.step(np.full(6, 0.3)) for _ in range(50)]
    first = next(k for k, s in enumerate(statuses) if s != STATUS_OK)
    assert first < 5  # measured: the second step
    assert statuses[first] == STATUS_BAD_ACCELERATION and STATUS_BAD_ACCELERATION in STATUS_MESSAGES
    # MuJoCo reset the state to qpos0 and went on; the simulator does not pretend nothing happened.
    assert set(statuses[first:]) == {STATUS_BAD_ACCELERATION} and sim.status == STATUS_BAD_ACCELERATION
    sim.reset()
    assert sim.status == STATUS_OK


def test_stiff_servo_with_armature_is_stable():
    # The armature must grow with the gain: the implicit update damps the servo, but the constraint
    # forces are solved against the explicit servo force, so a command jump opens the tips by about
    # kv * du * h^2 / armature (0.3 mm for a 1 m/s reversal at the defaults, 1 mm at 1e5 with 5 kg).
    sim = HexapodSim(zigzag_platform(), gain=1e5, armature=50.0)
    assert all(sim.step(np.full(6, 0.3 * (-1) ** (k // 400))) == STATUS_OK for k in range(800))
    assert sim.constraint_violation() < 1e-4


def test_substeps_and_period():
    platform = zigzag_platform()
    sim = HexapodSim(platform, tau=1e-3, substeps=4)
    assert sim.model.opt.timestep == pytest.approx(2.5e-4)
    assert sim.step(np.full(6, 0.1)) == STATUS_OK
    assert sim.time == pytest.approx(1e-3)
    sim.step(np.full(6, 0.1), tau=2e-3)
    assert sim.time == pytest.approx(3e-3)


def test_leg_contacts_option():
    platform = zigzag_platform()
    sim = HexapodSim(platform, leg_contacts=True)
    assert not sim.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert sim.model.geom("rod0").contype == 1
    for _ in range(20):
        assert sim.step(np.zeros(6)) == STATUS_OK
    assert sim.data.ncon == 0  # zig-zag legs never meet near home
    off = HexapodSim(platform)
    assert off.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT


@pytest.mark.parametrize(
    "options",
    [dict(gain=0.0), dict(armature=-1.0), dict(substeps=0), dict(payload_inertia=[1.0, -1.0, 1.0])],
    ids=["gain", "armature", "substeps", "inertia"],
)
def test_bad_model_options_raise(options):
    with pytest.raises(EtzdError):
        model_xml(zigzag_platform(), **options)


def test_full_payload_inertia():
    inertia = np.array([[0.05, 0.001, 0.0], [0.001, 0.05, 0.0], [0.0, 0.0, 0.09]])
    model = mujoco.MjModel.from_xml_string(model_xml(zigzag_platform(), payload_inertia=inertia))
    assert np.allclose(np.sort(model.body("platform").inertia), np.sort(np.linalg.eigvalsh(inertia)))


# ---------------------------------------------------------------------- the "mujoco" plant in etzd.simulate

import etzd  # noqa: E402
from etzd.errors import SimulationError  # noqa: E402

# The paper's settings per task (etzd.paper.published); ZD runs at the task's lambda.
CASES = {
    "rhomboid-ZD": ("rhomboid", lambda: etzd.ZD(lam=50.0)),
    "ellipse-ZD": ("ellipse", lambda: etzd.ZD(lam=100.0)),
    "rhomboid-ETZD": ("rhomboid", lambda: etzd.ETZD(lam=50.0, gamma=15.0)),
    "ellipse-ETZD": ("ellipse", lambda: etzd.ETZD(lam=100.0, gamma=25.0)),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_mujoco_plant_tracks_both_tasks(platform, case):
    """ZD and ETZD track within 1e-4 m on the multibody plant, 6-90x worse than on the "legs" plant.

    Measured MAPE, m (8 s, tau = 5e-4; "dflt" was measured on the crossed geometry the default had
    before; the default is now the zig-zag, so both columns of a plant are the zig-zag's today):

    ==============  =========  ==========  =========  ==========
    case            legs dflt  mujoco dflt legs zigz  mujoco zigz
    ==============  =========  ==========  =========  ==========
    rhomboid ZD     2.33e-06   1.45e-05    2.34e-06   2.80e-05
    ellipse ZD      7.65e-07   5.41e-05    7.47e-07   6.63e-05
    rhomboid ETZD   2.33e-06   1.45e-05    2.34e-06   2.80e-05
    ellipse ETZD    7.65e-07   5.41e-05    7.47e-07   6.63e-05
    ==============  =========  ==========  =========  ==========

    Why worse.  The "legs" plant moves every leg at exactly ``u`` from the start of the period: its
    only lag is the sampling one, ``e ~ tau r_d_ddot / (2 lambda)``.  The multibody legs are velocity
    servos: (1) each answers a command with a time constant ``t_s = (armature + load share) / kv``
    (about 0.55 ms), which adds ``t_s r_d_ddot / lambda`` to the lag -- and for the ellipse, whose
    path starts at 0.126 m/s while the legs start at rest, a start-up error of about ``v t_s``
    (5.4e-5 m at t = 5 ms, the ellipse's MAPE; after 0.2 s its error stays below 7e-6 m);
    (2) a velocity servo holds the weight only with a steady velocity error ``F / kv``, so the
    platform sinks at a constant rate ``v_s`` (about 0.5 mm/s), which the loop's ``lambda e`` term
    cancels at a steady height error ``v_s / lambda`` (1e-5 m at lambda = 50; see
    :func:`test_gravity_sag_is_rate_over_lambda`).  ETZD fires at nearly every sample on both
    plants at these settings, so it matches ZD to the printed digits.
    """
    task, controller = CASES[case]
    legs = etzd.simulate(platform, task, controller(), plant="legs")
    multibody = etzd.simulate(platform, task, controller(), plant="mujoco")
    assert len(multibody) == 16000 and multibody.params["plant"] == "mujoco"
    assert multibody.metrics["MAPE"] <= 1e-4
    assert multibody.metrics["MAOE"] <= 1e-4
    assert legs.metrics["MAPE"] < multibody.metrics["MAPE"] < 100 * legs.metrics["MAPE"]


def _sinking_rate(platform: StewartPlatform) -> float:
    """Open loop, legs commanded to stand still at home: the steady rate at which the weight sinks, m/s."""
    sim = HexapodSim(platform)
    out = np.empty(18)
    heights = []
    for _ in range(2000):
        sim.step(np.zeros(6))
        heights.append(sim.output(out)[2])
    return (heights[-1] - heights[999]) / (1000 * TAU)


HOLD_HOME = etzd.tasks.from_function(lambda t: np.zeros(6), lambda t: np.zeros(6), name="hold", duration=1.0)


@pytest.mark.parametrize("lam", [50.0, 100.0])
def test_gravity_sag_is_rate_over_lambda(platform, lam):
    # ZD closes the loop around the sinking: holding home, the height error settles where lambda e_z
    # cancels the open-loop sinking rate v_s (on the moving paths the load, so v_s, varies along the way).
    v_s = _sinking_rate(platform)
    assert -1e-3 < v_s < -2e-4  # m/s; measured -4.8e-4 (default), -3.5e-4 (zigzag)
    result = etzd.simulate(platform, HOLD_HOME, etzd.ZD(lam=lam), plant="mujoco")
    late = result.t > 0.5
    assert np.mean(result.error[late, 2]) == pytest.approx(-v_s / lam, rel=0.01)  # measured: within 0.1%
    assert np.max(np.abs(result.error[late][:, [0, 1, 3, 4, 5]])) < 1e-8  # symmetric load: only z


def test_runs_are_deterministic_and_own_their_simulator(platform):
    first = etzd.simulate(platform, "ellipse", etzd.ETZD(lam=100.0, gamma=25.0), plant="mujoco", duration=0.5)
    second = etzd.simulate(platform, "ellipse", etzd.ETZD(lam=100.0, gamma=25.0), plant="mujoco", duration=0.5)
    assert np.array_equal(first.pose_actual, second.pose_actual) and np.array_equal(first.u, second.u)


def test_interleaved_runs_do_not_share_state(platform):
    plant = etzd.PLANTS["mujoco"]
    assert plant.start is not None and not plant.compiled
    moving = plant.start(platform, np.zeros(6), 1)
    still = plant.start(platform, np.zeros(6), 1)
    assert isinstance(moving, etzd.stages.PythonPlant) and moving.sim is not still.sim
    out_moving, out_still = np.zeros(18), np.zeros(18)
    moving.output(out_moving)
    still.output(out_still)
    assert np.allclose(out_moving, np.concatenate([np.zeros(12), platform.home_leg_lengths]))
    for k in range(200):
        assert moving.advance(None, None, k, np.full(6, 0.05), TAU, out_moving) == STATUS_OK
        assert still.step(k, np.zeros(6), TAU, out_still) == STATUS_OK
    assert out_moving[2] > 4e-3 and abs(out_still[2]) < 1e-4  # rose ~5 mm vs sagged < 0.1 mm
    moving.close()
    assert moving.sim is None and still.sim is not None


def test_twist_is_the_pose_rate_at_the_new_state(platform):
    # The output at t_(k+1) carries MuJoCo's velocity there, the time derivative of the reported poses.
    run = etzd.mujoco.plant().start(platform, np.array([0.01, 0.0, -0.01, 0.05, 0.03, -0.04]), 1)
    out = np.zeros(18)
    run.output(out)
    rows = []
    for k in range(300):
        u = platform.jacobian(out[:6], "exact") @ np.array([0.05, -0.03, 0.02, 0.2, -0.1, 0.3])
        assert run.step(k, u, TAU, out) == STATUS_OK
        rows.append(out.copy())
    rows = np.array(rows)
    central = (rows[2:, :6] - rows[:-2, :6]) / (2 * TAU)
    assert np.allclose(central[20:], rows[1:-1, 6:12][20:], atol=2e-4, rtol=0)
    # The leg lengths are the slides'; the pose's legs differ by the connect constraints' give, 2e-5 m
    # while the servos take up the start from rest, then below 1e-7 m.
    assert np.allclose(rows[:, 12:], platform.leg_lengths(rows[:, :6]), atol=5e-5, rtol=0)
    assert np.allclose(rows[100:, 12:], platform.leg_lengths(rows[100:, :6]), atol=1e-7, rtol=0)


def test_initial_pose_is_where_the_multibody_starts(platform):
    pose0 = np.array([0.01, -0.01, 0.005, 0.02, -0.01, 0.03])
    result = etzd.simulate(platform, "ellipse", etzd.ZD(lam=100.0), plant="mujoco", duration=0.3, initial_pose=pose0)
    assert np.allclose(result.pose_actual[0], pose0, atol=1e-9)
    assert np.max(np.abs(result.error[-1, :3])) < 1e-4  # converged onto the path


def test_unstable_setting_raises_with_the_samples_kept(platform, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to MUJOCO_LOG.TXT in the working folder
    plant = etzd.mujoco.plant(armature=0.0, gain=1e9)
    assert plant.name == "mujoco[armature=0.0,gain=1000000000.0]"
    # Either blow-up check may fire first; measured: after step 1 the tips stand > 1 mm off their anchors.
    blow_up = "(a leg tip separated from its platform anchor|the physics engine found a bad acceleration)"
    with pytest.raises(
        SimulationError, match=rf"^simulation stopped at step \d+ \(t = [0-9.e-]+ s\): {blow_up}"
    ) as info:
        etzd.simulate(platform, "ellipse", etzd.ZD(lam=100.0), plant=plant)
    assert str(info.value).endswith(f"; {len(info.value.result)} samples kept in exc.result")
    kept = info.value.result
    assert 0 < len(kept) < 16000 and info.value.step == len(kept) - 1  # measured: step 1, 2 rows
    assert kept.params["plant"] == plant.name and np.all(np.isfinite(kept.pose_actual))


@pytest.mark.parametrize(
    "options, message",
    [(dict(stiffness=1.0), "unknown option"), (dict(timestep=1e-3), "unknown option"), (dict(gain=-1.0), "gain")],
    ids=["unknown", "period", "value"],
)
def test_plant_options_are_checked_when_made(options, message):
    with pytest.raises(EtzdError, match=message):
        etzd.mujoco.plant(**options)


def test_cli_mujoco_model_writes_a_loadable_model(tmp_path):
    from etzd.cli import main

    out = tmp_path / "hexapod.xml"
    assert main(["mujoco-model", "--out", str(out), "--payload-mass", "3.5"]) == 0
    model = mujoco.MjModel.from_xml_string(out.read_text())
    assert model.nu == 6 and model.neq == 6


# The best configurations of the triggers issue (benchmarks/bench_triggers.py), lambda = 50.
BEST = {
    "rhomboid-threshold-feedforward": ("rhomboid", "threshold", None, (("epsilon", 2.5e-6),), "feedforward"),
    "ellipse-etzd-floor-feedforward": ("ellipse", "etzd-floor", 15.0, (("epsilon", 2e-6),), "feedforward"),
}


@pytest.mark.parametrize("case", sorted(BEST))
def test_best_triggers_track_on_the_physics_plant(case):
    """The sparsest triggers of the legs plant still track within 1e-4 m on the multibody plant.

    Measured (8 s): rhomboid threshold + feedforward, legs 212 updates at MAPE 2.58e-6 m, mujoco
    16000 at 2.80e-5 m; ellipse etzd-floor + feedforward, legs 208 at 2.07e-6 m, mujoco 15957 at
    7.57e-5 m.  The servo lag and the sag (see test_mujoco_plant_tracks_both_tasks) keep |e| above
    the triggers' epsilon (2-2.5 um), so on the physics plant they fire at almost every sample: the
    savings of a threshold rule need a plant that follows the command, or an epsilon above the
    servo's steady error.
    """
    task, controller, gamma, options, hold = BEST[case]
    legs = etzd.RunConfig(task, controller, 50.0, gamma, options=options, actuator=hold).run()
    multibody = etzd.RunConfig(task, controller, 50.0, gamma, options=options, actuator=hold, plant="mujoco").run()
    assert legs.update_count < 320 < multibody.update_count
    assert multibody.metrics["MAPE"] <= 1e-4 and multibody.metrics["MAOE"] <= 1e-4
