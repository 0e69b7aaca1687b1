"""Wall time of one 8-s run (16 000 samples) as a user calls it, and the loop against a numpy loop.

Run: ``python benchmarks/bench_simulate.py`` (after ``pip install .``).  Prints medians; asserts nothing.

* ``fresh task``: ``etzd.simulate(platform, etzd.tasks.rhomboid(), etzd.ETZD(50, 15), plant=...)``
  with a new task object every call (what a user's script does): sampling the path, its
  workspace check (skipped when the same path was checked before), the loop and the result;
* ``same task, no check``: one task object, ``check_task=False``: the loop and the result;
* ``check``: the workspace check of the path alone (numpy);
* the ratio to the simplest per-sample numpy loop (tests/_reference.py), measured in the same run;
* the first call in a fresh process (numba cache load or compilation) and ``etzd run`` end to end;
* a cold ``etzd run --task rhomboid --controller etzd --gamma 15 --lambda 50 --json`` (each plant) into
  an empty numba cache: the process's CPU time, numba's compile CPU time and the kernels that take
  most of it (each kernel's own time, without the kernels it calls; from numba's compile events).
* with MuJoCo installed, one 8 s ETZD run on the ``"mujoco"`` plant, CPU per run: the compiled loop
  (``mj_step`` called from the plant's compiled kernel, the default) and the Python path
  (``compiled=False``), and the cold ``etzd run --plant mujoco``;
* the warm run's parts, CPU time (user + sys of this process) per run: what a batch worker and the
  store do for one noisy 8 s run of ``paper-mechanism`` (the configuration from its dictionary, the
  plan with the sensor's draws, the loop and its result, the metrics, the record and its file).
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import numpy as np  # noqa: E402

import etzd  # noqa: E402
from _reference import reference_simulate  # noqa: E402

TARGETS = {"legs": 20.0, "pose": 10.0}


def median_ms(fn, repeats: int, clock=time.perf_counter) -> float:
    """Median time of ``fn`` on ``clock`` (default: wall), ms."""
    times = []
    for _ in range(repeats):
        start = clock()
        fn()
        times.append(clock() - start)
    return 1e3 * statistics.median(times)


def first_call_seconds(cold: bool) -> float:
    """Import + first run in a fresh process; ``cold`` compiles everything into an empty numba cache."""
    env = dict(os.environ)
    if cold:
        env["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="etzd-numba-")
    code = (
        "import time; t = time.perf_counter(); import etzd; "
        "etzd.simulate(etzd.StewartPlatform.default(), 'rhomboid', etzd.ETZD(50, 15)); "
        "print(time.perf_counter() - t)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    return float(proc.stdout)


def cli_seconds() -> float:
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "etzd", "run", "--task", "rhomboid", "--gamma", "15", "--lambda", "50", "--json"],
        capture_output=True,
        check=True,
    )
    return time.perf_counter() - start


_COMPILE_EVENTS = """
import json, runpy, sys, time
from numba.core import event
stack, own = [], {}
class Listener(event.Listener):
    def on_start(self, ev):
        stack.append([time.process_time(), 0.0])
    def on_end(self, ev):
        start, inner = stack.pop()
        spent = time.process_time() - start
        name = ev.data["dispatcher"].py_func.__qualname__
        own[name] = own.get(name, 0.0) + spent - inner
        if stack:
            stack[-1][1] += spent
event.register("numba:compile", Listener())
sys.argv = ["etzd", *sys.argv[1:]]
try:
    runpy.run_module("etzd", run_name="__main__")
except SystemExit:
    pass
