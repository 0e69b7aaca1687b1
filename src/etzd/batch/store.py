"""The on-disk run store: ``<folder>/<key>.json`` per run and, for runs whose arrays are kept,
``<folder>/<key>.npz``; written atomically by the client alone (workers never touch it).

Every record carries a ``checksum``: the SHA-256 of its canonical JSON without that field, which
includes the SHA-256 of the arrays' names, dtypes, shapes and bytes (``arrays``).  :meth:`RunStore.load`
verifies both and the schema (keys and types of the record, array names, shapes and dtypes, the
sample count of the configuration); a run that does not verify raises :class:`StoredRunError`
naming the file and why, and the runner recomputes it.

A checksum catches damage and careless edits, not a forger who recomputes it.  So a record is also
held to what its key says it is: given the configuration the key was asked for, the record's
configuration and CSV columns must be that configuration's; its metrics must have the schema and
the ranges :func:`etzd.metrics.compute_metrics` gives (counts between 0 and the sample count, errors
finite and non-negative, the maxima the largest per-axis errors, the bytes the updates' bytes); and
a record loaded with its arrays must hold the metrics those arrays give.  The ``.npz`` is read as a
regular file only (a FIFO is refused, never waited on), and each member's declared size and ``.npy``
header are checked against the expected shapes before anything is inflated or allocated.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import stat
import zipfile
from pathlib import Path

import numpy as np

from .._io import atomic_path
from .._validate import read_bounded
from ..config import RunConfig
from ..defaults import FORMER_SENSOR_NAMES
from ..errors import EtzdError
from ..metrics import compute_metrics
from ..results import ARRAY_FIELDS, SimulationResult
from ._record_file import write_record

__all__ = ["RunStore", "StoredRunError", "make_record", "record_json", "result_from_arrays", "arrays_digest"]

#: The keys of a stored record and the JSON types of their values (None allowed where listed).
RECORD_SCHEMA = {
    "key": (str,),
    "config": (dict,),
    "spec": (dict,),
    "params": (dict, type(None)),
    "metrics": (dict, type(None)),
    "error": (str, type(None)),
    "arrays": (dict, type(None)),
    "checksum": (str,),
}
#: CSV columns a stored record may name by a former name: the run is the same, its columns renamed.
FORMER_COLUMNS = FORMER_SENSOR_NAMES
#: Element kinds an array of a stored run may have: floats, booleans (``updated``), integers (``flags``).
_ARRAY_KINDS = "fbiu"
#: Bound of one stored record's JSON, bytes (a record is about 2 kB).
_RECORD_BYTES = 2**20
#: Largest column count and element size of a stored array (poses and leg vectors have 6 columns).
_MAX_COLUMNS, _MAX_ITEMSIZE = 6, 8
#: Bytes a ``.npy`` member may hold beyond its data (its header).
_NPY_HEADER_BYTES = 4096
#: Metrics that count (integers); every other metric is a float, ``None`` only where listed.
_COUNTS = (
    "update_count",
    "samples",
    "saturated_samples",
    "stroke_limited_samples",
    "bytes_per_update",
    "upload_bytes",
    "bytes_sent",
)
_OPTIONAL = ("min_inter_event_time", "mean_inter_event_time")


class StoredRunError(EtzdError):
    """A stored run that does not verify (truncated, edited, wrong schema); the message names the file."""


def record_json(record: dict) -> str:
    """The text of a stored record (sorted keys, no NaN)."""
    return json.dumps(record, sort_keys=True, allow_nan=False, indent=1) + "\n"


def _checksum(record: dict) -> str:
    body = {k: v for k, v in record.items() if k != "checksum"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, allow_nan=False).encode()).hexdigest()


def arrays_digest(arrays: dict) -> dict:
    """``{"sha256", "shapes", "dtypes"}`` of a run's arrays, in :data:`ARRAY_FIELDS` order."""
    digest = hashlib.sha256()
    shapes, dtypes = {}, {}
    for name in ARRAY_FIELDS:
        value = np.ascontiguousarray(arrays[name])
        shapes[name], dtypes[name] = list(value.shape), value.dtype.str
        digest.update(f"{name}:{value.dtype.str}:{value.shape};".encode())
        digest.update(value.tobytes())
    return {"sha256": digest.hexdigest(), "shapes": shapes, "dtypes": dtypes}


