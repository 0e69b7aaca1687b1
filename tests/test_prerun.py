"""What a run does before it starts compiles nothing, and computes what the compiled kernels would.

The legs of a batch of poses, the workspace check of a path and the leg clearance are numpy
(``etzd._core.legs_numpy``, ``etzd._core.workspace``): the legs agree bit for bit with the loop's
compiled kernel, and building a platform and planning a run in a fresh process with an empty numba
cache triggers no compilation.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import etzd
from etzd._core import kinematics as K
from etzd._core import layout as L
from etzd._core.legs_numpy import legs

PLATFORM = etzd.StewartPlatform.default()


def _poses() -> np.ndarray:
    rng = np.random.default_rng(11)
    t = np.arange(2000) * 5e-4
    tasks = [etzd.tasks.get(name).sample(t)[0] for name in ("rhomboid", "ellipse")]
    return np.vstack([rng.uniform(-0.08, 0.08, (3000, 6)), rng.uniform(-1.0, 1.0, (500, 6)), *tasks])


@pytest.mark.parametrize("kind", [-1, L.KIND_PAPER, L.KIND_EXACT])
def test_numpy_legs_equal_the_compiled_kernel_bit_for_bit(kind):
    poses = _poses()
    m = poses.shape[0]
    lv, lens = np.empty((m, 6, 3)), np.empty((m, 6))
    A = np.empty((m, 6, 6)) if kind >= 0 else np.empty((m, 1, 1))
    K.batch_legs(PLATFORM.model, poses, kind, lv, lens, A)
    got_lv, got_lens, got_A = legs(PLATFORM.model, poses, kind)
    np.testing.assert_array_equal(got_lv, lv)
    np.testing.assert_array_equal(got_lens, lens)
    if kind < 0:
        assert got_A is None
    else:
        np.testing.assert_array_equal(got_A, A)


def test_the_paper_and_exact_jacobians_differ_by_the_euler_rate_map():
    pose = np.array([0.01, -0.02, 0.015, 0.1, -0.2, 0.3])
    _, _, paper = legs(PLATFORM.model, pose[None], L.KIND_PAPER)
    _, _, exact = legs(PLATFORM.model, pose[None], L.KIND_EXACT)
    E = etzd.kinematics.euler_rate_matrix(pose[3:])
    np.testing.assert_allclose(exact[0, :, 3:], paper[0, :, 3:] @ E, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(exact[0, :, :3], paper[0, :, :3])


def test_a_run_records_the_leg_lengths_the_numpy_legs_give():
    result = etzd.simulate(PLATFORM, "rhomboid", etzd.ETZD(lam=50.0, gamma=15.0), plant="pose", duration=0.05)
    np.testing.assert_array_equal(result.leg_lengths, etzd.kinematics.leg_lengths(PLATFORM, result.pose_actual))


_PLAN_ONLY = """
import json, sys
from numba.core import event
compiled = []
class Listener(event.Listener):
    def on_start(self, ev):
        compiled.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev):
        pass
event.register("numba:compile", Listener())
import etzd
config = etzd.RunConfig(task="rhomboid", controller="etzd", lam=50.0, gamma=15.0, actuator="feedforward", plant="legs",
                        initial_pose=(0.001, 0.0, 0.0, 0.0, 0.0, 0.0))
config.plan()
etzd.StewartPlatform.default().leg_clearance([[0.0, 0.0, 0.01, 0.0, 0.0, 0.0]] * 3)
json.dump(compiled, sys.stdout)
"""


def test_planning_a_run_compiles_nothing(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    env.pop("NUMBA_DISABLE_JIT", None)
    done = subprocess.run([sys.executable, "-c", _PLAN_ONLY], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == []
