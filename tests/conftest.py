"""Shared pytest hooks."""

from __future__ import annotations

from _fuzz_kinds import KINDS


def pytest_terminal_summary(terminalreporter) -> None:
    if KINDS:
        terminalreporter.write_line(f"fuzz: {len(KINDS)} distinct kinds of bad input covered")
