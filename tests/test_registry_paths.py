"""Registry entries by import path: imported at the first lookup, replayed in spawned batch workers."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing

import pytest

import etzd
from etzd.batch import worker
from etzd.config import RunConfig
from etzd.errors import EtzdError
from etzd.registry import Registry, path_registrations, replay_registrations


@pytest.fixture
def scratch_rule():
    etzd.CONTROLLERS.add("by-path-threshold", "etzd.controllers:ThresholdZD", replace=True)
    yield "by-path-threshold"
    if "by-path-threshold" in etzd.CONTROLLERS:
        etzd.CONTROLLERS.remove("by-path-threshold")


def test_a_path_entry_is_imported_at_its_first_lookup(scratch_rule):
    assert ("controller", scratch_rule, "etzd.controllers:ThresholdZD") in path_registrations()
    assert etzd.CONTROLLERS.get(scratch_rule) is etzd.ThresholdZD
    assert etzd.CONTROLLERS.description(scratch_rule) == "etzd.controllers:ThresholdZD"
    run = RunConfig("rhomboid", scratch_rule, lam=50.0, options={"epsilon": 2e-6}, duration=0.05).run()
    same = RunConfig("rhomboid", "threshold", lam=50.0, options={"epsilon": 2e-6}, duration=0.05).run()
    assert (run.u == same.u).all()
    assert etzd.CONTROLLERS.paths()[scratch_rule] == "etzd.controllers:ThresholdZD"  # still replayable


def test_remove_unregisters(scratch_rule):
    etzd.CONTROLLERS.remove(scratch_rule)
    assert scratch_rule not in etzd.CONTROLLERS
    assert all(name != scratch_rule for _, name, _ in path_registrations())
    with pytest.raises(EtzdError, match="unknown controller 'by-path-threshold'"):
        etzd.CONTROLLERS.remove(scratch_rule)


@pytest.mark.parametrize(
    ("path", "match"),
    [
        ("etzd.controllers", "is not an import path"),
        ("etzd controllers:ZD", "is not an import path"),
        ("etzd.controllers:", "is not an import path"),
    ],
)
def test_bad_paths_are_refused_when_added(path, match):
    registry = Registry("thing")
    with pytest.raises(EtzdError, match=match):
        registry.add("x", path)
    assert "x" not in registry


@pytest.mark.parametrize(
    ("path", "match"),
    [
        ("etzd.no_such_module:thing", "thing 'x': cannot import 'etzd.no_such_module'"),
        ("etzd.controllers:NoSuchRule", "thing 'x': 'etzd.controllers' has no 'NoSuchRule'"),
    ],
)
def test_an_unresolvable_path_fails_in_one_line_at_lookup(path, match):
    registry = Registry("thing")
    registry.add("x", path)
    with pytest.raises(EtzdError, match=match) as info:
        registry.get("x")
    assert "\n" not in str(info.value)


def test_replay_registers_and_refuses_an_unknown_kind():
    replay_registrations([("plant", "by-path-legs", "etzd.plants:PLANTS.get")])
    try:
        assert etzd.PLANTS.get("by-path-legs") == etzd.PLANTS.get
    finally:
        etzd.PLANTS.remove("by-path-legs")
    with pytest.raises(EtzdError, match="no gizmo registry"):
        replay_registrations([("gizmo", "x", "etzd:ZD")])


def _spawned(items, registrations):
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(1, mp_context=context) as pool:
        return pool.submit(worker.run_chunk, items, 0, (), registrations).result(timeout=300)


def test_a_spawned_worker_knows_a_name_registered_by_path(scratch_rule):
    config = RunConfig("rhomboid", scratch_rule, lam=50.0, options={"epsilon": 2e-6}, duration=0.02)
    items = [(config.to_dict(), False)]
    ((record, _, _),) = _spawned(items, path_registrations())
    assert record["error"] is None and record["params"]["controller"] == scratch_rule  # the run's name
    assert record["metrics"]["update_count"] > 0
    with pytest.raises(EtzdError, match="unknown controller 'by-path-threshold'"):  # never heard of it
        _spawned(items, ())
