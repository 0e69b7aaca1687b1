"""One description of a run (RunConfig), the registries, and file modes."""

from __future__ import annotations

import dataclasses
import json
import os
import stat

import numpy as np
import pytest

import etzd
from etzd import CONTROLLERS, Controller, RunConfig, Trigger, simulate
from etzd._core import layout as L
from etzd._core.jit import TRIGGER_SIG, njit
from etzd.batch import run_sweep, sweep_configs
from etzd.cli import main
from etzd.errors import ConfigError, EtzdError


def test_config_round_trips_and_runs_like_simulate():
    config = RunConfig(
        "ellipse", "etzd", 100, 25, duration=0.2, sensor={"position_std": 1e-6, "seed": 4}, initial_pose=[0.001] * 6
    )
    assert RunConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    result = config.run()
    assert result.config is config
    direct = simulate(
        etzd.StewartPlatform.default(),
        "ellipse",
        etzd.ETZD(100, 25),
        duration=0.2,
        sensor=etzd.Sensor(1e-6, seed=4),
        initial_pose=[0.001] * 6,
    )
    np.testing.assert_array_equal(result.pose_actual, direct.pose_actual)
    np.testing.assert_array_equal(result.updated, direct.updated)


def test_defaults_are_defined_once():
    config = RunConfig("rhomboid", "zd")
    assert (config.tau, config.plant, config.jacobian, config.actuator) == (
        etzd.defaults.TAU,
        etzd.defaults.PLANT,
        etzd.defaults.JACOBIAN,
        etzd.defaults.ACTUATOR,
    )
    import inspect

    params = inspect.signature(simulate).parameters
    assert params["tau"].default == config.tau and params["plant"].default == config.plant
    assert params["jacobian"].default == config.jacobian and params["actuator"].default == config.actuator


@pytest.mark.parametrize(
    "data, match",
    [
        ({"task": "rhomboid", "colour": 1}, "unknown field 'colour'"),
        ({"task": "nowhere"}, "unknown task 'nowhere'"),
        ({"task": "rhomboid", "controller": "zd", "plant": "rubber"}, "unknown plant 'rubber'"),
        ({"task": "rhomboid", "controller": "zd", "actuator": "magic"}, "unknown actuator 'magic'"),
        ({"task": "rhomboid", "lam": -1}, "lambda"),
        ({"task": "rhomboid", "lam": 5000, "controller": "zd"}, "tau \\* lambda >= 2"),
        ({"task": "rhomboid", "controller": "etzd"}, "gamma is required"),
        ({"task": "rhomboid", "controller": "zd", "initial_pose": [0, 0]}, "initial_pose: expected 6"),
    ],
)
def test_bad_config_names_the_field(data, match):
    with pytest.raises(ConfigError, match=match) as info:
        RunConfig.from_dict(data, source="run.json")
    assert str(info.value).startswith("run.json: ") and "\n" not in str(info.value)


