"""Tests of etzd.batch and `etzd sweep`: value parsing, tidy CSV, determinism, parallel = serial, resume."""

from __future__ import annotations

import io

import pytest

import etzd.batch.worker as worker_mod
from _interrupt import Interrupt
from etzd.batch import CSV_COLUMNS, Runner, parse_values, progress_bar, run_sweep, sweep_configs
from etzd.cli import main
from etzd.config import RunConfig
from etzd.errors import EtzdError

DURATION = 0.05  # 100 samples: fast, yet ETZD holds the input at some of them


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("1:5:1", [1.0, 2.0, 3.0, 4.0, 5.0]),
        ("1:10:3", [1.0, 4.0, 7.0, 10.0]),
        ("1:9:3", [1.0, 4.0, 7.0]),  # stop not on the grid: left out
        ("0.1:0.3:0.1", [0.1, 0.2, 0.3]),  # no binary noise, stop kept
        ("5:5:1", [5.0]),
        ("10,20,15", [10.0, 20.0, 15.0]),
        (" 2.5 ", [2.5]),
    ],
)
def test_parse_values(text, expected):
    assert parse_values(text) == expected


def test_listed_values_are_taken_exactly():
    """Two distinct listed values stay distinct (never rounded into one reported "given twice")."""
    assert parse_values("1.0000000000001,1") == [1.0000000000001, 1.0]
    assert parse_values("0.1,0.2,0.3") == [0.1, 0.2, 0.3]


def test_parse_values_paper_grids():
    assert len(parse_values("1:100:1")) == 100
    values = parse_values("10:2500:10")
    assert len(values) == 250 and values[0] == 10.0 and values[-1] == 2500.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "expected start:stop:step"),
        ("1:2", "expected start:stop:step"),
        ("a:2:1", "not a number"),
        ("1:2:0", "step must be positive"),
        ("1:2:-1", "step must be positive"),
        ("3:1:1", "below start"),
        ("1,,2", "not a number"),
        ("1,nan", "not finite"),
        ("1,inf", "not finite"),
        ("1,2,1", "given twice"),
        ("0:1e9:1", "more than"),
        ("1:2:5e-324", "'1:2:5e-324' gives infinitely many values, more than 100000"),
        ("1:1.000000000001:1e-13", "step 1e-13 is finer than the 12 significant digits"),
    ],
)
def test_parse_values_errors(text, message):
    with pytest.raises(EtzdError, match=message):
        parse_values(text)


def test_config_key_names_the_run():
    a = RunConfig("rhomboid", "ETZD", 50, 15).resolved()
    assert a.controller == "etzd" and a.controller_label == "ETZD" and a.duration == 8.0
    assert a.key() == RunConfig("rhomboid", "etzd", 50.0, 15.0, duration=8.0).resolved().key()
    assert a.key() != RunConfig("rhomboid", "ETZD", 50, 16).resolved().key()
    assert a.key() != RunConfig("rhomboid", "ETZD", 50, 15, actuator="ideal").resolved().key()
    # ZD has no gamma: one given is refused, not dropped.
    with pytest.raises(EtzdError, match="gamma: the zd controller takes no gamma"):
        RunConfig("rhomboid", "ZD", 50, 15)
    with pytest.raises(EtzdError, match="gamma is required"):
        RunConfig("rhomboid", "ETZD", 50)
    with pytest.raises(EtzdError, match="unknown controller"):
        RunConfig("rhomboid", "PID", 50)


def _specs(values=(10.0, 40.0, 70.0, 100.0, 130.0, 160.0)):
    return sweep_configs(
        "rhomboid",
        ["zd", "etzd"],
        "lambda",
        list(values),
        None,
        15.0,
        duration=DURATION,
        plant="pose",
        jacobian="paper",
    )


