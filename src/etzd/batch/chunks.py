"""Runs in chunks over an executor: order, chunk sizing, submission, retries of lost chunks, Ctrl-C.

Order.  A run's cost varies (a 1 s pose-plant run takes about 3 ms, an 8 s legs-plant run about
20 ms, an 8 s MuJoCo one 0.3 s), so the runs go out longest first (:func:`run_cost`, a prior from
the plant, the discretisation and the sample count): the last chunks of a batch are short runs,
and the workers finish together instead of one computing the last MuJoCo runs alone.

Chunk size.  The cost is measured, not guessed: the first chunks hold one run each, every finished
chunk reports its runs' times, and each new chunk holds enough runs to last :data:`TARGET_SECONDS`
(0.5 s) at the median time per sample of their class of run so far (the plant and the
discretisation; a class not measured yet: the prior scaled by what the others measured), but no
more than a share of the work left that leaves :data:`CHUNKS_PER_WORKER` (4) chunks per worker, so
that the last chunks balance.  At 0.5 s a chunk, a scheduler's few milliseconds per task are below
1% of the compute.  At most two chunks per worker are in flight, so later chunks are sized by what
the first ones measured.

Failures.  A chunk whose future fails (its worker was killed, the pool broke, the connection
dropped) is resubmitted, at most ``MAX_ATTEMPTS - 1`` times; a broken local pool is replaced
first.  A run's own error (an unreachable pose, ...) is not a failure: it is recorded in its
record.  Ctrl-C cancels the chunks not yet started and keeps the ones that finish.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import secrets
import statistics
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from ..config import RunConfig
from ..errors import EtzdError
from ..plugins import loaded
from ..registry import path_registrations
from . import worker

__all__ = [
    "ChunkSizer",
    "ChunkStats",
    "run_chunks",
    "run_cost",
    "TARGET_SECONDS",
    "CHUNKS_PER_WORKER",
    "MAX_ATTEMPTS",
]

TARGET_SECONDS = 0.5
CHUNKS_PER_WORKER = 4
MAX_ATTEMPTS = 4
IN_FLIGHT_PER_WORKER = 2
#: A sample's cost by plant, relative to the pose plant's (a prior: measured in a pool of two workers).
PLANT_COSTS = {"pose": 1.0, "legs": 1.2, "pose-rk45": 2.5, "mujoco": 16.0}
#: A sample's cost in a continuous-time discretisation, relative to the sampled one's (a prior).
CONTINUOUS_COST = 5.0


def run_cost(spec: RunConfig) -> float:
    """A run's expected cost, in samples of a sampled pose-plant run (a prior, before any run is timed).

    Parameters
    ----------
    spec : RunConfig
        A run (its duration filled in; one without counts as one sample).

    Returns
    -------
    float
    """
    samples = spec.duration / spec.tau if spec.duration is not None else 1.0
    factor = PLANT_COSTS.get(spec.plant, 1.0)
    return samples * (factor if spec.discretisation == "sampled" else factor * CONTINUOUS_COST)


def _cost_class(spec: RunConfig) -> tuple:
    return spec.plant, spec.discretisation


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


class _Plan:
    """The runs of a batch, longest first, taken chunk by chunk (see the module's docstring)."""

    def __init__(self, specs: Sequence[RunConfig], sizer: ChunkSizer, workers: int) -> None:
        self.sizer = sizer
        self.workers = max(1, workers)
        self.costs = [run_cost(s) for s in specs]
        self.samples = [s.duration / s.tau if s.duration is not None else 1.0 for s in specs]
        self.classes = [_cost_class(s) for s in specs]
        order = sorted(range(len(specs)), key=lambda i: -self.costs[i])  # stable: ties keep their order
        self.pending = deque(order)
        self.left = sum(self.costs)  # the prior cost of the runs not taken yet
        self.per_sample: dict[tuple, list[float]] = {}  # seconds a sample, by class of run
        self.per_cost: list[float] = []  # seconds per unit of prior cost, every run measured

    def observe(self, indices: Sequence[int], seconds: Sequence[float]) -> None:
        self.sizer.observe(seconds)
        for i, spent in zip(indices, seconds, strict=True):
            self.per_sample.setdefault(self.classes[i], []).append(spent / max(self.samples[i], 1e-9))
            self.per_cost.append(spent / max(self.costs[i], 1e-9))

    def _estimate(self, i: int, rates: dict, per_cost: float) -> float:
        rate = rates.get(self.classes[i])
        if rate is None:
            values = self.per_sample.get(self.classes[i])
            rate = rates[self.classes[i]] = statistics.median(values) if values else None
        return rate * self.samples[i] if rate is not None else per_cost * self.costs[i]

    def take(self) -> list[int]:
        """The indices of the next chunk (at least one run; none when all are taken)."""
        if not self.pending:
            return []
        if self.sizer.fixed is not None or not self.per_cost:
            count = min(self.sizer.fixed or 1, len(self.pending))
            taken = [self.pending.popleft() for _ in range(count)]
        else:
            per_cost = statistics.median(self.per_cost)
            budget = min(TARGET_SECONDS, self.left * per_cost / (CHUNKS_PER_WORKER * self.workers))
            rates: dict = {}
            taken = [self.pending.popleft()]
            spent = self._estimate(taken[0], rates, per_cost)
            while self.pending:
                more = self._estimate(self.pending[0], rates, per_cost)
                if spent + more > budget:
                    break
                spent += more
                taken.append(self.pending.popleft())
        self.left = max(0.0, self.left - sum(self.costs[i] for i in taken))
        return taken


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
    plan = _Plan(specs, sizer, workers)
    batch = secrets.token_hex(8)  # in every chunk's arguments: no two batches' tasks share a key
    stats = ChunkStats()
    futures: dict[cf.Future, tuple[list[int], int, cf.Executor]] = {}

    plugins = tuple(loaded())
    registrations = path_registrations()

    def submit(indices: list[int], attempt: int) -> None:
        items = [(specs[i].to_dict(), keep_trace) for i in indices]
        for _ in range(MAX_ATTEMPTS):
            executor = pool.executor
            try:
                future = executor.submit(worker.run_chunk, items, f"{batch}-{attempt}", plugins, registrations)
                futures[future] = (indices, attempt, executor)
                return
            except cf.BrokenExecutor:  # a worker died between two chunks: the pool refuses work
                pool.renew()
        raise EtzdError(f"the executor broke {MAX_ATTEMPTS} times in a row; no chunk could be submitted")

    def finish(future: cf.Future, indices: list[int]) -> None:
        results = future.result()
        seconds = [s for *_, s in results]
        plan.observe(indices, seconds)
        stats.run_seconds += sum(seconds)
        stats.sizes.append(len(indices))
        on_done([specs[i] for i in indices], [(record, arrays) for record, arrays, _ in results])

    try:
        while plan.pending or futures:
            while plan.pending and len(futures) < IN_FLIGHT_PER_WORKER * workers:
                submit(plan.take(), 0)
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
