"""Simulate the sampled-data control loop (docs/design.md, "The sampled-data loop").

There is one loop, ``etzd._core.loop.run_loop``, in three stages: the trigger (a
:class:`etzd.Trigger` of the controller), the actuator (:mod:`etzd.actuators`) and the plant
(:mod:`etzd.plants`), with an optional estimator (:class:`etzd.Estimator`) before the trigger.
When all of them are numba functions the loop runs compiled (and cached on disk); when the plant
is plain Python (a physics engine stepped from Python) the loop's Python definition runs with
the compiled control step; otherwise everything runs uncompiled -- the very same steps, slower.
"""

from __future__ import annotations

import numpy as np

from . import defaults
from ._core import layout as L
from ._core.jit import HAVE_NUMBA, ensure_compiled
from ._core.loop import run_loop
from ._setup import initial_pose_of, no_noise, resolve_task, run_params, task_arrays
from ._validate import MAX_GAIN, MAX_TIME, non_negative_number, positive_number, sample_count
from .actuators import Actuator, FeedForwardHold, _path_leg_rates, get_actuator
from .controllers import Controller
from .errors import EtzdError, SimulationError
from .estimators import Estimator, get_estimator
from .geometry import StewartPlatform
from .kinematics import JACOBIAN_KINDS
from .plants import Plant, get_plant
from .results import SimulationResult
from .sensors import Sensor

__all__ = ["simulate", "TRIGGER_INPUTS"]

#: What the trigger's ``e_dot`` is computed with (:func:`etzd.simulate`'s ``trigger_input``).
TRIGGER_INPUTS = ("held", "new")
_TWIST_CODES = {"ideal": L.TWIST_IDEAL, "difference": L.TWIST_DIFFERENCE, "filtered": L.TWIST_FILTERED}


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
        trigger, the actuator and the plant are numba functions.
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
    estimator : {"none", "kalman"} or Estimator, optional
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
    if not isinstance(platform, StewartPlatform):
        raise EtzdError(f"platform: expected a StewartPlatform, got {type(platform).__name__}")
    if not isinstance(controller, Controller):
        raise EtzdError(f"controller: expected an etzd controller (ZD, ETZD, ...), got {controller!r}")
    task = resolve_task(task)
    tau = positive_number("tau", tau)
    duration = positive_number("duration", task.duration if duration is None else duration, maximum=MAX_TIME, unit="s")
    if tau * controller.lam >= 2.0:
        raise EtzdError(
            f"tau * lambda = {tau * controller.lam:g} >= 2: the sampled ZD loop e_(k+1) = (1 - tau lambda) e_k "
            f"is unstable; lower lambda below {2.0 / tau:g} or the control period"
        )
    integral_gain = check_integral_gain(tau, controller.lam, integral_gain)
    n = sample_count(duration, tau)
    if n < 1:
        raise EtzdError(f"duration {duration:g} s is shorter than one control period {tau:g} s")
    if jacobian not in JACOBIAN_KINDS:
        raise EtzdError(f"jacobian: expected one of {sorted(JACOBIAN_KINDS)}, got {jacobian!r}")
    kind = JACOBIAN_KINDS[jacobian]
    plant = get_plant(plant)
    actuator = get_actuator(actuator)
    delay = int(getattr(actuator, "delay", 0) or 0)
    if delay > n:
        raise EtzdError(f"delay: {delay} control periods is longer than the run's {n} samples")
    estimator = get_estimator(estimator)
    if plant_platform is None:
        plant_platform = platform
    elif not isinstance(plant_platform, StewartPlatform):
        raise EtzdError(f"plant_platform: expected a StewartPlatform or None, got {type(plant_platform).__name__}")
    if sensor is not None and not isinstance(sensor, Sensor):
        raise EtzdError(f"sensor: expected an etzd Sensor or None, got {sensor!r}")
    if trigger_input not in TRIGGER_INPUTS:
        raise EtzdError(f"trigger_input: expected one of {', '.join(TRIGGER_INPUTS)}, got {trigger_input!r}")
    pose0 = initial_pose_of(platform, initial_pose)
    pose_d, twist_d = task_arrays(platform, task, tau, n, check_task)

    trigger = controller.trigger
    noise = no_noise(n) if sensor is None else sensor.noise(n, rng)
    noise.setflags(write=False)
    options = np.zeros(L.OPT_SIZE, dtype=np.int64)
    options[L.OPT_TWIST] = _TWIST_CODES["ideal" if sensor is None else sensor.twist]
    options[L.OPT_NEEDS_U_NEW] = bool(trigger.needs_command)
    options[L.OPT_TRIGGER_NEW] = trigger_input == "new"
    options[L.OPT_MIN_INTERVAL] = trigger.min_interval
    options[L.OPT_MAX_INTERVAL] = trigger.max_interval
    options[L.OPT_LEG_NOISE] = sensor is not None and sensor.leg_noise
    options[L.OPT_ESTIMATOR] = estimator.active
    law = np.empty(L.LAW_SIZE)
    law[L.LAW_LAMBDA], law[L.LAW_KIND], law[L.LAW_TAU] = controller.lam, kind, tau
    law[L.LAW_TWIST_ALPHA] = 0.0 if sensor is None else sensor.filter_gain(tau)
    law[L.LAW_LAMBDA_I] = integral_gain
    plant_params, plant_state, out0 = plant.init(plant_platform, pose0, kind)
    controller.reset()
    rec = np.zeros((n, L.REC_SIZE))
    flags = np.zeros(n, dtype=np.int64)
    status = np.zeros(2, dtype=np.int64)

    can_compile = HAVE_NUMBA and trigger.compiled and actuator.compiled and plant.compiled and estimator.compiled
    use_compiled = _stage(can_compile, compiled)
    kernels = (trigger.kernel_function, actuator.kernel_function, plant.advance, estimator.kernel)
    if use_compiled:
        stages = [ensure_compiled(f) for f in kernels]
        loop = ensure_compiled(run_loop)
    else:
        stages = list(kernels)
        loop = run_loop.py_func
    actuator_params = np.ascontiguousarray(actuator.params(platform, tau, pose_d, twist_d), float)
    estimator_params = estimator_stage_params(estimator, platform, tau, kind, actuator, sensor, pose_d, twist_d)
    params = run_params(task, controller, plant, actuator, jacobian, tau, duration, n, pose0, sensor, platform)
    if trigger_input != "held":
        params["trigger_input"] = trigger_input
    # left out at their defaults, so that the parameters of a plain run are what they were
    if estimator.active:
        params["estimator"] = estimator.as_dict()
    if integral_gain:
        params["integral_gain"] = integral_gain
    if plant_platform is not platform:
        params["plant_platform"] = plant_platform.name
    try:
        rows = loop(
            *stages,
            np.ascontiguousarray(trigger.params, float),
            controller.state,
            actuator_params,
            actuator.new_state(),
            np.ascontiguousarray(plant_params, float),
            np.ascontiguousarray(plant_state, float),
            estimator_params,
            estimator.new_state(),
            platform.model.copy(),
            law,
            pose_d,
            twist_d,
            noise,
            options,
            out0,
            rec,
            flags,
            status,
        )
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
            f"simulation stopped at step {step_k} (t = {step_k * tau:.6g} s): {L.STATUS_MESSAGES[code]}"
            f"{_leg_detail(platform, result, code)}; {rows} samples kept in exc.result",
            result=result,
            step=step_k,
        )
    return result