def test_sweep_csv_is_tidy_and_deterministic(tmp_path):
    out = run_sweep(_specs((10.0, 50.0)), "lambda", tmp_path / "a", workers=1, progress=False)
    lines = out.csv.read_text().splitlines()
    assert lines[0].split(",") == list(CSV_COLUMNS)
    assert len(lines) == 1 + 4  # two controllers x two lambdas
    rows = out.rows
    assert [r["controller"] for r in rows] == ["zd", "zd", "etzd", "etzd"]  # the registry names
    assert [r["label"] for r in rows] == ["ZD", "ZD", "ETZD", "ETZD"]
    # every effective parameter, defaults included, and the bytes sent
    assert rows[0]["options"] == rows[2]["options"] == "max_interval=0;min_interval=1"
    assert rows[0]["bytes_sent"] == 48 * rows[0]["update_count"] and rows[0]["upload_bytes"] == 0
    assert rows[0]["gamma"] is None and rows[2]["gamma"] == 15.0
    assert rows[0]["update_count"] == rows[0]["samples"] == 100
    assert all(r["plant"] == "pose" and r["jacobian"] == "paper" and r["duration"] == DURATION for r in rows)
    assert (tmp_path / "a" / "sweep_rhomboid_lambda.png").is_file()
    again = run_sweep(_specs((10.0, 50.0)), "lambda", tmp_path / "b", workers=1, progress=False)
    assert again.csv.read_bytes() == out.csv.read_bytes()


def test_parallel_equals_serial(tmp_path):
    serial = run_sweep(_specs(), "lambda", tmp_path / "serial", workers=1, progress=False)
    parallel = run_sweep(_specs(), "lambda", tmp_path / "parallel", workers=2, progress=False)
    assert parallel.simulated == serial.simulated == 12
    assert parallel.csv.read_bytes() == serial.csv.read_bytes()


def test_resume_after_interrupt(tmp_path, monkeypatch):
    reference = run_sweep(_specs(), "lambda", tmp_path / "reference", workers=1, progress=False)
    real = worker_mod.simulate_one
    monkeypatch.setattr(worker_mod, "simulate_one", Interrupt(real, limit=5))
    with pytest.raises(KeyboardInterrupt):
        run_sweep(_specs(), "lambda", tmp_path / "run", workers=1, progress=False)
    assert len(list((tmp_path / "run" / "runs").glob("*.json"))) == 5
    assert not (tmp_path / "run" / "sweep_rhomboid_lambda.csv").exists()
    assert not list((tmp_path / "run").rglob("*.tmp"))  # nothing half-written
    counter = Interrupt(real)
    monkeypatch.setattr(worker_mod, "simulate_one", counter)
    resumed = run_sweep(_specs(), "lambda", tmp_path / "run", workers=1, progress=False, resume=True)
    assert counter.calls == 12 - 5 and resumed.simulated == 7 and resumed.recalled == 5
    assert resumed.csv.read_bytes() == reference.csv.read_bytes()
    # Resuming a finished sweep simulates nothing.
    done = run_sweep(_specs(), "lambda", tmp_path / "run", workers=2, progress=False, resume=True)
    assert counter.calls == 7 and done.simulated == 0
    assert done.csv.read_bytes() == reference.csv.read_bytes()


def test_runner_shares_runs():
    runner = Runner(None, workers=1, progress=False)
    specs = _specs((10.0, 50.0))
    first = runner.metrics(specs)
    second = runner.metrics(specs[::-1])
    assert runner.simulated == 4 and second == first[::-1]
    trace = runner.trace(specs[-1])
    assert trace.update_count == trace.metrics["update_count"] == first[-1]["metrics"]["update_count"]


def test_progress_only_on_a_terminal():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    quiet = io.StringIO()
    with progress_bar(3, "x", stream=quiet) as bar:
        bar.update(3)
    assert quiet.getvalue() == ""
    tty = Tty()
    with progress_bar(3, "x", stream=tty) as bar:
        bar.update(3)
    assert "3/3" in tty.getvalue() and "run/s" in tty.getvalue()
    off = Tty()
    with progress_bar(3, "x", stream=off, enabled=False) as bar:
        bar.update(3)
    assert off.getvalue() == ""


