"""Parameter sweeps: many runs, in parallel, resumable, one tidy CSV (paper Figures 5-7, 10-12).

A run is named by a :class:`RunSpec` (task, controller, lambda, gamma, plant, Jacobian, tau,
duration, sensor, platform).  A :class:`Runner` computes the metrics of a list of specs:

* each distinct spec is simulated once per runner (figures that share runs share them);
* every finished run is saved at once as ``runs/<key>.json`` (and, for the runs whose
  per-sample arrays are plotted, ``runs/<key>.npz``), written atomically, so an interrupted
  sweep keeps what it finished and ``resume=True`` recomputes nothing already on disk;
* runs are spread over worker processes in chunks; a worker builds each platform and task
  once.  The results do not depend on the number of workers or the order runs finish in.

CSV files hold text that depends only on the runs' parameters (floats as ``repr``, which
round-trips exactly): the same sweep gives byte-identical files.
"""

from __future__ import annotations

import concurrent.futures as cf
import csv
import hashlib
import io
import json
import math
import multiprocessing
import os
import signal
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ._io import atomic_path, atomic_write_text
from ._validate import real_number
from .errors import EtzdError

__all__ = [
    "RunSpec",
    "Runner",
    "Trace",
    "Progress",
    "parse_values",
    "record_row",
    "sweep_specs",
    "check_specs",
    "METRIC_COLUMNS",
    "CSV_COLUMNS",
    "rows_to_csv",
    "run_sweep",
    "SweepOutput",
]

SWEEP_PARAMS = ("gamma", "lambda")
SPEC_COLUMNS = (
    "task",
    "controller",
    "plant",
    "jacobian",
    "tau",
    "duration",
    "lambda",
    "gamma",
    "noise_position",
    "noise_orientation",
    "twist",
    "seed",
)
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
)
CSV_COLUMNS = SPEC_COLUMNS + METRIC_COLUMNS + ("error",)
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


@dataclass(frozen=True)
class RunSpec:
    """Everything that defines one simulation; its :meth:`key` names it on disk.

    ``gamma`` is None for ZD (which has no trigger), so ZD runs at different gammas are one run.
    ``sensor`` is None (ideal) or ``(position_std, orientation_std, twist, seed)``.
    ``platform`` is None (the built-in default) or the path of a platform TOML file.
    ``duration`` is in s (resolve the task's default with :meth:`resolved`).
    """

    task: str
    controller: str
    lam: float
    gamma: float | None = None
    plant: str = "pose"
    jacobian: str = "paper"
    tau: float = 5e-4
    duration: float | None = None
    sensor: tuple | None = None
    platform: str | None = None

    def __post_init__(self) -> None:
        name = str(self.controller).upper()
        if name not in ("ZD", "ETZD"):
            raise EtzdError(f"unknown controller {self.controller!r} (known: etzd, zd)")
        object.__setattr__(self, "controller", name)
        if name == "ZD":
            object.__setattr__(self, "gamma", None)
        elif self.gamma is None:
            raise EtzdError("gamma is required for the ETZD controller")
        # Numbers as floats, so that 50 and 50.0 name the same run and print the same.
        for attr in ("lam", "gamma", "tau", "duration"):
            value = getattr(self, attr)
            if value is not None:
                object.__setattr__(self, attr, _as_float(value, attr))
        if self.sensor is not None:
            pos, ori, twist, seed = self.sensor
            object.__setattr__(
                self,
                "sensor",
                (_as_float(pos, "noise"), _as_float(ori, "noise"), str(twist), None if seed is None else int(seed)),
            )

    def resolved(self) -> RunSpec:
        """This spec with ``duration`` set (the task's own when None) and the platform path absolute."""
        from . import tasks

        duration = tasks.get(self.task).duration if self.duration is None else float(self.duration)
        platform = None if self.platform is None else str(Path(self.platform).resolve())
        return replace(self, duration=float(duration), platform=platform)

    def identity(self) -> dict:
        """The JSON-able fields that name the run (platform by content, not by path)."""
        data = asdict(self)
        data["sensor"] = None if self.sensor is None else list(self.sensor)
        data["platform"] = None if self.platform is None else _file_digest(self.platform)
        return data

    def key(self) -> str:
        text = json.dumps(self.identity(), sort_keys=True, allow_nan=False)
        return hashlib.sha1(text.encode()).hexdigest()[:20]

    def to_dict(self) -> dict:
        data = asdict(self)
        data["sensor"] = None if self.sensor is None else list(self.sensor)
        return data

    def columns(self) -> dict:
        """The spec as the CSV's leading columns (:data:`SPEC_COLUMNS`)."""
        pos, ori, twist, seed = self.sensor if self.sensor is not None else (0.0, 0.0, "ideal", None)
        return {
            "task": self.task,
            "controller": self.controller,
            "plant": self.plant,
            "jacobian": self.jacobian,
            "tau": self.tau,
            "duration": self.duration,
            "lambda": self.lam,
            "gamma": self.gamma,
            "noise_position": pos,
            "noise_orientation": ori,
            "twist": twist,
            "seed": seed,
        }


