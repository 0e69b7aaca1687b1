"""Shared pytest hooks and fixtures."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from _compile_kernels import SHARES
from _fuzz_kinds import KINDS

#: The short reproduction the experiment tests share: every experiment, 0.2 s runs, 3 points a grid.
REPRODUCTION_OPTIONS = {"duration": 0.2, "points": 3, "formats": ("png",)}


def pytest_sessionstart(session) -> None:
    """With ``pytest -n N`` (N > 1), compile the kernels once, in parallel, before the workers start.

    pytest-xdist's own ``pytest_sessionstart`` starts the workers after this hook.  Each share of
    ``_compile_kernels.py`` runs in a process of its own; a share that fails is reported and left to
    the tests, which then compile what they need themselves.
    """
    config = session.config
    workers = config.getoption("numprocesses", None)
    if hasattr(config, "workerinput") or not workers or workers == 1 or os.environ.get("NUMBA_DISABLE_JIT") == "1":
        return
    script = Path(__file__).with_name("_compile_kernels.py")
    procs = [
        subprocess.Popen([sys.executable, str(script), str(share)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        for share in SHARES
    ]
    for share, proc in zip(SHARES, procs, strict=True):
        _, err = proc.communicate()
        if proc.returncode != 0:
            last = err.decode(errors="replace").strip().splitlines()[-1:] or ["no message"]
            config.get_terminal_writer().line(f"conftest: compiling kernel share {share} failed: {last[0]}")


@pytest.fixture(scope="session")
def reproduction(tmp_path_factory):
    """Every registered experiment reproduced once per session (:data:`REPRODUCTION_OPTIONS`)."""
    from etzd import paper

    out = tmp_path_factory.mktemp("reproduce")
    return paper.reproduce(out, workers=2, progress=False, **REPRODUCTION_OPTIONS)


def pytest_terminal_summary(terminalreporter) -> None:
    if KINDS:
        terminalreporter.write_line(f"fuzz: {len(KINDS)} distinct kinds of bad input covered")
