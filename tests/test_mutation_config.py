"""The mutation-testing configs (``mutation/*.toml``) cover the modules they must, with runnable commands.

The mutation runs themselves are too slow for the suite (docs/guide/testing.md gives the command).
"""

from __future__ import annotations

import shlex
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted((ROOT / "mutation").glob("*.toml"))
#: The modules mutation testing covers: the compiled core, the metrics, the store, Monte Carlo, the triggers.
TARGETS = {
    *(p.relative_to(ROOT).as_posix() for p in (ROOT / "src/etzd/_core").glob("*.py") if p.name != "__init__.py"),
    "src/etzd/metrics.py",
    "src/etzd/batch/store.py",
    "src/etzd/batch/montecarlo.py",
    "src/etzd/triggers",
}


def _load(path: Path) -> dict:
    return tomllib.loads(path.read_text())["cosmic-ray"]


def _lines(config: dict) -> dict:
    return config.get("filters", {}).get("line-filter", {}).get("lines", {})


def test_every_target_module_has_one_whole_module_config():
    paths = [c["module-path"] for c in map(_load, CONFIGS) if not _lines(c)]
    assert len(paths) == len(set(paths))
    assert set(paths) == TARGETS


def test_the_firing_rule_config_mutates_the_firing_rule():
    lines = _lines(_load(ROOT / "mutation/core_loop_firing.toml"))
    assert list(lines) == ["src/etzd/_core/loop.py"]
    (line,) = lines["src/etzd/_core/loop.py"]
    source = (ROOT / "src/etzd/_core/loop.py").read_text().splitlines()[int(line) - 1]
    assert source.strip().startswith("return k == 0 or (J > 0.0 and since >= min_interval)")  # fires()


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_a_config_runs_existing_tests_uncompiled_on_one_worker(path):
    config = _load(path)
    assert (ROOT / config["module-path"]).exists()
    command = shlex.split(config["test-command"])
    # the mutant is what runs, uncompiled; the numba glue's options matter only compiled
    jit = "NUMBA_DISABLE_JIT=0" if config["module-path"] == "src/etzd/_core/jit.py" else "NUMBA_DISABLE_JIT=1"
    assert command[:4] == ["env", jit, "python", "-m"]
    assert "-x" in command and "no:xdist" in command
    tests = [a for a in command if a.startswith("tests/")]
    assert tests and all((ROOT / t.partition("::")[0]).is_file() for t in tests)
    assert config["distributor"]["name"] == "local" and config["timeout"] > 0
    excluded = config["filters"]["operators-filter"]["exclude-operators"]
    assert ("core/RemoveDecorator" in excluded) == ("/_core/" in config["module-path"])


def test_the_runner_and_the_extra():
    script = (ROOT / "mutation/run.sh").read_text()
    for step in ("cosmic-ray init", "cr-filter-operators", "cr-filter-lines", "skip-annotations", "cosmic-ray exec"):
        assert step in script
    assert "sessions.py score" in script and "sessions.py sample" in script  # mutation/run.sh NAME FRACTION SEED
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert any(r.startswith("cosmic-ray>=") for r in project["optional-dependencies"]["mutation"])
    assert "mutation/*.sqlite" in (ROOT / ".gitignore").read_text().split()


def test_annotation_spans_cover_annotations_only():
    pytest.importorskip("cosmic_ray", reason="the [mutation] extra is not installed")
    import importlib.util

    spec = importlib.util.spec_from_file_location("sessions", ROOT / "mutation/sessions.py")
    sessions = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(sessions)
    source = "def f(a: int | None = 1 | 2, *, b: list = []) -> dict | None:\n    c: str | None = 3 | 4\n"
    spans = sessions.annotation_spans(source)
    text = source.splitlines()
    got = sorted(text[lo[0] - 1][lo[1] : hi[1]] for lo, hi in spans)
    assert got == ["dict | None", "int | None", "list", "str | None"]