def _as_float(value: Any, name: str) -> float:
    return real_number(name, value)


@lru_cache(maxsize=32)
def _file_digest(path: str) -> str:
    try:
        return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:16]
    except OSError as exc:
        raise EtzdError(f"platform file {path}: cannot read: {exc.strerror or exc}") from None


_WORKER_CACHE: dict[tuple, Any] = {}


def _cached(kind: str, name: str | None, build: Callable[[], Any]) -> Any:
    """A platform or task built once per process."""
    key = (kind, name)
    if key not in _WORKER_CACHE:
        _WORKER_CACHE[key] = build()
    return _WORKER_CACHE[key]


def _platform(path: str | None):
    from .geometry import StewartPlatform

    build = StewartPlatform.default if path is None else lambda: StewartPlatform.from_toml(path)
    return _cached("platform", path, build)


def _task(name: str):
    from . import tasks

    return _cached("task", name, lambda: tasks.get(name))


def _simulate_one(spec: RunSpec):
    """Simulate one run; the only place a sweep calls :func:`etzd.simulate`."""
    from .controllers import ETZD, ZD
    from .sensors import Sensor
    from .simulate import simulate

    controller = ZD(spec.lam) if spec.controller == "ZD" else ETZD(spec.lam, spec.gamma)
    sensor = None if spec.sensor is None else Sensor(*spec.sensor)
    return simulate(
        _platform(spec.platform),
        _task(spec.task),
        controller,
        tau=spec.tau,
        duration=spec.duration,
        plant=spec.plant,
        jacobian=spec.jacobian,
        sensor=sensor,
    )


def _run_record(spec: RunSpec, keep_trace: bool) -> tuple[dict, dict | None]:
    """``({"metrics": ..., "error": ...}, arrays or None)`` of one run; failures are recorded, not raised."""
    try:
        result = _simulate_one(spec)
    except EtzdError as exc:
        return {"metrics": None, "error": str(exc).splitlines()[0]}, None
    arrays = None
    if keep_trace:
        arrays = {"pose_actual": result.pose_actual, "u": result.u, "updated": result.updated, "J": result.J}
    return {"metrics": result.metrics, "error": None}, arrays


def _run_chunk(items: list[tuple[dict, bool]]) -> list[tuple[dict, dict | None]]:
    """Worker entry point: small parameter dicts in, metric dicts (and traces if asked) out."""
    return [_run_record(RunSpec(**spec), keep) for spec, keep in items]


def _ignore_sigint() -> None:
    # Ctrl-C reaches the whole process group; the parent decides what to keep and stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


# --------------------------------------------------------------------------------------------
# Per-sample arrays of a run (Figures 3-4, 8-9)
# --------------------------------------------------------------------------------------------


