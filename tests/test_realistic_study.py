"""The realistic-conditions study: its grids, the best configuration, its JSON and ``etzd pareto --condition``."""

from __future__ import annotations

import json

import pytest

from etzd import RunConfig
from etzd.batch import Runner
from etzd.cli import main
from etzd.studies.realistic import (
    CONDITIONS,
    FULL_GRIDS,
    NOISE_SENSOR,
    REPRODUCE_GRIDS,
    STUDY_CONDITIONS,
    TARGETS,
    Grid,
    realistic_study,
    study_configs,
)

SMALL = Grid((1e-6, 3e-6, 1e-5), ("zoh", "feedforward"), ({},), (0.0, 500.0), ({},), (0.0, 500.0))


def test_grids_and_conditions():
    assert set(FULL_GRIDS) == set(TARGETS) == set(CONDITIONS) > set(REPRODUCE_GRIDS) == set(STUDY_CONDITIONS)
    for condition, grid in FULL_GRIDS.items():
        zd, triggered = study_configs("ellipse", condition, grid)
        assert len(zd) + len(triggered) == grid.runs
        assert all(c.controller == "zd" and c.lam == 100.0 for c in zd)
        assert all(c.controller == "threshold" for c in triggered)
        for config in zd + triggered:
            for field, value in CONDITIONS[condition].items():
                assert getattr(config, field) == (value if field != "sensor" else config.sensor)
    all_at_once = study_configs("rhomboid", "all", FULL_GRIDS["all"])[1][0]
    assert (all_at_once.plant, all_at_once.delay, all_at_once.loss) == ("mujoco", 2, 0.1)
    assert all_at_once.calibration_error == 5e-4 and all_at_once.sensor.position_std == 1e-6
    assert 2 * sum(FULL_GRIDS[c].runs for c in STUDY_CONDITIONS) == 1112
    assert (CONDITIONS["noisy-mujoco"]["plant"], CONDITIONS["channel-mujoco"]["delay"]) == ("mujoco", 2)
    # ZD runs through its own holds (the decaying hold would apply what the mean one does), the trigger every hold
    zd, triggered = study_configs("rhomboid", "noisy", FULL_GRIDS["noisy"])
    assert {c.actuator for c in zd} == {"feedforward", "feedforward-mean"}
    assert {c.actuator for c in triggered} == {"feedforward-mean", "feedforward-decay"}
    # the firing rule's guard is a grid axis: absent from the options at 1, ZD has none
    zd, triggered = study_configs("rhomboid", "mujoco", FULL_GRIDS["mujoco"])
    spacing = [dict(c.options).get("min_interval", 1) for c in triggered]
    assert spacing.count(1) == spacing.count(4) == len(triggered) // 2
    assert all("min_interval" not in dict(c.options) for c in zd)
    assert "min_interval ∈ {1, 4}" in FULL_GRIDS["mujoco"].describe()
    assert {c.estimator for c in triggered} == {"none", "kalman-startup"}
    with pytest.raises(Exception, match="condition: expected one of"):
        study_configs("rhomboid", "windy", SMALL)


def test_the_study_moved_from_the_paper_keeps_the_paper_settings():
    import etzd.paper.realistic as old
    import etzd.studies.realistic as study
    from etzd.paper import ELLIPSE, RHOMBOID
    from etzd.paper import NOISE_SENSOR as PAPER_NOISE

    assert old.FULL_GRIDS is study.FULL_GRIDS and old.realistic_study is study.realistic_study
    assert study.LAMBDAS == {"rhomboid": RHOMBOID["lam"], "ellipse": ELLIPSE["lam"]}
    assert NOISE_SENSOR == PAPER_NOISE
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        old.nothing  # noqa: B018


def test_study_picks_the_fewest_updates_within_the_bound_and_its_json_reruns(tmp_path):
    runner = Runner(tmp_path / "runs", workers=1, progress=False)
    study = realistic_study("rhomboid", "calibration", tmp_path, runner, SMALL, duration=0.5)
    rows = study["rows"]
    zd_rows = [r for r in rows if r["controller"] == "zd"]
    assert study["reference"]["MAPE"] == min(r["MAPE"] for r in zd_rows)
    share, bound = TARGETS["calibration"]
    fits = [r for r in rows if r["controller"] != "zd" and r["MAPE"] <= bound * study["reference"]["MAPE"]]
    best = study["best"]
    if fits:
        assert best["update_count"] == min(r["update_count"] for r in fits)
        assert best["met"] == (best["update_count"] <= share * study["reference"]["update_count"])
    else:
        assert best is None
    plain = [r for r in zd_rows if r["integral_gain"] == 0.0]
    assert study["reference_plain"]["MAPE"] == min(r["MAPE"] for r in plain)
    by_gain = study["by_max_integral_gain"]
    assert list(by_gain) == ["0", "500"]  # ZD's gains in SMALL
    assert by_gain["500"]["reference"] == study["reference"] and by_gain["500"]["best"] == study["best"]
    assert by_gain["0"]["reference"] == study["reference_plain"]
    zero = by_gain["0"]["best"]
    assert zero is None or RunConfig.from_dict(zero["config"]).integral_gain == 0.0
    written = json.loads((tmp_path / "realistic-calibration-rhomboid.json").read_text())
    assert written["reference"] == json.loads(json.dumps(study["reference"]))
    # every named configuration re-runs to the same figures
    for entry in (written["reference"], written["best"], written["reference_plain"], written["best_plain"]):
        if entry is None:
            continue
        metrics = RunConfig.from_dict(entry["config"]).run().metrics
        assert metrics["update_count"] == entry["update_count"]
        assert metrics["MAPE"] == entry["MAPE"]
    csv = (tmp_path / "realistic-calibration-rhomboid.csv").read_text()
    assert csv.count("\n") == SMALL.runs + 1 and csv.split("\n")[0].split(",")[4] == "min_interval"


def test_cli_pareto_condition(tmp_path, capsys):
    argv = ["pareto", "--condition", "calibration", "--task", "rhomboid", "--duration", "0.2", "--out", str(tmp_path)]
    assert main([*argv, "--workers", "2"]) == 0
    out = capsys.readouterr().out
    assert "calibration rhomboid (<= 10% at <= 2x" in out
    assert f"{FULL_GRIDS['calibration'].runs} runs" in out
    assert (tmp_path / "realistic.png").read_bytes()[:4] == b"\x89PNG"
    summary = json.loads((tmp_path / "realistic-calibration-rhomboid.json").read_text())
    assert summary["runs"] == FULL_GRIDS["calibration"].runs and summary["failed"] == 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--condition", "windy"], "expected a comma list of noisy, mujoco, calibration, channel, all"),
        ([], "--task is required"),
        (["--condition", "noisy", "--position-std", "1e-6"], "--position-std does not apply"),
    ],
)
def test_cli_pareto_condition_bad_input(tmp_path, capsys, argv, message):
    try:
        code = main(["pareto", "--out", str(tmp_path), *argv])
    except SystemExit as exc:  # argparse's usage error
        code = exc.code
    err = capsys.readouterr().err
    assert code != 0 and message in err and "Traceback" not in err