sys.stderr.write(json.dumps(own) + "\\n")
"""


def cold_run_compile(plant: str) -> tuple[float, float, list[tuple[str, float]]]:
    """A cold ``etzd run`` of ``plant`` in a fresh process: its CPU s, numba's compile CPU s, the top kernels."""
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="etzd-numba-"))
    args = ["run", "--task", "rhomboid", "--controller", "etzd", "--gamma", "15", "--lambda", "50", "--json"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run(
        [sys.executable, "-c", _COMPILE_EVENTS, *args, "--plant", plant], capture_output=True, text=True, env=env
    )
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    own = json.loads(proc.stderr.strip().splitlines()[-1])
    return cpu, sum(own.values()), sorted(own.items(), key=lambda item: -item[1])[:6]


def cpu_ms(fn, repeats: int) -> float:
    """Median CPU time (user + sys of this process) of ``fn``, ms."""
    return median_ms(fn, repeats, time.process_time)


def warm_parts(repeats: int = 30) -> None:
    """CPU per part of one noisy 8 s run as a batch computes and stores it (numba cache warm)."""
    from etzd.batch.store import RunStore, make_record
    from etzd.batch.worker import run_record
    from etzd.simulate import run_plan

    sensor = etzd.Sensor(1e-5, 1e-5, "difference", 0)
    config = etzd.RunConfig(
        task="rhomboid", controller="etzd", gamma=15.0, lam=50.0, plant="pose", jacobian="paper",
        actuator="ideal", duration=8.0, sensor=sensor,
    )  # fmt: skip
    spec = config.to_dict()
    record, _ = run_record(etzd.RunConfig.from_dict(spec), False)
    plan = config.plan()
    result = run_plan(plan)

    def metrics():
        result.__dict__.pop("metrics", None)
        result.__dict__.pop("error", None)
        return result.metrics

    with tempfile.TemporaryDirectory(prefix="etzd-bench-") as folder:
        store = RunStore(folder)
        parts = {
            "configuration from its dictionary": lambda: etzd.RunConfig.from_dict(spec),
            "plan (path, sensor draws)": config.plan,
            "loop and result (run_plan)": lambda: run_plan(plan),
            "error and metrics": metrics,
            "worker's whole run (run_record)": lambda: run_record(etzd.RunConfig.from_dict(spec), False),
            "record (make_record)": lambda: make_record(config, record),
            "record and its file (make_record, save)": lambda: store.save(make_record(config, record), None),
        }
        print(f"  warm run's parts, CPU per run (median of {repeats}), noisy paper-mechanism run of 8 s:")
        for name, fn in parts.items():
            print(f"    {name:<36} {cpu_ms(fn, repeats):7.3f} ms")


def mujoco_runs(platform, repeats: int = 5) -> None:
    """CPU of one 8 s MuJoCo run, compiled and through the Python path, and a cold ``etzd run`` of it."""
    try:
        import mujoco  # noqa: F401
    except ModuleNotFoundError:
        print("  mujoco plant: MuJoCo not installed")
        return
    for compiled, label in ((None, "compiled loop"), (False, "Python path (compiled=False)")):
        run = lambda c=compiled: etzd.simulate(platform, "rhomboid", etzd.ETZD(50, 15), plant="mujoco", compiled=c)  # noqa: E731
        run()
        print(f"  ETZD plant mujoco, {label:<28} {cpu_ms(run, repeats):6.1f} ms CPU per run")
    cpu, compiled, top = cold_run_compile("mujoco")
    kernels = ", ".join(f"{name} {seconds:.2f}" for name, seconds in top)
    print(f"  cold etzd run --plant mujoco: {cpu:.2f} s CPU, numba compiling {compiled:.2f} s CPU")
    print(f"    most of it (s CPU, each kernel's own): {kernels}")


def main() -> None:
    platform = etzd.StewartPlatform.default()
    task = etzd.tasks.get("rhomboid")
    t = np.arange(16000) * 5e-4
    pose_d, twist_d = task.sample(t)
    print(f"etzd {etzd.__version__}: one 8 s run, 16 000 samples, rhomboid; medians")
    print(f"  first call, empty numba cache (compiles):  {first_call_seconds(True):.2f} s  (target <= 10 s)")
    print(f"  first call, warm numba cache (loads):      {first_call_seconds(False):.2f} s")
    for plant in ("legs", "pose"):
        cpu, compiled, top = cold_run_compile(plant)
        kernels = ", ".join(f"{name} {seconds:.2f}" for name, seconds in top)
        print(f"  cold etzd run --plant {plant}: {cpu:.2f} s CPU, numba compiling {compiled:.2f} s CPU (target <= 6 s)")
        print(f"    most of it (s CPU, each kernel's own): {kernels}")
    platform.check_path(pose_d, twist_d, t)
    check = median_ms(lambda: platform.check_path(pose_d, twist_d, t), 15)
    print(f"  workspace check of the path (16 000 poses): {check:6.2f} ms")
    for plant in ("pose", "legs"):
        for make in (lambda: etzd.ZD(50), lambda: etzd.ETZD(50, 15)):
            name = make().name
            etzd.simulate(platform, task, make(), plant=plant)
            fresh = median_ms(lambda m=make, p=plant: etzd.simulate(platform, etzd.tasks.rhomboid(), m(), plant=p), 15)
            same = median_ms(lambda m=make, p=plant: etzd.simulate(platform, task, m(), plant=p, check_task=False), 15)
            print(
                f"  {name:<4} plant {plant:<4} fresh task {fresh:6.1f} ms (target <= {TARGETS[plant]:.0f} ms), "
                f"same task, no check {same:6.1f} ms"
            )
    for plant in ("pose", "legs"):
        compiled = median_ms(
            lambda p=plant: etzd.simulate(platform, etzd.tasks.rhomboid(), etzd.ETZD(50, 15), plant=p), 15
        )
        slow = median_ms(lambda p=plant: reference_simulate(platform, task, etzd.ETZD(50, 15), plant=p), 1)
        print(f"  ETZD plant {plant:<4} per-sample numpy loop {slow:8.0f} ms   ratio {slow / compiled:6.0f}x")
    mujoco_runs(platform)
    print(f"  etzd run end to end (warm cache): {cli_seconds():.2f} s  (target <= 3 s)")
    warm_parts()


if __name__ == "__main__":
    main()
