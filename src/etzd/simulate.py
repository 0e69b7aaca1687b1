"""The sampled-data simulation loop (DESIGN.md, "The sampled-data loop").

There is one loop, :func:`_loop`.  Triggers and plants are first-class
function arguments; when they are all numba functions the loop runs
compiled (and cached on disk), otherwise its Python definition
(``_loop.py_func``) runs the very same steps, slower.
"""

from __future__ import annotations

import math

import numpy as np

from ._core import kinematics as K
from ._core import layout as L
from ._core.jit import HAVE_NUMBA, LOOP_SIG, njit
from ._validate import positive_number
from .controllers import Controller
from .errors import EtzdError, SimulationError, SingularityError, TaskError, UnreachablePoseError
from .geometry import StewartPlatform
from .kinematics import JACOBIAN_KINDS, as_batch
from .plants import (
    STATUS_MESSAGES,
    STATUS_NONFINITE,
    STATUS_OK,
    STATUS_STROKE,
    STATUS_TRIGGER,
    WORK_SHAPE,
    Plant,
    get_plant,
)
from .results import SimulationResult
from .sensors import Sensor

__all__ = ["simulate"]


@njit(LOOP_SIG)
def _loop(
    trigger,
    advance,
    model,
    trigger_params,
    trigger_state,
    pose_d,
    twist_d,
    noise,
    fd_twist,
    lam,
    tau,
    pose0,
    lengths0,
    pose_actual,
    pose_measured,
    u_out,
    updated,
    J_out,
    lengths_out,
    status,
):
    """Run the loop; return the number of complete rows, with ``status = [code, step]``.

    At sample ``k``: measure pose (+ noise) and twist (held input, or backward
    difference), form ``e``, ``e_dot``, evaluate the trigger ``J``; recompute
    ``u = A(r_m) (r_d_dot + lambda e)`` if ``k == 0`` or ``J > 0``, else hold;
    then advance the plant over ``[t_k, t_k + tau)``.
    """
    n = pose_d.shape[0]
    work = np.zeros(WORK_SHAPE)
    R = np.empty((3, 3))
    lv = np.empty((6, 3))
    lens_m = np.empty(6)
    A = np.empty((6, 6))
    pose = pose0.copy()
    lengths = lengths0.copy()
    u = np.zeros(6)
    meas = np.empty(6)
    prev = np.empty(6)
    twist = np.zeros(6)
    plant_twist = np.zeros(6)  # the held input's twist at the current state: zero before the first update
    e = np.empty(6)
    e_dot = np.empty(6)
    v = np.empty(6)
    kind = int(model[L.OFF_KIND])
    for k in range(n):
        for i in range(6):
            pose_actual[k, i] = pose[i]
            lengths_out[k, i] = lengths[i]
            meas[i] = pose[i] + noise[k, i]
            pose_measured[k, i] = meas[i]
        if fd_twist:
            for i in range(6):
                twist[i] = (meas[i] - prev[i]) / tau if k > 0 else 0.0
        else:
            for i in range(6):
                twist[i] = plant_twist[i]
        for i in range(6):
            e[i] = pose_d[k, i] - meas[i]
            e_dot[i] = twist_d[k, i] - twist[i]
            prev[i] = meas[i]
        J = trigger(trigger_params, trigger_state, k, e, e_dot)
        J_out[k] = J
        if not math.isfinite(J):
            status[0] = STATUS_TRIGGER
            status[1] = k
            return k
        if k == 0 or J > 0.0:
            K.legs_into(model, meas, R, lv, lens_m, A, kind)
            for i in range(6):
                v[i] = twist_d[k, i] + lam * e[i]
            for i in range(6):
                s = 0.0
                for j in range(6):
                    s += A[i, j] * v[j]
                u[i] = s
            updated[k] = True
        else:
            updated[k] = False
        for i in range(6):
            u_out[k, i] = u[i]
            if not math.isfinite(u[i]):
                status[0] = STATUS_NONFINITE
                status[1] = k
                return k
        code = advance(model, pose, lengths, u, tau, plant_twist, work)
        if code != 0:
            status[0] = code
            status[1] = k
            return k + 1
    status[0] = 0
    status[1] = n
    return n


def _sample_task(task, tau: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) * tau
    pose_d, twist_d = task.sample(t)
    pose_d = np.ascontiguousarray(pose_d, dtype=float)
    twist_d = np.ascontiguousarray(twist_d, dtype=float)
    pose_d.setflags(write=False)
    twist_d.setflags(write=False)
    return pose_d, twist_d


