"""A stand-in for ``etzd.batch.worker.simulate_one`` shared by the resume tests."""

from __future__ import annotations


class Interrupt:
    """Counts calls and raises KeyboardInterrupt after ``limit`` of them (never when ``limit`` is None)."""

    def __init__(self, real, limit=None):
        self.real, self.limit, self.calls = real, limit, 0

    def __call__(self, spec):
        if self.limit is not None and self.calls >= self.limit:
            raise KeyboardInterrupt
        self.calls += 1
        return self.real(spec)
