"""A study: a list of runs (optionally each under many sensor seeds), computed over any executor."""

from __future__ import annotations

import concurrent.futures as cf
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..config import RunConfig
from ..errors import EtzdError
from .montecarlo import SUMMARY_COLUMNS, seeded_configs, summarize
from .runner import Runner
from .table import CSV_COLUMNS, record_row, rows_to_csv, rows_to_dataframe, table_repr

__all__ = ["Study", "StudyTable"]


@dataclass
class StudyTable:
    """What :meth:`etzd.Study.run` computed: one row per run (:data:`etzd.batch.CSV_COLUMNS`), in the study's order.

    Parameters
    ----------
    rows : list of dict
        One row per run.
    summary : list of dict or None
        One row per grid point (:data:`etzd.batch.SUMMARY_COLUMNS`: mean, standard deviation and 95%
        interval of every metric over the seeds) when the study has seeds, else None.
    simulated, recalled : int
        Runs computed and runs read back from the store.
    rejected : list of str
        Stored runs that did not verify and were recomputed.
    """

    rows: list[dict]
    summary: list[dict] | None
    simulated: int
    recalled: int
    rejected: list[str] = field(default_factory=list)  # stored runs that did not verify, recomputed

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self):
        return iter(self.rows)

    def __getitem__(self, index):
        return self.rows[index]

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if r["error"] is not None]

    def to_csv(self, path: str | os.PathLike) -> Path:
        """The runs' rows as CSV (floats as ``repr``: byte-identical for the same study).

        Parameters
        ----------
        path : path-like
            The file.

        Returns
        -------
        Path
            The file written.
        """
        return rows_to_csv(self.rows, path, CSV_COLUMNS)

    def to_dataframe(self):
        """The runs' rows as a pandas DataFrame (needs pandas).

        Returns
        -------
        pandas.DataFrame
            One row per run, the columns :data:`etzd.batch.CSV_COLUMNS`.
        """
        return rows_to_dataframe(self.rows, CSV_COLUMNS)

    def summary_dataframe(self):
        """The grid points' statistics as a pandas DataFrame (Monte Carlo studies only; needs pandas).

        Returns
        -------
        pandas.DataFrame
            One row per grid point.
        """
        if self.summary is None:
            raise EtzdError("summary_dataframe: a study without seeds has no summary")
        return rows_to_dataframe(self.summary, SUMMARY_COLUMNS)

    def __repr__(self) -> str:
        points = None if self.summary is None else len(self.summary)
        return table_repr(
            "StudyTable", self.rows, simulated=self.simulated, recalled=self.recalled, **{"summary points": points}
        )

    def summary_to_csv(self, path: str | os.PathLike) -> Path:
        """The grid points' statistics as CSV (Monte Carlo studies only).

        Parameters
        ----------
        path : path-like
            The file.

        Returns
        -------
        Path
            The file written.

        Raises
        ------
        EtzdError
            For a study without seeds.
        """
        if self.summary is None:
            raise EtzdError("summary_to_csv: a study without seeds has no summary")
        return rows_to_csv(self.summary, path, SUMMARY_COLUMNS)


class Study:
    """Runs to compute, as :class:`etzd.RunConfig`; with ``seeds``, each one once per sensor seed.

    Parameters
    ----------
    configs : sequence of RunConfig
        The grid points.
    seeds : sequence of int or None
        Monte Carlo: each configuration's sensor seed replaced by each of these (a noisy sensor is
        required); the rows are grid point major, seeds in the given order.
    """

    def __init__(self, configs: Sequence[RunConfig], seeds: Sequence[int] | None = None) -> None:
        self.points = list(configs)
        if not self.points:
            raise EtzdError("Study: no runs")
        if any(not isinstance(c, RunConfig) for c in self.points):
            raise EtzdError("Study: expected a sequence of RunConfig")
        self.seeds = None if seeds is None else [int(s) for s in seeds]
        if self.seeds is not None and not self.seeds:
            raise EtzdError("Study: seeds is empty")
        self.configs = self.points if self.seeds is None else seeded_configs(self.points, self.seeds)

    def __len__(self) -> int:
        return len(self.configs)

    def run(
        self,
        executor: cf.Executor | None = None,
        store: str | os.PathLike | None = None,
        resume: bool = False,
        progress: bool = True,
        chunk: int | None = None,
        workers: int | None = None,
        label: str = "runs",
    ) -> StudyTable:
        """Compute every run; the client alone writes ``store`` (``<key>.json`` per run).

        Parameters
        ----------
        executor : concurrent.futures.Executor or None
            Where runs are computed (Dask's ``client.get_executor()``, a thread pool, ...); None: a
            local process pool of ``workers`` processes (default all cores).
        store : path-like or None
            Folder of the finished runs; None keeps them in memory.
        resume : bool
            Recall the runs already in ``store`` instead of recomputing them.
        progress : bool
            A progress bar on stderr when it is a terminal.
        chunk : int or None
            Runs per chunk; None measures it (target 0.5 s per chunk, at least 4 chunks per worker).
        workers : int or None
            Processes of the local pool (default all cores); ignored with ``executor``.
        label : str
            The progress bar's label.

        Returns
        -------
        StudyTable
        """
        runner = Runner(store, workers=workers, resume=resume, progress=progress, executor=executor, chunk=chunk)
        return self.run_on(runner, label)

    def run_on(self, runner: Runner, label: str = "runs") -> StudyTable:
        """Compute every run with ``runner`` (shared with other studies, so that shared runs run once).

        Parameters
        ----------
        runner : etzd.batch.Runner
            Computes or recalls the runs.
        label : str
            The progress bar's label.

        Returns
        -------
        StudyTable
        """
        simulated, recalled, rejected = runner.simulated, runner.recalled, len(runner.rejected)
        rows = [record_row(r) for r in runner.metrics(self.configs, label=label)]
        summary = None if self.seeds is None else summarize(rows, self.seeds)
        return StudyTable(
            rows, summary, runner.simulated - simulated, runner.recalled - recalled, runner.rejected[rejected:]
        )
