"""Tests of etzd.batch's executors: Dask (a LocalCluster on 127.0.0.1), thread pools and the local
process pool give byte-identical CSVs; lost chunks are resubmitted, a lost Dask worker costs only its
runs; interrupted studies resume under every executor; Monte Carlo seeds and intervals.

The Dask cluster runs its two workers as threads of this process (``processes=False``): worker
processes must each import etzd and load numba's cache, about 10 s each on a loaded 2-core machine
(25 s per test module), which the suite cannot afford.  Process workers are exercised by
``benchmarks/bench_batch.py``; a worker process dying is tested on the local pool.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
import os

import pytest

import etzd.batch.worker as worker_mod
from _interrupt import Interrupt
from etzd import RunConfig, Sensor, Study
from etzd.batch import (
    METRIC_COLUMNS,
    ChunkSizer,
    Runner,
    batch_executor,
    mean_interval,
    parse_seeds,
    run_sweep,
    summarize,
    sweep_configs,
)
from etzd.batch.chunks import MAX_ATTEMPTS
from etzd.cli import main
from etzd.errors import EtzdError

distributed = pytest.importorskip("dask.distributed")
#: with pytest -n: one worker, so that the module's fixtures (a Dask cluster, a sweep) are made once
pytestmark = pytest.mark.xdist_group("batch")

DURATION = 0.05
NOISE = Sensor(1e-6, 1e-6, "difference", 0)


def _specs(values=(10.0, 40.0, 70.0, 100.0, 130.0, 160.0), **model):
    common = {"duration": DURATION, "plant": "pose", "jacobian": "paper", **model}
    return sweep_configs("rhomboid", ["zd", "etzd"], "lambda", list(values), None, 15.0, **common)


@pytest.fixture(scope="module")
def cluster():
    """Two workers of one thread each on the loopback interface, stopped after the module."""
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    )
    try:
        yield cluster
    finally:
        cluster.close(timeout=30)


@pytest.fixture(scope="module")
def client(cluster):
    client = distributed.Client(cluster, timeout=30)
    try:
        yield client
    finally:
        client.close(timeout=30)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The serial run of the small sweep."""
    return run_sweep(_specs(), "lambda", tmp_path_factory.mktemp("serial"), workers=1, progress=False)


class Wrapper(cf.Executor):
    """An executor that hands work to another; ``before(n)`` runs before the n-th submission."""

    def __init__(self, inner: cf.Executor, before=None) -> None:
        self.inner, self.before, self.submitted = inner, before, 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        if self.before is not None:
            future = self.before(self.submitted)
            if future is not None:
                return future
        return self.inner.submit(fn, *args, **kwargs)


def _failed(error: BaseException) -> cf.Future:
    future: cf.Future = cf.Future()
    future.set_exception(error)
    return future


# ---------------------------------------------------------------------------- byte identity


def test_dask_equals_local_pool_and_serial(client, reference, tmp_path):
    dask = run_sweep(_specs(), "lambda", tmp_path / "dask", progress=False, executor=client.get_executor())
    pool = run_sweep(_specs(), "lambda", tmp_path / "pool", workers=2, progress=False)
    assert dask.simulated == pool.simulated == 12
    assert dask.csv.read_bytes() == pool.csv.read_bytes() == reference.csv.read_bytes()


def test_thread_pool_and_fixed_chunks_equal_serial(reference, tmp_path):
    with cf.ThreadPoolExecutor(3) as pool:
        table = Study(_specs()).run(executor=pool, chunk=5, progress=False)
    assert table.to_csv(tmp_path / "t.csv").read_bytes() == reference.csv.read_bytes()


def test_scheduler_address_from_the_environment(client, reference, tmp_path):
    with batch_executor(environ={"ETZD_SCHEDULER": client.scheduler.address}) as executor:
        assert executor is not None
        table = Study(_specs()).run(executor=executor, progress=False)
    assert table.to_csv(tmp_path / "t.csv").read_bytes() == reference.csv.read_bytes()
    with batch_executor(environ={}) as executor:
        assert executor is None