def estimator_stage_params(estimator, platform, tau, kind, actuator, sensor, pose_d, twist_d) -> np.ndarray:
    """The estimator stage's parameters for a run (``[0.0]`` for ``none``): the simulator's and the
    real-time runner's, so both loops predict with the same model."""
    if not estimator.active:
        return np.zeros(1)
    rates = _path_leg_rates(platform, pose_d, twist_d)
    twist = "ideal" if sensor is None else sensor.twist
    feedforward = isinstance(actuator, FeedForwardHold)
    return estimator.params(platform, tau, kind, actuator, twist, rates, feedforward)


def check_integral_gain(tau: float, lam: float, lam_i) -> float:
    """``lam_i`` checked: a number in [0, MAX_GAIN] within the sampled recursion's stability bound."""
    lam_i = non_negative_number("integral_gain", lam_i, maximum=MAX_GAIN, unit="1/s^2")
    _check_integral(tau, lam, lam_i)
    return lam_i


def _check_integral(tau: float, lam: float, lam_i: float) -> None:
    """Refuse an integral gain outside the stability region of the sampled error recursion.

    With ``z_k = z_(k-1) + tau e_k`` and ``e_(k+1) = e_k - tau (lambda e_k + lambda_I z_k)`` the
    state ``(e_k, tau lambda_I z_(k-1))`` evolves by ``[[1 - a - b, -1], [b, 1]]``, ``a = tau lambda``,
    ``b = tau^2 lambda_I``: determinant ``1 - a``, trace ``2 - a - b``.  Jury's conditions give
    ``0 < a < 2`` (the plain bound), ``b > 0`` and ``b < 4 - 2 a``.
    """
    if lam_i > 0.0 and tau * tau * lam_i + 2.0 * tau * lam >= 4.0:
        raise EtzdError(
            f"tau^2 lambda_I + 2 tau lambda = {tau * tau * lam_i + 2.0 * tau * lam:g} >= 4: the sampled "
            f"integral ZD loop is unstable; lower integral_gain below {(4.0 - 2.0 * tau * lam) / (tau * tau):g}"
        )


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
