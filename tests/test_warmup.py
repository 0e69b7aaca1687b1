"""The warm-up before a local pool forks, and the one pool a runner keeps inside ``with``."""

from __future__ import annotations

import json
import os
import signal
import time

import pytest

from etzd.batch import Runner, warmup
from etzd.batch.warmup import CompileAside, compiles_apart, kernel_kind, warm_up
from etzd.config import RunConfig
from etzd.sensors import Sensor


def _specs(lams, duration=0.05, **fields):
    return [RunConfig("rhomboid", "etzd", lam, 15.0, duration=duration, **fields).resolved() for lam in lams]


def test_runs_of_one_kind_differ_only_in_numbers():
    a, b = _specs([50.0, 80.0])
    assert kernel_kind(a) == kernel_kind(b)
    assert kernel_kind(a) != kernel_kind(_specs([50.0], plant="pose")[0])
    assert kernel_kind(a) != kernel_kind(_specs([50.0], actuator="foh")[0])
    assert kernel_kind(a) != kernel_kind(_specs([50.0], sensor=Sensor(1e-7, 1e-7, "difference", 0))[0])
    assert kernel_kind(a) != kernel_kind(_specs([50.0], delay=2)[0])


def test_warm_up_runs_each_new_kind_once():
    warm: set = set()
    specs = _specs([50.0, 80.0, 90.0]) + _specs([50.0, 70.0], plant="pose") + _specs([60.0], delay=3)
    assert warm_up(specs, warm) == 3
    assert warm == {kernel_kind(specs[0]), kernel_kind(specs[3]), kernel_kind(specs[5])}
    assert warm_up(specs, warm) == 0


def test_a_runner_in_with_keeps_one_pool_until_a_new_kind_comes():
    reference = Runner(None, workers=1, progress=False)
    first, second, pose = (
        _specs([10.0, 20.0, 30.0, 40.0]),
        _specs([50.0, 60.0, 70.0, 80.0]),
        _specs([10.0, 20.0, 30.0, 40.0], plant="pose"),
    )
    with Runner(None, workers=2, progress=False) as runner:
        got = runner.metrics(first)
        pool = runner._pool
        assert pool is not None
        got += runner.metrics(second)
        assert runner._pool is pool  # the same kind: the same workers
        got += runner.metrics(pose)
        assert runner._pool is not None and runner._pool is not pool  # forked again, with the pose plant warm
    assert runner._pool is None
    want = reference.metrics(first + second + pose)
    assert [r["metrics"] for r in got] == [r["metrics"] for r in want]


def test_the_continuous_time_family_compiles_apart():
    sampled, pose, continuous, dwell, rk45 = (
        _specs([50.0])[0],
        _specs([50.0], plant="pose")[0],
        _specs([50.0], discretisation="continuous", plant="pose", actuator="ideal")[0],
        _specs([50.0], discretisation="continuous-dwell", plant="pose", actuator="ideal")[0],
        _specs([50.0], plant="pose-rk45")[0],
    )
    assert [compiles_apart(s) for s in (sampled, pose, continuous, dwell, rk45)] == [False, False, True, True, True]


def _record_into(path):
    def record(configs):
        path.write_text(json.dumps(configs))

    return record


aside = pytest.mark.skipif(not CompileAside.available(), reason="no fork or no numba JIT: nothing compiles aside")


@aside
def test_compile_aside_runs_the_warm_up_in_a_forked_process(tmp_path, monkeypatch):
    marker = tmp_path / "configs.json"
    monkeypatch.setattr(warmup, "_compile_into_cache", _record_into(marker))
    specs = _specs([50.0, 60.0], plant="pose-rk45")
    with CompileAside(specs) as aside:
        aside.wait()
    assert json.loads(marker.read_text()) == [s.to_dict() for s in specs]


def _start_then_sleep(marker):
    def compile_slowly(configs):
        marker.write_text("compiling")
        time.sleep(60)

    return compile_slowly