# ---------------------------------------------------------------------------- failures


def test_lost_chunks_are_resubmitted(reference, tmp_path):
    with cf.ThreadPoolExecutor(2) as pool:
        lost = {2, 3, 5}  # the 2nd, 3rd and 5th submissions fail as if their worker died
        flaky = Wrapper(pool, lambda n: _failed(OSError("worker lost")) if n in lost else None)
        runner = Runner(tmp_path / "runs", executor=flaky, progress=False, chunk=2)
        table = Study(_specs()).run_on(runner)
    assert runner.chunks.retries == 3 and runner.simulated == 12
    assert sorted(runner.chunks.sizes) == [2] * 6  # every chunk counted once
    assert len(list((tmp_path / "runs").glob("*.json"))) == 12
    assert table.to_csv(tmp_path / "t.csv").read_bytes() == reference.csv.read_bytes()


def test_a_chunk_that_always_fails_stops_the_study(tmp_path):
    with cf.ThreadPoolExecutor(1) as pool:
        broken = Wrapper(pool, lambda n: _failed(OSError("no worker")))
        with pytest.raises(EtzdError, match=f"failed {MAX_ATTEMPTS} times.*no worker"):
            Study(_specs((10.0,))).run(executor=broken, progress=False)


def _die_once(marker):
    real = worker_mod.simulate_one

    def simulate(config):
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL)  # the first run of any process only
        except FileExistsError:
            return real(config)
        os.close(fd)
        os._exit(1)  # the worker process dies: the pool is broken

    return simulate


def test_broken_local_pool_is_replaced(reference, tmp_path, monkeypatch):
    monkeypatch.setattr(worker_mod, "simulate_one", _die_once(str(tmp_path / "died")))
    runner = Runner(tmp_path / "runs", workers=2, progress=False)
    table = Study(_specs()).run_on(runner)
    assert (tmp_path / "died").exists() and runner.chunks.retries >= 1 and runner.simulated == 12
    assert table.to_csv(tmp_path / "t.csv").read_bytes() == reference.csv.read_bytes()


# ---------------------------------------------------------------------------- resume


def _interrupted(kind, client, monkeypatch):
    """(executor or None, workers) of ``kind``, interrupted (Ctrl-C) part-way."""
    if kind == "serial":
        monkeypatch.setattr(worker_mod, "simulate_one", Interrupt(worker_mod.simulate_one, limit=5))
        return None, 1
    if kind == "pool":  # every worker process counts its own runs
        monkeypatch.setattr(worker_mod, "simulate_one", Interrupt(worker_mod.simulate_one, limit=2))
        return None, 2
    inner = cf.ThreadPoolExecutor(2) if kind == "threads" else client.get_executor()

    def interrupt(n):
        if n > 4:
            raise KeyboardInterrupt

    return Wrapper(inner, interrupt), 2


@pytest.mark.parametrize("kind", ["serial", "pool", "threads", "dask"])
def test_resume_under_each_executor(kind, client, reference, tmp_path, monkeypatch):
    real = worker_mod.simulate_one
    executor, workers = _interrupted(kind, client, monkeypatch)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(_specs(), "lambda", out, workers=workers, executor=executor, chunk=1, progress=False)
    done = len(list((out / "runs").glob("*.json")))
    assert 0 < done < 12 and not (out / "sweep_rhomboid_lambda.csv").exists()
    assert not list(out.rglob("*.tmp"))
    monkeypatch.setattr(worker_mod, "simulate_one", real)
    executor = executor.inner if executor is not None else None
    resumed = run_sweep(_specs(), "lambda", out, workers=workers, executor=executor, progress=False, resume=True)
    assert resumed.recalled == done and resumed.simulated == 12 - done
    assert resumed.csv.read_bytes() == reference.csv.read_bytes()


# ---------------------------------------------------------------------------- Monte Carlo


