"""The on-disk run store: ``<folder>/<key>.json`` per run and, for runs whose arrays are kept,
``<folder>/<key>.npz``; written atomically by the client alone (workers never touch it)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .._io import atomic_path, atomic_write_text
from ..config import RunConfig
from ..results import ARRAY_FIELDS, SimulationResult

__all__ = ["RunStore", "make_record", "record_json", "result_from_arrays"]


def record_json(record: dict) -> str:
    """The text of a stored record (sorted keys, no NaN)."""
    return json.dumps(record, sort_keys=True, allow_nan=False, indent=1) + "\n"


def make_record(config: RunConfig, result: dict) -> dict:
    """The stored record of a run: its key, configuration, CSV columns, parameters, metrics and error.

    Round-tripped through JSON, so that a recalled run and a fresh one hold the same floats.
    """
    record = {
        "key": config.key(),
        "config": config.to_dict(),
        "spec": config.columns(),
        "params": result["params"],
        "metrics": result["metrics"],
        "error": result["error"],
    }
    return json.loads(record_json(record))


def result_from_arrays(config: RunConfig, arrays, record: dict) -> SimulationResult:
    """The :class:`SimulationResult` of a stored run, its arrays and parameters as saved."""
    result = SimulationResult.from_arrays({name: np.asarray(arrays[name]) for name in ARRAY_FIELDS}, config.tau)
    result.params = dict(record.get("params") or {})
    result.config = config
    return result


class RunStore:
    """A folder of finished runs, named by :meth:`etzd.RunConfig.key`."""

    def __init__(self, folder: str | os.PathLike) -> None:
        self.folder = Path(folder)

    def paths(self, key: str) -> tuple[Path, Path]:
        return self.folder / f"{key}.json", self.folder / f"{key}.npz"

    def load(self, key: str, arrays: bool = False) -> tuple[dict, dict | None] | None:
        """``(record, arrays or None)`` of a stored run, or None if absent, unreadable or not this key's."""
        json_path, npz_path = self.paths(key)
        try:
            record = json.loads(json_path.read_text(encoding="utf-8"))
            if record.get("key") != key:
                return None
            if not arrays:
                return record, None
            with np.load(npz_path) as data:
                return record, {name: data[name] for name in data.files}
        except (OSError, ValueError, KeyError):
            return None

    def save(self, record: dict, arrays: dict | None) -> None:
        """Write a run (arrays first, so a record on disk always has its arrays if it was saved with them)."""
        json_path, npz_path = self.paths(record["key"])
        if arrays is not None:
            with atomic_path(npz_path) as tmp, open(tmp, "wb") as handle:
                np.savez(handle, **arrays)
        atomic_write_text(json_path, record_json(record))
