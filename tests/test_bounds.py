"""Integers never pass through float; contradictory or unbounded sizes are refused before anything is
allocated, with one line naming the field."""

from __future__ import annotations

import re

import numpy as np
import pytest

import etzd
from _fuzz_kinds import covered
from etzd._validate import sample_limit, whole_number
from etzd.batch import Runner
from etzd.errors import EtzdError
from etzd.triggers import MAX_STATE_SIZE, Trigger


@pytest.mark.parametrize("value", [2**53, 2**53 + 1, 2**63 - 2, 2**63 - 1, 0])
def test_integers_are_exact(value):
    assert whole_number("seed", value, 0, 2**63 - 1) == value
    assert etzd.Sensor(position_std=1e-6, seed=value).seed == value


def test_two_seeds_beyond_float_precision_are_two_runs():
    specs = [
        etzd.RunConfig("rhomboid", "zd", lam=50.0, duration=0.05, sensor=etzd.Sensor(position_std=1e-6, seed=seed))
        for seed in (2**53, 2**53 + 1)
    ]
    assert len({s.resolved().key() for s in specs}) == 2
    rows = Runner(None, workers=1, progress=False).metrics(specs)
    assert rows[0]["metrics"]["MAPE"] != rows[1]["metrics"]["MAPE"]
    covered("seeds 2^53 and 2^53+1")


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (2.0**60, "a float too large to be exact; give it as an integer"),
        (2.5, "expected a whole number in [0, 100]"),
        (1e300, "expected a whole number in [0, 100]"),
        (-1, "expected a whole number in [0, 100], got -1"),
        (101, "expected a whole number in [0, 100], got 101"),
        (True, "expected a finite number"),
    ],
)
def test_inexact_or_out_of_range_whole_numbers_are_refused(value, message):
    with pytest.raises(EtzdError, match=message.replace("[", r"\[").replace("]", r"\]")):
        whole_number("field", value, 0, 100 if value != 2.0**60 else None)
    covered(f"whole number {value!r}")


def test_min_interval_above_max_interval_is_refused():
    trigger = Trigger()
    with pytest.raises(EtzdError, match="min_interval 50 is above max_interval 10"):
        trigger.set_intervals(50, 10)
    trigger.set_intervals(10, 10)  # equal: every 10th sample exactly, both hold
    trigger.set_intervals(50, 0)  # no heartbeat: no contradiction
    with pytest.raises(EtzdError, match=r"min_interval: expected a whole number in \[1, 10000000\], got 1e\+300"):
        trigger.set_intervals(1e300, 0)
    covered("min_interval above max_interval")
    covered("min_interval 1e300")


def test_a_huge_trigger_state_is_refused_before_allocation():
    trigger = Trigger()
    trigger.state_size = 10**12
    with pytest.raises(EtzdError, match=f"Trigger.state_size: 1000000000000 is above the limit {MAX_STATE_SIZE}"):
        trigger.new_state()
    covered("trigger state_size 10^12")


def test_a_sample_limit_beyond_memory_is_refused(monkeypatch):
    monkeypatch.setenv("ETZD_MAX_SAMPLES", "1e30")
    with pytest.raises(EtzdError, match=r"ETZD_MAX_SAMPLES: 1e\+30 samples per run is more than this machine's memory"):
        sample_limit()
    monkeypatch.setenv("ETZD_MAX_SAMPLES", "20000000")
    assert sample_limit() == 20_000_000
    covered("ETZD_MAX_SAMPLES 1e30")


@pytest.fixture(scope="module")
def short_run():
    return etzd.simulate(etzd.StewartPlatform.default(), etzd.tasks.rhomboid(), etzd.ZD(50), duration=0.05)


@pytest.mark.parametrize(
    ("name", "kwargs", "message"),
    [
        ("a.gif", {"speed": 1e-12}, r"5e\+12 frames \(fps 30, speed 1e-12\) is more than 4369"),
        ("a.mp4", {"speed": 1e-12}, r"5e\+12 frames \(fps 30, speed 1e-12\) is more than 1000000"),
        ("a.gif", {"dpi": 1e6}, r"dpi: 1e\+06 is above the limit 600"),
    ],
)
def test_animation_sizes_are_checked_before_drawing(short_run, tmp_path, name, kwargs, message):
    from etzd.animation import animate

    with pytest.raises(EtzdError, match=message):
        animate(short_run, tmp_path / name, etzd.StewartPlatform.default(), **kwargs)
    assert list(tmp_path.iterdir()) == []
    covered(f"animation {name} {kwargs}")