def _check_task_poses(platform: StewartPlatform, task, pose_d: np.ndarray, tau: float) -> None:
    """Check every desired pose against the stroke and the singularity limit, naming the first bad time."""
    lengths = platform.leg_lengths(pose_d)
    bad = (lengths < platform.min_leg_length) | (lengths > platform.max_leg_length)
    if np.any(bad):
        k, i = (int(v) for v in np.argwhere(bad)[0])
        raise UnreachablePoseError(
            f"task {task.name!r} at t = {k * tau:.6g} s (sample {k}): leg {i + 1} needs length "
            f"{lengths[k, i]:.6f} m, outside its stroke [{platform.min_leg_length[i]:.6f}, "
            f"{platform.max_leg_length[i]:.6f}] m"
        )
    A = platform.jacobian(pose_d, "exact")
    eig = np.linalg.eigvalsh(np.swapaxes(A, -1, -2) @ A)  # cond = sqrt of A^T A's, faster than an SVD each
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(eig[:, 0] > 0, np.sqrt(eig[:, -1] / eig[:, 0]), np.inf)
    over = np.flatnonzero(~(cond <= platform.max_condition) | (np.abs(np.cos(pose_d[:, 4])) < 1e-6))
    if over.size:
        k = int(over[0])
        raise SingularityError(
            f"task {task.name!r} at t = {k * tau:.6g} s (sample {k}): Jacobian condition number "
            f"{cond[k]:.4g} exceeds the limit {platform.max_condition:.4g}"
        )


# Sweeps simulate one task thousands of times: its samples and its workspace check are kept per task
# *object* (identity, not equality: two user tasks may share a name), for the last few setups.
_task_cache: dict = {}


def _task_arrays(platform: StewartPlatform, task, tau: float, n: int, check: bool):
    """Sample the task at ``t_k`` and check it against the platform, once per (task, tau, N, platform)."""
    key = (id(task), tau, n)
    entry = _task_cache.get(key)
    if entry is None or entry["task"] is not task:
        if len(_task_cache) >= 16:
            _task_cache.clear()
        entry = {"task": task, "arrays": _sample_task(task, tau, n), "checked": set()}
        _task_cache[key] = entry
    pose_d, twist_d = entry["arrays"]
    platform_key = (platform.model.tobytes(), platform.max_condition)
    if check and platform_key not in entry["checked"]:
        _check_task_poses(platform, task, pose_d, tau)
        entry["checked"].add(platform_key)
    return pose_d, twist_d


def _initial_pose(platform: StewartPlatform, initial_pose) -> np.ndarray:
    if initial_pose is None:
        return np.zeros(6)
    flat, batch = as_batch(initial_pose, 6, "initial_pose")
    if batch != ():
        raise EtzdError(f"initial_pose: expected shape (6,), got {batch + (6,)}")
    pose0 = flat[0].copy()
    try:
        platform.check_pose(pose0)
    except (UnreachablePoseError, SingularityError) as exc:
        raise type(exc)(f"initial_pose: {exc}") from None
    return pose0


def _resolve_task(task):
    if isinstance(task, str):
        from . import tasks

        return tasks.get(task)
    if not hasattr(task, "sample") or not hasattr(task, "name"):
        raise TaskError(f"task: expected an etzd task or a task name, got {task!r}")
    return task


