"""The loop's record is allocated without zeroing it (``etzd.simulate._run``): every row the loop
completes must be written whole, in every kind of run, or a run's arrays would carry whatever the
allocator left there.  Each run here is computed twice, once into a record filled with NaN (and flags
with a sentinel) and once into zeros; the two results must be the same bits."""

from __future__ import annotations

import importlib
import types

import numpy as np
import pytest

import etzd
from etzd import RunConfig, Sensor
from etzd.errors import SimulationError
from etzd.results import ARRAY_FIELDS

_SENTINEL = -(2**61) + 12345
simulate_module = importlib.import_module("etzd.simulate")  # the module, not the function of that name


def _filled(fill):
    """A stand-in for the ``np`` module of :mod:`etzd.simulate` whose ``empty`` is ``fill``-filled."""

    def empty(shape, dtype=float):
        if np.dtype(dtype).kind == "f":
            return np.full(shape, fill, dtype=dtype)
        return np.full(shape, _SENTINEL if np.isnan(fill) else 0, dtype=dtype)

    names = {name: getattr(np, name) for name in dir(np) if not name.startswith("__")}
    return types.SimpleNamespace(**{**names, "empty": empty})


def _result(monkeypatch, run, fill: float):
    monkeypatch.setattr(simulate_module, "np", _filled(fill))
    try:
        return run()
    except SimulationError as exc:  # a run that stops: the samples kept are compared
        return exc.result
    finally:
        monkeypatch.setattr(simulate_module, "np", np)


_NOISY = Sensor(1e-5, 2e-5, "difference", 3, leg_length_std=2e-6)

CONFIGS = {
    "zd-pose": RunConfig("rhomboid", "zd", plant="pose", duration=0.5),
    "etzd-legs-exact": RunConfig("ellipse", "etzd", gamma=15.0, plant="legs", jacobian="exact", duration=0.5),
    "etzd-rk45": RunConfig("rhomboid", "etzd", gamma=15.0, plant="pose-rk45", duration=0.2),
    "threshold-feedforward-noisy": RunConfig(
        "rhomboid", "threshold", options=(("epsilon", 1e-4),), actuator="feedforward", plant="legs",
        sensor=_NOISY, duration=0.5,
    ),
    "etzd-foh-delay-loss": RunConfig(
        "ellipse", "etzd", gamma=15.0, actuator="foh", delay=3, loss=0.2, loss_seed=1, duration=0.5
    ),
    "etzd-kalman-integral": RunConfig(
        "rhomboid", "etzd", gamma=15.0, sensor=_NOISY, estimator="kalman", integral_gain=100.0, duration=0.5
    ),
    "etzd-new-input-calibration": RunConfig(
        "rhomboid", "etzd", gamma=15.0, trigger_input="new", calibration_error=1e-4, duration=0.5
    ),
}  # fmt: skip
RUNS = {name: config.run for name, config in CONFIGS.items()}
# a path beyond the stroke, unchecked: the pose plant stops with the last row (the stopping step) kept
RUNS["zd-pose-stroke-exit"] = lambda: RunConfig(
    "ellipse", "zd", plant="pose", task_options={"a": 0.4}, duration=2.0
).run(check_task=False)


def _mujoco(**options):
    mujoco = pytest.importorskip("etzd.mujoco")
    return etzd.simulate(
        etzd.StewartPlatform.default(), "ellipse", etzd.ZD(lam=100.0), plant=mujoco.plant(**options), duration=0.1
    )


RUNS["zd-mujoco"] = _mujoco
# unstable: stops after a step or two, the stopping step's row kept
RUNS["zd-mujoco-blow-up"] = lambda: _mujoco(armature=0.0, gain=1e9)


@pytest.mark.parametrize("name", sorted(RUNS))
def test_a_record_allocated_unzeroed_gives_the_same_bits(monkeypatch, tmp_path, name):
    monkeypatch.chdir(tmp_path)  # MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working folder
    dirty = _result(monkeypatch, RUNS[name], np.nan)
    clean = _result(monkeypatch, RUNS[name], 0.0)
    assert len(dirty) == len(clean) > 0
    for field in ARRAY_FIELDS:
        a, b = np.asarray(getattr(dirty, field)), np.asarray(getattr(clean, field))
        assert a.tobytes() == b.tobytes(), f"{name}: {field} differs where the record was not zeroed"
    assert repr(dirty.metrics) == repr(clean.metrics)
