"""Parameter sweeps: many runs, in parallel, resumable, one tidy CSV (paper Figures 5-7, 10-12).

A run is named by a :class:`etzd.RunConfig` (the one description of a run: task, controller,
lambda, gamma, actuator, plant, Jacobian, tau, duration, sensor, platform).  A :class:`Runner`
computes the metrics of a list of configurations:

* each distinct configuration is simulated once per runner (figures that share runs share them);
* every finished run is saved at once as ``runs/<key>.json`` (and, for the runs whose
  per-sample arrays are plotted, ``runs/<key>.npz``, from which the run's
  :class:`etzd.SimulationResult` is rebuilt), written atomically, so an interrupted
  sweep keeps what it finished and ``resume=True`` recomputes nothing already on disk;
* runs are spread over worker processes in chunks; a worker reads each platform file once.
  The results do not depend on the number of workers or the order runs finish in.

CSV files hold text that depends only on the runs' parameters (floats as ``repr``, which
round-trips exactly): the same sweep gives byte-identical files.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import math
import multiprocessing
import os
import signal
import sys
import time
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ._io import atomic_path, atomic_write_text, write_rows
from .config import CONFIG_COLUMNS, RunConfig, load_platform, load_task
from .errors import EtzdError
from .plotting import plot_sweep
from .results import ARRAY_FIELDS, SimulationResult

__all__ = [
    "Runner",
    "Progress",
    "parse_values",
    "record_row",
    "sweep_configs",
    "check_configs",
    "METRIC_COLUMNS",
    "CSV_COLUMNS",
    "rows_to_csv",
    "run_sweep",
    "SweepOutput",
]

SWEEP_PARAMS = ("gamma", "lambda")
METRIC_COLUMNS = (
    "update_count",
    "samples",
    "update_ratio",
    "MAPE",
    "AAPE",
    "MAOE",
    "AAOE",
    "max_abs_e_x",
    "max_abs_e_y",
    "max_abs_e_z",
    "max_abs_e_phi",
    "max_abs_e_theta",
    "max_abs_e_psi",
    "min_inter_event_time",
    "mean_inter_event_time",
    "final_position_error",
    "final_orientation_error",
    "max_leg_speed",
    "max_command_speed",
    "saturated_samples",
    "stroke_limited_samples",
)
CSV_COLUMNS = CONFIG_COLUMNS + METRIC_COLUMNS + ("error",)
MAX_VALUES = 100_000


# --------------------------------------------------------------------------------------------
# Values of the swept parameter
# --------------------------------------------------------------------------------------------


def _clean(value: float) -> float:
    """Round away binary noise of ``start + i * step`` (12 significant digits)."""
    return float(f"{value:.12g}")


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise EtzdError(f"{what}: {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise EtzdError(f"{what}: {text.strip()!r} is not finite")
    return value


def parse_values(text: str, name: str = "--values") -> list[float]:
    """Parse ``start:stop:step`` (stop included when it lands on the grid) or ``a,b,c``.

    Returns the values in the given order (ranges ascending), rounded to 12 significant digits.

    Raises
    ------
    EtzdError
        Empty, non-numeric or non-finite entries, ``step <= 0``, ``stop < start``, duplicates,
        or more than 100000 values (one line, naming ``name``).
    """
    if not isinstance(text, str) or not text.strip():
        raise EtzdError(f"{name}: expected start:stop:step or a comma list, got {text!r}")
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise EtzdError(f"{name}: expected start:stop:step, got {text!r}")
        start, stop, step = (_number(p, name) for p in parts)
        if step <= 0:
            raise EtzdError(f"{name}: step must be positive, got {step:g}")
        if stop < start:
            raise EtzdError(f"{name}: stop {stop:g} is below start {start:g}")
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > MAX_VALUES:
            raise EtzdError(f"{name}: {count} values is more than {MAX_VALUES}")
        values = [_clean(start + i * step) for i in range(count)]
    else:
        values = [_clean(_number(p, name)) for p in text.split(",")]
        if len(values) > MAX_VALUES:
            raise EtzdError(f"{name}: {len(values)} values is more than {MAX_VALUES}")
    duplicates = sorted(v for v, n in Counter(values).items() if n > 1)
    if duplicates:
        raise EtzdError(f"{name}: value {duplicates[0]:g} is given twice")
    return values


# --------------------------------------------------------------------------------------------
# One run
# --------------------------------------------------------------------------------------------


def _simulate_one(config: RunConfig) -> SimulationResult:
    """Simulate one run; the only place a sweep simulates."""
    return config.run()


def _run_record(config: RunConfig, keep_trace: bool) -> tuple[dict, dict | None]:
    """``({"metrics", "error", "params"}, arrays or None)`` of one run; failures are recorded, not raised."""
    try:
        result = _simulate_one(config)
    except EtzdError as exc:
        return {"metrics": None, "error": str(exc).splitlines()[0], "params": None}, None
    arrays = {name: getattr(result, name) for name in ARRAY_FIELDS} if keep_trace else None
    return {"metrics": result.metrics, "error": None, "params": result.params}, arrays


def _run_chunk(items: list[tuple[dict, bool]]) -> list[tuple[dict, dict | None]]:
    """Worker entry point: configuration dicts in, metric dicts (and arrays if asked) out."""
    return [_run_record(RunConfig.from_dict(config), keep) for config, keep in items]


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; the parent decides what to keep and stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# --------------------------------------------------------------------------------------------
# Progress
# --------------------------------------------------------------------------------------------


class Progress:
    """A one-line progress bar on ``stream`` (runs done/total, runs/s, time left), drawn only when
    the stream is a terminal and ``enabled``; otherwise silent."""

    def __init__(self, total: int, label: str = "runs", stream=None, enabled: bool = True) -> None:
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.active = bool(enabled and total > 0 and isatty is not None and isatty())
        self.total, self.label, self.done = total, label, 0
        self.start = time.perf_counter()
        self._last = 0.0

    def advance(self, count: int = 1) -> None:
        self.done += count
        now = time.perf_counter()
        if self.active and (now - self._last > 0.1 or self.done >= self.total):
            self._last = now
            self._draw(now - self.start)

    def _draw(self, elapsed: float) -> None:
        rate = self.done / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("nan")
        width = 28
        filled = int(width * self.done / self.total)
        eta = "--:--" if not math.isfinite(left) else f"{int(left) // 60:02d}:{int(left) % 60:02d}"
        self.stream.write(
            f"\r{self.label:<14} [{'#' * filled}{'.' * (width - filled)}] "
            f"{self.done}/{self.total} {rate:6.1f} runs/s  {eta} left "
        )
        self.stream.flush()

    def close(self) -> None:
        if self.active:
            self.stream.write("\n")
            self.stream.flush()


# --------------------------------------------------------------------------------------------
# The runner
# --------------------------------------------------------------------------------------------


def _to_json(record: dict) -> str:
    return json.dumps(record, sort_keys=True, allow_nan=False, indent=1) + "\n"


class Runner:
    """Computes (or recalls) the metrics of runs; saves every finished run at once.

    Parameters
    ----------
    store : path-like or None
        Folder of the per-run files (``<key>.json``, ``<key>.npz``); None keeps runs in memory only.
    workers : int or None
        Worker processes (default ``os.cpu_count()``); 1 runs in this process.
    resume : bool
        Reuse the runs already in ``store`` (otherwise they are recomputed and overwritten).
    progress : bool
        Draw a progress bar on stderr (only when it is a terminal).
    """

    def __init__(
        self,
        store: str | os.PathLike | None = None,
        workers: int | None = None,
        resume: bool = False,
        progress: bool = True,
    ) -> None:
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
            raise EtzdError(f"workers: expected a positive integer, got {workers!r}")
        self.store = None if store is None else Path(store)
        self.workers = workers or os.cpu_count() or 1
        self.resume = resume
        self.progress = progress
        self.simulated = 0  # runs simulated by this runner (not recalled)
        self.recalled = 0  # runs read back from the store
        self.seconds = 0.0  # wall time spent simulating
        self._records: dict[str, dict] = {}
        self._traces: dict[str, SimulationResult] = {}

    # -------------------------------------------------------------- public

    @property
    def distinct(self) -> int:
        """Number of distinct runs this runner holds (simulated or recalled)."""
        return len(self._records)

    def metrics(self, specs: Sequence[RunConfig], label: str = "runs") -> list[dict]:
        """The records ``{"spec": columns, "metrics": dict | None, "error": str | None}``, in order."""
        specs = [s.resolved() for s in specs]
        keys = [s.key() for s in specs]
        todo: dict[str, RunConfig] = {}
        for key, spec in zip(keys, specs, strict=True):
            if key not in self._records and key not in todo and not self._recall(key, spec, trace=False):
                todo[key] = spec
        self._compute(list(todo.values()), keep_trace=False, label=label)
        return [self._records[k] for k in keys]

    def trace(self, spec: RunConfig) -> SimulationResult:
        """The whole result of one run, arrays included (simulated once, then recalled)."""
        spec = spec.resolved()
        key = spec.key()
        if key not in self._traces and not self._recall(key, spec, trace=True):
            self._compute([spec], keep_trace=True, label=spec.task)
        record = self._records[key]
        if record["error"] is not None:
            raise EtzdError(f"{spec.task} {spec.label}: {record['error']}")
        return self._traces[key]

    # -------------------------------------------------------------- storage

    def _paths(self, key: str) -> tuple[Path, Path]:
        assert self.store is not None
        return self.store / f"{key}.json", self.store / f"{key}.npz"

    def _recall(self, key: str, spec: RunConfig, trace: bool) -> bool:
        if key in self._records and not trace:
            return True
        if not (self.resume and self.store is not None):
            return False
        json_path, npz_path = self._paths(key)
        try:
            record = json.loads(json_path.read_text(encoding="utf-8"))
            if record.get("key") != key:
                return False
            if trace:
                with np.load(npz_path) as data:
                    arrays = {name: data[name] for name in data.files}
        except (OSError, ValueError, KeyError):
            return False
        self._records[key] = record
        if trace:
            self._traces[key] = _result(spec, arrays, record)
        self.recalled += 1
        return True

    def _save(self, spec: RunConfig, result: dict, arrays: dict | None) -> None:
        key = spec.key()
        record = {
            "key": key,
            "config": spec.to_dict(),
            "spec": spec.columns(),
            "params": result["params"],
            "metrics": result["metrics"],
            "error": result["error"],
        }
        # Round-trip through JSON so that a recalled run and a fresh one are the same floats.
        record = json.loads(_to_json(record))
        if self.store is not None:
            json_path, npz_path = self._paths(key)
            if arrays is not None:
                with atomic_path(npz_path) as tmp, open(tmp, "wb") as handle:
                    np.savez(handle, **arrays)
            atomic_write_text(json_path, _to_json(record))
        self._records[key] = record
        if arrays is not None:
            self._traces[key] = _result(spec, arrays, record)
        self.simulated += 1

    # -------------------------------------------------------------- execution

    def _compute(self, specs: list[RunConfig], keep_trace: bool, label: str) -> None:
        if not specs:
            return
        start = time.perf_counter()
        bar = Progress(len(specs), label, enabled=self.progress)
        try:
            if self.workers == 1 or len(specs) < 4:
                for spec in specs:
                    self._save(spec, *_run_record(spec, keep_trace))
                    bar.advance()
            else:
                self._compute_parallel(specs, keep_trace, bar)
        finally:
            bar.close()
            self.seconds += time.perf_counter() - start

    def _compute_parallel(self, specs: list[RunConfig], keep_trace: bool, bar: Progress) -> None:
        workers = min(self.workers, len(specs))
        size = max(1, min(32, math.ceil(len(specs) / (workers * 6))))
        chunks = [specs[i : i + size] for i in range(0, len(specs), size)]
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        context = multiprocessing.get_context(method)
        with cf.ProcessPoolExecutor(workers, mp_context=context, initializer=_ignore_sigint) as pool:
            futures = {pool.submit(_run_chunk, [(s.to_dict(), keep_trace) for s in chunk]): chunk for chunk in chunks}
            try:
                for future in cf.as_completed(futures):
                    self._save_chunk(futures[future], future.result())
                    bar.advance(len(futures[future]))
            except KeyboardInterrupt:
                # Keep what finished or is running; drop what has not started.
                for future in futures:
                    future.cancel()
                for future, chunk in futures.items():
                    if not future.cancelled() and chunk[0].key() not in self._records:
                        self._save_chunk(chunk, future.result())
                raise

    def _save_chunk(self, chunk: Sequence[RunConfig], results) -> None:
        for spec, (result, arrays) in zip(chunk, results, strict=True):
            self._save(spec, result, arrays)


def _result(config: RunConfig, arrays, record: dict) -> SimulationResult:
    """The :class:`SimulationResult` of a stored run, its arrays and parameters as saved."""
    result = SimulationResult.from_arrays({name: np.asarray(arrays[name]) for name in ARRAY_FIELDS}, config.tau)
    result.params = dict(record.get("params") or {})
    result.config = config
    return result


# --------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------


def record_row(record: Mapping[str, Any]) -> dict:
    """One tidy row (:data:`CSV_COLUMNS`) of a runner record."""
    metrics = record.get("metrics") or {}
    return {**record["spec"], **{m: metrics.get(m) for m in METRIC_COLUMNS}, "error": record.get("error")}


def rows_to_csv(
    rows: Iterable[Mapping[str, Any]], path: str | os.PathLike, columns: Sequence[str] | None = None
) -> Path:
    """Write rows as CSV (see :func:`etzd._io.write_rows`); columns default to the first row's."""
    rows = list(rows)
    return write_rows(path, rows, list(columns if columns is not None else (rows[0] if rows else [])))