@aside
def test_compile_aside_ignores_ctrl_c_and_ends_when_left_early(tmp_path, monkeypatch):
    marker = tmp_path / "started"
    monkeypatch.setattr(warmup, "_compile_into_cache", _start_then_sleep(marker))
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt), CompileAside(_specs([50.0], plant="pose-rk45")) as aside:
        process = aside._process
        while not marker.exists() and time.monotonic() - start < 30:
            time.sleep(0.01)
        os.kill(process.pid, signal.SIGINT)  # Ctrl-C reaches the whole process group: the parent's to handle
        time.sleep(0.3)
        assert process.is_alive()
        raise KeyboardInterrupt
    assert not process.is_alive() and process.exitcode is not None
    assert time.monotonic() - start < 30


@aside
def test_a_batch_computes_its_continuous_time_runs_last(monkeypatch):
    continuous = _specs([50.0, 60.0, 70.0, 80.0], plant="pose-rk45", duration=0.01)
    sampled = _specs([50.0, 60.0, 70.0, 80.0], plant="pose")
    saved = []
    with Runner(None, workers=2, progress=False) as runner:
        original = runner._save
        monkeypatch.setattr(runner, "_save", lambda spec, *rest: (saved.append(spec.plant), original(spec, *rest)))
        got = runner.metrics(continuous + sampled)
    assert saved == ["pose"] * 4 + ["pose-rk45"] * 4
    want = Runner(None, workers=1, progress=False).metrics(continuous + sampled)
    assert [r["metrics"] for r in got] == [r["metrics"] for r in want]
    assert all(r["error"] is None for r in got)


class _CountingAside(CompileAside):
    """A :class:`CompileAside` that records the kinds of each one started, and compiles nothing."""

    started: list = []

    def __init__(self, specs):
        super().__init__(specs)
        _CountingAside.started.append(sorted(str(kernel_kind(s)) for s in specs))


@aside
def test_compile_ahead_starts_one_process_that_the_batch_needing_it_waits_for(tmp_path, monkeypatch):
    marker = tmp_path / "configs.json"
    monkeypatch.setattr(warmup, "_compile_into_cache", _record_into(marker))
    monkeypatch.setattr("etzd.batch.runner.CompileAside", _CountingAside)
    _CountingAside.started = []
    continuous = _specs([50.0, 60.0, 70.0, 80.0], plant="pose-rk45", duration=0.01)
    sampled = _specs([50.0, 60.0, 70.0, 80.0], plant="pose")
    with Runner(None, workers=2, progress=False) as runner:
        got = runner.metrics(sampled)  # the pose plant's kind warm here
        assert runner.compile_ahead(sampled + continuous)  # one process, for the kind not warm only
        assert not runner.compile_ahead(continuous)  # one at a time
        assert runner._ahead_kinds == {kernel_kind(continuous[0])}
        got += runner.metrics(_specs([91.0, 92.0, 93.0, 94.0], plant="pose"))  # no continuous run: it goes on
        assert runner._ahead is not None
        got += runner.metrics(continuous + _specs([90.0], plant="pose"))
        assert runner._ahead is None  # waited for, not started again
    assert _CountingAside.started == [[str(kernel_kind(continuous[0]))]]
    assert [c["plant"] for c in json.loads(marker.read_text())] == ["pose-rk45"]
    others = _specs([91.0, 92.0, 93.0, 94.0], plant="pose")
    want = Runner(None, workers=1, progress=False).metrics(sampled + others + continuous + _specs([90.0], plant="pose"))
    assert [r["metrics"] for r in got] == [r["metrics"] for r in want]


@aside
def test_compile_ahead_is_ended_by_close_and_skipped_where_it_cannot_help(tmp_path, monkeypatch):
    marker = tmp_path / "started"
    monkeypatch.setattr(warmup, "_compile_into_cache", _start_then_sleep(marker))
    continuous = _specs([50.0], plant="pose-rk45")
    runner = Runner(None, workers=2, progress=False)
    assert runner.compile_ahead(continuous)
    process = runner._ahead._process
    start = time.monotonic()
    while not marker.exists() and time.monotonic() - start < 30:
        time.sleep(0.01)
    runner.close()
    assert not process.is_alive() and runner._ahead is None
    assert not Runner(None, workers=1, progress=False).compile_ahead(continuous)  # one worker: this process only
    warm = Runner(None, workers=2, progress=False)
    warm._warm.add(kernel_kind(continuous[0]))
    assert not warm.compile_ahead(continuous)  # already compiled here