def test_a_long_gif_is_refused_by_its_memory(short_run, tmp_path):
    """1000 s at 5 fps is 5000 frames of 240 kB: above the GIF bound, refused before the first frame."""
    from etzd.animation import animate

    class Long:
        t = np.arange(2000) * 0.5
        pose_desired = pose_actual = np.zeros((2000, 6))
        leg_lengths = np.tile(etzd.StewartPlatform.default().home_leg_lengths, (2000, 1))
        updated = np.ones(2000, dtype=bool)

    with pytest.raises(EtzdError, match=r"5e\+03 frames .* is more than 4369 \(a GIF's frames are held in memory"):
        animate(Long(), tmp_path / "long.gif", etzd.StewartPlatform.default(), fps=5)
    covered("animation: a GIF beyond its memory bound")


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"controller": "threshold", "options": "epsilon=1e-6"}, "options: expected a mapping or (name, value) pairs"),
        ({"controller": "threshold", "options": (("epsilon",),)}, "options: expected a mapping or (name, value) pairs"),
        (
            {"controller": "etzd", "gamma": 15.0, "options": {"bogus": 1.0}},
            "bogus: the etzd controller takes no bogus (it takes: min_interval, max_interval)",
        ),
        (
            {"controller": "etzd", "gamma": 15.0, "options": {"gamma": 1.0}},
            "options: 'gamma' is a field of its own, not an option",
        ),
        (
            {"controller": "etzd", "gamma": 15.0, "options": (("min_interval", 2), ("min_interval", 3))},
            "options: 'min_interval' is given twice",
        ),
        ({"controller": "zd", "jacobian": ["exact"]}, "jacobian: expected one of ['exact', 'paper'], got ['exact']"),
    ],
)
def test_run_fields_of_the_wrong_shape_are_one_line(fields, message):
    with pytest.raises(EtzdError) as info:
        etzd.RunConfig("rhomboid", lam=50.0, **fields)
    assert str(info.value) == message or str(info.value).startswith(message)
    covered(f"RunConfig {fields}")


def test_options_as_mapping_or_pairs_are_one_run():
    a = etzd.RunConfig("rhomboid", "threshold", lam=50.0, options={"epsilon": 1e-6})
    b = etzd.RunConfig("rhomboid", "threshold", lam=50.0, options=[("epsilon", 1e-6)])
    assert a.options == b.options == (("epsilon", 1e-6),) and a.key() == b.key()


def _raising_factory():
    raise ZeroDivisionError("division by zero\nsecond line")


@pytest.mark.parametrize(
    ("factory", "message"),
    [
        (_raising_factory, "task 'broken': its factory raised ZeroDivisionError: division by zero"),
        (lambda: 42, "task 'broken': its factory returned a int, not a Task"),
    ],
)
def test_a_task_factory_that_fails_is_one_line(factory, message):
    from etzd import tasks

    tasks.TASKS.add("broken", factory, "fails", replace=True)
    try:
        with pytest.raises(etzd.TaskError) as info:
            etzd.RunConfig("broken", "zd", lam=50.0).run()
    finally:
        tasks.TASKS._entries.pop("broken")
        tasks.TASKS._descriptions.pop("broken")
    assert str(info.value) == message
    covered(f"task factory: {message[16:40]}")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"cluster": "local:999"}, "--cluster: 999 workers is more than"),
        ({"cluster": "local:" + "9" * 40}, "--cluster: expected local:N"),
        ({"scheduler": "tcp://127.0.0.1:99999"}, "--scheduler: port '99999' of 'tcp://127.0.0.1:99999' is not a port"),
        ({"scheduler": "tcp://127.0.0.1:0"}, "is not a port number (1 to 65535)"),
        ({"scheduler": "tcp://:8786"}, "names no host"),
        ({"scheduler": "gopher://host:70"}, "unknown protocol 'gopher'"),
    ],
)
def test_executor_addresses_and_counts_are_checked_at_once(kwargs, message):
    import time

    from etzd.batch import batch_executor

    start = time.monotonic()
    with pytest.raises(EtzdError, match=re.escape(message)):
        with batch_executor(**kwargs):
            pass
    assert time.monotonic() - start < 20.0  # refused at once, not after the 30 s connection time-out
    covered(f"executor {kwargs}")


def test_a_model_mujoco_refuses_is_never_written(tmp_path, capsys):
    pytest.importorskip("mujoco")
    from etzd.cli import main

    out = tmp_path / "model.xml"
    assert main(["mujoco-model", "--payload-mass", "1e-300", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "MuJoCo refuses the model" in err and "mjMINVAL" in err
    assert not out.exists()
    assert main(["mujoco-model", "--payload-mass", "3.5", "--out", str(out)]) == 0
    assert 'mass="3.5"' in out.read_text()
    covered("mujoco-model --payload-mass 1e-300")


def test_a_pathlib_task_is_a_file_task(tmp_path):
    from pathlib import Path

    rows = "".join(f"{0.1 * k:g},{0.001 * k:g},0,0,0,0,0\n" for k in range(6))
    csv = tmp_path / "path.csv"
    csv.write_text("t,x,y,z,phi,theta,psi\n" + rows)
    config = etzd.RunConfig(Path(csv), "zd", lam=50.0)
    assert config.task == str(csv) and config.key() == etzd.RunConfig(str(csv), "zd", lam=50.0).key()
    assert config.run().update_count == 1000