def test_cli_sweep(tmp_path, capsys):
    code = main(
        [
            "sweep",
            "--task",
            "ellipse",
            "--controller",
            "etzd",
            "--param",
            "gamma",
            "--values",
            "10,20",
            "--lambda",
            "50",
            "--plant",
            "pose",
            "--jacobian",
            "paper",
            "--duration",
            str(DURATION),
            "--out",
            str(tmp_path),
            "--workers",
            "1",
            "--quiet",
        ]
    )
    assert code == 0
    assert capsys.readouterr().out == ""
    lines = (tmp_path / "sweep_ellipse_gamma.csv").read_text().splitlines()
    assert len(lines) == 3 and lines[1].startswith("ellipse,etzd,zoh,pose,paper,0.0005,0.05,50.0,10.0,")
    assert (tmp_path / "sweep_ellipse_gamma.png").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--values", "1:0:1"], "below start"),
        (["--values", "x"], "not a number"),
        (["--values", "0,10"], "--param gamma = 0: gamma: expected a positive"),
        (["--task", "square"], "unknown task"),
        (["--controller", "pid"], "unknown controller"),
        (["--controller", "zd"], "the zd controller takes no gamma"),
        (["--param", "lambda", "--values", "10,20"], "--gamma is required"),
        (["--param", "lambda", "--gamma", "5", "--values", "4000"], "unstable"),
        (["--param", "mu", "--gamma", "5"], "--param mu: the etzd controller takes no mu"),
        (
            ["--param", "delay", "--values", "0.5", "--gamma", "5"],
            "delay = 0.5: delay: expected a whole",
        ),
        (["--workers", "0"], "positive integer"),
    ],
)
def test_cli_sweep_bad_input(tmp_path, capsys, args, message):
    base = {"--task": "rhomboid", "--controller": "etzd", "--param": "gamma", "--values": "10,20"}
    for flag, value in zip(args[::2], args[1::2], strict=True):
        base[flag] = value
    argv = ["sweep", *[x for kv in base.items() for x in kv], "--out", str(tmp_path), "--duration", "0.01"]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    err = capsys.readouterr().err
    assert code != 0
    assert len(err.strip().splitlines()) == 1 and message in err
    assert not list(tmp_path.glob("*.csv"))


def _rename_stored_columns(folder, rename: dict, value=None) -> int:
    """Rewrite each stored record's CSV columns under former names (and re-seal it), as an older etzd
    stored them; ``value`` replaces the renamed columns' values (a forgery)."""
    import json

    from etzd.batch.store import _checksum, record_json

    count = 0
    for path in sorted(folder.glob("*.json")):
        record = json.loads(path.read_text())
        spec = {rename.get(k, k): v if k not in rename or value is None else value for k, v in record["spec"].items()}
        record["spec"] = spec
        record["checksum"] = _checksum(record)
        path.write_text(record_json(record))
        count += 1
    return count


def test_a_store_with_the_former_noise_columns_resumes(tmp_path):
    from etzd.sensors import Sensor

    specs = [RunConfig("rhomboid", "zd", lam=lam, duration=DURATION, sensor=Sensor(1e-6, 2e-6)) for lam in (10, 50)]
    first = run_sweep(specs, "lambda", tmp_path, workers=1, progress=False)
    former = {"position_std": "noise_position", "orientation_std": "noise_orientation", "leg_length_std": "noise_legs"}
    assert _rename_stored_columns(tmp_path / "runs", former) == 2
    resumed = run_sweep(specs, "lambda", tmp_path, workers=1, progress=False, resume=True)
    assert (resumed.recalled, resumed.simulated, resumed.rejected) == (2, 0, [])
    assert resumed.csv.read_bytes() == first.csv.read_bytes()
    assert "position_std" in resumed.csv.read_text().splitlines()[0]
    # a former name holding another value is still another run's columns
    _rename_stored_columns(tmp_path / "runs", {"noise_position": "noise_position"}, value=3e-6)
    forged = run_sweep(specs, "lambda", tmp_path, workers=1, progress=False, resume=True)
    assert forged.recalled == 0 and forged.simulated == 2 and len(forged.rejected) == 2
    assert all("CSV columns are not its configuration's" in why for why in forged.rejected)
