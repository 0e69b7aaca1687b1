"""The per-run shortcuts give the very same bits: the seeded noise draws kept per process, the
compiled maxima of the metrics."""

from __future__ import annotations

import numpy as np
import pytest

from etzd import Sensor
from etzd._core.layout import NOISE_LEGS, NOISE_POSE, NOISE_SIZE
from etzd.metrics import compute_metrics


def _fresh_noise(sensor: Sensor, n: int) -> np.ndarray:
    """The noise as a new generator draws it: the pose's first, then the legs'."""
    rng = np.random.default_rng(sensor.seed)
    out = np.zeros((n, NOISE_SIZE))
    std = np.array([sensor.position_std] * 3 + [sensor.orientation_std] * 3)
    if np.any(std):
        out[:, NOISE_POSE : NOISE_POSE + 6] = rng.standard_normal((n, 6)) * std
    if sensor.leg_length_std > 0:
        out[:, NOISE_LEGS : NOISE_LEGS + 6] = rng.standard_normal((n, 6)) * sensor.leg_length_std
    return out


@pytest.mark.parametrize(
    "sensor",
    [
        Sensor(1e-5, 2e-5, "ideal", 0),
        Sensor(0.0, 0.0, "difference", 3, leg_length_std=3e-6),
        Sensor(1e-4, 0.0, "filtered", 7, leg_length_std=1e-6),
        Sensor(0.0, 3e-5, "ideal", 0),
    ],
)
def test_seeded_noise_is_a_fresh_generators(sensor):
    first = sensor.noise(500)
    first[:] = 1.0  # the caller's array is its own: the draws kept for the next run stay as drawn
    again = sensor.noise(500)
    assert again.tobytes() == _fresh_noise(sensor, 500).tobytes()
    assert np.any(again[:, NOISE_POSE : NOISE_POSE + 3] != 0.0) == (sensor.position_std > 0)
    assert np.any(again[:, NOISE_LEGS:] != 0.0) == (sensor.leg_length_std > 0)


def test_noise_of_another_seed_or_generator_differs():
    sensor = Sensor(1e-5, 1e-5, "ideal", 0)
    assert not np.array_equal(sensor.noise(200), Sensor(1e-5, 1e-5, "ideal", 1).noise(200))
    given = sensor.noise(200, np.random.default_rng(5))
    assert given.tobytes() == _fresh_noise(Sensor(1e-5, 1e-5, "ideal", 5), 200).tobytes()
    unseeded = Sensor(1e-5, 1e-5, "ideal", None)
    assert not np.array_equal(unseeded.noise(200), unseeded.noise(200))


def _numpy_maxima(error, u, command):
    abs_e = np.abs(error)
    return (
        [abs_e[:, :3].max(), abs_e[:, 3:].max()]
        + [abs_e[:, i].max() for i in range(6)]
        + [np.abs(u).max(), np.abs(command).max()]
    )


@pytest.mark.parametrize("trial", range(12))
def test_metric_maxima_are_numpys(trial):
    rng = np.random.default_rng(trial)
    n = int(rng.integers(1, 40))
    record = rng.standard_normal((n, 31)) * 10.0 ** rng.integers(-8, 2)
    error = record[:, :6] if trial % 2 else np.asfortranarray(record[:, :6])
    u, command = record[:, 12:18], record[:, 18:24]  # strided, as a result's record columns
    if trial % 3 == 0:
        error = error.copy()
        error[rng.integers(n), rng.integers(6)] = np.nan
    metrics = compute_metrics(error, np.ones(n, bool), u, 5e-4, command)
    got = [metrics[k] for k in ("MAPE", "MAOE")] + [metrics[f"max_abs_e_{a}"] for a in "x y z phi theta psi".split()]
    got += [metrics["max_leg_speed"], metrics["max_command_speed"]]
    assert repr(got) == repr([float(v) for v in _numpy_maxima(error, u, command)])


def test_metric_maxima_take_the_largest_magnitude():
    error = np.zeros((4, 6))
    error[2, 1] = -3.0  # a negative error is a large one
    error[1, 4] = 0.5
    u = np.zeros((4, 6))
    u[3, 5] = -2.0
    metrics = compute_metrics(error, np.ones(4, bool), u, 5e-4, u * 0.5)
    assert metrics["MAPE"] == metrics["max_abs_e_y"] == 3.0
    assert metrics["MAOE"] == metrics["max_abs_e_theta"] == 0.5
    assert metrics["max_leg_speed"] == 2.0 and metrics["max_command_speed"] == 1.0


def test_record_file_replaces_a_record_and_leaves_no_temporary(tmp_path):
    from etzd.batch._record_file import write_record

    path = tmp_path / "k.json"
    write_record(path, "one\n")
    write_record(path, "two\n")
    assert path.read_text() == "two\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.json"]


def test_record_file_refuses_what_is_not_a_regular_file(tmp_path):
    from etzd.batch._record_file import write_record
    from etzd.errors import OutputError

    folder = tmp_path / "k.json"
    folder.mkdir()
    with pytest.raises(OutputError, match="k.json"):
        write_record(folder, "one\n")
    assert folder.is_dir()
