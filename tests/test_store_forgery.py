"""A stored run cannot be fooled by a record whose checksum was recomputed: the store holds each record
to what its key says it is (its configuration, the metrics' schema and ranges, the sample count, and the
metrics its arrays give), reads its ``.npz`` only as a regular file, and checks every member's size and
header before inflating anything."""

from __future__ import annotations

import io
import json
import os
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from _fuzz_kinds import covered
from etzd import RunConfig
from etzd.batch import Runner
from etzd.batch.store import RunStore, StoredRunError, _checksum, record_json

SPECS = [RunConfig("rhomboid", "etzd", lam=lam, gamma=15.0, duration=0.2) for lam in (10.0, 20.0)]


def _stored(folder: Path, arrays: bool) -> tuple[list[RunConfig], list]:
    runner = Runner(folder, workers=1, resume=True, progress=False)
    out = runner.traces(SPECS) if arrays else runner.metrics(SPECS)
    return [s.resolved() for s in SPECS], out


def _forge(path: Path, change) -> None:
    """Edit a record and recompute its checksum, as a forger would."""
    record = json.loads(path.read_text())
    change(record)
    record["checksum"] = _checksum(record)
    path.write_text(record_json(record))


def _metric(name, value):
    def change(record):
        record["metrics"][name] = value

    return change


def _other_config(record):
    record["config"]["lam"] = 999.0


def _other_run(folder: Path):
    """This key's file holds the other run's record (whose own key is rewritten to this one)."""

    def change(record):
        key = record["key"]
        other = [p for p in folder.glob("*.json") if p.stem != key][0]
        record.clear()
        record.update(json.loads(other.read_text()))
        record["key"] = key

    return change


def _spec_column(record):
    record["spec"]["lambda"] = 1.0


FORGERIES = {
    "update count -5": lambda folder: _metric("update_count", -5),
    "update count above the samples": lambda folder: _metric("update_count", 10**6),
    "samples 10^18": lambda folder: _metric("samples", 10**18),
    "update count a float": lambda folder: _metric("update_count", 3.0),
    "MAPE negative": lambda folder: _metric("MAPE", -1.0),
    "MAPE not its axes' largest": lambda folder: _metric("MAPE", 1.0),
    "bytes sent inconsistent": lambda folder: _metric("bytes_sent", 7),
    "empty metrics": lambda folder: lambda record: record.update(metrics={}),
    "unknown metric": lambda folder: _metric("bonus", 1.0),
    "lambda 999 in the configuration": lambda folder: _other_config,
    "another run's configuration under this key": _other_run,
    "CSV columns not the configuration's": lambda folder: _spec_column,
}


@pytest.mark.parametrize("kind", sorted(FORGERIES))
def test_forged_record_is_refused_and_recomputed(kind, tmp_path):
    specs, fresh = _stored(tmp_path, arrays=False)
    victim = RunStore(tmp_path).paths(specs[0].key())[0]
    _forge(victim, FORGERIES[kind](tmp_path))
    with pytest.raises(StoredRunError, match=victim.name):
        RunStore(tmp_path).load(specs[0].key(), config=specs[0])
    runner = Runner(tmp_path, workers=1, resume=True, progress=False)
    again = runner.metrics(SPECS)
    assert runner.simulated == 1 and runner.recalled == 1 and len(runner.rejected) == 1
    assert again == fresh
    covered(f"forged stored run: {kind}")


def test_unforged_record_still_loads(tmp_path):
    specs, _ = _stored(tmp_path, arrays=True)
    record, arrays = RunStore(tmp_path).load(specs[0].key(), arrays=True, config=specs[0])
    assert record["config"] == json.loads(json.dumps(specs[0].to_dict()))
    assert set(arrays) and all(len(a) == 400 for a in arrays.values())


