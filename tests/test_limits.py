"""Work bounds: a run, a sweep or a parameter that would exhaust memory or overflow is refused
up front, in one line naming the limit and how to go past it -- fast, never a MemoryError."""

from __future__ import annotations

import os
import time

import pytest

from _fuzz_kinds import covered
from etzd import ETZD, ZD, RunConfig, Sensor, StewartPlatform, simulate, tasks
from etzd._validate import MAX_SAMPLES, SAMPLES_LIMIT_ENV, sample_count
from etzd.actuators import Hold
from etzd.batch.montecarlo import seeded_configs
from etzd.cli import main
from etzd.config import _file_digest
from etzd.errors import ConfigError, EtzdError

FAST_S = 2.0  # every refusal here comes before any allocation


def _cli_error(argv, capsys, pattern: str) -> None:
    start = time.perf_counter()
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and pattern in err, (code, err)
    assert time.perf_counter() - start < FAST_S


@pytest.mark.parametrize(
    ("options", "pattern"),
    [
        (["--duration", "1e6"], "shorter runs or a larger tau"),
        (["--tau", "1e-9"], "shorter runs or a larger tau"),
        (["--duration", "1e12"], "above the limit 1e+06 s"),
        (["--lambda", "1e300"], "lambda: 1e+300 1/s is above the limit"),
        (["--gamma", "1e300"], "gamma: 1e+300 1/s is above the limit"),
        (["--position-std", "1e9"], "--position-std: 1000000000.0 m is above the limit"),
        (["--orientation-std", "1e9"], "--orientation-std: 1000000000.0 rad is above the limit"),
        (["--position-std", "0.001", "--seed", "-1"], "--seed: expected a whole number"),
    ],
)
def test_run_beyond_a_limit_is_one_line(options, pattern, capsys):
    _cli_error(["run", "--task", "rhomboid", "--gamma", "1", *options], capsys, pattern)
    covered(f"run option beyond its limit: {options[0]} {options[1]}")


def test_reproduce_points_are_bounded(capsys, tmp_path):
    _cli_error(["reproduce", "--out", str(tmp_path), "--points", "1000000000"], capsys, "above the limit of 100000")
    covered("reproduce --points beyond its limit")


def test_the_sample_limit_names_its_override(monkeypatch):
    assert sample_count(8.0, 5e-4) == 16000
    with pytest.raises(EtzdError, match=SAMPLES_LIMIT_ENV):
        sample_count(MAX_SAMPLES * 1e-3 + 1.0, 1e-3)
    monkeypatch.setenv(SAMPLES_LIMIT_ENV, "100")
    with pytest.raises(EtzdError, match="limit of 100 samples"):
        RunConfig("rhomboid", "zd", duration=1.0, tau=1e-3)
    with pytest.raises(EtzdError, match="limit of 100 samples"):
        simulate(StewartPlatform.default(), tasks.get("rhomboid"), ZD(50.0), duration=1.0, tau=1e-3)
    covered("run: samples beyond the limit set in the environment")
    monkeypatch.setenv(SAMPLES_LIMIT_ENV, "lots")
    with pytest.raises(EtzdError, match=f"{SAMPLES_LIMIT_ENV}: expected a positive number"):
        sample_count(1.0, 1e-3)
    covered("environment: sample limit not a number")


def test_parameters_are_bounded():
    for make, pattern in [
        (lambda: ZD(1e12), "lambda"),
        (lambda: ETZD(50.0, 1e12), "gamma"),
        (lambda: Sensor(0.0, 0.0, seed=-1), "sensor seed"),
        (lambda: Sensor(0.0, 0.0, leg_length_std=1e6), "leg_length_std"),
        (lambda: Hold(delay=10**12), "delay"),
        (lambda: RunConfig("rhomboid", "zd", loss=1.5), "loss"),
    ]:
        with pytest.raises(EtzdError, match=pattern):
            make()
        covered(f"parameter beyond its limit: {pattern}")
    with pytest.raises(EtzdError, match="longer than the run"):
        simulate(StewartPlatform.default(), "rhomboid", ZD(50.0), duration=0.01, actuator=Hold(delay=100))
    covered("parameter beyond its limit: delay longer than the run")


def test_monte_carlo_runs_are_bounded():
    config = RunConfig("rhomboid", "zd", sensor=Sensor(1e-4, 0.0))
    with pytest.raises(EtzdError, match="runs per sweep"):
        seeded_configs([config] * 20, range(100_000))
    covered("sweep: values x seeds beyond the run limit")


def test_file_digest_follows_edits_and_refuses_fifos(tmp_path):
    path = tmp_path / "task.csv"
    path.write_text("t,x\n0,1\n")
    first = _file_digest(str(path), "a task CSV file")
    path.write_text("t,x\n0,2\n1,3\n")
    assert _file_digest(str(path), "a task CSV file") != first
    fifo = tmp_path / "fifo.csv"
    os.mkfifo(fifo)
    start = time.perf_counter()
    with pytest.raises(ConfigError, match="not a regular file"):
        _file_digest(str(fifo), "a task CSV file")
    assert time.perf_counter() - start < FAST_S
    covered("file digest: a FIFO")
