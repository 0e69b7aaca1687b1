"""The firing rule is strict: an event when ``J > 0`` (eq. 5), never when ``J == 0``.

ETZD holding a constant pose from rest has ``e = 0`` and ``e_dot = 0`` at every sample, so
``J = V_dot + gamma V = 0`` exactly: it computes the input at ``k = 0`` (no last input exists) and
never again.  A rule ``J >= 0`` would update at every sample: this test tells the two apart, in the
compiled loop and in the Python one."""

from __future__ import annotations

import numpy as np
import pytest

import etzd
from etzd import tasks


def _still() -> etzd.tasks.Task:
    return tasks.Task(
        "still",
        "the home pose, held",
        lambda t: np.zeros((t.size, 6)),
        lambda t: np.zeros((t.size, 6)),
        duration=0.1,
    )


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
@pytest.mark.parametrize("plant", ["pose", "legs"])
def test_zero_J_never_fires(compiled, plant):
    result = etzd.simulate(
        etzd.StewartPlatform.default(), _still(), etzd.ETZD(lam=50.0, gamma=15.0), plant=plant, compiled=compiled
    )
    assert np.all(result.J[1:] == 0.0)
    assert result.update_count == 1 and result.updated[0] and not result.updated[1:].any()
    assert np.all(result.error == 0.0)


def test_positive_J_fires():
    """The same hold, started 1 mm off the path: J > 0 at k = 1 (the held zero input leaves the error),
    so the rule does fire after k = 0; the strictness above is not a rule that never fires."""
    result = etzd.simulate(
        etzd.StewartPlatform.default(),
        _still(),
        etzd.ETZD(lam=50.0, gamma=200.0),
        plant="pose",
        initial_pose=np.array([1e-3, 0, 0, 0, 0, 0]),
    )
    assert result.update_count > 1