def make_record(config: RunConfig, result: dict, arrays: dict | None = None) -> dict:
    """The stored record of a run: its key, configuration, CSV columns, parameters, metrics, error,
    the digest of its arrays (if kept) and the checksum of all that.

    Round-tripped through JSON, so that a recalled run and a fresh one hold the same floats.
    """
    record = {
        "key": config.key(),
        "config": config.to_dict(),
        "spec": config.columns(),
        "params": result["params"],
        "metrics": result["metrics"],
        "error": result["error"],
        "arrays": None if arrays is None else arrays_digest(arrays),
    }
    # compact, so that json's C encoder does it (an indent takes the pure-Python one): the same values
    record = json.loads(json.dumps(record, sort_keys=True, allow_nan=False))
    record["checksum"] = _checksum(record)
    return record


def result_from_arrays(config: RunConfig, arrays, record: dict) -> SimulationResult:
    """The :class:`SimulationResult` of a stored run, its arrays and parameters as saved."""
    result = SimulationResult.from_arrays({name: np.asarray(arrays[name]) for name in ARRAY_FIELDS}, config.tau)
    result.params = dict(record.get("params") or {})
    result.config = config
    return result


def _check_record(record, key: str) -> None:
    """Raise ``ValueError(why)`` unless ``record`` has the schema, the key and the checksum of a stored run."""
    if not isinstance(record, dict):
        raise ValueError("not a JSON object")
    missing = sorted(set(RECORD_SCHEMA) - set(record))
    extra = sorted(set(record) - set(RECORD_SCHEMA))
    if missing or extra:
        raise ValueError(f"{'missing' if missing else 'unknown'} field {(missing or extra)[0]!r}")
    for name, types in RECORD_SCHEMA.items():
        if not isinstance(record[name], types):
            raise ValueError(f"field {name!r} is a {type(record[name]).__name__}")
    if record["key"] != key:
        raise ValueError(f"holds run {record['key'][:40]!r}, not {key!r}")
    if record["checksum"] != _checksum(record):
        raise ValueError("checksum mismatch (edited or damaged)")
    if (record["error"] is None) == (record["metrics"] is None):
        raise ValueError("holds both metrics and an error, or neither")


@functools.cache
def _metric_names() -> frozenset:
    """The keys :func:`compute_metrics` gives (derived from it, so the schema follows the function)."""
    two = np.zeros((2, 6))
    return frozenset(compute_metrics(two, np.ones(2, dtype=bool), two, 1.0))


def _check_counts(metrics: dict, samples: int, continuous: bool) -> None:
    for name in _COUNTS:
        value = metrics[name]
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"metric {name!r} is {value!r}, expected a whole number >= 0")
    if metrics["samples"] != samples:
        raise ValueError(f"metric 'samples' is {metrics['samples']}, its configuration gives {samples}")
    count = metrics["update_count"]
    if count < 1 or (count > samples and not continuous):
        raise ValueError(f"metric 'update_count' is {count}, outside [1, {samples}]")
    for name in ("saturated_samples", "stroke_limited_samples"):
        if metrics[name] > samples:
            raise ValueError(f"metric {name!r} is {metrics[name]}, more than the {samples} samples")
    if metrics["bytes_sent"] != count * metrics["bytes_per_update"] + metrics["upload_bytes"]:
        raise ValueError("metric 'bytes_sent' is not update_count * bytes_per_update + upload_bytes")
    if metrics["update_ratio"] != count / samples:
        raise ValueError("metric 'update_ratio' is not update_count / samples")


def _check_metrics(metrics, samples: int, continuous: bool) -> None:
    """Raise ``ValueError(why)`` unless ``metrics`` has the schema and ranges of a run of ``samples`` samples."""
    if not isinstance(metrics, dict):
        raise ValueError("metrics are not a JSON object")
    names = _metric_names()
    missing, extra = sorted(names - set(metrics)), sorted(set(metrics) - names)
    if missing or extra:
        raise ValueError(f"{'missing' if missing else 'unknown'} metric {(missing or extra)[0]!r}")
    for name in sorted(names - set(_COUNTS)):
        value = metrics[name]
        if value is None and name in _OPTIONAL:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise ValueError(f"metric {name!r} is {value!r}, expected a finite number >= 0")
    _check_counts(metrics, samples, continuous)
    for group, axes in (("MAPE", ("x", "y", "z")), ("MAOE", ("phi", "theta", "psi"))):
        if metrics[group] != max(metrics[f"max_abs_e_{axis}"] for axis in axes):
            raise ValueError(f"metric {group!r} is not the largest of its axes' max |e|")