def test_seeds_are_distinct_and_reproducible(tmp_path):
    specs = _specs((40.0, 100.0), sensor=NOISE)
    study = Study(specs, seeds=parse_seeds("3:6"))
    assert len(study) == 12 and [c.sensor.seed for c in study.configs[:3]] == [3, 4, 5]
    first = study.run(workers=1, progress=False)
    assert [r["seed"] for r in first.rows] == [3, 4, 5] * 4
    for start in range(0, 12, 3):
        assert len({r["MAPE"] for r in first.rows[start : start + 3]}) == 3  # each seed its own noise
    with cf.ThreadPoolExecutor(2) as pool:
        again = study.run(executor=pool, progress=False)
    assert again.rows == first.rows and again.summary == first.summary
    assert len(first.summary) == 4 and first.summary[0]["seeds"] == "3:6" and first.summary[0]["runs"] == 3


def test_seeds_need_a_noisy_sensor():
    with pytest.raises(EtzdError, match="noisy sensor"):
        Study(_specs((40.0,)), seeds=[0, 1])
    with pytest.raises(EtzdError, match="noisy sensor"):
        Study(_specs((40.0,), sensor=Sensor(0.0, 0.0, "difference")), seeds=[0, 1])


@pytest.mark.parametrize(("text", "seeds"), [("0:3", [0, 1, 2]), ("5:6", [5]), ("7,2,9", [7, 2, 9])])
def test_parse_seeds(text, seeds):
    assert parse_seeds(text) == seeds


@pytest.mark.parametrize("text", ["", "3:3", "4:1", "1:2:3", "a:3", "1.5", "-1:2", "1,1"])
def test_parse_seeds_errors(text):
    with pytest.raises(EtzdError, match="--seeds"):
        parse_seeds(text)


def test_interval_known_answers():
    # 1..5: mean 3, s = sqrt(2.5); t_(0.975, 4) = 2.7764451 (tables: 2.776)
    mean, std, low, high = mean_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.7764451051977987 * math.sqrt(2.5) / math.sqrt(5.0)
    assert mean == 3.0 and std == pytest.approx(math.sqrt(2.5), rel=1e-15)
    assert (low, high) == pytest.approx((3.0 - half, 3.0 + half), rel=1e-12)
    # two values 0, 2: s = sqrt(2), t_(0.975, 1) = 12.7062047 -> half width 12.7062047
    assert mean_interval([0.0, 2.0])[2:] == pytest.approx((1.0 - 12.706204736174698, 1.0 + 12.706204736174698))
    assert mean_interval([4.0, 4.0, 4.0]) == (4.0, 0.0, 4.0, 4.0)
    one = mean_interval([7.0])
    assert one[0] == 7.0 and all(math.isnan(v) for v in one[1:])


def test_summary_rows_group_the_seeds():
    base = {**RunConfig("rhomboid", "zd", 50.0, sensor=NOISE, duration=DURATION).columns()}
    base.update({m: None for m in METRIC_COLUMNS})
    rows = [{**base, "seed": s, "MAPE": v, "update_count": 100, "error": None} for s, v in enumerate([1.0, 2.0, 3.0])]
    rows += [{**base, "seed": 3, "MAPE": None, "update_count": None, "error": "unreachable"}]
    (point,) = summarize(rows, [0, 1, 2, 3])
    assert point["runs"] == 3 and point["failed"] == 1 and "seed" not in point
    assert point["MAPE_mean"] == 2.0 and point["MAPE_std"] == 1.0
    assert point["MAPE_ci_high"] == pytest.approx(2.0 + 4.302652729911275 / math.sqrt(3.0))
    assert point["update_count_std"] == 0.0 and point["AAPE_mean"] is None


