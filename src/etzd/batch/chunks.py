"""Runs in chunks over an executor: chunk sizing, submission, retries of lost chunks, Ctrl-C.

Chunk size.  A run's cost varies (a 1 s pose-plant run takes about 3 ms, an 8 s legs-plant run
about 100 ms), so the size is measured, not guessed: the first chunks hold one run each, every
finished chunk reports its runs' times, and each new chunk holds enough runs to last
:data:`TARGET_SECONDS` (0.5 s) at the median time per run so far, but no more than a share that
leaves :data:`CHUNKS_PER_WORKER` (4) chunks per worker, so that the last chunks balance.  At 0.5 s
a chunk, a scheduler's few milliseconds per task are below 1% of the compute.  At most two chunks
per worker are in flight, so later chunks are sized by what the first ones measured.

Failures.  A chunk whose future fails (its worker was killed, the pool broke, the connection
dropped) is resubmitted, at most ``MAX_ATTEMPTS - 1`` times; a broken local pool is replaced
first.  A run's own error (an unreachable pose, ...) is not a failure: it is recorded in its
record.  Ctrl-C cancels the chunks not yet started and keeps the ones that finish.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import statistics
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..config import RunConfig
from ..errors import EtzdError
from ..plugins import loaded
from ..registry import path_registrations
from . import worker

__all__ = ["ChunkSizer", "ChunkStats", "run_chunks", "TARGET_SECONDS", "CHUNKS_PER_WORKER", "MAX_ATTEMPTS"]

TARGET_SECONDS = 0.5
CHUNKS_PER_WORKER = 4
MAX_ATTEMPTS = 4
IN_FLIGHT_PER_WORKER = 2


class ChunkSizer:
    """The size of the next chunk, from the run times measured so far (see the module's docstring).

    Parameters
    ----------
    total : int
        Runs to compute.
    workers : int
        Runs the executor computes at once.
    fixed : int or None
        A fixed chunk size (no measuring).
    """

    def __init__(self, total: int, workers: int, fixed: int | None = None) -> None:
        if fixed is not None and (isinstance(fixed, bool) or not isinstance(fixed, int) or fixed < 1):
            raise EtzdError(f"chunk: expected a positive integer, got {fixed!r}")
        self.fixed = fixed
        self.cap = max(1, math.ceil(total / (CHUNKS_PER_WORKER * max(1, workers))))
        self.times: list[float] = []

    @property
    def seconds_per_run(self) -> float | None:
        return statistics.median(self.times) if self.times else None

    def size(self) -> int:
        if self.fixed is not None:
            return self.fixed
        per_run = self.seconds_per_run
        if per_run is None:
            return 1
        return max(1, min(self.cap, math.ceil(TARGET_SECONDS / max(per_run, 1e-6))))

    def observe(self, seconds: Sequence[float]) -> None:
        self.times.extend(seconds)


class _Fixed:
    """An executor given by the caller: never replaced."""

    def __init__(self, executor: cf.Executor) -> None:
        self.executor = executor

    def renew(self) -> cf.Executor:
        return self.executor


@dataclass
class ChunkStats:
    """What :func:`run_chunks` did: the sizes of the chunks that finished, the resubmissions."""

    sizes: list[int] = field(default_factory=list)
    retries: int = 0
    seconds_per_run: float | None = None
    run_seconds: float = 0.0  # the runs' own times, summed, as the workers measured them


def _error(future: cf.Future) -> BaseException | None:
    """The future's exception, or None; Dask hands a chunk cancelled mid-flight back as a *result*
    that is an exception (``FutureCancelledError``), which counts as its exception."""
    error = future.exception()
    if error is None and isinstance(future.result(), BaseException):
        return future.result()
    return error


Done = Callable[[Sequence[RunConfig], list[tuple[dict, dict | None]]], None]


def run_chunks(
    pool,
    specs: Sequence[RunConfig],
    keep_trace: bool,
    on_done: Done,
    workers: int,
    chunk: int | None = None,
) -> ChunkStats:
    """Compute ``specs`` on ``pool`` in chunks; ``on_done(configs, [(result, arrays), ...])`` per chunk.

    ``pool`` is an executor, or an object with ``.executor`` and ``.renew()`` (:class:`LocalPool`).
    Returns the chunk statistics; raises :class:`EtzdError` when a chunk fails ``MAX_ATTEMPTS`` times.
    """
    pool = pool if hasattr(pool, "renew") else _Fixed(pool)
    sizer = ChunkSizer(len(specs), workers, chunk)
    stats = ChunkStats()
    pending = deque(range(len(specs)))
    futures: dict[cf.Future, tuple[list[int], int, cf.Executor]] = {}

    plugins = tuple(loaded())
    registrations = path_registrations()

    def submit(indices: list[int], attempt: int) -> None:
        items = [(specs[i].to_dict(), keep_trace) for i in indices]
        for _ in range(MAX_ATTEMPTS):
            executor = pool.executor
            try:
                future = executor.submit(worker.run_chunk, items, attempt, plugins, registrations)
                futures[future] = (indices, attempt, executor)
                return
            except cf.BrokenExecutor:  # a worker died between two chunks: the pool refuses work
                pool.renew()
        raise EtzdError(f"the executor broke {MAX_ATTEMPTS} times in a row; no chunk could be submitted")

    def finish(future: cf.Future, indices: list[int]) -> None:
        results = future.result()
        seconds = [s for *_, s in results]
        sizer.observe(seconds)
        stats.run_seconds += sum(seconds)
        stats.sizes.append(len(indices))
        on_done([specs[i] for i in indices], [(record, arrays) for record, arrays, _ in results])

    try:
        while pending or futures:
            while pending and len(futures) < IN_FLIGHT_PER_WORKER * workers:
                size = min(sizer.size(), len(pending))
                submit([pending.popleft() for _ in range(size)], 0)
            done, _ = cf.wait(list(futures), return_when=cf.FIRST_COMPLETED)
            for future in done:
                indices, attempt, executor = futures.pop(future)
                if future.cancelled():  # cancelled with a broken pool: not its fault
                    submit(indices, attempt)
                    continue
                error = _error(future)
                if error is None:
                    finish(future, indices)
                    continue
                if isinstance(error, KeyboardInterrupt):
                    raise KeyboardInterrupt
                if attempt + 1 >= MAX_ATTEMPTS:
                    raise EtzdError(
                        f"a chunk of {len(indices)} runs failed {MAX_ATTEMPTS} times; last: "
                        f"{type(error).__name__}: {error}"
                    ) from error
                if isinstance(error, cf.BrokenExecutor) and executor is pool.executor:
                    pool.renew()
                stats.retries += 1
                submit(indices, attempt + 1)
    except KeyboardInterrupt:
        # Keep what finished or is running; drop what has not started.
        for future in futures:
            future.cancel()
        for future, (indices, _, _) in futures.items():
            if not future.cancelled() and _error(future) is None:
                finish(future, indices)
        raise
    stats.seconds_per_run = sizer.seconds_per_run
    return stats
