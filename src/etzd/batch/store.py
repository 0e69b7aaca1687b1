"""The on-disk run store: ``<folder>/<key>.json`` per run and, for runs whose arrays are kept,
``<folder>/<key>.npz``; written atomically by the client alone (workers never touch it).

Every record carries a ``checksum``: the SHA-256 of its canonical JSON without that field, which
includes the SHA-256 of the arrays' names, dtypes, shapes and bytes (``arrays``).  :meth:`RunStore.load`
verifies both and the schema (keys and types of the record, array names, shapes and dtypes, the
sample count of the configuration); a run that does not verify raises :class:`StoredRunError`
naming the file and why, and the runner recomputes it.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from .._io import atomic_path, atomic_write_text
from .._validate import read_bounded
from ..config import RunConfig
from ..errors import EtzdError
from ..results import ARRAY_FIELDS, SimulationResult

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
#: Element kinds an array of a stored run may have: floats, booleans (``updated``), integers (``flags``).
_ARRAY_KINDS = "fbiu"
#: Bound of one stored record's JSON, bytes (a record is about 2 kB).
_RECORD_BYTES = 2**20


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
    record = json.loads(record_json(record))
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

    def load(self, key: str, arrays: bool = False) -> tuple[dict, dict | None] | None:
        """A stored run, verified.

        Parameters
        ----------
        key : str
            The run's key.
        arrays : bool
            Read and verify its arrays too.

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
        except (EtzdError, ValueError) as exc:
            raise StoredRunError(f"{json_path}: {_reason(exc, json_path)}") from None
        if not arrays:
            return record, None
        if record["arrays"] is None:
            return None  # kept without arrays: computed again, with them
        try:
            with np.load(npz_path, allow_pickle=False) as data:
                loaded = {name: data[name] for name in data.files}
            _check_arrays(loaded, record)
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
        atomic_write_text(json_path, record_json(record))


def _reason(exc: Exception, path: Path) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    text = text.removeprefix(f"{path}: ")
    if isinstance(exc, json.JSONDecodeError):
        return f"not valid JSON ({exc.msg} at offset {exc.pos})"
    if isinstance(exc, (zipfile.BadZipFile, EOFError)) or "zip" in text.lower():
        return f"not a complete .npz archive ({text})"
    return text
