"""Simulate the sampled-data control loop (docs/design.md, "The sampled-data loop").

There is one loop, ``etzd._core.loop.run_loop``, in three stages: the trigger (a
:class:`etzd.Trigger` of the controller), the actuator (:mod:`etzd.actuators`) and the plant
(:mod:`etzd.plants`), with an optional estimator (:class:`etzd.Estimator`) before the trigger.
When all of them are numba functions the loop runs compiled (and cached on disk) -- also for a plant
with Python state that offers its period as a numba kernel (``PythonPlant.compiled_step``: the MuJoCo
plant calls ``mj_step`` from one); when the plant is plain Python (a physics engine stepped from
Python) the loop's Python definition runs with the compiled control step; otherwise everything runs
uncompiled -- the very same steps, slower.
"""

from __future__ import annotations

import numpy as np

from . import defaults
from ._core import layout as L
from ._core.jit import ensure_compiled
from ._core.loop import run_loop
from .actuators import Actuator
from .controllers import Controller
from .errors import EtzdError, SimulationError
from .estimators import Estimator
from .geometry import StewartPlatform
from .plan import TRIGGER_INPUTS, RunPlan, plan_run
from .plants import Plant
from .results import SimulationResult
from .sensors import Sensor

__all__ = ["simulate", "run_plan", "TRIGGER_INPUTS"]


def _stage(compiled_ok: bool, compiled: bool | None) -> bool:
    if compiled and not compiled_ok:
        raise EtzdError("compiled=True needs numba and a trigger, actuator and plant compiled with the etzd signatures")
    return compiled_ok if compiled is None else compiled


def simulate(
    platform: StewartPlatform,
    task,
    controller: Controller,
    tau: float = defaults.TAU,
    duration: float | None = None,
    plant: str | Plant = defaults.PLANT,
    jacobian: str = defaults.JACOBIAN,
    initial_pose=None,
    sensor: Sensor | None = None,
    rng: np.random.Generator | None = None,
    check_task: bool = True,
    compiled: bool | None = None,
    actuator: str | Actuator | None = defaults.ACTUATOR,
    trigger_input: str = "held",
    estimator: str | Estimator | None = None,
    integral_gain: float = 0.0,
    plant_platform: StewartPlatform | None = None,
) -> SimulationResult:
    """Simulate the sampled-data control loop of docs/design.md.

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
        Check every desired pose against the stroke, the singularity limit and the leg speed
        limit first.
    compiled : bool, optional
        Force (True) or refuse (False) the compiled loop; by default compiled whenever the
        trigger, the actuator and the plant are numba functions (a plant with Python state counts
        when it offers its step as one, :meth:`etzd.stages.PythonPlant.compiled_step`, as the
        ``"mujoco"`` plant does; ``False`` then steps it from Python).
    actuator : {"zoh", "ideal", "foh", "feedforward"} or Actuator
        What the legs do with the transmitted command (:mod:`etzd.actuators`): ``"zoh"`` holds
        it within the platform's speed and stroke limits (the default), ``"ideal"`` holds it
        unlimited, ``"foh"`` extrapolates it, ``"feedforward"`` adds it (as a correction) to the
        path's preloaded leg velocities; a :class:`etzd.Hold` object sets the channel (delay, loss).
        Its ``params`` get the desired path.
    trigger_input : {"held", "new"}
        Which input the trigger's ``e_dot`` belongs to: ``"held"``, the one the legs are
        following (docs/design.md, step 1; the measured twist); ``"new"``, the command the law has
        just computed at this sample, through the law's model (``A^-1 u_new = r_d_dot +
        lambda e``, so ``e_dot = -lambda e`` and ETZD's ``J = (gamma / 2 - lambda) |e|^2``).
        ``"new"`` computes the law at every sample.
    estimator : {"none", "kalman", "kalman-startup"} or Estimator, optional
        What the law and the trigger see of the pose (:class:`etzd.Estimator`); None: the
        measurement (``"none"``, the plain run bit for bit).
    integral_gain : float
        ``lambda_I``, 1/s^2: the integration-enhanced law ``u = A (r_d_dot + lambda e + lambda_I z)``,
        ``z_k = z_(k-1) + tau e_k``, held while the last period saturated a leg speed or stopped a
        leg at its stroke (anti-windup).  0: the plain law (eq. 2).  The sampled error recursion
        is stable for ``tau^2 lambda_I + 2 tau lambda < 4`` (refused otherwise).
    plant_platform : StewartPlatform, optional
        The real geometry the plant moves (a calibration error,
        :func:`etzd.perturbed_platform`); the law, the feed-forward and the estimator use
        ``platform``.  None: ``platform``.

    Returns
    -------
    SimulationResult

    Raises
    ------
    EtzdError
        On bad arguments (one line, naming the argument).
    TaskError, UnreachablePoseError, SingularityError, LegSpeedError
        When the task leaves the workspace or needs more than the legs' speed limit (naming the
        time and the leg) -- before simulating.
    SimulationError
        When the run fails part-way (naming the step); ``exc.result`` holds the rows before it.
    """
    plan = plan_run(platform, task, controller, tau, duration, plant, jacobian, initial_pose, sensor, rng, check_task,
                    actuator, trigger_input, estimator, integral_gain, plant_platform)  # fmt: skip
    return run_plan(plan, compiled)


