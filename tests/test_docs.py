"""The documentation covers the public API, the gallery has its examples, the version is defined once.

The site itself is built (and every example run) by ``sphinx-build -W -n`` in ``.ci/run``; these
checks are the parts a plain test run can make without Sphinx.
"""

from __future__ import annotations

import ast
import importlib
import importlib.metadata
import re
import tomllib
from pathlib import Path

import pytest

import etzd

ROOT = Path(__file__).resolve().parents[1]
API = ROOT / "docs" / "api"
PACKAGES = [
    "etzd",
    "etzd.tasks",
    "etzd.defaults",
    "etzd.batch",
    "etzd.studies.pareto",
    "etzd.studies.realistic",
    "etzd.paper",
    "etzd.mujoco",
    "etzd.realtime",
]


def _documented() -> dict[str, set[str]]:
    """Names listed in the API pages' autosummary blocks (or ``.. data::``), per current module."""
    names: dict[str, set[str]] = {}
    for page in API.glob("*.rst"):
        module = None
        for line in page.read_text(encoding="utf-8").splitlines():
            if match := re.match(r"\.\. (?:current)?module:: (\S+)", line):
                module = match.group(1)
            elif module and (match := re.match(r"(?:   |\.\. data:: )([A-Za-z_][\w.]*)$", line)):
                names.setdefault(module, set()).add(match.group(1))
    return names


@pytest.mark.parametrize("package", PACKAGES)
def test_every_public_name_is_in_the_api_reference(package):
    if package == "etzd.mujoco":
        pytest.importorskip("mujoco", reason="etzd.mujoco needs the mujoco extra")
    module = importlib.import_module(package)
    documented = _documented()
    top_level = {id(getattr(etzd, n)) for n in documented.get("etzd", ()) if hasattr(etzd, n)}
    missing = [
        name
        for name in module.__all__
        if name not in documented.get(package, set()) and id(getattr(module, name)) not in top_level
    ]
    assert not missing, f"{package}: public names missing from docs/api/*.rst: {missing}"


def _resolve(dotted: str):
    """The object named ``dotted``: the longest importable module prefix, then attributes."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for part in parts[i:]:
            obj = getattr(obj, part)
        return obj
    raise ImportError(dotted)


def test_the_api_reference_names_only_existing_objects():
    for module, names in _documented().items():
        for name in names:
            try:
                _resolve(f"{module}.{name}")
            except (ImportError, AttributeError):
                pytest.fail(f"docs/api/*.rst lists {module}.{name}, which does not exist")


def test_the_gallery_has_ten_titled_examples():
    examples = sorted((ROOT / "examples").glob("plot_*.py"))
    assert len(examples) >= 10
    for path in examples:
        doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8")))
        assert doc, f"{path.name}: no docstring (sphinx-gallery takes the title and story from it)"
        title, underline = doc.splitlines()[:2]
        assert title and set(underline) == {"="} and len(underline) >= len(title), f"{path.name}: no reST title"


def test_the_version_is_defined_once():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert importlib.metadata.version("etzd") == etzd.__version__
