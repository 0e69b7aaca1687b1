"""Faults: an ``etzd sweep`` killed (SIGINT, SIGTERM, SIGKILL) at seeded random moments, then
resumed, writes the very CSV of an uninterrupted sweep and leaves no process behind; a stored run that
was damaged on disk is detected, named on stderr and recomputed."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import etzd
from _fuzz_kinds import covered
from etzd import RunConfig
from etzd.batch import Runner
from etzd.batch.store import RunStore, StoredRunError
from etzd.cli import main

#: the folder the tested etzd is imported from: the sweeps' processes import that same package, and
#: load its kernels from the same numba cache as this process
PACKAGE_ROOT = Path(etzd.__file__).resolve().parents[1]
#: with pytest -n: one worker, so that the module's fixtures (two sweeps) are computed once
pytestmark = pytest.mark.xdist_group("faults")
#: 120 runs of 0.4 s (2 x 10^4 samples each), two local workers: about 3 s of runs after 1.3 s of
#: start-up (warm numba cache), then about 1.3 s of plotting -- long enough that the pool is still
#: computing when the kill comes (at most KILL_WINDOW_S after the first stored run).
SWEEP = [
    "sweep", "--task", "rhomboid", "--controller", "zd", "--param", "lambda", "--values", "10:1200:10",
    "--duration", "0.4", "--tau", "2e-5", "--workers", "2", "--quiet",
]  # fmt: skip
#: The kill comes this long at most after the first run is stored: while the pool computes.
KILL_WINDOW_S = 0.5
CSV = "sweep_rhomboid_lambda.csv"
WAIT_S = 300  # a hang guard on a whole sweep (the suite may share the cores with its other tests)


def _etzd(args: list[str]) -> subprocess.Popen:
    env = {**os.environ, "PYTHONPATH": str(PACKAGE_ROOT)}
    # SIGINT as a terminal gives it, also when pytest was started in the background (which ignores it)
    return subprocess.Popen([sys.executable, "-m", "etzd", *args], env=env, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)  # fmt: skip


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parents[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {child for child, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> bytes:
    """The CSV of the uninterrupted sweep."""
    out = tmp_path_factory.mktemp("reference")
    proc = _etzd([*SWEEP, "--out", str(out)])
    assert proc.wait(WAIT_S) == 0, proc.stderr.read()
    return (out / CSV).read_bytes()


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=lambda s: s.name)
def test_killed_sweep_resumes_to_the_same_csv(signum, reference, tmp_path):
    out = tmp_path / "sweep"
    proc = _etzd([*SWEEP, "--out", str(out)])
    # some time into the sweep: once the pool has started (a run is stored), then a seeded random delay
    deadline = time.monotonic() + WAIT_S
    while proc.poll() is None and not list(out.glob("runs/*.json")) and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(float(np.random.default_rng(int(signum)).uniform(0.0, KILL_WINDOW_S)))
    workers = _children(proc.pid)
    assert workers, "the pool had ended before the kill: the sweep is too short to test"
    proc.send_signal(signum)
    code = proc.wait(WAIT_S)
    err = proc.stderr.read()
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -9}[signum]
    assert code == expected, (code, err)
    if signum != signal.SIGKILL:
        assert err.splitlines()[-1].endswith("(run again with --resume to continue)"), err
    until = time.monotonic() + 5.0
    while any(_alive(p) for p in workers) and time.monotonic() < until:
        time.sleep(0.05)
    assert not [p for p in workers if _alive(p)], f"workers of the killed sweep survive ({signum.name})"
    resumed = _etzd([*SWEEP, "--out", str(out), "--resume"])
    assert resumed.wait(WAIT_S) == 0, resumed.stderr.read()
    assert (out / CSV).read_bytes() == reference
    assert not list(out.rglob("*.tmp"))
    covered(f"interrupt: {signum.name} during a sweep")


# ------------------------------------------------------------------------------------------ damaged store


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def _edit_json(path: Path, change) -> None:
    record = json.loads(path.read_text())
    change(record)
    path.write_text(json.dumps(record))


def _shorten_arrays(path: Path) -> None:
    with np.load(path) as data:
        arrays = {name: data[name][:100] for name in data.files}
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def _rename_array(path: Path) -> None:
    with np.load(path) as data:
        arrays = {("J2" if name == "J" else name): data[name] for name in data.files}
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def _edit_array(path: Path) -> None:
    with np.load(path) as data:
        arrays = {name: data[name].copy() for name in data.files}
    arrays["pose_actual"][10, 0] += 1e-9
    with open(path, "wb") as handle:
        np.savez(handle, **arrays)


def _flip_checksum(record: dict) -> None:
    record["checksum"] = record["checksum"][::-1]


def _wrong_metric_type(record: dict) -> None:
    record["metrics"] = ["not", "a", "table"]


def _edit_metric(record: dict) -> None:  # a plausible edit: only the checksum tells
    record["metrics"]["update_count"] += 1


def _wrong_key(record: dict) -> None:
    record["key"] = "0" * 20


def _missing_field(record: dict) -> None:
    del record["spec"]


JSON_DAMAGE = {
    "truncated json": _truncate,
    "not json": lambda p: p.write_bytes(b"\x00\x01binary"),
    "flipped checksum": lambda p: _edit_json(p, _flip_checksum),
    "wrong schema: metrics a list": lambda p: _edit_json(p, _wrong_metric_type),
    "wrong schema: missing field": lambda p: _edit_json(p, _missing_field),
    "edited metric": lambda p: _edit_json(p, _edit_metric),
    "wrong key": lambda p: _edit_json(p, _wrong_key),
    "json array": lambda p: p.write_text("[1, 2]"),
}
NPZ_DAMAGE = {
    "truncated npz": _truncate,
    "empty npz": lambda p: p.write_bytes(b""),
    "shortened arrays": _shorten_arrays,
    "renamed array": _rename_array,
    "edited array": _edit_array,
    "missing npz": lambda p: p.unlink(),
}


@pytest.fixture(scope="module")
def sweep_reference(tmp_path_factory):
    """The sweep's arguments, its folder (the CSV, the figures, the store) and its CSV."""
    out = tmp_path_factory.mktemp("store")
    args = ["sweep", "--task", "rhomboid", "--controller", "zd", "--param", "lambda", "--values", "10,20,30"]
    args += ["--duration", "0.2", "--workers", "1", "--quiet", "--formats", "svg"]
    assert main([*args, "--out", str(out)]) == 0
    return args, out, (out / CSV).read_bytes()


