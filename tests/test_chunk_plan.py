"""The parent's share of a batch: a stored record's text (json's indented text, byte for byte, whatever
writes it) and the order and sizes of the chunks (longest runs first, chunks of about half a second,
the last ones small), on a fake executor that simulates nothing."""

from __future__ import annotations

import concurrent.futures as cf
import json
from dataclasses import replace

import numpy as np
import pytest

from etzd import RunConfig, Sensor
from etzd.batch.chunks import TARGET_SECONDS, run_chunks, run_cost
from etzd.batch.store import make_record, record_json
from etzd.config import load_task
from etzd.results import ARRAY_FIELDS


def _reference(value) -> str:
    return json.dumps(value, sort_keys=True, allow_nan=False, indent=1) + "\n"


def _record(arrays: bool) -> dict:
    config = RunConfig("rhomboid", "etzd", 50.0, 15.0, duration=0.005, sensor=Sensor(position_std=1e-5)).resolved()
    rng = np.random.default_rng(3)
    kept = {name: rng.normal(size=(10, 6)) for name in ARRAY_FIELDS} if arrays else None
    metrics = {"MAPE": 1.25e-05, "update_count": 7, "min_inter_event_time": None, "ratio": 0.1 + 0.2}
    params = {"lambda": 50.0, "initial_pose": [0.0, -0.0, 1e-300, 2.5e16], "derived": {}, "options": {"k": [[]]}}
    return make_record(config, {"metrics": metrics, "error": None, "params": params}, kept)


@pytest.mark.parametrize("arrays", [False, True])
def test_record_text_is_jsons_indented_text(arrays):
    record = _record(arrays)
    assert record_json(record) == _reference(record)
    assert json.loads(record_json(record)) == record


@pytest.mark.parametrize(
    "value",
    [
        {},
        [],
        {"a": {}, "b": [], "c": [{}], "d": [[1, [2, {"e": "f"}]], {"g": None}]},
        {'é\n"\\': "ü\t\u2028", "": "", "z": True, "y": False, "x": None, "w": -0.0, "v": 10**30},
        {"scalars": [1, 2.5, "three", None, True], "then": {"nested": [{"a": 1}, {"b": [2, 3]}]}, "a": 0},
        {"b": 1, "a": [2]},
        {"t": (1, 2), "u": {"v": (3, {"w": 4})}},  # tuples: json writes them as lists
        {10: "ten", 2: "two"},  # keys json converts, then sorts as it does
        {"s": {1.5: 1, 10.0: 2, -1.0: [3]}},
        [{"a": 1}, (2, 3), "x"],
        "a string",
        3.5,
        None,
    ],
)
def test_record_text_matches_json_on_edge_cases(value):
    assert record_json(value) == _reference(value)


@pytest.mark.parametrize("value", [{"a": float("nan")}, {"a": [1, float("inf")]}, {"a": {"b": -float("inf")}}])
def test_record_text_refuses_nan_as_json_does(value):
    with pytest.raises(ValueError, match="not JSON compliant"):
        record_json(value)


def test_record_text_refuses_what_json_refuses():
    with pytest.raises(TypeError, match="not JSON serializable"):
        record_json({"a": np.float32(1.0)})
    with pytest.raises(TypeError, match="not JSON serializable"):
        record_json({"a": {"b": object()}})
    with pytest.raises(TypeError, match="not supported between"):
        record_json({1: 1, "a": 2})
    loop: dict = {"a": 1}
    loop["self"] = loop
    with pytest.raises(ValueError, match="Circular reference"):
        record_json(loop)


# ---------------------------------------------------------------------------- chunks


#: A run's fake time, s, by plant (the fake executor reports it as the worker would).
_SECONDS = {"pose": 0.01, "legs": 0.012, "pose-rk45": 0.025}


class _Fake(cf.Executor):
    """Runs nothing: each run's record names its key; its time is the plant's fake time."""

    def __init__(self) -> None:
        self.submitted: list[list[str]] = []

    def submit(self, fn, items, *args, **kwargs):
        configs = [RunConfig.from_dict(config) for config, _ in items]
        self.submitted.append([c.key() for c in configs])
        future: cf.Future = cf.Future()
        future.set_result(
            [({"key": c.key()}, None, _SECONDS[c.plant] * c.duration / 8.0) for c in configs],
        )
        return future