def simulate(
    platform: StewartPlatform,
    task,
    controller: Controller,
    tau: float = 5e-4,
    duration: float | None = None,
    plant: str | Plant = "legs",
    jacobian: str = "exact",
    initial_pose=None,
    sensor: Sensor | None = None,
    rng: np.random.Generator | None = None,
    check_task: bool = True,
    compiled: bool | None = None,
) -> SimulationResult:
    """Simulate the sampled-data control loop of DESIGN.md.

    Parameters
    ----------
    platform : StewartPlatform
    task : Task or str
        Desired trajectory (``etzd.tasks``), or a registered task's name.
    controller : Controller
        :class:`etzd.ZD`, :class:`etzd.ETZD`, or a controller with a custom trigger.
    tau : float
        Control period, s (the paper: 5e-4).
    duration : float, optional
        Simulated time, s; the task's duration (8 s) by default.  ``N = round(duration / tau)``.
    plant : {"legs", "pose"} or Plant
        ``"pose"``: the paper's model; ``"legs"``: legs integrated, pose by forward kinematics.
    jacobian : {"exact", "paper"}
        Jacobian of the controller (and of the ``"pose"`` plant).
    initial_pose : array_like (6,), optional
        True pose at ``t = 0``; the home pose (the path's start) by default.
    sensor : Sensor, optional
        Measurement model; ideal when omitted.
    rng : numpy.random.Generator, optional
        Source of the sensor noise; ``default_rng(sensor.seed)`` when omitted.
    check_task : bool
        Check every desired pose against the stroke and the singularity limit first.
    compiled : bool, optional
        Force (True) or refuse (False) the compiled loop; by default compiled
        whenever the trigger and the plant are numba functions.

    Returns
    -------
    SimulationResult

    Raises
    ------
    EtzdError
        On bad arguments (one line, naming the argument).
    TaskError, UnreachablePoseError, SingularityError
        When the task leaves the workspace (naming the time) -- before simulating.
    SimulationError
        When the run fails part-way (naming the step); ``exc.result`` holds the rows before it.
    """
    if not isinstance(platform, StewartPlatform):
        raise EtzdError(f"platform: expected a StewartPlatform, got {type(platform).__name__}")
    if not isinstance(controller, Controller):
        raise EtzdError(f"controller: expected an etzd controller (ZD, ETZD, ...), got {controller!r}")
    task = _resolve_task(task)
    tau = positive_number("tau", tau)
    duration = positive_number("duration", task.duration if duration is None else duration)
    if tau * controller.lam >= 2.0:
        raise EtzdError(
            f"tau * lambda = {tau * controller.lam:g} >= 2: the sampled ZD loop e_(k+1) = (1 - tau lambda) e_k "
            f"is unstable; lower lambda below {2.0 / tau:g} or the control period"
        )
    n = int(round(duration / tau))
    if n < 1:
        raise EtzdError(f"duration {duration:g} s is shorter than one control period {tau:g} s")
    if jacobian not in JACOBIAN_KINDS:
        raise EtzdError(f"jacobian: expected one of {sorted(JACOBIAN_KINDS)}, got {jacobian!r}")
    plant = get_plant(plant)
    if sensor is not None and not isinstance(sensor, Sensor):
        raise EtzdError(f"sensor: expected an etzd Sensor or None, got {sensor!r}")
    pose0 = _initial_pose(platform, initial_pose)
    pose_d, twist_d = _task_arrays(platform, task, tau, n, check_task)

    model = platform.model.copy()
    model[L.OFF_KIND] = JACOBIAN_KINDS[jacobian]
    noise = np.zeros((n, 6)) if sensor is None else sensor.noise(n, rng)
    fd_twist = sensor is not None and sensor.twist == "difference"
    controller.reset()
    out = dict(
        pose_actual=np.zeros((n, 6)),
        pose_measured=np.zeros((n, 6)),
        u=np.zeros((n, 6)),
        updated=np.zeros(n, dtype=np.bool_),
        J=np.zeros(n),
        leg_lengths=np.zeros((n, 6)),
    )
    status = np.zeros(2, dtype=np.int64)
    trigger = controller.trigger
    can_compile = HAVE_NUMBA and trigger.compiled and hasattr(plant.advance, "signatures")
    if compiled and not can_compile:
        raise EtzdError("compiled=True needs numba and a trigger and plant compiled with the etzd signatures")
    use_compiled = can_compile if compiled is None else compiled
    loop = _loop if use_compiled else _loop.py_func
    rows = loop(
        trigger.kernel_function,
        plant.advance,
        model,
        np.ascontiguousarray(trigger.params, float),
        controller.state,
        pose_d,
        twist_d,
        noise,
        fd_twist,
        controller.lam,
        tau,
        pose0,
        platform.leg_lengths(pose0),
        out["pose_actual"],
        out["pose_measured"],
        out["u"],
        out["updated"],
        out["J"],
        out["leg_lengths"],
        status,
    )
    params = _run_params(task, controller, plant, jacobian, tau, duration, n, pose0, sensor, platform)
    result = SimulationResult(
        t=np.arange(rows) * tau,
        pose_desired=pose_d[:rows],
        twist_desired=twist_d[:rows],
        tau=tau,
        params=params,
        **{key: arr[:rows] for key, arr in out.items()},
    )
    if int(status[0]) != STATUS_OK:
        step = int(status[1])
        raise SimulationError(
            f"simulation stopped at step {step} (t = {step * tau:.6g} s): {STATUS_MESSAGES[int(status[0])]}"
            f"{_leg_detail(platform, result, int(status[0]))}; {rows} samples kept in exc.result",
            result=result,
            step=step,
        )
    return result


def _run_params(task, controller, plant, jacobian, tau, duration, n, pose0, sensor, platform) -> dict:
    """Everything that defines a run, JSON-able (``SimulationResult.params``)."""
    return {
        "task": task.name,
        "controller": controller.name,
        **{k: v for k, v in controller.as_dict().items() if k != "controller"},
        "label": controller.label,
        "plant": plant.name,
        "jacobian": jacobian,
        "tau": tau,
        "duration": duration,
        "samples": n,
        "initial_pose": pose0.tolist(),
        "sensor": None if sensor is None else sensor.as_dict(),
        "platform": platform.name,
    }


def _leg_detail(platform: StewartPlatform, result: SimulationResult, code: int) -> str:
    """For a stroke exit: which leg, from the last row's lengths and the input held over that period."""
    if code != STATUS_STROKE or len(result) == 0:
        return ""
    lengths = result.leg_lengths[-1] + result.tau * result.u[-1]
    low, high = platform.min_leg_length, platform.max_leg_length
    out = np.flatnonzero((lengths < low) | (lengths > high))
    if out.size == 0:
        return ""
    i = int(out[0])
    return f" (leg {i + 1} reaches {lengths[i]:.6f} m, stroke [{low[i]:.6f}, {high[i]:.6f}] m)"
