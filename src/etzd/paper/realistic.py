"""The realistic-conditions study's names, importable from here too: the study is the general
:mod:`etzd.studies.realistic`; the registered experiment ``realistic`` is :mod:`etzd.paper.realistic_report`."""

from __future__ import annotations

from ..studies import realistic as _study

__all__: list[str] = []


def __getattr__(name: str):
    """The study's names (``etzd.studies.realistic.__all__``) are importable from here too."""
    if name in _study.__all__:
        return getattr(_study, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