@pytest.mark.parametrize("kind", sorted(JSON_DAMAGE))
def test_damaged_record_is_recomputed(kind, sweep_reference, tmp_path, capsys):
    args, reference, csv = sweep_reference
    shutil.copytree(reference, tmp_path, dirs_exist_ok=True)  # what the sweep wrote, as a fresh sweep writes it
    victim = sorted((tmp_path / "runs").glob("*.json"))[1]
    JSON_DAMAGE[kind](victim)
    capsys.readouterr()
    assert main([*args, "--out", str(tmp_path), "--resume"]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "1 stored run(s) did not verify" in err[0] and victim.name in err[0], err
    assert (tmp_path / CSV).read_bytes() == csv
    # recomputed and stored again: a second resume recalls everything, silently
    assert main([*args, "--out", str(tmp_path), "--resume"]) == 0
    assert capsys.readouterr().err == ""
    covered(f"stored run: {kind}")


def _trace_store(folder: Path) -> tuple[Runner, list[RunConfig]]:
    specs = [RunConfig("rhomboid", "zd", lam=lam, duration=0.2) for lam in (10.0, 20.0)]
    return Runner(folder, workers=1, resume=True, progress=False), specs


@pytest.mark.parametrize("kind", sorted(NPZ_DAMAGE))
def test_damaged_arrays_are_recomputed(kind, tmp_path):
    runner, specs = _trace_store(tmp_path)
    fresh = runner.traces(specs)
    victim = RunStore(tmp_path).paths(specs[0].resolved().key())[1]
    NPZ_DAMAGE[kind](victim)
    with pytest.raises(StoredRunError, match=victim.name):
        RunStore(tmp_path).load(specs[0].resolved().key(), arrays=True)
    again, specs = _trace_store(tmp_path)
    traces = again.traces(specs)
    assert again.simulated == 1 and again.recalled == 1
    assert len(again.rejected) == 1 and victim.name in again.rejected[0]
    for old, new in zip(fresh, traces, strict=True):
        assert np.array_equal(old.pose_actual, new.pose_actual) and np.array_equal(old.updated, new.updated)
    covered(f"stored arrays: {kind}")
