"""The MuJoCo plant's compiled period (``mj_step`` called from the compiled loop) equals the Python one, bit for bit.

The Python path (``compiled=False``: the loop's Python definition calling ``HexapodSim.step``) is the
reference: every record, status and failure of a compiled run must be the same.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import etzd  # noqa: E402
from etzd.errors import SimulationError  # noqa: E402
from etzd.mujoco import (  # noqa: E402
    STATUS_BAD_ACCELERATION,
    STATUS_BAD_STATE,
    STATUS_CONSTRAINT,
    STATUS_NONFINITE,
    STATUS_OK,
    HexapodSim,
)
from etzd.mujoco._compiled import step_kernel  # noqa: E402
from etzd.mujoco._runs import MujocoRun  # noqa: E402

TAU = 5e-4
PLATFORM = etzd.StewartPlatform.default()
FIELDS = ("pose_actual", "pose_measured", "leg_lengths", "u", "u_applied", "J", "updated")


def _same(a, b) -> bool:
    return all(np.asarray(getattr(a, f)).tobytes() == np.asarray(getattr(b, f)).tobytes() for f in FIELDS)


def _refuse(*args):
    raise AssertionError("the Python step ran")


@pytest.fixture
def no_python_step(monkeypatch):
    """A compiled run never steps the simulator from Python."""
    monkeypatch.setattr(MujocoRun, "step", _refuse)


@pytest.mark.parametrize("options", [{}, {"substeps": 2}, {"leg_contacts": True}, {"hold_gravity": True}], ids=str)
def test_a_compiled_run_equals_the_python_run(options, monkeypatch):
    plant = etzd.mujoco.plant(**options)
    run = lambda compiled: etzd.simulate(  # noqa: E731
        PLATFORM, "ellipse", etzd.ETZD(lam=100.0, gamma=25.0), plant=plant, duration=0.1, compiled=compiled
    )
    python = run(False)
    with monkeypatch.context() as patch:
        patch.setattr(MujocoRun, "step", _refuse)
        compiled = run(None)
    assert len(compiled) == len(python) == 200 and _same(compiled, python)
    assert compiled.params == python.params


def test_a_diverging_run_fails_the_same_way(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warning to MUJOCO_LOG.TXT in the working folder
    plant = etzd.mujoco.plant(armature=0.0, gain=1e9)

    def failure(compiled):
        with pytest.raises(SimulationError) as info:
            etzd.simulate(PLATFORM, "ellipse", etzd.ZD(lam=100.0), plant=plant, compiled=compiled)
        return info.value

    slow = failure(False)
    with monkeypatch.context() as patch:
        patch.setattr(MujocoRun, "step", _refuse)
        fast = failure(None)
    assert str(fast) == str(slow) and fast.step == slow.step and _same(fast.result, slow.result)
    assert "the physics engine" in str(fast) or "leg tip separated" in str(fast)


def _pair(**options):
    """Two simulators at rest, one stepped from Python, one by the compiled kernel."""
    python, fast = HexapodSim(PLATFORM, **options), HexapodSim(PLATFORM, **options)
    kernel, params, state = step_kernel(fast, TAU)
    return python, fast, lambda k, u, out: kernel(params, state, k, u, TAU, out)


def _perturb_velocity(sim):
    sim.data.qvel[0] = 1e11  # MuJoCo's bad-velocity check: it warns, resets and goes on


def _perturb_position(sim):
    sim.data.qpos[0] += 0.01  # the platform 1 cm off the leg tips: the gap check at the next step


@pytest.mark.parametrize(
    "perturb, u, code",
    [
        (None, np.full(6, np.nan), STATUS_NONFINITE),  # MuJoCo's bad-control warning
        (_perturb_velocity, np.zeros(6), STATUS_BAD_STATE),
        (_perturb_position, np.zeros(6), STATUS_CONSTRAINT),
    ],
    ids=["control", "velocity", "constraint"],
)
def test_the_kernel_maps_each_failure_as_the_python_step(tmp_path, monkeypatch, perturb, u, code):
    monkeypatch.chdir(tmp_path)
    python, fast, step = _pair()
    out_python, out_fast = np.zeros(18), np.zeros(18)
    for k in range(3):  # three good periods, then the failure, which is sticky
        assert python.step(np.full(6, 0.01), TAU) == step(k, np.full(6, 0.01), out_fast) == STATUS_OK
        python.output(out_python)
        assert out_python.tobytes() == out_fast.tobytes()
    for sim in (python, fast):
        if perturb is not None:
            perturb(sim)
    assert python.step(u, TAU) == step(3, u, out_fast) == code
    time = fast.time
    assert step(4, np.zeros(6), out_fast) == code and fast.time == time  # sticky: no more steps
    assert python.data.qpos.tobytes() == fast.data.qpos.tobytes()


def test_the_kernel_reports_a_bad_acceleration(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    python, fast, step = _pair(armature=0.0, gain=1e9)
    out = np.zeros(18)
    codes_python = [python.step(np.full(6, 0.3), TAU) for _ in range(5)]
    codes_fast = [step(k, np.full(6, 0.3), out) for k in range(5)]
    assert codes_fast == codes_python and STATUS_BAD_ACCELERATION in codes_fast


def test_the_kernel_sets_the_run_period():
    sim = HexapodSim(PLATFORM, substeps=4)
    _, params, state = step_kernel(sim, 1e-3)
    assert sim.model.opt.timestep == 2.5e-4 and sim.tau == 1e-3 and state[0] == STATUS_OK


def test_without_the_loaded_library_the_run_steps_from_python(monkeypatch):
    from etzd.mujoco import _compiled

    monkeypatch.setattr(_compiled, "_loaded_mj_step", lambda: None)
    sim = HexapodSim(PLATFORM)
    assert step_kernel(sim, TAU) is None
    calls = []
    step = MujocoRun.step
    monkeypatch.setattr(MujocoRun, "step", lambda self, *args: calls.append(1) or step(self, *args))
    etzd.simulate(PLATFORM, "ellipse", etzd.ZD(lam=100.0), plant="mujoco", duration=0.01)
    assert len(calls) == 20


def test_compiled_true_takes_the_compiled_step(no_python_step):
    result = etzd.simulate(PLATFORM, "ellipse", etzd.ZD(lam=100.0), plant="mujoco", duration=0.01, compiled=True)
    assert len(result) == 20
