"""Batches of runs: the ``--values``/``--seeds`` grammars, the run store, executors (a local process
pool or Dask distributed), chunked computation with retries, studies, Monte Carlo, ``etzd sweep``."""

from __future__ import annotations

from .chunks import CHUNKS_PER_WORKER, TARGET_SECONDS, ChunkSizer
from .executor import SCHEDULER_ENV, LocalPool, batch_executor, dask_executor, executor_workers
from .montecarlo import SUMMARY_COLUMNS, mean_interval, seeded_configs, summarize
from .progress import progress_bar
from .runner import Runner
from .store import RunStore
from .study import Study, StudyTable
from .sweep import SweepOutput, check_configs, run_sweep, sweep_configs
from .table import CSV_COLUMNS, METRIC_COLUMNS, record_row, rows_to_csv
from .values import parse_seeds, parse_values

__all__ = [
    "Study",
    "StudyTable",
    "Runner",
    "RunStore",
    "LocalPool",
    "batch_executor",
    "dask_executor",
    "executor_workers",
    "SCHEDULER_ENV",
    "ChunkSizer",
    "TARGET_SECONDS",
    "CHUNKS_PER_WORKER",
    "progress_bar",
    "parse_values",
    "parse_seeds",
    "seeded_configs",
    "mean_interval",
    "summarize",
    "SUMMARY_COLUMNS",
    "CSV_COLUMNS",
    "METRIC_COLUMNS",
    "record_row",
    "rows_to_csv",
    "run_sweep",
    "sweep_configs",
    "check_configs",
    "SweepOutput",
]