def _check_config(record: dict, config: RunConfig) -> None:
    """Raise ``ValueError(why)`` unless ``record`` holds ``config`` (configuration and CSV columns)."""
    expected = json.loads(json.dumps(config.to_dict(), sort_keys=True, allow_nan=False))
    held = record["config"]
    if held != expected:
        names = sorted(set(held) | set(expected), key=str)
        name = next(n for n in names if held.get(n, "<absent>") != expected.get(n, "<absent>"))
        got, want = held.get(name, "<absent>"), expected.get(name, "<absent>")
        raise ValueError(f"holds another configuration (field {name!r} is {str(got)[:40]}, expected {str(want)[:40]})")
    spec = {FORMER_COLUMNS.get(name, name): value for name, value in record["spec"].items()}
    if spec != json.loads(json.dumps(config.columns(), sort_keys=True, allow_nan=False)):
        raise ValueError("its CSV columns are not its configuration's")


def _expected_samples(record: dict) -> int:
    config = record["config"]
    try:
        return int(round(float(config["duration"]) / float(config["tau"])))
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        raise ValueError("its configuration has no duration and tau") from None


def _check_arrays(arrays: dict, record: dict) -> None:
    """Raise ``ValueError(why)`` unless ``arrays`` are the ones ``record`` was saved with."""
    digest = record["arrays"]
    if sorted(arrays) != sorted(ARRAY_FIELDS):
        raise ValueError(f"array names {sorted(arrays)[:4]}..., expected {list(ARRAY_FIELDS)[:4]}...")
    samples = _expected_samples(record)
    for name in ARRAY_FIELDS:
        value = arrays[name]
        if value.dtype.kind not in _ARRAY_KINDS or value.ndim not in (1, 2) or len(value) != samples:
            raise ValueError(f"array {name!r} of shape {value.shape} and dtype {value.dtype}, expected {samples} rows")
    if not isinstance(digest, dict) or arrays_digest(arrays) != digest:
        raise ValueError("arrays' checksum mismatch (edited or damaged)")


def _member_bound(name: str, digest: dict, samples: int) -> tuple[tuple, np.dtype]:
    """The shape and dtype ``digest`` states for array ``name``, checked against the run's sample count."""
    try:
        shape, dtype = tuple(int(n) for n in digest["shapes"][name]), np.dtype(digest["dtypes"][name])
    except (KeyError, TypeError, ValueError):
        raise ValueError(f"the record states no shape and dtype for array {name!r}") from None
    if (
        not 1 <= len(shape) <= 2
        or shape[0] != samples
        or any(n > _MAX_COLUMNS for n in shape[1:])
        or dtype.kind not in _ARRAY_KINDS
        or dtype.itemsize > _MAX_ITEMSIZE
    ):
        raise ValueError(f"array {name!r} stated as {shape} {dtype}, expected {samples} rows")
    return shape, dtype


def _npy_header(member, name: str) -> tuple:
    """``(shape, fortran_order, dtype)`` of a ``.npy`` member (formats 1.0 and 2.0, those numpy writes)."""
    version = np.lib.format.read_magic(member)
    readers = {(1, 0): np.lib.format.read_array_header_1_0, (2, 0): np.lib.format.read_array_header_2_0}
    if version not in readers:
        raise ValueError(f"member {name} is .npy format {version[0]}.{version[1]}, expected 1.0 or 2.0")
    return readers[version](member)


def _read_npz(path: Path, record: dict) -> dict:
    """The arrays of ``path``, read only after every member's size and header match ``record``."""
    samples = _expected_samples(record)
    digest = record["arrays"] if isinstance(record["arrays"], dict) else {}
    bounds = {f"{name}.npy": (name, *_member_bound(name, digest, samples)) for name in ARRAY_FIELDS}
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    with os.fdopen(fd, "rb") as handle:
        if not stat.S_ISREG(os.fstat(handle.fileno()).st_mode):
            raise ValueError("not a regular file (a pipe, device or socket)")
        with zipfile.ZipFile(handle) as archive:
            infos = archive.infolist()
            members = sorted(i.filename for i in infos)
            if members != sorted(bounds):
                raise ValueError(f"members {members[:4]}..., expected {sorted(bounds)[:4]}...")
            loaded = {}
            for info in infos:
                name, shape, dtype = bounds[info.filename]
                size = math.prod(shape) * dtype.itemsize
                if info.file_size > size + _NPY_HEADER_BYTES:
                    raise ValueError(f"member {info.filename} inflates to {info.file_size} bytes, expected {size}")
                with archive.open(info) as member:
                    header = _npy_header(member, info.filename)
                if header[0] != shape or header[2] != dtype:
                    raise ValueError(f"member {info.filename} holds {header[0]} {header[2]}, expected {shape} {dtype}")
                with archive.open(info) as member:
                    loaded[name] = np.lib.format.read_array(member, allow_pickle=False)
    return loaded