def test_cli_names_come_from_the_registries(capsys):
    assert main(["run", "--task", "rhomboid", "--controller", "zd", "--plant", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("etzd run: error: unknown plant 'nope'") and len(err.splitlines()) == 1
    for name in etzd.PLANTS.names():
        assert name in err.split("(known: ")[1]
    assert main(["tasks"]) == 0
    assert capsys.readouterr().out.split()[::1][0] in etzd.tasks.TASKS.names()


# ----------------------------------------------------------------------------- custom entries swept like the built-ins


@njit(TRIGGER_SIG)
def _threshold(params, state, k, sig):
    worst = 0.0
    for i in range(6):
        worst = max(worst, abs(sig[L.SIG_E + i]))
    return worst - params[0]


class Threshold(Trigger):
    name = "threshold"
    kernel = _threshold

    def __init__(self, eps):
        self.params = np.array([eps])


class ThresholdZD(Controller):
    name = "threshold-ZD"

    def __init__(self, lam, eps=1e-6):
        super().__init__(lam, Threshold(eps))


@pytest.fixture
def registered():
    CONTROLLERS.add("my-threshold", ThresholdZD, "ZD law, send-on-delta trigger", replace=True)
    yield
    CONTROLLERS._entries.pop("my-threshold", None)


@pytest.mark.parametrize("workers", [1, 2])
def test_registered_controller_and_csv_task_are_swept(registered, tmp_path, workers):
    path = tmp_path / "path.csv"
    t = np.linspace(0, 1, 41)
    rows = np.column_stack([t, 0.01 * np.sin(t), 0.005 * t, 0 * t, 0 * t, 0 * t, 0.01 * t])
    path.write_text("t,x,y,z,phi,theta,psi\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n")
    configs = sweep_configs(
        str(path), ["my-threshold"], "lambda", [20.0, 40.0], None, None, duration=0.5, options=(("eps", 2e-6),)
    )
    out = run_sweep(configs, "lambda", tmp_path / f"out{workers}", workers=workers, progress=False)
    assert [r["controller"] for r in out.rows] == ["my-threshold"] * 2
    assert [r["label"] for r in out.rows] == ["threshold-ZD"] * 2
    assert [r["options"] for r in out.rows] == ["eps=2e-06"] * 2
    assert all(0 < r["update_count"] < r["samples"] for r in out.rows)
    # a stored run names its configuration; re-running it gives the same numbers
    record = json.loads(next((tmp_path / f"out{workers}" / "runs").glob("*.json")).read_text())
    again = RunConfig.from_dict(record["config"]).run()
    assert again.metrics["update_count"] == record["metrics"]["update_count"]


def test_output_files_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        res = simulate(etzd.StewartPlatform.default(), "rhomboid", etzd.ZD(50), duration=0.01)
        csv = res.to_csv(tmp_path / "a.csv")
        js = tmp_path / "a.json"
        res.to_json(js)
        toml = etzd.StewartPlatform.default().to_toml(tmp_path / "p.toml")
        for path in (csv, js, toml):
            assert stat.S_IMODE(path.stat().st_mode) == 0o644, path
    finally:
        os.umask(old)


def test_unknown_registry_name_is_one_line():
    with pytest.raises(EtzdError, match=r"unknown controller 'pid' \(known: zd, etzd"):
        CONTROLLERS.get("pid")
    with pytest.raises(EtzdError, match="already registered"):
        CONTROLLERS.add("zd", etzd.ZD)


def test_result_params_are_the_configurations_fields():
    """One identity: a run's params carry exactly RunConfig's fields under the same names, what follows
    from them under "derived"; a run of objects names the same fields."""
    config = RunConfig("rhomboid", "threshold", 50.0, options={"epsilon": 3e-6}, duration=0.05, delay=1, loss=0.1,
                       loss_seed=4, integral_gain=5.0, sensor={"position_std": 1e-7, "seed": 2})  # fmt: skip
    params = config.run().params
    names = {f.name for f in dataclasses.fields(RunConfig)}
    assert set(params) - {"derived"} == names
    for name in names - {"options", "sensor", "duration", "initial_pose", "task_options"}:
        assert params[name] == getattr(config, name), name
    assert params["options"]["epsilon"] == 3e-6 and params["duration"] == 0.05 and params["initial_pose"] == [0.0] * 6
    assert params["sensor"] == config.sensor.as_dict() and params["task_options"] == {}
    assert params["derived"]["label"] == "threshold (λ=50, epsilon=3e-06)" and params["derived"]["samples"] == 100
    direct = etzd.simulate(etzd.StewartPlatform.default(), "rhomboid", etzd.ThresholdZD(50.0, 3e-6), duration=0.05)
    assert set(direct.params) == set(params) and direct.params["controller"] == "threshold"
    assert direct.params["actuator"] == "zoh" and direct.params["lam"] == 50.0
    ideal = etzd.simulate(etzd.StewartPlatform.default(), "rhomboid", etzd.ZD(50.0), duration=0.01, actuator="ideal")
    assert ideal.params["actuator"] == "ideal" and ideal.params["derived"]["limits"] is False


def test_task_options_reach_the_task_factory_and_the_identity():
    config = RunConfig("ellipse", "zd", 50.0, task_options={"period": 2.0, "a": 0.1}, duration=0.1)
    assert config.task_options == (("a", 0.1), ("period", 2.0))
    run = config.run()
    expected = etzd.tasks.ellipse(period=2.0, a=0.1).sample(run.t)[0]
    np.testing.assert_array_equal(run.pose_desired, expected)
    assert not np.allclose(run.pose_desired, etzd.tasks.ellipse().sample(run.t)[0])  # not the default path
    assert run.params["task_options"] == {"a": 0.1, "period": 2.0}
    plain = RunConfig("ellipse", "zd", 50.0, duration=0.1)
    assert "task_options" not in plain.to_dict() and config.key() != plain.key()
    assert RunConfig.from_dict(config.to_dict()) == config
    assert config.columns()["task"] == "ellipse(a=0.1, period=2.0)" and plain.columns()["task"] == "ellipse"
    assert config.resolved().duration == 0.1


@pytest.mark.parametrize(
    ("task_options", "match"),
    [
        ({"foo": 1.0}, "task 'ellipse' takes no option 'foo' \\(it takes: period, a, b"),
        ({"period": -1.0}, "period: expected a positive"),
        ({"period": "x"}, "period"),
        ("period=2", "task_options: expected a mapping"),
    ],
)
def test_bad_task_options_are_refused_in_one_line(task_options, match):
    with pytest.raises(EtzdError, match=match) as info:
        RunConfig("ellipse", "zd", 50.0, task_options=task_options)
    assert "\n" not in str(info.value)


def test_a_csv_task_takes_no_options(tmp_path):
    path = tmp_path / "line.csv"
    path.write_text("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n1,0.01,0,0,0,0,0\n")
    with pytest.raises(EtzdError, match="a task CSV file takes no options"):
        RunConfig(str(path), "zd", 50.0, task_options={"period": 2.0})
