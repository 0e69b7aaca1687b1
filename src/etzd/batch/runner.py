"""The runner: computes (or recalls) runs over an executor, keeps each one once, saves it at once.

* each distinct configuration is simulated once per runner (figures that share runs share them);
* every finished run is saved at once in the :class:`RunStore` by this process (the client), so an
  interrupted batch keeps what it finished and ``resume=True`` recomputes nothing already stored;
* a stored run that does not verify (:class:`~etzd.batch.store.StoredRunError`: truncated, edited,
  wrong schema) is recomputed and overwritten; :attr:`Runner.rejected` lists the files and why, one
  line each also on stderr unless ``progress`` is off (the command line prints a summary always);
* runs go to the executor in chunks (:mod:`etzd.batch.chunks`); without one, to a local process
  pool.  Results do not depend on the executor, the number of workers or the order runs finish in;
* before a local pool forks, this process runs a few samples of each kind of run in the batch
  (:mod:`etzd.batch.warmup`), so that the workers inherit the compiled kernels; used as a context
  manager (``with Runner(...) as runner:``) the runner keeps one pool for all its batches, forked
  again only when a batch brings a kind of run its workers have not inherited;
* the continuous-time kinds of a batch that also holds other runs are computed last, and compiled
  in a forked process while the pool computes the others (:class:`~etzd.batch.warmup.CompileAside`);
  :meth:`Runner.compile_ahead` compiles kinds before the batches that need them, so that it overlaps
  earlier batches (a reproduction starts it for the kinds its later experiments declare).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import time
from collections.abc import Sequence

from tqdm import tqdm

from ..config import RunConfig
from ..errors import EtzdError
from ..results import SimulationResult
from .chunks import ChunkStats, run_chunks
from .executor import LocalPool, executor_workers
from .progress import progress_bar
from .store import RunStore, StoredRunError, make_record, result_from_arrays
from .warmup import CompileAside, compiles_apart, kernel_kind, warm_up
from .worker import run_record

__all__ = ["Runner"]


class Runner:
    """Computes (or recalls) the metrics of runs; saves every finished run at once.

    Parameters
    ----------
    store : path-like or None
        Folder of the per-run files (``<key>.json``, ``<key>.npz``); None keeps runs in memory only.
    workers : int or None
        Worker processes of the local pool (default ``os.cpu_count()``); 1 runs in this process.
        Ignored when ``executor`` is given.
    resume : bool
        Reuse the runs already in ``store`` (otherwise they are recomputed and overwritten).
    progress : bool
        Draw a progress bar on stderr (only when it is a terminal).
    executor : concurrent.futures.Executor or None
        Computes the runs (Dask's ``client.get_executor()``, a thread pool, ...); None: a local process pool.
    chunk : int or None
        Runs per chunk; None measures it (:class:`etzd.batch.ChunkSizer`).
    """

    def __init__(
        self,
        store: str | os.PathLike | None = None,
        workers: int | None = None,
        resume: bool = False,
        progress: bool = True,
        executor: cf.Executor | None = None,
        chunk: int | None = None,
    ) -> None:
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise EtzdError(f"workers: expected a positive integer, got {workers!r}")
        if executor is not None and not isinstance(executor, cf.Executor):
            raise EtzdError(f"executor: expected a concurrent.futures.Executor, got {type(executor).__name__}")
        self.store = None if store is None else RunStore(store)
        self.executor = executor
        self.workers = executor_workers(executor) if executor is not None else (workers or os.cpu_count() or 1)
        self.resume = resume
        self.progress = progress
        self.chunk = chunk
        self.simulated = 0  # runs simulated by this runner (not recalled)
        self.recalled = 0  # runs read back from the store
        self.seconds = 0.0  # wall time spent simulating
        self.rejected: list[str] = []  # "file: why" of every stored run that did not verify (recomputed)
        self.chunks = ChunkStats()  # chunk sizes and resubmissions, over all batches
        self._records: dict[str, dict] = {}
        self._traces: dict[str, SimulationResult] = {}
        self._warm: set = set()  # kinds of run (warmup.kernel_kind) this process has run
        self._keep_pool = False  # inside ``with``: one local pool for every batch
        self._pool: LocalPool | None = None
        self._pool_kinds: frozenset = frozenset()  # the kinds warm in this process when the pool forked
        self._ahead: CompileAside | None = None  # compile_ahead's process, until a batch waits for it
        self._ahead_kinds: frozenset = frozenset()  # the kinds it compiles

    def __enter__(self) -> Runner:
        self._keep_pool = True
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Shut down the runner's local pool (if any) and stop keeping one; end a compilation ahead."""
        self._keep_pool = False
        self._close_pool()
        self._end_ahead()

    def _take_ahead(self) -> CompileAside | None:
        """The compilation ahead (if any), no longer the runner's to end."""
        ahead, self._ahead, self._ahead_kinds = self._ahead, None, frozenset()
        return ahead

    def _end_ahead(self) -> None:
        ahead = self._take_ahead()
        if ahead is not None:
            ahead.__exit__(None, None, None)  # ends the process if it still runs

    def _close_pool(self) -> None:
        if self._pool is not None:
            pool, self._pool = self._pool, None
            pool.__exit__(None, None, None)

    # -------------------------------------------------------------- public

    @property
    def distinct(self) -> int:
        """Number of distinct runs this runner holds (simulated or recalled)."""
        return len(self._records)

    def metrics(self, specs: Sequence[RunConfig], label: str = "runs") -> list[dict]:
        """The records of runs, computing the missing ones together.

        Parameters
        ----------
        specs : sequence of RunConfig
            The runs.
        label : str
            The progress bar's label.

        Returns
        -------
        list of dict
            ``{"spec": columns, "metrics": dict or None, "error": str or None, ...}``, in ``specs``' order.
        """
        specs = [s.resolved() for s in specs]
        keys = [s.key() for s in specs]
        todo: dict[str, RunConfig] = {}
        for key, spec in zip(keys, specs, strict=True):
            if key not in self._records and key not in todo and not self._recall(key, spec, trace=False):
                todo[key] = spec
        self._compute(list(todo.values()), keep_trace=False, label=label)
        return [self._records[k] for k in keys]

    def traces(self, specs: Sequence[RunConfig], label: str = "traces") -> list[SimulationResult]:
        """The whole results of runs, arrays included (the missing ones computed together, then recalled).

        Parameters
        ----------
        specs : sequence of RunConfig
            The runs.
        label : str
            The progress bar's label.

        Returns
        -------
        list of SimulationResult
            In ``specs``' order.
        """
        specs = [s.resolved() for s in specs]
        todo: dict[str, RunConfig] = {}
        for spec in specs:
            key = spec.key()
            if key not in self._traces and key not in todo and not self._recall(key, spec, trace=True):
                todo[key] = spec
        self._compute(list(todo.values()), keep_trace=True, label=label)
        return [self.trace(spec) for spec in specs]

    def trace(self, spec: RunConfig) -> SimulationResult:
        """The whole result of one run, arrays included (simulated once, then recalled).

        Parameters
        ----------
        spec : RunConfig
            The run.

        Returns
        -------
        SimulationResult

        Raises
        ------
        EtzdError
            When the run failed (naming the task and the controller).
        """
        spec = spec.resolved()
        key = spec.key()
        if key not in self._traces and not self._recall(key, spec, trace=True):
            self._compute([spec], keep_trace=True, label=spec.task)
        record = self._records[key]
        if record["error"] is not None:
            raise EtzdError(f"{spec.task} {spec.label}: {record['error']}")
        return self._traces[key]

    def compile_ahead(self, specs: Sequence[RunConfig]) -> bool:
        """Start compiling the kinds of ``specs`` not warm here into numba's disk cache, in a forked process.

        For runs later batches will bring: the compilation (about twenty CPU seconds cold for the
        continuous-time family, a second or two for a MuJoCo or an estimator's kind) then overlaps
        this runner's earlier batches.  A batch that brings continuous-time kinds it compiles waits
        for it instead of compiling them itself; any other kind is loaded from the cache if the
        process has compiled it by then (else this process compiles it too, as without it).  Nothing
        starts without a local pool of two or more workers (an executor's workers have caches of their
        own), when every kind is warm here, when a compilation ahead is already running, or where
        ``CompileAside`` (``etzd.batch.warmup``) is not available.

        Parameters
        ----------
        specs : sequence of RunConfig
            Runs of the kinds to compile (one of each kind is enough), in the order they are needed.

        Returns
        -------
        bool
            Whether a process started.
        """
        if self.executor is not None or self.workers == 1 or self._ahead is not None or not CompileAside.available():
            return False
        chosen: dict[tuple, RunConfig] = {}
        for spec in specs:
            spec = spec.resolved()
            kind = kernel_kind(spec)
            if kind not in self._warm and kind not in chosen:
                chosen[kind] = spec
        if not chosen:
            return False
        self._ahead = CompileAside(list(chosen.values())).__enter__()
        self._ahead_kinds = frozenset(chosen)
        return True

    # -------------------------------------------------------------- storage

    def _recall(self, key: str, spec: RunConfig, trace: bool) -> bool:
        if key in self._records and not trace:
            return True
        if not (self.resume and self.store is not None):
            return False
        try:
            stored = self.store.load(key, arrays=trace, config=spec)
        except StoredRunError as exc:
            self._reject(str(exc))
            return False
        if stored is None:
            return False
        record, arrays = stored
        # the columns from this etzd's RunConfig.columns(): a run stored by an older one has the same key
        record = {**record, "spec": spec.columns()}
        self._records[key] = record
        if trace:
            self._traces[key] = result_from_arrays(spec, arrays, record)
        self.recalled += 1
        return True

    def _reject(self, why: str) -> None:
        self.rejected.append(why)
        if self.progress:
            tqdm.write(f"etzd: recomputing a stored run that does not verify: {why}", file=sys.stderr)

    def _save(self, spec: RunConfig, result: dict, arrays: dict | None) -> None:
        record = make_record(spec, result, arrays)
        if self.store is not None:
            self.store.save(record, arrays)
        self._records[record["key"]] = record
        if arrays is not None:
            self._traces[record["key"]] = result_from_arrays(spec, arrays, record)
        self.simulated += 1

    # -------------------------------------------------------------- execution

    def _compute(self, specs: list[RunConfig], keep_trace: bool, label: str) -> None:
        if not specs:
            return
        start = time.perf_counter()
        with progress_bar(len(specs), label, enabled=self.progress) as bar:

            def done(chunk: Sequence[RunConfig], results) -> None:
                for spec, (result, arrays) in zip(chunk, results, strict=True):
                    self._save(spec, result, arrays)
                bar.update(len(chunk))

            try:
                if self.executor is not None:
                    self._chunked(self.executor, specs, keep_trace, done)
                elif self.workers == 1 or len(specs) < 4:
                    for spec in specs:
                        done([spec], [run_record(spec, keep_trace)])
                else:
                    self._local(specs, keep_trace, done)
            finally:
                self.seconds += time.perf_counter() - start

    def _local(self, specs: list[RunConfig], keep_trace: bool, done) -> None:
        """Compute on a local pool; the continuous-time kinds not yet warm compile aside, then run last."""
        apart = [compiles_apart(s) and kernel_kind(s) not in self._warm for s in specs]
        later = [s for s, aside in zip(specs, apart, strict=True) if aside]
        first = [s for s, aside in zip(specs, apart, strict=True) if not aside]
        ahead = bool(later) and self._ahead is not None and {kernel_kind(s) for s in later} <= self._ahead_kinds
        if not ahead and (not later or not first or not CompileAside.available()):
            self._local_warm(specs, keep_trace, done)
            return
        # compiled ahead (done by now, as a rule) or aside while the pool computes the others
        with self._take_ahead() if ahead else CompileAside(later) as aside:
            if first:
                self._local_warm(first, keep_trace, done)
            aside.wait()
        self._local_warm(later, keep_trace, done)  # this process loads them from the disk cache

    def _local_warm(self, specs: list[RunConfig], keep_trace: bool, done) -> None:
        """Compute on a local pool whose workers fork with every kind of run in ``specs`` warm."""
        warm_up(specs, self._warm)
        if not self._keep_pool:
            with LocalPool(min(self.workers, len(specs))) as pool:
                self._chunked(pool, specs, keep_trace, done)
            return
        kinds = {kernel_kind(s) for s in specs}
        if self._pool is not None and not kinds <= self._pool_kinds:
            self._close_pool()
        if self._pool is None:
            self._pool = LocalPool(self.workers)
            self._pool_kinds = frozenset(self._warm)
        try:
            self._chunked(self._pool, specs, keep_trace, done)
        except BaseException:  # an interrupt or a failed batch: the pool's workers go with it
            self._close_pool()
            raise

    def _chunked(self, pool, specs: list[RunConfig], keep_trace: bool, done) -> None:
        workers = min(self.workers, len(specs))
        stats = run_chunks(pool, specs, keep_trace, done, workers, self.chunk)
        self.chunks.sizes += stats.sizes
        self.chunks.retries += stats.retries
        self.chunks.run_seconds += stats.run_seconds
        self.chunks.seconds_per_run = stats.seconds_per_run