class RunStore:
    """A folder of finished runs, named by :meth:`etzd.RunConfig.key`.

    Parameters
    ----------
    folder : path-like
        The folder (created on the first save).
    """

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)

    def paths(self, key: str) -> tuple[Path, Path]:
        return self.folder / f"{key}.json", self.folder / f"{key}.npz"

    def load(self, key: str, arrays: bool = False, config: RunConfig | None = None) -> tuple[dict, dict | None] | None:
        """A stored run, verified.

        Parameters
        ----------
        key : str
            The run's key.
        arrays : bool
            Read and verify its arrays too.
        config : RunConfig, optional
            The configuration ``key`` was made from: the record must hold it (see the module's note
            on forged records), and with ``arrays`` its metrics must be those the arrays give.

        Returns
        -------
        tuple of (dict, dict or None), or None
            ``(record, arrays or None)``; None if the run is absent, or stored without arrays when
            they are asked for.

        Raises
        ------
        StoredRunError
            The run's files are there but do not verify (one line: the file and why).
        """
        json_path, npz_path = self.paths(key)
        if not json_path.exists():
            return None
        try:
            record = json.loads(read_bounded(json_path, "a stored run", max_bytes=_RECORD_BYTES))
            _check_record(record, key)
            if config is not None:
                _check_config(record, config)
            if record["metrics"] is not None:
                continuous = str(record["config"].get("discretisation", "sampled")) != "sampled"
                _check_metrics(record["metrics"], _expected_samples(record), continuous)
        except RecursionError:
            raise StoredRunError(f"{json_path}: nested too deeply to be a stored run") from None
        except (EtzdError, ValueError) as exc:
            raise StoredRunError(f"{json_path}: {_reason(exc, json_path)}") from None
        if not arrays:
            return record, None
        if record["arrays"] is None:
            return None  # kept without arrays: computed again, with them
        try:
            loaded = _read_npz(npz_path, record)
            _check_arrays(loaded, record)
            if config is not None and record["metrics"] is not None:
                _check_recomputed(record, result_from_arrays(config, loaded, record))
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            raise StoredRunError(f"{npz_path}: {_reason(exc, npz_path)}") from None
        return record, loaded

    def save(self, record: dict, arrays: dict | None) -> None:
        """Write a run, atomically: arrays first, so a record on disk always has its arrays if it was saved with them.

        Parameters
        ----------
        record : dict
            The run's record (with its ``key`` and checksum).
        arrays : dict of str to ndarray, or None
            Its per-sample arrays (:data:`etzd.results.ARRAY_FIELDS`), or None (not kept).
        """
        json_path, npz_path = self.paths(record["key"])
        if arrays is not None:
            with atomic_path(npz_path) as tmp, open(tmp, "wb") as handle:
                np.savez(handle, **{name: arrays[name] for name in ARRAY_FIELDS})
        write_record(json_path, record_json(record))


def _check_recomputed(record: dict, result: SimulationResult) -> None:
    """Raise ``ValueError(why)`` unless the record's metrics are those of its arrays."""
    metrics = json.loads(json.dumps(result.metrics, allow_nan=False))
    differing = sorted(name for name in metrics if metrics[name] != record["metrics"].get(name))
    if differing:
        raise ValueError(f"metric {differing[0]!r} is not the one its arrays give")


def _reason(exc: Exception, path: Path) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    text = text.removeprefix(f"{path}: ")
    if isinstance(exc, json.JSONDecodeError):
        return f"not valid JSON ({exc.msg} at offset {exc.pos})"
    if isinstance(exc, (zipfile.BadZipFile, EOFError)) or "zip" in text.lower():
        return f"not a complete .npz archive ({text})"
    return text