def test_metrics_that_do_not_match_the_arrays_are_refused(tmp_path):
    """Edited metrics kept consistent among themselves still differ from what the arrays give."""
    specs, _ = _stored(tmp_path, arrays=True)
    victim = RunStore(tmp_path).paths(specs[0].key())[0]

    def change(record):
        for name in ("AAPE", "AAOE"):
            record["metrics"][name] *= 0.5

    _forge(victim, change)
    RunStore(tmp_path).load(specs[0].key(), config=specs[0])  # consistent by itself
    with pytest.raises(StoredRunError, match="metric 'AAOE' is not the one its arrays give"):
        RunStore(tmp_path).load(specs[0].key(), arrays=True, config=specs[0])
    covered("forged stored run: metrics that are not the arrays'")


def _rewrite_npz(npz: Path, member, compression=zipfile.ZIP_STORED) -> None:
    """Write ``npz`` again, each array's ``.npy`` bytes from ``member(name, value)``."""
    with np.load(npz) as data:
        arrays = {name: data[name] for name in data.files}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=compression) as archive:
        for name, value in arrays.items():
            archive.writestr(f"{name}.npy", member(name, value))
    npz.write_bytes(buf.getvalue())


def _npy(value: np.ndarray) -> bytes:
    out = io.BytesIO()
    np.lib.format.write_array(out, value)
    return out.getvalue()


def _bomb(npz: Path) -> None:
    """Replace one member by a highly compressible one far larger than the record states."""

    def member(name, value):  # pose_actual: 192 MB inflated, about 190 kB compressed
        return _npy(np.zeros((400 * 10**4, 6)) if name == "pose_actual" else value)

    _rewrite_npz(npz, member, zipfile.ZIP_DEFLATED)


def test_npz_bomb_is_refused_before_inflating(tmp_path):
    specs, _ = _stored(tmp_path, arrays=True)
    npz = RunStore(tmp_path).paths(specs[0].key())[1]
    _bomb(npz)
    assert npz.stat().st_size < 2 * 10**6
    with pytest.raises(StoredRunError, match=r"member pose_actual\.npy inflates to \d+ bytes, expected 19200"):
        RunStore(tmp_path).load(specs[0].key(), arrays=True, config=specs[0])
    covered("stored arrays: zip bomb")


def test_npz_header_larger_than_stated_is_refused(tmp_path):
    """A member whose .npy header declares 10^9 rows is refused before numpy allocates them."""
    specs, _ = _stored(tmp_path, arrays=True)
    npz = RunStore(tmp_path).paths(specs[0].key())[1]

    def member(name, value):
        if name != "u":
            return _npy(value)
        out = io.BytesIO()
        np.lib.format.write_array_header_1_0(
            out, {"descr": value.dtype.str, "fortran_order": False, "shape": (10**9, 6)}
        )
        return out.getvalue() + value.tobytes()

    _rewrite_npz(npz, member)
    with pytest.raises(StoredRunError, match=r"member u\.npy holds \(1000000000, 6\) float64, expected \(400, 6\)"):
        RunStore(tmp_path).load(specs[0].key(), arrays=True, config=specs[0])
    covered("stored arrays: forged .npy header")


def test_fifo_in_place_of_the_npz_is_refused_without_waiting(tmp_path):
    specs, _ = _stored(tmp_path, arrays=True)
    npz = RunStore(tmp_path).paths(specs[0].key())[1]
    npz.unlink()
    os.mkfifo(npz)
    outcome: list = []

    def load():
        try:
            RunStore(tmp_path).load(specs[0].key(), arrays=True, config=specs[0])
        except StoredRunError as exc:
            outcome.append(str(exc))

    reader = threading.Thread(target=load, daemon=True)
    reader.start()
    reader.join(10)
    if reader.is_alive():  # unblock the reader so the test process can end
        with open(npz, "wb"):
            pass
        pytest.fail("loading a FIFO in place of a run's .npz blocked")
    assert len(outcome) == 1 and "not a regular file" in outcome[0] and npz.name in outcome[0]
    covered("stored arrays: a FIFO in place of the .npz")


def test_deeply_nested_record_is_one_line(tmp_path):
    specs, _ = _stored(tmp_path, arrays=False)
    victim = RunStore(tmp_path).paths(specs[0].key())[0]
    victim.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(StoredRunError, match=victim.name) as info:
        RunStore(tmp_path).load(specs[0].key(), config=specs[0])
    assert "\n" not in str(info.value)
    covered("stored run: nested 100 000 deep")