# --------------------------------------------------------------------------------------------
# One sweep: `etzd sweep`
# --------------------------------------------------------------------------------------------


@dataclass
class SweepOutput:
    """What :func:`run_sweep` wrote and computed."""

    csv: Path
    figures: list[Path]
    rows: list[dict]
    simulated: int
    recalled: int


def sweep_configs(
    task: str,
    controllers: Sequence[str],
    param: str,
    values: Sequence[float],
    lam: float | None,
    gamma: float | None,
    **common,
) -> list[RunConfig]:
    """The runs of a sweep of ``param`` ("gamma" or "lambda") over ``values``, for each controller.

    ``common`` holds the other :class:`etzd.RunConfig` fields (plant, jacobian, actuator, tau, ...).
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
        probe = RunConfig(task, name, 1.0 if lam is None else lam, 1.0 if gamma is None else gamma, **common)
        takes_gamma = probe.gamma is not None
        if param == "gamma" and not takes_gamma:
            raise EtzdError(f"--param gamma: {probe.controller_label} has no gamma; sweep gamma with --controller etzd")
        if param == "lambda" and takes_gamma and gamma is None:
            raise EtzdError(f"--gamma is required for the {probe.controller} controller")
        for value in values:
            lam_v, gamma_v = (value, gamma) if param == "lambda" else (lam, value)
            configs.append(RunConfig(task, name, lam_v, gamma_v if takes_gamma else None, **common))
    return configs


def check_configs(configs: Sequence[RunConfig]) -> None:
    """Read each distinct task and platform file once, up front (a bad file fails before any run)."""
    for config in {(c.task, c.platform): c for c in configs}.values():
        load_task(config.task)
        load_platform(config.platform)


def _sweep_title(specs: Sequence[RunConfig], param: str) -> str:
    first = specs[0]
    controllers = " vs ".join(dict.fromkeys(s.controller_label for s in specs))
    symbol = {"gamma": "γ", "lambda": "λ"}[param]
    fixed = f"λ = {first.lam:g}" if param == "gamma" else ("" if first.gamma is None else f"γ = {first.gamma:g}")
    noise = "" if first.sensor is None else ", noisy sensor"
    model = f"plant {first.plant!r}, Jacobian {first.jacobian!r}{noise}"
    return f"{first.task}: {controllers} over {symbol} ({', '.join(x for x in (fixed, model) if x)})"


def run_sweep(
    specs: Sequence[RunConfig],
    param: str,
    out: str | os.PathLike,
    name: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    formats: Sequence[str] = ("png",),
    title: str | None = None,
) -> SweepOutput:
    """Run ``specs``, write ``<out>/<name>.csv`` (one row per run) and a figure of every metric
    against ``param``; per-run files go to ``<out>/runs/``."""
    check_configs(specs)
    out = Path(out)
    name = name or f"sweep_{specs[0].task}_{param}"
    runner = Runner(out / "runs", workers=workers, resume=resume, progress=progress)
    records = runner.metrics(specs, label=name)
    rows = [record_row(r) for r in records]
    csv_path = rows_to_csv(rows, out / f"{name}.csv", CSV_COLUMNS)
    good = [r for r in rows if r["error"] is None]
    figures = []
    if good:
        title = title if title is not None else _sweep_title(specs, param)
        figures = plot_sweep(good, param, out / f"{name}.png", log_x=False, title=title, formats=formats)
    failed = [r for r in rows if r["error"] is not None]
    if failed:
        raise EtzdError(
            f"{len(failed)} of {len(rows)} runs failed (rows kept in {csv_path}); first: {failed[0]['error']}"
        )
    return SweepOutput(csv_path, list(figures), rows, runner.simulated, runner.recalled)
