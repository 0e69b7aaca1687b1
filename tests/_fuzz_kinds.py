"""The registry of the kinds of bad input the fuzz suite covers: each case registers its kind when it passes.

``tests/conftest.py`` prints the count at the end of the run (the reliability rules ask for at least 100 overall).
"""

from __future__ import annotations

KINDS: set[str] = set()


def covered(kind: str) -> None:
    """Record that the suite showed one kind of bad input ending in a typed one-line error."""
    KINDS.add(kind)