def run_plan(plan: RunPlan, compiled: bool | None = None) -> SimulationResult:
    """Run a validated plan (:func:`etzd.plan_run`) in the one sampled-data loop.

    Parameters
    ----------
    plan : RunPlan
        The run; its controller's memory is reset first, so a plan runs again the same.
    compiled : bool, optional
        As in :func:`etzd.simulate`.

    Returns
    -------
    SimulationResult

    Raises
    ------
    EtzdError
        ``compiled=True`` where a stage is not compiled.
    SimulationError
        When the run fails part-way (naming the step); ``exc.result`` holds the rows before it.
    """
    if not isinstance(plan, RunPlan):
        raise EtzdError(f"plan: expected an etzd RunPlan (etzd.plan_run), got {type(plan).__name__}")
    plant = plan.plant
    compilable = plan.compilable
    if plant.start is None:
        plant_params, plant_state, out0 = plant.init(plan.plant_platform, plan.initial_pose, plan.kind)
        advance, instance = plant.advance, None
    else:  # a plant with Python state: one instance for this run
        instance = plant.start(plan.plant_platform, plan.initial_pose, plan.kind)
        plant_params, plant_state, out0 = np.zeros(1), np.zeros(1), np.zeros(L.OUT_SIZE)
        instance.output(out0)
        advance = instance.advance
    try:
        if instance is not None and compiled is not False and plan.control_compilable:
            kernel = _compiled_step(instance, plan.tau)  # the run then takes the compiled loop
            if kernel is not None:
                advance, plant_params, plant_state = kernel
                compilable = True
        return _run(plan, compiled, compilable, advance, plant_params, plant_state, out0)
    finally:
        if instance is not None:
            instance.close()


def _compiled_step(instance, tau: float) -> tuple | None:
    """A Python plant's period as a numba kernel (``PythonPlant.compiled_step``), checked; or None."""
    kernel = instance.compiled_step(tau)
    if kernel is None:
        return None
    if not (isinstance(kernel, tuple) and len(kernel) == 3 and hasattr(kernel[0], "signatures")):
        raise EtzdError(f"{type(instance).__name__}.compiled_step: expected (numba kernel, params, state) or None")
    return kernel


def _run(plan: RunPlan, compiled, compilable, advance, plant_params, plant_state, out0) -> SimulationResult:
    controller, actuator, estimator = plan.controller, plan.actuator, plan.estimator
    trigger = controller.trigger
    platform, tau, n = plan.platform, plan.tau, plan.samples
    pose_d, twist_d = plan.pose_desired, plan.twist_desired
    controller.reset()
    # not zeroed: the loop writes every column of each row it completes, and only those rows are read
    rec = np.empty((n, L.REC_SIZE))
    flags = np.empty(n, dtype=np.int64)
    status = np.zeros(2, dtype=np.int64)

    use_compiled = _stage(compilable, compiled)
    kernels = (trigger.kernel_function, actuator.kernel_function, advance, estimator.kernel)
    if use_compiled:
        stages = tuple(ensure_compiled(f) for f in kernels)
        loop = ensure_compiled(run_loop)
    else:
        stages = kernels
        loop = run_loop.py_func
    stage_data = (
        np.ascontiguousarray(trigger.params, float),
        controller.state,
        np.ascontiguousarray(actuator.params(platform, tau, pose_d, twist_d), float),
        actuator.new_state(),
        np.ascontiguousarray(plant_params, float),
        np.ascontiguousarray(plant_state, float),
        plan.estimator_params(),
        estimator.new_state(),
    )
    params = plan.params()
    try:
        rows = loop(*plan.loop_arguments(stages, stage_data, out0, (rec, flags, status)))
    except Exception as exc:  # raised by a stage (a user's trigger, actuator or plant): typed, samples kept
        rows = int(status[1])
        partial = SimulationResult.from_record(rec[:rows], flags[:rows], pose_d[:rows], twist_d[:rows], tau, params)
        partial.platform = platform
        message = str(exc).splitlines()[0] if str(exc) else ""
        raise SimulationError(
            f"simulation stopped at step {rows} (t = {rows * tau:.6g} s): a stage raised {type(exc).__name__}"
            f"{': ' + message if message else ''}; {rows} samples kept in exc.result",
            result=partial,
            step=rows,
        ) from exc
    result = SimulationResult.from_record(rec[:rows], flags[:rows], pose_d[:rows], twist_d[:rows], tau, params)
    result.platform = platform
    if int(status[0]) != L.STATUS_OK:
        step_k = int(status[1])
        code = int(status[0])
        raise SimulationError(
            f"simulation stopped at step {step_k} (t = {step_k * tau:.6g} s): {_status_text(code)}"
            f"{_leg_detail(platform, result, code)}; {rows} samples kept in exc.result",
            result=result,
            step=step_k,
        )
    return result


def _status_text(code: int) -> str:
    return L.STATUS_MESSAGES.get(code, f"status {code}, which no stage registered")


def _leg_detail(platform: StewartPlatform, result: SimulationResult, code: int) -> str:
    """For a stroke exit: which leg, from the last row's lengths and the input held over that period."""
    if code != L.STATUS_STROKE or len(result) == 0:
        return ""
    lengths = result.leg_lengths[-1] + result.tau * result.u_applied[-1]
    low, high = platform.min_leg_length, platform.max_leg_length
    out = np.flatnonzero((lengths < low) | (lengths > high))
    if out.size == 0:
        return ""
    i = int(out[0])
    return f" (leg {i + 1} reaches {lengths[i]:.6f} m, stroke [{low[i]:.6f}, {high[i]:.6f}] m)"
