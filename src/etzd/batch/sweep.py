"""``etzd sweep``: one parameter over a grid, per controller (paper Figures 5-7, 10-12), optionally
under many sensor seeds; one tidy CSV, a summary CSV with seeds, one figure of every metric."""

from __future__ import annotations

import concurrent.futures as cf
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .._io import check_output_folder, file_stem, safe_stem
from ..config import RunConfig, _is_file_task, load_platform, load_task, takes_gamma
from ..errors import EtzdError
from ..plotting import plot_sweep
from .montecarlo import STAT_SUFFIXES, SUMMARY_COLUMNS
from .runner import Runner
from .study import Study
from .table import CSV_COLUMNS, METRIC_COLUMNS, rows_to_csv, rows_to_dataframe, table_repr

__all__ = ["SWEEP_PARAMS", "SweepOutput", "sweep_configs", "check_configs", "run_sweep"]

SWEEP_PARAMS = ("gamma", "lambda")


@dataclass
class SweepOutput:
    """What :func:`run_sweep` wrote and computed.

    Parameters
    ----------
    csv : Path
        The tidy CSV, one row per run.
    figures : list of Path
        The figures' files.
    rows : list of dict
        The CSV's rows.
    simulated, recalled : int
        Runs computed and runs read back from the store.
    summary : Path or None
        The Monte Carlo summary CSV (a sweep with seeds).
    summary_rows : list of dict or None
        Its rows.
    rejected : list of str
        Stored runs that did not verify and were recomputed.
    """

    csv: Path
    figures: list[Path]
    rows: list[dict]
    simulated: int
    recalled: int
    summary: Path | None = None
    summary_rows: list[dict] | None = None
    rejected: list[str] = field(default_factory=list)  # stored runs that did not verify, recomputed

    def to_dataframe(self):
        """The runs' rows as a pandas DataFrame (needs pandas).

        Returns
        -------
        pandas.DataFrame
            One row per run, the columns :data:`etzd.batch.CSV_COLUMNS`.
        """
        return rows_to_dataframe(self.rows, CSV_COLUMNS)

    def summary_dataframe(self):
        """The Monte Carlo summary as a pandas DataFrame (sweeps with seeds only; needs pandas).

        Returns
        -------
        pandas.DataFrame
            One row per grid point.
        """
        if self.summary_rows is None:
            raise EtzdError("summary_dataframe: a sweep without seeds has no summary")
        return rows_to_dataframe(self.summary_rows, SUMMARY_COLUMNS)

    def __repr__(self) -> str:
        return table_repr("SweepOutput", self.rows, csv=str(self.csv), simulated=self.simulated, recalled=self.recalled)


def sweep_configs(
    task: str,
    controllers: Sequence[str],
    param: str,
    values: Sequence[float],
    lam: float | None,
    gamma: float | None,
    **common,
) -> list[RunConfig]:
    """The runs of a sweep of ``param`` over ``values``, for each controller.

    Parameters
    ----------
    task : str
        A registered task or a task CSV.
    controllers : sequence of str
        Registered controllers.
    param : {"gamma", "lambda"}
        The swept parameter.
    values : sequence of float
        Its values, each ``> 0``.
    lam, gamma : float or None
        The fixed ``lambda`` and ``gamma`` (the swept one is ignored), 1/s.
    **common
        The other :class:`etzd.RunConfig` fields (plant, jacobian, actuator, tau, ...).

    Returns
    -------
    list of RunConfig
        Controller major, values in order.

    Raises
    ------
    EtzdError
        For an unknown parameter, a value that is not positive, or a missing ``lambda`` or ``gamma``.
    """
    if param not in SWEEP_PARAMS:
        raise EtzdError(f"--param: expected one of {', '.join(SWEEP_PARAMS)}, got {param!r}")
    for value in values:
        if value <= 0:
            raise EtzdError(f"--values: {param} must be positive, got {value:g}")
    if param == "gamma" and lam is None:
        raise EtzdError("--lambda is required when sweeping gamma")
    configs = []
    for name in (c.strip() for c in controllers):
        has_gamma = takes_gamma(name)
        probe_gamma = (1.0 if gamma is None else gamma) if has_gamma else None
        probe = RunConfig(task, name, 1.0 if lam is None else lam, probe_gamma, **common)
        if param == "gamma" and not has_gamma:
            raise EtzdError(f"--param gamma: {probe.controller_label} has no gamma; sweep gamma with --controller etzd")
        if param == "lambda" and has_gamma and gamma is None:
            raise EtzdError(f"--gamma is required for the {probe.controller} controller")
        for value in values:
            lam_v, gamma_v = (value, gamma) if param == "lambda" else (lam, value)
            configs.append(RunConfig(task, name, lam_v, gamma_v if has_gamma else None, **common))
    return configs


def check_configs(configs: Sequence[RunConfig]) -> None:
    """Read each distinct task and platform file once, up front (a bad file fails before any run).

    Parameters
    ----------
    configs : sequence of RunConfig
        The runs.

    Raises
    ------
    EtzdError
        (``TaskError``, ``ConfigError``, ...) Naming the file.
    """
    for config in {(c.task, c.platform): c for c in configs}.values():
        load_task(config.task)
        load_platform(config.platform)


