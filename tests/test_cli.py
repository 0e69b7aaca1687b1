"""The command line: `etzd run`, `etzd tasks`, `etzd describe`, one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import etzd
from etzd.cli import main


def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_run_json_equals_api(capsys):
    argv = [
        "run",
        "--task",
        "rhomboid",
        "--controller",
        "etzd",
        "--gamma",
        "15",
        "--lambda",
        "50",
        "--duration",
        "0.5",
        "--plant",
        "pose",
        "--jacobian",
        "paper",
        "--json",
    ]
    code, out, err = run_cli(capsys, *argv)
    assert code == 0, err
    data = json.loads(out)
    api = etzd.simulate(
        etzd.StewartPlatform.default(), "rhomboid", etzd.ETZD(50, 15), duration=0.5, plant="pose", jacobian="paper"
    ).metrics
    for key in ("update_count", "MAPE", "AAPE", "MAOE", "AAOE"):
        assert data[key] == api[key]
    assert data["params"]["gamma"] == 15 and data["params"]["plant"] == "pose"


def test_run_table_and_outputs(capsys, tmp_path):
    code, out, err = run_cli(
        capsys,
        "run",
        "--task",
        "ellipse",
        "--controller",
        "zd",
        "--lambda",
        "100",
        "--duration",
        "0.2",
        "--out",
        str(tmp_path),
    )
    assert code == 0, err
    assert "update_count" in out and "MAPE" in out
    for name in ("ellipse_zd.csv", "ellipse_zd.json", "ellipse_zd_pose.png", "ellipse_zd_errors.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert json.loads((tmp_path / "ellipse_zd.json").read_text())["metrics"]["update_count"] == 400


def test_run_from_csv_task(capsys, tmp_path):
    task = etzd.tasks.get("ellipse")
    t = np.arange(0, 1.0001, 0.001)
    pose = task.pose(t)
    path = tmp_path / "path.csv"
    np.savetxt(path, np.column_stack([t, pose]), delimiter=",", header="t,x,y,z,phi,theta,psi", comments="")
    code, out, err = run_cli(
        capsys, "run", "--task", str(path), "--gamma", "25", "--lambda", "100", "--duration", "0.5", "--json"
    )
    assert code == 0, err
    assert json.loads(out)["samples"] == 1000


def test_tasks_and_describe(capsys):
    code, out, _ = run_cli(capsys, "tasks")
    assert code == 0 and "rhomboid" in out and "ellipse" in out
    code, out, _ = run_cli(capsys, "describe")
    assert code == 0 and "0.574623685" in out


@pytest.mark.parametrize(
    "argv,needle",
    [
        (["run", "--task", "square", "--gamma", "1"], "unknown task 'square'"),
        (["run", "--task", "rhomboid", "--controller", "zd", "--lambda", "-5"], "lambda"),
        (["run", "--task", "rhomboid", "--gamma", "1", "--lambda", "4000"], "tau * lambda"),
        (["run", "--task", "rhomboid", "--lambda", "50"], "--gamma is required"),
        (["run", "--task", "rhomboid", "--controller", "pid", "--gamma", "1"], "unknown controller"),
        (["run", "--task", "rhomboid", "--gamma", "1", "--initial-pose", "1,2"], "--initial-pose"),
    ],
)
def test_bad_input_one_line(capsys, argv, needle):
    code, out, err = run_cli(capsys, *argv)
    assert code != 0
    assert len(err.strip().splitlines()) == 1 and needle in err, err


def test_malformed_csv_one_line(capsys, tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n0.1,abc,0,0,0,0,0\n")
    code, _, err = run_cli(capsys, "run", "--task", str(path), "--gamma", "1")
    assert code != 0 and len(err.strip().splitlines()) == 1 and "bad.csv" in err, err


def test_argparse_errors_are_one_line():
    proc = subprocess.run(
        [sys.executable, "-m", "etzd", "run", "--task", "rhomboid", "--lambda", "x"], capture_output=True, text=True
    )
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "--lambda" in proc.stderr


def test_version_and_help():
    proc = subprocess.run([sys.executable, "-m", "etzd", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and etzd.__version__ in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "etzd", "--help"], capture_output=True, text=True)
    assert proc.returncode == 0 and "run" in proc.stdout


def test_unwritable_output_is_one_line(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code, _, err = run_cli(
        capsys, "run", "--task", "rhomboid", "--gamma", "15", "--duration", "0.01", "--out", str(blocker / "sub")
    )
    assert code != 0 and len(err.strip().splitlines()) == 1 and "file" in err, err