@dataclass(eq=False)
class Trace:
    """The per-sample arrays of one run that figures plot (duck-types :class:`SimulationResult`
    for :func:`etzd.plotting.plot_run`).  ``t`` (N,) s; ``pose_desired``, ``twist_desired``,
    ``pose_actual`` (N, 6); ``u`` (N, 6) m/s; ``updated`` (N,) bool; ``J`` (N,)."""

    spec: RunSpec
    t: np.ndarray
    pose_desired: np.ndarray
    twist_desired: np.ndarray
    pose_actual: np.ndarray
    u: np.ndarray
    updated: np.ndarray
    J: np.ndarray
    metrics: dict = field(default_factory=dict)

    @classmethod
    def from_arrays(cls, spec: RunSpec, arrays: Mapping[str, np.ndarray], metrics: dict) -> Trace:
        n = len(arrays["updated"])
        t = np.arange(n) * spec.tau
        pose_d, twist_d = _task(spec.task).sample(t)
        return cls(
            spec,
            t,
            np.asarray(pose_d),
            np.asarray(twist_d),
            np.asarray(arrays["pose_actual"]),
            np.asarray(arrays["u"]),
            np.asarray(arrays["updated"], dtype=bool),
            np.asarray(arrays["J"]),
            dict(metrics),
        )

    @property
    def error(self) -> np.ndarray:
        return self.pose_desired - self.pose_actual

    @property
    def controller(self) -> str:
        return self.spec.controller

    @property
    def label(self) -> str:
        if self.spec.controller == "ZD":
            return f"ZD (λ={self.spec.lam:g})"
        return f"ETZD (λ={self.spec.lam:g}, γ={self.spec.gamma:g})"

    @property
    def task_name(self) -> str:
        return self.spec.task

    @property
    def update_count(self) -> int:
        return int(np.count_nonzero(self.updated))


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
        self._traces: dict[str, Trace] = {}

    # -------------------------------------------------------------- public

    @property
    def distinct(self) -> int:
        """Number of distinct runs this runner holds (simulated or recalled)."""
        return len(self._records)

    def metrics(self, specs: Sequence[RunSpec], label: str = "runs") -> list[dict]:
        """The records ``{"spec": columns, "metrics": dict | None, "error": str | None}``, in order."""
        specs = [s.resolved() for s in specs]
        keys = [s.key() for s in specs]
        todo: dict[str, RunSpec] = {}
        for key, spec in zip(keys, specs, strict=True):
            if key not in self._records and key not in todo and not self._recall(key, spec, trace=False):
                todo[key] = spec
        self._compute(list(todo.values()), keep_trace=False, label=label)
        return [self._records[k] for k in keys]

    def trace(self, spec: RunSpec) -> Trace:
        """The per-sample arrays of one run (simulated once, then recalled)."""
        spec = spec.resolved()
        key = spec.key()
        if key not in self._traces and not self._recall(key, spec, trace=True):
            self._compute([spec], keep_trace=True, label=spec.task)
        record = self._records[key]
        if record["error"] is not None:
            raise EtzdError(f"{spec.task} {spec.controller} λ={spec.lam:g}: {record['error']}")
        return self._traces[key]

    # -------------------------------------------------------------- storage

    def _paths(self, key: str) -> tuple[Path, Path]:
        assert self.store is not None
        return self.store / f"{key}.json", self.store / f"{key}.npz"

    def _recall(self, key: str, spec: RunSpec, trace: bool) -> bool:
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
            self._traces[key] = Trace.from_arrays(spec, arrays, record["metrics"])
        self.recalled += 1
        return True

    def _save(self, spec: RunSpec, result: dict, arrays: dict | None) -> None:
        key = spec.key()
        record = {"key": key, "spec": spec.columns(), "metrics": result["metrics"], "error": result["error"]}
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
            self._traces[key] = Trace.from_arrays(spec, arrays, record["metrics"] or {})
        self.simulated += 1

    # -------------------------------------------------------------- execution

    def _compute(self, specs: list[RunSpec], keep_trace: bool, label: str) -> None:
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

    def _compute_parallel(self, specs: list[RunSpec], keep_trace: bool, bar: Progress) -> None:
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

    def _save_chunk(self, chunk: Sequence[RunSpec], results) -> None:
        for spec, (result, arrays) in zip(chunk, results, strict=True):
            self._save(spec, result, arrays)


# --------------------------------------------------------------------------------------------
# CSV
# --------------------------------------------------------------------------------------------


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return repr(value)
    return str(value)