def _sweep_title(specs: Sequence[RunConfig], param: str, seeds: Sequence[int] | None) -> str:
    first = specs[0]
    controllers = " vs ".join(dict.fromkeys(s.controller_label for s in specs))
    symbol = {"gamma": "γ", "lambda": "λ"}.get(param, param)
    lam = "" if param == "lambda" else f"λ = {first.lam:g}"
    gamma = "" if param == "gamma" or first.gamma is None else f"γ = {first.gamma:g}"
    fixed = ", ".join(x for x in ((lam, gamma) if param != "gamma" else (lam,)) if x)
    noise = "" if first.sensor is None else ", noisy sensor"
    if seeds is not None:
        noise += f", mean and 95% interval over {len(seeds)} seeds"
    model = f"plant {first.plant!r}, Jacobian {first.jacobian!r}{noise}"
    return f"{first.task}: {controllers} over {symbol} ({', '.join(x for x in (fixed, model) if x)})"


def _band_rows(summary: Sequence[dict]) -> list[dict]:
    """Summary rows with each metric's mean under the metric's name (the line plot_sweep draws)."""
    rows = []
    for row in summary:
        if row["runs"] == 0:
            continue
        rows.append({**row, **{m: row[f"{m}_mean"] for m in METRIC_COLUMNS}})
    return rows


def run_sweep(
    specs: Sequence[RunConfig],
    param: str | None,
    out: str | os.PathLike,
    name: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    formats: Sequence[str] = ("png",),
    title: str | None = None,
    seeds: Sequence[int] | None = None,
    executor: cf.Executor | None = None,
    chunk: int | None = None,
) -> SweepOutput:
    """Run ``specs`` (each once per seed of ``seeds``, if given) and write the sweep's files.

    ``<out>/<name>.csv`` (one row per run); with seeds ``<out>/<name>_summary.csv`` (statistics per
    grid point); one figure of the update count, the position and the orientation errors against
    ``param`` (with seeds: the mean and its 95% interval); per-run files go to ``<out>/runs/``.

    Parameters
    ----------
    specs : sequence of RunConfig
        The grid points.
    param : str or None
        The swept parameter, the figure's x axis: any column of the table or a controller parameter
        (then added as a column); None: the specs are one point each (a Monte Carlo at one point),
        and no figure is drawn.
    out : path-like
        The output folder.
    name : str, optional
        The files' stem (a plain file name: no separator, no leading dot); ``sweep_<task>_<param>``
        when omitted.
    workers : int, optional
        Local worker processes (default all cores).
    resume : bool
        Reuse the finished runs in ``<out>/runs/``.
    progress : bool
        A progress bar on stderr when it is a terminal.
    formats : sequence of {"png", "svg", "pdf"}
        The figures' formats.
    title : str, optional
        The figures' heading.
    seeds : sequence of int, optional
        Monte Carlo: sensor seeds.
    executor : concurrent.futures.Executor, optional
        Computes the runs; None: a local process pool.
    chunk : int, optional
        Runs per chunk; None measures it.

    Returns
    -------
    SweepOutput
    """
    check_configs(specs)
    study = Study(specs, seeds)
    out = Path(out)
    task = Path(specs[0].task).stem if _is_file_task(specs[0].task) else specs[0].task
    name = file_stem(name, "name") if name is not None else safe_stem(f"sweep_{task}_{param or 'point'}")
    check_output_folder(out)  # before the runs: a bad --out is refused first
    runner = Runner(out / "runs", workers=workers, resume=resume, progress=progress, executor=executor, chunk=chunk)
    table = study.run_on(runner, label=name)
    extra = () if param is None or param in CSV_COLUMNS else (param,)
    if extra:  # a controller parameter: its value as a column of its own, next to the options text
        for row, config in zip(table.rows, study.configs, strict=True):
            row[param] = config.parameters.get(param)
        if table.summary is not None:
            for row, config in zip(table.summary, study.points, strict=True):
                row[param] = config.parameters.get(param)
    csv_path = rows_to_csv(table.rows, out / f"{name}.csv", CSV_COLUMNS + extra)
    summary_path = None
    if table.summary is not None:
        summary_path = rows_to_csv(table.summary, out / f"{name}_summary.csv", SUMMARY_COLUMNS + extra)
    figures: list[Path] = []
    title = title if title is not None else _sweep_title(specs, param or "point", seeds)
    if param is None:  # one grid point: the table (and the summary) say it all
        pass
    elif table.summary is not None:
        band_rows = _band_rows(table.summary)
        if band_rows:
            band = (f"{{}}_{STAT_SUFFIXES[2]}", f"{{}}_{STAT_SUFFIXES[3]}")
            figures = plot_sweep(band_rows, param, out / f"{name}.png", title=title, formats=formats, band=band)
    else:
        good = [r for r in table.rows if r["error"] is None]
        if good:
            figures = plot_sweep(good, param, out / f"{name}.png", log_x=False, title=title, formats=formats)
    failed = table.failed
    if failed:
        raise EtzdError(
            f"{len(failed)} of {len(table)} runs failed (rows kept in {csv_path}); first: {failed[0]['error']}"
        )
    return SweepOutput(
        csv_path,
        list(figures),
        table.rows,
        table.simulated,
        table.recalled,
        summary_path,
        table.summary,
        table.rejected,
    )
