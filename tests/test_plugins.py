"""Plug-ins: a user's controller by --plugin, $ETZD_PLUGINS and an entry point; batch workers import it."""

from __future__ import annotations

import json
import sys
import textwrap

import pytest

import etzd
from etzd import plugins
from etzd.cli import main

PLUGIN = textwrap.dedent(
    """
    from etzd import CONTROLLERS, ThresholdZD


    class WideThreshold(ThresholdZD):
        name = "wide-threshold"

        def __init__(self, lam, epsilon=5e-6, min_interval=1, max_interval=0):
            super().__init__(lam, epsilon, min_interval, max_interval)


    CONTROLLERS.add("{name}", WideThreshold, "send-on-delta at 5 um", replace=True)
    """
)


@pytest.fixture
def plugin_dir(tmp_path, monkeypatch):
    """A folder on sys.path and $PYTHONPATH (for worker processes) holding two plug-in modules."""
    folder = tmp_path / "site"
    folder.mkdir()
    for module, name in (("etzd_test_wide", "wide"), ("etzd_test_env", "wide-env"), ("etzd_test_ep", "wide-ep")):
        (folder / f"{module}.py").write_text(PLUGIN.replace("{name}", name))
    monkeypatch.syspath_prepend(str(folder))
    monkeypatch.setenv("PYTHONPATH", str(folder))
    monkeypatch.delenv(plugins.PLUGIN_ENV, raising=False)
    yield folder
    for name in ("wide", "wide-env", "wide-ep"):
        etzd.CONTROLLERS._entries.pop(name, None)
    for target in ("etzd_test_wide", "etzd_test_env", "etzd_test_ep"):
        plugins._loaded.pop(target, None)
        sys.modules.pop(target, None)


def _updates(capsys, *argv) -> int:
    code = main([*argv, "--duration", "0.5", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)["update_count"]


def test_plugin_flag_names_a_users_controller(plugin_dir, capsys):
    assert "wide" not in etzd.CONTROLLERS
    updates = _updates(capsys, "--plugin", "etzd_test_wide", "run", "--task", "rhomboid", "--controller", "wide")
    reference = _updates(capsys, "run", "--task", "rhomboid", "--controller", "threshold", "--epsilon", "5e-6")
    assert updates == reference < 1000
    assert "etzd_test_wide" in plugins.loaded()


def test_plugin_environment_variable(plugin_dir, capsys, monkeypatch):
    monkeypatch.setenv(plugins.PLUGIN_ENV, "etzd_test_env")
    assert _updates(capsys, "run", "--task", "rhomboid", "--controller", "wide-env") < 1000


def test_entry_point_found_by_importlib_metadata(plugin_dir, capsys):
    dist = plugin_dir / "etzd_test_ep-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: etzd-test-ep\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(f"[{plugins.ENTRY_POINT_GROUP}]\nwide = etzd_test_ep\n")
    assert ("wide", "etzd_test_ep") in plugins._entry_points()  # the real lookup
    assert _updates(capsys, "run", "--task", "rhomboid", "--controller", "wide-ep") < 1000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--plugin", "etzd_no_such_module"], "--plugin: cannot import plug-in 'etzd_no_such_module'"),
        (["--plugin", "not a module"], "--plugin: 'not a module' is not a module path"),
        (["--plugin", "etzd_test_wide:nothing"], "has no function 'nothing'"),
    ],
)
def test_bad_plugin_is_one_line(plugin_dir, capsys, argv, message):
    code = main([*argv, "run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.01"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err


@pytest.mark.parametrize("where", [["--workers", "2"], ["--cluster", "local:1"]], ids=["local pool", "dask"])
def test_batch_workers_import_the_plugin(plugin_dir, capsys, tmp_path, where):
    if where[0] == "--cluster":
        pytest.importorskip("distributed", reason="the Dask extra is not installed")
    argv = ["--plugin", "etzd_test_wide", "sweep", "--task", "rhomboid", "--controller", "wide", "--param",
            "lambda", "--values", "20,30,40,50", "--duration", "0.2", "--out", tmp_path, "--quiet", *where]  # fmt: skip
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 0, err
    rows = (tmp_path / "sweep_rhomboid_lambda.csv").read_text().splitlines()
    assert len(rows) == 5 and all(",wide," in r for r in rows[1:])