def record_row(record: Mapping[str, Any]) -> dict:
    """One tidy row (:data:`CSV_COLUMNS`) of a runner record."""
    metrics = record.get("metrics") or {}
    return {**record["spec"], **{m: metrics.get(m) for m in METRIC_COLUMNS}, "error": record.get("error")}


def rows_to_csv(
    rows: Iterable[Mapping[str, Any]], path: str | os.PathLike, columns: Sequence[str] | None = None
) -> Path:
    """Write rows as CSV (``\\n`` line ends, floats as ``repr``), atomically; columns default to the first row's."""
    rows = list(rows)
    columns = list(columns if columns is not None else (rows[0] if rows else []))
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return atomic_write_text(path, buf.getvalue())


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


def sweep_specs(
    task: str,
    controllers: Sequence[str],
    param: str,
    values: Sequence[float],
    lam: float | None,
    gamma: float | None,
    **common,
) -> list[RunSpec]:
    """The runs of a sweep of ``param`` ("gamma" or "lambda") over ``values``, for each controller."""
    if param not in SWEEP_PARAMS:
        raise EtzdError(f"--param: expected one of {', '.join(SWEEP_PARAMS)}, got {param!r}")
    names = [c.strip().upper() for c in controllers]
    if param == "gamma" and "ZD" in names:
        raise EtzdError("--param gamma: ZD has no gamma; sweep gamma with --controller etzd")
    if param == "lambda" and "ETZD" in names and gamma is None:
        raise EtzdError("--gamma is required for the etzd controller")
    if param == "gamma" and lam is None:
        raise EtzdError("--lambda is required when sweeping gamma")
    for value in values:
        if value <= 0:
            raise EtzdError(f"--values: {param} must be positive, got {value:g}")
    specs = []
    for name in names:
        for value in values:
            lam_v, gamma_v = (value, gamma) if param == "lambda" else (lam, value)
            specs.append(RunSpec(task, name, lam_v, gamma_v if name == "ETZD" else None, **common))
    return specs


def check_specs(specs: Sequence[RunSpec]) -> None:
    """Reject what would fail every run (unknown task / plant / Jacobian, unstable tau * lambda) up front."""
    from . import tasks
    from .kinematics import JACOBIAN_KINDS
    from .plants import get_plant

    for spec in {(s.task, s.plant, s.jacobian, s.tau): s for s in specs}.values():
        tasks.get(spec.task)
        get_plant(spec.plant)
        if spec.jacobian not in JACOBIAN_KINDS:
            raise EtzdError(f"jacobian: expected one of {sorted(JACOBIAN_KINDS)}, got {spec.jacobian!r}")
        if not (math.isfinite(spec.tau) and spec.tau > 0):
            raise EtzdError(f"--tau: expected a positive number, got {spec.tau!r}")
        if spec.duration is not None and not (math.isfinite(spec.duration) and spec.duration > 0):
            raise EtzdError(f"--duration: expected a positive number, got {spec.duration!r}")
    worst = max(specs, key=lambda s: s.lam * s.tau)
    if worst.lam * worst.tau >= 2.0:
        raise EtzdError(
            f"lambda {worst.lam:g} with tau {worst.tau:g}: tau * lambda >= 2 makes the sampled ZD loop "
            f"unstable; keep lambda below {2.0 / worst.tau:g}"
        )


def _sweep_title(specs: Sequence[RunSpec], param: str) -> str:
    first = specs[0]
    controllers = " vs ".join(dict.fromkeys(s.controller for s in specs))
    symbol = {"gamma": "γ", "lambda": "λ"}[param]
    fixed = f"λ = {first.lam:g}" if param == "gamma" else ("" if first.gamma is None else f"γ = {first.gamma:g}")
    noise = "" if first.sensor is None else ", noisy sensor"
    model = f"plant {first.plant!r}, Jacobian {first.jacobian!r}{noise}"
    return f"{first.task}: {controllers} over {symbol} ({', '.join(x for x in (fixed, model) if x)})"


def run_sweep(
    specs: Sequence[RunSpec],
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
    from .plotting import plot_sweep

    check_specs(specs)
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
