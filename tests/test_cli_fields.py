"""The command line's run fields, flags shared across commands, error format and exit codes, outputs."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

import etzd
from etzd._cli.fields import CLI_NAMES, run_fields
from etzd.cli import build_parser, main


def cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _json(capsys, *argv) -> dict:
    code, out, err = cli(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


# ----------------------------------------------------------------------------- every field reachable


def test_fields_read_from_the_source_are_the_dataclass_fields():
    declared = {
        f.name: f for f in dataclasses.fields(etzd.RunConfig) if f.name not in ("options", "sensor", "task_options")
    }
    read = {f.field: f for f in run_fields().values()}
    assert list(read) == list(declared)
    for name, field in declared.items():
        default = None if field.default is dataclasses.MISSING else field.default
        assert read[name].default == default, name
        assert read[name].name == CLI_NAMES.get(name, name)


@pytest.mark.parametrize("command", ["run", "sweep", "pareto"])
def test_every_run_field_has_a_flag(command):
    sub = build_parser()._subparsers._group_actions[0].choices[command]
    flags = set(sub._option_string_actions)
    own = {"controller", "gamma", "actuator"} if command == "pareto" else set()  # the Pareto grid sets them
    for field in run_fields().values():
        if field.name not in own:
            assert f"--{field.name.replace('_', '-')}" in flags, (command, field.name)
    assert "--set" in flags and "--plugin" in flags


def test_channel_flags_and_set_build_the_same_config(capsys):
    by_flags = _json(capsys, "run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.1",
                     "--delay", "2", "--loss", "0.1", "--loss-seed", "3")  # fmt: skip
    by_set = _json(capsys, "run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.1",
                   "--set", "delay=2", "--set", "loss=0.1", "--set", "loss-seed=3")  # fmt: skip
    api = etzd.RunConfig("rhomboid", "zd", duration=0.1, delay=2, loss=0.1, loss_seed=3)
    assert by_flags["config"] == by_set["config"] == json.loads(json.dumps(api.to_dict()))
    assert by_flags["update_count"] == api.run().update_count


def test_etzd_floor_from_the_command_line(capsys):
    code, _, err = cli(capsys, "run", "--task", "rhomboid", "--controller", "etzd-floor", "--gamma", "15")
    assert code == 2 and err == "etzd run: error: --epsilon is required for the etzd-floor controller\n"
    flag = _json(capsys, "run", "--task", "rhomboid", "--controller", "etzd-floor", "--gamma", "15",
                 "--epsilon", "2e-6", "--duration", "0.5")  # fmt: skip
    given = _json(capsys, "run", "--task", "rhomboid", "--controller", "etzd-floor", "--gamma", "15",
                  "--set", "epsilon=2e-6", "--duration", "0.5")  # fmt: skip
    api = etzd.simulate(etzd.StewartPlatform.default(), "rhomboid", etzd.ETZDFloor(50, 15, 2e-6), duration=0.5)
    assert flag["update_count"] == given["update_count"] == api.update_count < 1000


def test_task_options_from_the_command_line(capsys):
    out = _json(capsys, "run", "--task", "ellipse", "--controller", "zd", "--duration", "0.2", "--set", "task.period=2")
    api = etzd.RunConfig("ellipse", "zd", 50.0, task_options={"period": 2.0}, duration=0.2).run()
    assert out["config"]["task_options"] == {"period": 2.0} == out["params"]["task_options"]
    default = etzd.RunConfig("ellipse", "zd", 50.0, duration=0.2).run()
    assert out["MAPE"] == api.metrics["MAPE"] != default.metrics["MAPE"]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--controller", "zd", "--epsilon", "1e-6"], "--epsilon: the zd controller takes no epsilon"),
        (["--controller", "zd", "--set", "mu=1"], "--set mu: the zd controller takes no mu"),
        (["--controller", "zd", "--position-std", "-1e-6"], "--position-std: expected a non-negative"),
        (["--controller", "zd", "--loss", "1.5"], "--loss: expected a probability"),
        (["--controller", "zd", "--delay", "0.5"], "--delay: expected a whole number"),
        (["--controller", "zd", "--set", "lambda"], "--set: expected NAME=VALUE"),
        (["--controller", "zd", "--plant", "rubber"], "unknown plant 'rubber'"),
        (["--controller", "zd", "--set", "task.foo=1"], "task 'rhomboid' takes no option 'foo'"),
        (["--controller", "zd", "--set", "task.period=x"], "--set task.period"),
    ],
)
def test_bad_fields_are_one_line_naming_the_flag(capsys, argv, message):
    try:
        code = main(["run", "--task", "rhomboid", "--duration", "0.1", *argv])
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("etzd run: error: ") and len(err.splitlines()) == 1, err
    assert message in err, err


def test_exit_codes_file_system_1_bad_content_2(capsys, tmp_path):
    code, _, err = cli(capsys, "run", "--task", tmp_path / "missing.csv", "--controller", "zd")
    assert code == 1 and "missing.csv: cannot read file" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("t,x\n0,1\n")
    code, _, err = cli(capsys, "run", "--task", bad, "--controller", "zd")
    assert code == 2 and "bad.csv" in err and err.startswith("etzd run: error: ")


# ----------------------------------------------------------------------------- outputs


def test_run_out_never_replaces_another_run(capsys, tmp_path):
    base = ["run", "--task", "ellipse", "--controller", "zd", "--duration", "0.05", "--out", tmp_path, "--quiet"]
    assert cli(capsys, *base, "--lambda", "100")[0] == 0
    first = (tmp_path / "ellipse_zd.json").read_bytes()
    assert cli(capsys, *base, "--lambda", "100")[0] == 0  # the same run again: its own files
    code, _, err = cli(capsys, *base, "--lambda", "50")
    assert code == 2 and "ellipse_zd.json holds another run" in err and "--name" in err
    assert (tmp_path / "ellipse_zd.json").read_bytes() == first
    assert cli(capsys, *base, "--lambda", "50", "--name", "slow", "--formats", "png,svg")[0] == 0
    assert (tmp_path / "slow.json").is_file() and (tmp_path / "slow_pose.svg").is_file()
    assert json.loads((tmp_path / "slow.json").read_text())["config"]["lam"] == 50.0
    assert cli(capsys, *base, "--lambda", "50", "--overwrite")[0] == 0
    assert json.loads((tmp_path / "ellipse_zd.json").read_text())["config"]["lam"] == 50.0


def test_table_and_summary_say_what_ran(capsys):
    code, out, _ = cli(capsys, "run", "--task", "rhomboid", "--controller", "threshold", "--duration", "0.05")
    assert code == 0 and "controller 'threshold': epsilon=2e-06, max_interval=0, min_interval=1" in out
    assert "bytes_sent" in out and "upload_bytes" in out


def test_monte_carlo_at_one_point(capsys, tmp_path):
    code, out, err = cli(capsys, "sweep", "--task", "ellipse", "--gamma", "25", "--position-std", "1e-6",
                         "--orientation-std", "1e-6", "--seeds", "0:3", "--duration", "0.05", "--workers", "1",
                         "--out", tmp_path)  # fmt: skip
    assert code == 0, err
    assert "ETZD (3 runs, seeds 0:3): update_count" in out and "(mean [95% interval])" in out
    summary = (tmp_path / "sweep_ellipse_point_summary.csv").read_text().splitlines()
    assert len(summary) == 2 and not list(tmp_path.glob("*.png"))
    assert len((tmp_path / "sweep_ellipse_point.csv").read_text().splitlines()) == 4


def test_sweep_of_a_trigger_parameter_has_its_column(capsys, tmp_path):
    code, _, err = cli(capsys, "sweep", "--task", "rhomboid", "--controller", "etzd-floor", "--gamma", "15",
                       "--param", "epsilon", "--values", "1e-6,4e-6", "--duration", "0.2", "--workers", "1",
                       "--out", tmp_path, "--quiet")  # fmt: skip
    assert code == 0, err
    header, *rows = (tmp_path / "sweep_rhomboid_epsilon.csv").read_text().splitlines()
    assert header.split(",")[-1] == "epsilon" and [r.split(",")[-1] for r in rows] == ["1e-06", "4e-06"]
    counts = [int(r.split(",")[header.split(",").index("update_count")]) for r in rows]
    assert counts[0] > counts[1]  # a higher floor holds more often
    assert (tmp_path / "sweep_rhomboid_epsilon.png").is_file()


def test_a_path_that_does_not_start_at_home_is_warned(capsys, tmp_path):
    t = np.linspace(0.0, 1.0, 101)
    pose = etzd.tasks.get("ellipse").pose(t) + np.array([0.01, 0, 0, 0, 0, 0])
    path = tmp_path / "offset.csv"
    np.savetxt(path, np.column_stack([t, pose]), delimiter=",", header="t,x,y,z,phi,theta,psi", comments="")
    code, _, err = cli(capsys, "run", "--task", path, "--controller", "zd", "--duration", "0.05", "--quiet")
    assert code == 0 and err.startswith("etzd run: warning: the task starts 0.01 m / 0 rad away from home")
    start = ",".join(f"{v:.9g}" for v in pose[0])
    code, _, err = cli(capsys, "run", "--task", path, "--controller", "zd", "--duration", "0.05", "--quiet",
                       "--initial-pose", start)  # fmt: skip
    assert code == 0 and err == ""


def test_pareto_takes_the_model_flags(capsys, tmp_path):
    toml = tmp_path / "hexapod.toml"
    etzd.StewartPlatform.default().to_toml(toml)
    code, _, err = cli(capsys, "pareto", "--task", "rhomboid", "--lambda", "40", "--plant", "pose", "--platform", toml,
                       "--points", "1", "--duration", "0.05", "--workers", "1", "--out", tmp_path, "--quiet",
                       "--name", "p")  # fmt: skip
    assert code == 0, err
    summary = json.loads((tmp_path / "p.json").read_text())
    assert summary["reference"]["update_count"] == 100
    stored = [json.loads(p.read_text())["config"] for p in (tmp_path / "runs").glob("*.json")]
    assert stored and all(c["lam"] == 40.0 and c["plant"] == "pose" and c["platform"] for c in stored)
    code, _, err = cli(capsys, "pareto", "--task", "rhomboid", "--set", "epsilon=1e-6", "--out", tmp_path)
    assert code == 2 and "--set epsilon: the Pareto study sets" in err


# ----------------------------------------------------------------------------- light parsing


def test_unknown_flag_is_reported_by_its_command():
    proc = subprocess.run(
        [sys.executable, "-m", "etzd", "pareto", "--task", "rhomboid", "--out", "x", "--epsilon", "1"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and proc.stderr == "etzd pareto: error: unrecognized arguments: --epsilon 1\n"


def test_help_imports_no_numerical_module():
    code = (
        "import sys\n"
        "from etzd.cli import build_parser\n"
        "parser = build_parser()\n"
        "parser.format_help()\n"
        "for name, sub in parser._subparsers._group_actions[0].choices.items(): sub.format_help()\n"
        "heavy = [m for m in ('numpy', 'numba', 'matplotlib', 'scipy', 'etzd.controllers') if m in sys.modules]\n"
        "print(heavy)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert proc.stdout.strip() == "[]"


def test_lazy_package_names_resolve():
    for name in etzd.__all__:
        assert getattr(etzd, name) is not None, name
    assert callable(etzd.simulate) and etzd.simulate.__name__ == "simulate"
    assert set(etzd.__all__) <= set(dir(etzd))
    with pytest.raises(AttributeError):
        etzd.no_such_name  # noqa: B018


# ----------------------------------------------------------------------------- tables, figures, messages


def test_tables_have_dataframes_and_short_reprs(tmp_path):
    pytest.importorskip("pandas")
    configs = [etzd.RunConfig("rhomboid", c, 50.0, g, duration=0.05) for c, g in (("zd", None), ("etzd", 15.0))]
    table = etzd.Study(configs).run(workers=1, progress=False)
    frame = table.to_dataframe()
    assert list(frame["controller"]) == ["zd", "etzd"] and list(frame["label"]) == ["ZD", "ETZD"]
    assert list(frame["bytes_sent"]) == [48 * n for n in frame["update_count"]]
    text = repr(table)
    assert "\n" not in text and text.startswith("StudyTable(2 rows; 0 failed; simulated 2") and len(text) < 200
    from etzd.batch import run_sweep

    out = run_sweep(configs, "lambda", tmp_path, workers=1, progress=False)
    assert out.to_dataframe().shape[0] == 2 and repr(out).startswith("SweepOutput(2 rows")


def test_a_band_of_one_point_is_drawn_as_an_error_bar():
    from etzd.plotting import plot_sweep

    row = {"controller": "etzd", "label": "ETZD", "lambda": 50.0}
    for metric, value in (("update_count", 100.0), ("MAPE", 2e-6), ("AAPE", 1e-6), ("MAOE", 3e-6), ("AAOE", 1e-6)):
        row.update({metric: value, f"{metric}_low": value * 0.9, f"{metric}_high": value * 1.1})
    fig = plot_sweep([row], "lambda", None, band=("{}_low", "{}_high"))
    assert all(len(ax.containers) >= 1 for ax in fig.axes)  # one error bar per metric line
    low, high = fig.axes[0].containers[0].lines[2][0].get_segments()[0][:, 1]
    assert (low, high) == pytest.approx((90.0, 110.0))


def test_path_panel_axes_are_no_tighter_than_the_path():
    from etzd.plotting._run import PATH_AXIS_SHARE, _path_limits

    t = np.linspace(0.0, 1.0, 50)
    desired = np.column_stack([0.1 * np.cos(t), 0.1 * np.sin(t), 0 * t, 0 * t, 0 * t, 0 * t])
    actual = desired + np.array([0, 0, 2e-8, 0, 0, 0])  # a 20 nm offset in z
    (x0, x1), _, (z0, z1) = _path_limits(desired, actual)
    assert z1 - z0 >= PATH_AXIS_SHARE * np.ptp(desired[:, 0]) * 0.999
    assert z0 < 0.0 < 2e-8 < z1 and x0 <= desired[:, 0].min() and x1 >= desired[:, 0].max()


def test_stroke_refusal_prints_the_digits_that_differ():
    platform = etzd.StewartPlatform.default()
    low, high = 0.0, 0.2
    for _ in range(80):  # the height at which the longest leg passes its stroke by about 3e-8 m
        mid = (low + high) / 2
        excess = platform.leg_lengths(np.array([0, 0, mid, 0, 0, 0])).max() - platform.max_leg_length.max()
        low, high = (mid, high) if excess < 3e-8 else (low, mid)
    with pytest.raises(etzd.UnreachablePoseError) as info:
        platform.check_pose(np.array([0, 0, high, 0, 0, 0]))
    length, bounds = str(info.value).split(" length ")[1].split(" m is outside its stroke ")
    upper = bounds.strip("[] m").split(", ")[1]
    assert length != upper and len(length.split(".")[1]) == len(upper.split(".")[1]) >= 8
    assert float(length) > float(upper)


def test_reproduce_takes_a_platform(capsys, tmp_path):
    toml = tmp_path / "hexapod.toml"
    etzd.StewartPlatform.symmetric(base_radius=0.55).to_toml(toml)
    code, _, err = cli(capsys, "reproduce", "--only", "table2", "--duration", "0.05", "--platform", toml,
                       "--workers", "1", "--quiet", "--formats", "png", "--out", tmp_path / "r")  # fmt: skip
    assert code == 0, err
    stored = [json.loads(p.read_text())["config"] for p in (tmp_path / "r" / "runs").glob("*.json")]
    assert stored and all(c["platform"] == str(toml.resolve()) and c["plant"] == "pose" for c in stored)


# ----------------------------------------------------------------------------- the sensor's names


def test_sensor_flags_and_csv_columns_are_the_sensor_field_names():
    sensor = {f.name for f in dataclasses.fields(etzd.Sensor)}
    from etzd._cli.fields import SENSOR_FIELDS

    assert {key for key, _ in SENSOR_FIELDS.values()} <= sensor
    assert all(name == key for name, (key, _) in SENSOR_FIELDS.items())  # one name: the flag is the field
    from etzd.config import CONFIG_COLUMNS

    assert {"position_std", "orientation_std", "leg_length_std"} <= set(CONFIG_COLUMNS)
    assert not any(c.startswith("noise_") for c in CONFIG_COLUMNS)


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (
            ["--noise-position", "1e-6", "--noise-orientation", "2e-6", "--noise-legs", "3e-6"],
            ["--noise-position", "--noise-orientation", "--noise-legs"],
        ),
        (
            ["--set", "noise_position=1e-6", "--set", "noise-orientation=2e-6", "--set", "noise_legs=3e-6"],
            ["noise_position", "noise_orientation", "noise_legs"],
        ),
    ],
)
def test_former_sensor_names_still_set_the_sensor_with_a_warning(capsys, argv, named):
    code, out, err = cli(capsys, "run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.01", *argv,
                         "--json")  # fmt: skip
    assert code == 0, err
    sensor = json.loads(out)["config"]["sensor"]
    assert (sensor["position_std"], sensor["orientation_std"], sensor["leg_length_std"]) == (1e-6, 2e-6, 3e-6)
    assert [line.split(" is deprecated")[0].split()[-1] for line in err.splitlines()] == named


def test_former_sensor_flag_warns_once_naming_the_new_flag(capsys):
    code, _, err = cli(capsys, "run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.01",
                       "--noise-position", "1e-6", "--quiet")  # fmt: skip
    assert code == 0
    assert err.strip().splitlines() == ["etzd: warning: --noise-position is deprecated; use --position-std"]
    code, _, err = cli(capsys, "run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.01",
                       "--set", "noise_legs=1e-6", "--quiet")  # fmt: skip
    assert code == 0
    assert err.strip().splitlines() == ["etzd: warning: --set noise_legs is deprecated; use leg_length_std"]


def test_sweep_over_a_former_sensor_name_writes_the_new_column(capsys, tmp_path):
    code, _, err = cli(capsys, "sweep", "--task", "rhomboid", "--controller", "zd", "--param", "noise_position",
                       "--values", "0,1e-6", "--duration", "0.02", "--workers", "1", "--out", tmp_path,
                       "--quiet")  # fmt: skip
    assert code == 0 and "--param noise_position is deprecated; use position_std" in err
    (csv,) = tmp_path.glob("*.csv")
    header, *rows = csv.read_text().splitlines()
    column = header.split(",").index("position_std")
    assert [float(r.split(",")[column]) for r in rows] == [0.0, 1e-6]
