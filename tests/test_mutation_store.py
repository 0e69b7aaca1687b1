"""The run store's every check, on a synthetic ten-sample run (the mutation target of batch/store.py).

No simulation runs: the arrays are seeded random numbers and the metrics those arrays give, so each
check is reached in milliseconds.  Each forgery edits one thing and recomputes the checksum, as a
forger would; the message says which check caught it.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest

from etzd import RunConfig
from etzd.batch.store import (
    RunStore,
    StoredRunError,
    _check_arrays,
    _check_metrics,
    _checksum,
    arrays_digest,
    make_record,
    record_json,
    result_from_arrays,
)
from etzd.results import ARRAY_FIELDS, SimulationResult

CONFIG = RunConfig("rhomboid", "zd", duration=0.005).resolved()  # 10 samples of 0.5 ms
N = 10


def _arrays(seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    arrays = {name: rng.normal(size=(N, 6)) for name in ARRAY_FIELDS}
    arrays["updated"] = np.array([True, False, True] + [False] * 6 + [True])
    arrays["J"] = rng.normal(size=N)
    arrays["flags"] = np.array([1, 2, 4, 6, 0, 0, 2, 0, 0, 1], dtype=np.int64)
    return arrays


def _result(arrays: dict) -> dict:
    metrics = SimulationResult.from_arrays(arrays, CONFIG.tau).metrics
    return {"params": {"controller": "ZD", "lambda": 50.0}, "metrics": json.loads(json.dumps(metrics)), "error": None}


@pytest.fixture
def stored(tmp_path):
    """A store holding the synthetic run with its arrays."""
    arrays = _arrays()
    store = RunStore(tmp_path / "runs")
    record = make_record(CONFIG, _result(arrays), arrays)
    store.save(record, arrays)
    return store, record, arrays


def _forge(store: RunStore, key: str, change) -> None:
    path = store.paths(key)[0]
    record = json.loads(path.read_text())
    change(record)
    record["checksum"] = _checksum(record)
    path.write_text(record_json(record))


def _refused(store: RunStore, key: str, match: str, arrays: bool = False, config=CONFIG) -> None:
    with pytest.raises(StoredRunError, match=match) as info:
        store.load(key, arrays=arrays, config=config)
    assert str(info.value).startswith(str(store.folder)) and "\n" not in str(info.value)


# ----------------------------------------------------------------------------- records and digests


def test_record_round_trips_with_its_arrays(stored):
    store, record, arrays = stored
    assert record["key"] == CONFIG.key() and record["config"] == json.loads(json.dumps(CONFIG.to_dict()))
    assert record["metrics"]["update_count"] == 3 and record["metrics"]["samples"] == N
    assert record["arrays"] == arrays_digest(arrays) and record["params"]["lambda"] == 50.0
    got, loaded = store.load(CONFIG.key(), arrays=True, config=CONFIG)
    assert got == record
    for name in ARRAY_FIELDS:
        np.testing.assert_array_equal(loaded[name], arrays[name])
        assert loaded[name].dtype == arrays[name].dtype
    assert store.load(CONFIG.key()) == (record, None)
    assert store.load(CONFIG.key(), config=CONFIG) == (record, None)


def test_a_run_kept_without_arrays_is_absent_when_they_are_asked_for(tmp_path):
    store = RunStore(tmp_path)
    record = make_record(CONFIG, _result(_arrays()))
    store.save(record, None)
    assert record["arrays"] is None and not store.paths(CONFIG.key())[1].exists()
    assert store.load(CONFIG.key()) == (record, None)
    assert store.load(CONFIG.key(), arrays=True) is None
    assert RunStore(tmp_path / "none").load(CONFIG.key()) is None


def test_a_failed_run_is_stored_with_its_error(tmp_path):
    store = RunStore(tmp_path)
    record = make_record(CONFIG, {"params": None, "metrics": None, "error": "boom"})
    store.save(record, None)
    assert store.load(CONFIG.key(), config=CONFIG) == (record, None)


def test_record_json_is_sorted_indented_and_refuses_nan():
    assert record_json({"b": 1, "a": [2]}) == '{\n "a": [\n  2\n ],\n "b": 1\n}\n'
    with pytest.raises(ValueError):
        record_json({"a": float("nan")})


def test_checksum_covers_every_field_but_itself(stored):
    _, record, _ = stored
    assert record["checksum"] == _checksum({**record, "checksum": "anything"})
    assert _checksum({**record, "error": "x"}) != record["checksum"]
    assert len(record["checksum"]) == 64


def test_digest_sees_bytes_dtypes_and_shapes():
    arrays = _arrays()
    digest = arrays_digest(arrays)
    assert list(digest["shapes"]) == list(ARRAY_FIELDS)
    assert digest["shapes"]["u"] == [N, 6] and digest["shapes"]["J"] == [N]
    assert digest["dtypes"]["updated"] == "|b1" and digest["dtypes"]["flags"] == "<i8"
    reshaped = {**arrays, "J": arrays["J"].reshape(N, 1)}  # same bytes, another shape
    retyped = {**arrays, "flags": arrays["flags"].view(np.float64)}  # same bytes, another dtype
    nudged = {**arrays, "u": arrays["u"] + np.eye(N, 6) * 1e-12}
    digests = [arrays_digest(a)["sha256"] for a in (arrays, reshaped, retyped, nudged)]
    assert len(set(digests)) == 4
    assert arrays_digest(_arrays())["sha256"] == digests[0]


def test_result_from_arrays_keeps_the_parameters(stored):
    _, record, arrays = stored
    result = result_from_arrays(CONFIG, arrays, record)
    assert result.params == {"controller": "ZD", "lambda": 50.0} and result.config is CONFIG
    assert result.metrics["update_count"] == 3
    assert result_from_arrays(CONFIG, arrays, {"params": None}).params == {}


# ----------------------------------------------------------------------------- forgeries of the record


def _set(path: str, value):
    def change(record):
        *parents, last = path.split(".")
        node = record
        for part in parents:
            node = node[part]
        node[last] = value

    return change


FORGERIES = [
    ("metrics.update_count", -5, "'update_count' is -5, expected a whole number >= 0"),
    ("metrics.update_count", 0, r"'update_count' is 0, outside \[1, 10\]"),
    ("metrics.update_count", 11, r"'update_count' is 11, outside \[1, 10\]"),
    ("metrics.update_count", 3.0, "'update_count' is 3.0"),
    ("metrics.saturated_samples", True, "'saturated_samples' is True"),
    ("metrics.saturated_samples", -1, "'saturated_samples' is -1, expected a whole number >= 0"),
    ("metrics.samples", 10**18, "'samples' is 1000000000000000000, its configuration gives 10"),
    ("metrics.saturated_samples", 11, "'saturated_samples' is 11, more than the 10 samples"),
    ("metrics.stroke_limited_samples", 11, "'stroke_limited_samples' is 11, more than the 10 samples"),
    ("metrics.bytes_sent", 145, "'bytes_sent' is not update_count"),
    ("metrics.upload_bytes", 1, "'bytes_sent' is not update_count"),
    ("metrics.update_ratio", 0.4, "'update_ratio' is not update_count / samples"),
    ("metrics.update_ratio", 0.2, "'update_ratio' is not update_count / samples"),
    ("metrics.samples", 9, "'samples' is 9, its configuration gives 10"),
    ("metrics.MAPE", -1.0, "'MAPE' is -1.0, expected a finite number >= 0"),
    ("metrics.AAPE", "1", "'AAPE' is '1'"),
    ("metrics.AAOE", False, "'AAOE' is False"),
    ("metrics.MAPE", 99.0, "'MAPE' is not the largest of its axes' max"),
    ("metrics.MAPE", 1e-3, "'MAPE' is not the largest of its axes' max"),
    ("metrics.MAOE", 1e-3, "'MAOE' is not the largest of its axes' max"),
    ("metrics.MAOE", 99.0, "'MAOE' is not the largest of its axes' max"),
    ("metrics.MAPE", None, "'MAPE' is None"),
    ("metrics.bonus", 1.0, "unknown metric 'bonus'"),
    ("metrics", {}, "missing metric 'AAOE'"),
    ("config.lam", 999.0, r"another configuration \(field 'lam' is 999.0, expected 50.0\)"),
    ("config.extra", 1, r"field 'extra' is 1, expected <absent>"),
    ("spec.lambda", 1.0, "its CSV columns are not its configuration's"),
    ("error", "boom", "holds both metrics and an error, or neither"),
    ("key", "0" * 20, "holds run '00000000000000000000', not"),
    ("key", "0123456789" * 5, "holds run '0123456789012345678901234567890123456789', not"),
    ("key", "f" * 20, "holds run 'ffffffffffffffffffff', not"),  # after the key in order, as "0" * 20 is before
    ("config.task", "t" * 50, r"\(field 'task' is t{40}, expected rhomboid\)"),
    ("params", [], "field 'params' is a list"),
    ("bonus", 1, "unknown field 'bonus'"),
]


@pytest.mark.parametrize(("path", "value", "match"), FORGERIES, ids=[f"{p}={v!r}" for p, v, _ in FORGERIES])
def test_a_forged_record_is_refused(stored, path, value, match):
    store, record, _ = stored
    _forge(store, record["key"], _set(path, value))
    _refused(store, record["key"], match)


def test_a_missing_field_and_an_edit_without_a_new_checksum(stored):
    store, record, _ = stored
    _forge(store, record["key"], lambda r: r.pop("spec"))
    _refused(store, record["key"], "missing field 'spec'")
    store.paths(record["key"])[0].write_text(record_json({**record, "error": None, "params": {"x": 1}}))
    _refused(store, record["key"], r"checksum mismatch \(edited or damaged\)")


def test_the_configuration_checks_need_the_configuration(stored):
    store, record, _ = stored
    _forge(store, record["key"], _set("config.lam", 999.0))
    assert store.load(record["key"])[0]["config"]["lam"] == 999.0  # no configuration given: not compared
    _forge(store, record["key"], _set("config.duration", None))
    _refused(store, record["key"], "its configuration has no duration and tau", config=None)


@pytest.mark.parametrize(("name", "value"), [("update_count", 10), ("saturated_samples", 10), ("update_count", 1)])
def test_counts_at_their_bounds_are_accepted(stored, name, value):
    store, record, _ = stored

    def change(r):
        m = r["metrics"]
        m[name] = value
        m["update_ratio"] = m["update_count"] / N
        m["bytes_sent"] = m["update_count"] * m["bytes_per_update"] + m["upload_bytes"]

    _forge(store, record["key"], change)
    assert store.load(record["key"])[0]["metrics"][name] == value


def test_a_continuous_time_run_may_count_more_updates_than_samples(stored):
    store, record, _ = stored

    def change(r, discretisation):
        r["config"]["discretisation"] = discretisation
        r["metrics"].update(update_count=25, update_ratio=2.5, bytes_sent=25 * 48)

    _forge(store, record["key"], lambda r: change(r, "continuous"))
    assert store.load(record["key"])[0]["metrics"]["update_count"] == 25
    _forge(store, record["key"], lambda r: change(r, "sampled"))
    _refused(store, record["key"], "outside", config=None)


def test_no_inter_event_time_is_allowed(stored):
    store, record, _ = stored
    _forge(store, record["key"], _set("metrics.min_inter_event_time", None))
    assert store.load(record["key"])[0]["metrics"]["min_inter_event_time"] is None
    with pytest.raises(ValueError, match="'max_leg_speed' is inf, expected a finite number >= 0"):
        _check_metrics({**record["metrics"], "max_leg_speed": float("inf")}, N, False)


# ----------------------------------------------------------------------------- damaged files


def test_damaged_json(stored):
    store, record, _ = stored
    path = store.paths(record["key"])[0]
    path.write_text('{"key": ')
    _refused(store, record["key"], r"not valid JSON \(Expecting value at offset 8\)")
    path.write_text("[1]")
    _refused(store, record["key"], "not a JSON object")
    path.write_text("[" * 100_000 + "]" * 100_000)
    _refused(store, record["key"], "nested too deeply to be a stored run")
    path.write_text(" " * (2**20 + 1))
    _refused(store, record["key"], "a stored run")


def _rewrite(path: Path, members: dict) -> None:
    """Write ``members`` (name -> bytes) as the archive at ``path``."""
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)


def _npy(value) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, value)
    return buffer.getvalue()


def _members(arrays: dict) -> dict:
    return {f"{name}.npy": _npy(arrays[name]) for name in ARRAY_FIELDS}


def test_arrays_edited_or_damaged(stored):
    store, record, arrays = stored
    npz = store.paths(record["key"])[1]
    _rewrite(npz, _members({**arrays, "u": arrays["u"] * 2}))
    _refused(store, record["key"], r"arrays' checksum mismatch", arrays=True)
    _rewrite(npz, {**_members(arrays), "bonus.npy": _npy(np.zeros(3))})
    _refused(
        store,
        record["key"],
        re.escape(
            "members ['J.npy', 'bonus.npy', 'flags.npy', 'leg_lengths.npy']..., "
            "expected ['J.npy', 'flags.npy', 'leg_lengths.npy', 'pose_actual.npy']..."
        ),
        arrays=True,
    )
    _rewrite(npz, _members({**arrays, "J": arrays["J"][:9]}))
    _refused(store, record["key"], r"member J.npy holds \(9,\) float64, expected \(10,\) float64", arrays=True)
    _rewrite(npz, _members({**arrays, "flags": arrays["flags"].astype(np.int32)}))
    _refused(store, record["key"], r"member flags.npy holds \(10,\) int32", arrays=True)
    _rewrite(npz, {**_members(arrays), "u.npy": _npy(np.zeros((N, 6))) + b"\0" * 4097})
    _refused(store, record["key"], r"member u.npy inflates to 4705 bytes, expected 480", arrays=True)
    npz.write_bytes(npz.read_bytes()[:100])
    _refused(store, record["key"], r"not a complete .npz archive", arrays=True)


def test_a_member_of_another_npy_format_is_refused(stored):
    store, record, arrays = stored
    members = _members(arrays)
    members["u.npy"] = b"\x93NUMPY\x03\x00" + members["u.npy"][8:]
    _rewrite(store.paths(record["key"])[1], members)
    _refused(store, record["key"], r"member u.npy is .npy format 3.0, expected 1.0 or 2.0", arrays=True)


def test_a_format_2_member_is_read(stored):
    store, record, arrays = stored
    members = _members(arrays)
    buffer = io.BytesIO()
    np.lib.format.write_array(buffer, arrays["u"], version=(2, 0))
    members["u.npy"] = buffer.getvalue()
    _rewrite(store.paths(record["key"])[1], members)
    np.testing.assert_array_equal(store.load(record["key"], arrays=True, config=CONFIG)[1]["u"], arrays["u"])


def test_arrays_whose_metrics_are_not_the_records(stored):
    store, record, arrays = stored
    other = {**arrays, "pose_actual": arrays["pose_actual"] + 1.0}
    forged = make_record(CONFIG, _result(arrays), other)
    store.save(forged, other)
    _refused(store, record["key"], "metric 'AAOE' is not the one its arrays give", arrays=True)
    assert store.load(record["key"], arrays=True)[1] is not None  # without the configuration: not recomputed


@pytest.mark.parametrize(
    ("name", "shape", "dtype", "match"),
    [
        ("u", [N, 7], "<f8", r"array 'u' stated as \(10, 7\) float64, expected 10 rows"),
        ("u", [N, 6, 1], "<f8", r"array 'u' stated as \(10, 6, 1\)"),
        ("u", [], "<f8", r"array 'u' stated as \(\)"),
        ("J", [N + 1], "<f8", r"array 'J' stated as \(11,\)"),
        ("J", [N - 1], "<f8", r"array 'J' stated as \(9,\)"),
        ("J", [N], "<c16", r"array 'J' stated as \(10,\) complex128"),
        ("J", [N], "<f16", r"array 'J' stated as \(10,\) float128"),
        ("J", [N], "no-such-dtype", "the record states no shape and dtype for array 'J'"),
    ],
)
def test_stated_shapes_are_bounded_before_reading(stored, name, shape, dtype, match):
    store, record, _ = stored

    def change(r):
        r["arrays"]["shapes"][name] = shape
        r["arrays"]["dtypes"][name] = dtype

    _forge(store, record["key"], change)
    _refused(store, record["key"], match, arrays=True)


@pytest.mark.parametrize("columns", [1, 3, 6])
def test_stated_shapes_within_their_bounds_are_read(stored, columns):
    store, record, arrays = stored
    wide = {**arrays, "J": np.zeros((N, columns), dtype=np.float32)}  # at most 6 columns, 4-byte floats
    store.save(make_record(CONFIG, _result(arrays), wide), wide)
    assert store.load(record["key"], arrays=True)[1]["J"].shape == (N, columns)


def test_metrics_that_are_not_an_object():
    with pytest.raises(ValueError, match="metrics are not a JSON object"):
        _check_metrics([], N, False)


def test_array_names_and_kinds_are_checked(stored):
    _, record, arrays = stored
    names = "array names ['J', 'flags', 'leg_lengths', 'pose_actual']..., expected "
    with pytest.raises(
        ValueError, match=re.escape(names + "['pose_desired', 'twist_desired', 'pose_actual', 'pose_measured']...")
    ):
        _check_arrays({k: v for k, v in arrays.items() if k != "u"}, record)
    with pytest.raises(ValueError, match=r"array 'J' of shape \(10,\) and dtype complex128, expected 10 rows"):
        _check_arrays({**arrays, "J": arrays["J"].astype(complex)}, record)
    with pytest.raises(ValueError, match=r"array 'u' of shape \(10, 6, 1\)"):
        _check_arrays({**arrays, "u": arrays["u"][..., None]}, record)
    with pytest.raises(ValueError, match=r"array 'u' of shape \(9, 6\)"):
        _check_arrays({**arrays, "u": arrays["u"][:9]}, record)
    with pytest.raises(ValueError, match="arrays' checksum mismatch"):
        _check_arrays(arrays, {**record, "arrays": None})
    _check_arrays(
        {**arrays, "flags": arrays["flags"].astype(np.uint8)},
        {**record, "arrays": arrays_digest({**arrays, "flags": arrays["flags"].astype(np.uint8)})},
    )


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
def test_a_fifo_in_place_of_the_arrays_is_refused_at_once(stored):
    store, record, _ = stored
    npz = store.paths(record["key"])[1]
    npz.unlink()
    os.mkfifo(npz)
    _refused(store, record["key"], r"not a regular file \(a pipe, device or socket\)", arrays=True)


def test_a_zero_metric_is_a_metric(stored):
    store, record, _ = stored
    _forge(store, record["key"], _set("metrics.max_leg_speed", 0.0))
    assert store.load(record["key"])[0]["metrics"]["max_leg_speed"] == 0.0


def test_every_metric_is_checked_after_a_missing_inter_event_time(stored):
    store, record, _ = stored

    def change(r):
        r["metrics"].update(min_inter_event_time=None, mean_inter_event_time=None, update_ratio="0.3")

    _forge(store, record["key"], change)
    _refused(store, record["key"], "'update_ratio' is '0.3', expected a finite number >= 0")


def test_a_record_just_under_the_size_bound_is_read(tmp_path):
    store = RunStore(tmp_path)
    result = {**_result(_arrays()), "params": {"note": "n" * 1_000_000}}  # about 1.0e6 of the 2**20 bytes
    record = make_record(CONFIG, result)
    store.save(record, None)
    assert store.load(CONFIG.key())[0]["params"]["note"] == "n" * 1_000_000


def test_an_oversized_record_is_named_once(stored):
    store, record, _ = stored
    path = store.paths(record["key"])[0]
    path.write_text(" " * (2**20 + 1))
    with pytest.raises(StoredRunError) as info:
        store.load(record["key"])
    assert str(info.value).startswith(f"{path}: ") and str(path) not in str(info.value)[len(str(path)) :]
    assert "limit for a stored run" in str(info.value)


def test_a_member_padded_to_its_bound_is_read_and_one_byte_more_is_not(stored):
    store, record, arrays = stored
    npz = store.paths(record["key"])[1]
    data = _npy(arrays["u"])
    assert len(data) == 128 + 480  # a (10, 6) float64 .npy: 128 header bytes
    _rewrite(npz, {**_members(arrays), "u.npy": data + b"\0" * (4096 - 128)})
    np.testing.assert_array_equal(store.load(record["key"], arrays=True, config=CONFIG)[1]["u"], arrays["u"])
    _rewrite(npz, {**_members(arrays), "u.npy": data + b"\0" * (4096 - 128 + 1)})
    _refused(store, record["key"], "member u.npy inflates to 4577 bytes, expected 480", arrays=True)


def test_missing_arrays_and_a_corrupt_member(stored):
    store, record, arrays = stored
    npz = store.paths(record["key"])[1]
    blob = npz.read_bytes()
    at = blob.index(arrays["u"].tobytes())
    npz.write_bytes(blob[:at] + bytes([blob[at] ^ 0xFF]) + blob[at + 1 :])
    _refused(store, record["key"], r"not a complete .npz archive \(Bad CRC-32 for file 'u.npy'\)", arrays=True)
    npz.unlink()
    _refused(store, record["key"], "No such file or directory", arrays=True)


def _key_order(value) -> list:
    """The keys of every JSON object in ``value``, in the order a walk meets them."""
    if isinstance(value, dict):
        return [[key, _key_order(item)] for key, item in value.items()]
    if isinstance(value, list):
        return [_key_order(item) for item in value]
    return []


def test_a_fresh_record_has_the_key_order_of_a_recalled_one(stored):
    store, record, _ = stored
    recalled, _ = store.load(record["key"], config=CONFIG)
    assert set(record) == set(recalled)  # the checksum is added last to a fresh record, sorted on disk
    for field in record:
        assert _key_order(record[field]) == _key_order(recalled[field]), field
    assert list(record["spec"]) == sorted(CONFIG.columns())  # a row's columns come in this order (record_row)


def test_a_configuration_mismatch_quotes_40_characters_of_each_value(tmp_path):
    pose = (0.0011, 0.0022, 0.0033, 0.011, 0.022, 0.033)
    config = RunConfig("rhomboid", "zd", duration=0.005, initial_pose=pose).resolved()
    store = RunStore(tmp_path)
    record = make_record(config, _result(_arrays()))
    store.save(record, None)
    _forge(store, record["key"], _set("config.initial_pose", [0.0] * 6))
    want = "[0.0011, 0.0022, 0.0033, 0.011, 0.022, 0.033]"[:40]
    assert len(str(list(pose))) > 41 and want == "[0.0011, 0.0022, 0.0033, 0.011, 0.022, 0"
    _refused(store, record["key"], re.escape(f"(field 'initial_pose' is {[0.0] * 6}, expected {want})"), config=config)


@pytest.mark.parametrize("checksum", ["0" * 64, "f" * 64])
def test_a_checksum_before_or_after_the_right_one_is_refused(stored, checksum):
    store, record, _ = stored
    store.paths(record["key"])[0].write_text(record_json({**record, "checksum": checksum}))
    _refused(store, record["key"], r"checksum mismatch \(edited or damaged\)")


def test_more_rows_or_another_name_are_refused_in_any_order(stored):
    _, record, arrays = stored
    with pytest.raises(ValueError, match=r"array 'u' of shape \(11, 6\) and dtype float64, expected 10 rows"):
        _check_arrays({**arrays, "u": np.zeros((N + 1, 6))}, record)
    with pytest.raises(ValueError, match=re.escape("array names ['J', 'bonus', 'flags', 'leg_lengths']...")):
        _check_arrays({**arrays, "bonus": arrays["J"]}, record)  # names sorted before the expected ones


def test_an_archive_missing_a_member_is_refused_by_its_members(stored):
    store, record, arrays = stored
    members = _members(arrays)
    del members["J.npy"]  # the members left sort after the expected ones ("J" < "f")
    _rewrite(store.paths(record["key"])[1], members)
    match = re.escape("members ['flags.npy', 'leg_lengths.npy', 'pose_actual.npy', 'pose_desired.npy']..., expected")
    _refused(store, record["key"], match, arrays=True)


def test_a_run_of_300_samples_round_trips(tmp_path):
    config = RunConfig("rhomboid", "zd", duration=0.15).resolved()  # 300 samples: not one of Python's cached ints
    rng = np.random.default_rng(3)
    arrays = {name: rng.normal(size=(300, 6)) for name in ARRAY_FIELDS}
    arrays["updated"] = np.arange(300) % 7 == 0
    arrays["J"] = rng.normal(size=300)
    arrays["flags"] = np.zeros(300, dtype=np.int64)
    metrics = SimulationResult.from_arrays(arrays, config.tau).metrics
    store = RunStore(tmp_path)
    record = make_record(config, {"params": None, "metrics": json.loads(json.dumps(metrics)), "error": None}, arrays)
    store.save(record, arrays)
    got, loaded = store.load(record["key"], arrays=True, config=config)
    assert got == record and got["metrics"]["samples"] == 300 and got["metrics"]["update_count"] == 43
    np.testing.assert_array_equal(loaded["u"], arrays["u"])


def test_two_missing_fields_name_the_first(stored):
    store, record, _ = stored
    _forge(store, record["key"], lambda r: (r.pop("spec"), r.pop("params")))
    _refused(store, record["key"], "missing field 'params'")


def test_a_nan_in_a_record_is_refused_whatever_its_checksum(stored):
    store, record, _ = stored
    forged = {**record, "params": {"lambda": float("nan")}}
    body = {k: v for k, v in forged.items() if k != "checksum"}
    forged["checksum"] = hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()  # NaN allowed
    store.paths(record["key"])[0].write_text(json.dumps(forged, sort_keys=True))
    _refused(store, record["key"], "Out of range float values are not JSON compliant")


def test_arrays_whose_metrics_are_not_finite_are_refused(stored):
    store, record, arrays = stored
    nan = {**arrays, "pose_actual": np.where(np.eye(N, 6) > 0, np.nan, arrays["pose_actual"])}
    store.save(make_record(CONFIG, _result(arrays), nan), nan)  # the record's metrics, the NaN arrays' digest
    _refused(store, record["key"], "Out of range float values are not JSON compliant", arrays=True)


def test_big_endian_arrays_round_trip(stored):
    store, record, arrays = stored
    swapped = {**arrays, "u": arrays["u"].astype(">f8")}  # a dtype numpy makes anew each time it reads one
    store.save(make_record(CONFIG, _result(arrays), swapped), swapped)
    loaded = store.load(record["key"], arrays=True, config=CONFIG)[1]
    assert loaded["u"].dtype.str == ">f8"
    np.testing.assert_array_equal(loaded["u"], arrays["u"])


def test_upload_bytes_add_to_the_bytes_sent(stored):
    store, record, _ = stored
    count, per_update = record["metrics"]["update_count"], record["metrics"]["bytes_per_update"]
    _forge(store, record["key"], lambda r: r["metrics"].update(upload_bytes=100, bytes_sent=count * per_update + 100))
    assert store.load(record["key"])[0]["metrics"]["bytes_sent"] == 3 * per_update + 100


def test_the_checksum_covers_the_arrays_digest(stored):
    store, record, _ = stored
    path = store.paths(record["key"])[0]
    edited = json.loads(path.read_text())
    edited["arrays"]["sha256"] = "0" * 64  # "arrays" sorts before "checksum"
    path.write_text(record_json(edited))
    _refused(store, record["key"], r"checksum mismatch \(edited or damaged\)")


@pytest.mark.parametrize(
    ("name", "value", "match"),
    [
        ("J", np.zeros(N + 1), r"member J.npy holds \(11,\) float64, expected \(10,\) float64"),
        ("flags", np.zeros(N), r"member flags.npy holds \(10,\) float64, expected \(10,\) int64"),
    ],
)
def test_a_member_of_more_rows_or_another_kind_is_refused_by_its_header(stored, name, value, match):
    store, record, arrays = stored
    _rewrite(store.paths(record["key"])[1], {**_members(arrays), f"{name}.npy": _npy(value)})
    _refused(store, record["key"], match, arrays=True)


def test_arrays_whose_errors_are_smaller_than_the_records_are_refused(stored):
    store, record, arrays = stored
    exact = {**arrays, "pose_actual": arrays["pose_desired"]}  # no error: every error metric below the record's
    store.save(make_record(CONFIG, _result(arrays), exact), exact)
    _refused(store, record["key"], "metric 'AAOE' is not the one its arrays give", arrays=True)