def _batch() -> list[RunConfig]:
    specs = [RunConfig("rhomboid", "etzd", float(lam), 15.0, duration=8.0) for lam in range(1, 301)]
    specs += [RunConfig("rhomboid", "etzd", float(lam), 15.0, duration=8.0, plant="legs") for lam in range(1, 41)]
    specs += [RunConfig("ellipse", "zd", float(lam), duration=1.0) for lam in range(1, 21)]  # short
    specs += [RunConfig("rhomboid", "etzd", float(lam), 15.0, duration=8.0, plant="pose-rk45") for lam in (1, 2, 3)]
    return [s.resolved() for s in specs]


def _run(specs, chunk=None):
    pool = _Fake()
    done: list[tuple[list[str], list[str]]] = []

    def on_done(configs, results):
        done.append(([c.key() for c in configs], [record["key"] for record, _ in results]))

    stats = run_chunks(pool, specs, False, on_done, workers=2, chunk=chunk)
    return pool, done, stats


def test_runs_go_out_longest_first_each_once_with_its_own_result():
    specs = _batch()
    pool, done, stats = _run(specs)
    order = [key for chunk in pool.submitted for key in chunk]
    assert sorted(order) == sorted(s.key() for s in specs)  # every run once
    by_key = {s.key(): s for s in specs}
    costs = [run_cost(by_key[k]) for k in order]
    assert costs == sorted(costs, reverse=True)
    assert [by_key[k].plant for k in order[:3]] == ["pose-rk45"] * 3
    assert {by_key[k].duration for k in order[-20:]} == {1.0}  # the short runs last
    # runs of one cost keep the batch's order
    pose = [k for k in order if by_key[k].plant == "pose" and by_key[k].duration == 8.0]
    assert pose == [s.key() for s in specs if s.plant == "pose" and s.duration == 8.0]
    for configs, results in done:  # each run's record is handed back with its own configuration
        assert configs == results
    assert sum(stats.sizes) == len(specs)


def test_chunks_last_about_half_a_second_and_shrink_at_the_end():
    specs = _batch()
    pool, _, stats = _run(specs)
    by_key = {s.key(): s for s in specs}
    seconds = [sum(_SECONDS[by_key[k].plant] * by_key[k].duration / 8.0 for k in chunk) for chunk in pool.submitted]
    assert len(pool.submitted[0]) == 1  # nothing measured yet
    assert max(seconds) <= TARGET_SECONDS + 1e-9
    assert max(len(chunk) for chunk in pool.submitted) > 10  # the 10 ms runs are grouped
    assert len(pool.submitted[-1]) <= 3  # the last chunks balance the workers
    assert sorted(stats.sizes) == sorted(len(chunk) for chunk in pool.submitted)


def test_a_fixed_chunk_size_is_kept():
    specs = _batch()
    pool, _, stats = _run(specs, chunk=7)
    assert [len(chunk) for chunk in pool.submitted] == [7] * (len(specs) // 7) + [len(specs) % 7]
    assert sorted(stats.sizes) == sorted(len(chunk) for chunk in pool.submitted)


def test_a_resolved_configuration_resolves_to_itself():
    config = RunConfig("rhomboid", "zd", duration=8)
    resolved = config.resolved()
    assert type(resolved.duration) is float and resolved == replace(config, duration=8.0)
    assert resolved.resolved() is resolved
    assert resolved.key() == config.key() == replace(config, duration=8.0).key()
    untimed = RunConfig("rhomboid", "zd")
    assert untimed.duration is None and untimed.resolved() is not untimed
    assert untimed.resolved().duration == load_task("rhomboid").duration
    assert untimed.resolved().resolved() is not None and untimed.resolved().resolved() == untimed.resolved()
    assert untimed.resolved().key() == replace(untimed, duration=load_task("rhomboid").duration).key()