def test_cli_sweep_seeds(tmp_path, capsys):
    argv = ["sweep", "--task", "rhomboid", "--param", "gamma", "--values", "10,20", "--duration", str(DURATION)]
    argv += ["--seeds", "0:3", "--workers", "1"]
    noise = ["--position-std", "1e-6", "--twist", "difference"]
    assert main([*argv, *noise, "--out", str(tmp_path), "--quiet"]) == 0
    runs = (tmp_path / "sweep_rhomboid_gamma.csv").read_text().splitlines()
    summary = (tmp_path / "sweep_rhomboid_gamma_summary.csv").read_text().splitlines()
    assert len(runs) == 1 + 6 and len(summary) == 1 + 2
    assert "MAPE_ci_low" in summary[0].split(",") and (tmp_path / "sweep_rhomboid_gamma.png").is_file()
    code = main([*argv, "--out", str(tmp_path / "b")])
    assert code == 2 and "noisy sensor" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("extra", "message"),
    [(["--cluster", "remote:2"], "local:N"), (["--cluster", "local:0"], "local:N"), (["--seeds", "x"], "--seeds")],
)
def test_cli_batch_options_bad_input(tmp_path, capsys, extra, message):
    argv = ["sweep", "--task", "rhomboid", "--param", "gamma", "--values", "10", "--out", str(tmp_path), *extra]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err


def test_local_cluster_workers_keep_glibc_malloc_and_no_profiler(monkeypatch):
    """``--cluster local:N`` nannies spawn workers without Dask's MALLOC_TRIM_THRESHOLD_ (page faults
    on every large array) and with the profiler off, also when one restarts a worker later: the
    configuration holds while the cluster lives, and is restored after."""
    monkeypatch.delenv("MALLOC_TRIM_THRESHOLD_", raising=False)
    closed = []

    class Cluster:
        def __init__(self, **options):
            self.options = options

        def close(self):
            closed.append("cluster")

    class Client:
        def __init__(self, cluster, timeout):
            self.cluster = cluster

        def get_executor(self, pure):
            return self

        def close(self):
            closed.append("client")

    monkeypatch.setattr(distributed, "LocalCluster", Cluster)
    monkeypatch.setattr(distributed, "Client", Client)
    before = distributed.Nanny("tcp://127.0.0.1:1")
    profile = before.config["distributed"]["worker"]["profile"]["enabled"]
    with batch_executor(cluster="local:2") as executor:
        assert executor.cluster.options["n_workers"] == 2 and executor.cluster.options["processes"] is True
        nanny = distributed.Nanny("tcp://127.0.0.1:1")  # as a restarting nanny reads it
        assert "MALLOC_TRIM_THRESHOLD_" not in nanny.pre_spawn_env
        assert nanny.config["distributed"]["worker"]["profile"]["enabled"] is False
    assert closed == ["client", "cluster"]
    after = distributed.Nanny("tcp://127.0.0.1:1")
    assert after.pre_spawn_env == before.pre_spawn_env
    assert after.config["distributed"]["worker"]["profile"]["enabled"] == profile


def test_chunk_sizer_targets_half_a_second():
    sizer = ChunkSizer(total=2000, workers=2)
    assert sizer.size() == 1  # nothing measured yet
    sizer.observe([0.02] * 5)
    assert sizer.size() == 25  # 0.5 s of 20 ms runs
    sizer.observe([0.0001] * 100)
    assert sizer.size() == 250  # capped: at least 4 chunks per worker
    with pytest.raises(EtzdError, match="chunk"):
        ChunkSizer(10, 2, fixed=0)


# ---------------------------------------------------------------------------- a worker killed


def test_dask_worker_lost_mid_study(cluster, client, reference, tmp_path):
    victim = next(iter(cluster.workers.values()))

    def lose(n):
        if n == 3:  # the worker goes away abruptly, its chunks with it
            cluster.loop.add_callback(victim.close, executor_wait=False)

    executor = Wrapper(client.get_executor(), lose)
    runner = Runner(tmp_path / "runs", executor=executor, progress=False, chunk=1)
    table = Study(_specs(), seeds=None).run_on(runner)
    assert victim.status.name in ("closing", "closed")
    assert runner.simulated == 12 and len(list((tmp_path / "runs").glob("*.json"))) == 12
    assert len({r["lambda"] for r in table.rows}) == 6 and len(table.rows) == 12
    assert table.to_csv(tmp_path / "t.csv").read_bytes() == reference.csv.read_bytes()
