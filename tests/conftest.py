"""Shared pytest hooks and fixtures."""

from __future__ import annotations

import pytest

from _fuzz_kinds import KINDS

#: The short reproduction the experiment tests share: every experiment, 0.2 s runs, 3 points a grid.
REPRODUCTION_OPTIONS = {"duration": 0.2, "points": 3, "formats": ("png",)}


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory):
    """Every registered experiment reproduced once per session (:data:`REPRODUCTION_OPTIONS`)."""
    from etzd import paper

    out = tmp_path_factory.mktemp("reproduce")
    return paper.reproduce(out, workers=2, progress=False, **REPRODUCTION_OPTIONS)


def pytest_terminal_summary(terminalreporter) -> None:
    if KINDS:
        terminalreporter.write_line(f"fuzz: {len(KINDS)} distinct kinds of bad input covered")
