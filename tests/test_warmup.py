"""The warm-up before a local pool forks, and the one pool a runner keeps inside ``with``."""

from __future__ import annotations

from etzd.batch import Runner
from etzd.batch.warmup import kernel_kind, warm_up
from etzd.config import RunConfig
from etzd.sensors import Sensor


def _specs(lams, **fields):
    return [RunConfig("rhomboid", "etzd", lam, 15.0, duration=0.05, **fields).resolved() for lam in lams]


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
