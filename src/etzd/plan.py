"""One run validated once: :class:`RunPlan`, the object every simulator runs (docs/design.md, "The plan").

:func:`plan_run` checks the arguments of a run -- each rule stated once, in this module -- and
resolves them into a :class:`RunPlan`: the platform and the plant's geometry, the task sampled
at ``t_k`` and checked against the workspace, the controller, the plant, the actuator, the
estimator and the sensor's noise.  :func:`etzd.simulate` is ``run_plan(plan_run(...))``;
:meth:`etzd.RunConfig.plan` builds the same plan from names; the continuous-time simulator and
the real-time runner apply the same rules (:func:`check_rate`, :func:`check_jacobian`,
:func:`check_samples`, :func:`check_integral_gain`).  The plan packs what the one loop takes
(:meth:`RunPlan.loop_arguments`): the stages' functions, their parameters and states, the path,
the law's set-up and the record, as tuples whose slots ``etzd._core.layout`` names (``STAGE_*``,
``PATH_*``, ``SETUP_*``, ``RECORD_*``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import defaults
from ._core import layout as L
from ._params import actuator_name, controller_name, run_params
from ._setup import initial_pose_of, no_noise, resolve_task, task_arrays
from ._validate import MAX_GAIN, MAX_TIME, non_negative_number, positive_number, sample_count
from .actuators import Actuator, FeedForwardHold, _path_leg_rates, get_actuator
from .controllers import Controller
from .errors import EtzdError
from .estimators import Estimator, get_estimator
from .geometry import StewartPlatform
from .kinematics import JACOBIAN_KINDS
from .plants import Plant, get_plant
from .sensors import Sensor

__all__ = [
    "RunPlan",
    "plan_run",
    "check_rate",
    "check_jacobian",
    "check_samples",
    "check_integral_gain",
    "run_params",
    "controller_name",
    "actuator_name",
    "TRIGGER_INPUTS",
]

#: What the trigger's ``e_dot`` is computed with (:func:`etzd.simulate`'s ``trigger_input``).
TRIGGER_INPUTS = ("held", "new")
_TWIST_CODES = {"ideal": L.TWIST_IDEAL, "difference": L.TWIST_DIFFERENCE, "filtered": L.TWIST_FILTERED}


def check_rate(tau: float, lam: float) -> None:
    """Refuse ``tau * lambda >= 2``: the sampled error recursion ``e_(k+1) = (1 - tau lambda) e_k`` diverges.

    Parameters
    ----------
    tau : float
        Control period, s.
    lam : float
        ``lambda``, 1/s.

    Raises
    ------
    EtzdError
        One line, with the largest stable ``lambda``.
    """
    if tau * lam >= 2.0:
        raise EtzdError(
            f"tau * lambda >= 2 ({tau * lam:g} with tau {tau:g} s, lambda {lam:g} 1/s): the sampled ZD loop "
            f"e_(k+1) = (1 - tau lambda) e_k is unstable; lower lambda below {2.0 / tau:g} or the control period"
        )


def check_integral_gain(tau: float, lam: float, lam_i) -> float:
    """``lambda_I`` checked: a number in [0, MAX_GAIN] inside the sampled recursion's stability region.

    With ``z_k = z_(k-1) + tau e_k`` and ``e_(k+1) = e_k - tau (lambda e_k + lambda_I z_k)`` the
    state ``(e_k, tau lambda_I z_(k-1))`` evolves by ``[[1 - a - b, -1], [b, 1]]``, ``a = tau lambda``,
    ``b = tau^2 lambda_I``: determinant ``1 - a``, trace ``2 - a - b``.  Jury's conditions give
    ``0 < a < 2`` (:func:`check_rate`), ``b > 0`` and ``b < 4 - 2 a``.

    Parameters
    ----------
    tau, lam : float
        Control period, s, and ``lambda``, 1/s.
    lam_i : float
        ``lambda_I``, 1/s^2 (0: the plain law).

    Returns
    -------
    float

    Raises
    ------
    EtzdError
        Not a number in range, or ``tau^2 lambda_I + 2 tau lambda >= 4``.
    """
    lam_i = non_negative_number("integral_gain", lam_i, maximum=MAX_GAIN, unit="1/s^2")
    if lam_i > 0.0 and tau * tau * lam_i + 2.0 * tau * lam >= 4.0:
        raise EtzdError(
            f"integral_gain {lam_i:g}: tau^2 lambda_I + 2 tau lambda = {tau * tau * lam_i + 2.0 * tau * lam:g} >= 4 "
            f"makes the sampled integral ZD loop unstable; lower integral_gain below "
            f"{(4.0 - 2.0 * tau * lam) / (tau * tau):g}"
        )
    return lam_i


def check_jacobian(jacobian) -> int:
    """The code of a Jacobian kind (``"exact"``, ``"paper"``).

    Parameters
    ----------
    jacobian : str

    Returns
    -------
    int
        ``etzd._core.layout.KIND_*``.

    Raises
    ------
    EtzdError
        For another value.
    """
    if not isinstance(jacobian, str) or jacobian not in JACOBIAN_KINDS:
        raise EtzdError(f"jacobian: expected one of {sorted(JACOBIAN_KINDS)}, got {jacobian!r}")
    return JACOBIAN_KINDS[jacobian]


def check_samples(task, tau, duration) -> tuple[float, float, int]:
    """``tau``, the duration (the task's when None) and ``N = round(duration / tau) >= 1``, checked.

    Parameters
    ----------
    task : Task
    tau : float
        Control period, s.
    duration : float or None
        Simulated time, s.

    Returns
    -------
    tau : float
    duration : float
    n : int

    Raises
    ------
    EtzdError
        A non-positive or oversized value, more samples than the limit, or fewer than one.
    """
    tau = positive_number("tau", tau)
    duration = positive_number("duration", task.duration if duration is None else duration, maximum=MAX_TIME, unit="s")
    n = sample_count(duration, tau)
    if n < 1:
        raise EtzdError(f"duration {duration:g} s is shorter than one control period {tau:g} s")
    return tau, duration, n


@dataclass
class RunPlan:
    """A run resolved and validated (:func:`plan_run`): everything the loop needs, by name.

    Build one with :func:`plan_run` (or :meth:`etzd.RunConfig.plan`), which checks every field;
    :func:`etzd.run_plan` runs it.

    Parameters
    ----------
    platform, plant_platform : StewartPlatform
        The controller's geometry and the one the plant moves (the same object without a
        calibration error).
    task : Task
        The desired path.
    controller : Controller
        The law and its trigger.
    plant : Plant
        What advances the platform.
    actuator : Actuator
        The hold.
    estimator : Estimator
        What the law and the trigger see of the pose.
    sensor : Sensor or None
        The measurement model; None: ideal.
    tau, duration : float
        Control period and simulated time, s.
    samples : int
        ``N = round(duration / tau)``.
    jacobian : str
        The law's Jacobian kind.
    kind : int
        Its code (``etzd._core.layout.KIND_*``).
    trigger_input : {"held", "new"}
        Which input the trigger's ``e_dot`` belongs to.
    integral_gain : float
        ``lambda_I``, 1/s^2.
    initial_pose : ndarray, shape (6,)
        The true pose at ``t = 0``.
    pose_desired, twist_desired : ndarray, shape (N, 6)
        The path at ``t_k`` (read-only).
    noise : ndarray, shape (N, NOISE_SIZE)
        The sensor's per-sample noise (read-only; zeros without a sensor).
    """

    platform: StewartPlatform
    plant_platform: StewartPlatform
    task: object
    controller: Controller
    plant: Plant
    actuator: Actuator
    estimator: Estimator
    sensor: Sensor | None
    tau: float
    duration: float
    samples: int
    jacobian: str
    kind: int
    trigger_input: str
    integral_gain: float
    initial_pose: np.ndarray
    pose_desired: np.ndarray
    twist_desired: np.ndarray
    noise: np.ndarray = field(repr=False)

    @property
    def compilable(self) -> bool:
        """Whether every stage is a numba function (the loop can then run compiled)."""
        return self.control_compilable and self.plant.compiled

    @property
    def control_compilable(self) -> bool:
        """Whether the trigger, the actuator and the estimator are numba functions (the plant aside)."""
        from ._core.jit import HAVE_NUMBA

        stages = (self.controller.trigger, self.actuator, self.estimator)
        return HAVE_NUMBA and all(stage.compiled for stage in stages)

    def options(self) -> np.ndarray:
        """The loop's integer options (``OPT_*``).

        Returns
        -------
        ndarray of int64, shape (OPT_SIZE,)
        """
        trigger = self.controller.trigger
        options = np.zeros(L.OPT_SIZE, dtype=np.int64)
        options[L.OPT_TWIST] = _TWIST_CODES["ideal" if self.sensor is None else self.sensor.twist]
        options[L.OPT_NEEDS_U_NEW] = bool(trigger.needs_command)
        options[L.OPT_TRIGGER_NEW] = self.trigger_input == "new"
        options[L.OPT_MIN_INTERVAL] = trigger.min_interval
        options[L.OPT_MAX_INTERVAL] = trigger.max_interval
        options[L.OPT_LEG_NOISE] = self.sensor is not None and self.sensor.leg_noise
        options[L.OPT_ESTIMATOR] = self.estimator.active
        same = np.array_equal(self.plant_platform.model, self.platform.model)  # no calibration error
        options[L.OPT_PLANT_FACTORS] = self.plant.keeps_jacobian and same
        return options

    def law(self) -> np.ndarray:
        """The law's parameters (``LAW_*``): lambda, the Jacobian kind, tau, the twist filter's gain, lambda_I.

        Returns
        -------
        ndarray, shape (LAW_SIZE,)
        """
        law = np.empty(L.LAW_SIZE)
        law[L.LAW_LAMBDA], law[L.LAW_KIND], law[L.LAW_TAU] = self.controller.lam, self.kind, self.tau
        law[L.LAW_TWIST_ALPHA] = 0.0 if self.sensor is None else self.sensor.filter_gain(self.tau)
        law[L.LAW_LAMBDA_I] = self.integral_gain
        return law

    def estimator_params(self) -> np.ndarray:
        """The estimator stage's parameters (``[0.0]`` for ``none``), predicting with the plan's model.

        Returns
        -------
        ndarray
        """
        if not self.estimator.active:
            return np.zeros(1)
        rates = _path_leg_rates(self.platform, self.pose_desired, self.twist_desired)
        twist = "ideal" if self.sensor is None else self.sensor.twist
        feedforward = isinstance(self.actuator, FeedForwardHold)
        return self.estimator.params(self.platform, self.tau, self.kind, self.actuator, twist, rates, feedforward)

    def params(self) -> dict:
        """The run's JSON-able parameters (``SimulationResult.params``), :class:`etzd.RunConfig`'s fields.

        Returns
        -------
        dict
        """
        return run_params(
            self.task, self.controller, self.plant, self.actuator, self.jacobian, self.tau, self.duration,
            self.samples, self.initial_pose, self.sensor, self.platform, trigger_input=self.trigger_input,
            estimator=self.estimator, integral_gain=self.integral_gain, plant_platform=self.plant_platform,
        )  # fmt: skip

    def loop_arguments(self, stages, stage_data, out0, record) -> tuple:
        """The one loop's arguments: ``(trigger, actuator, plant, estimator, stage, path, setup, record)``.

        Parameters
        ----------
        stages : tuple of 4 callables
            The trigger, actuator, plant and estimator kernels (compiled or not).
        stage_data : tuple of 8 ndarrays
            Their parameters and states, in ``STAGE_*`` order.
        out0 : ndarray, shape (OUT_SIZE,)
            The plant's output at ``t_0``.
        record : tuple
            ``(rec, flags, status)``: (N, REC_SIZE) floats, (N,) and (2,) int64, written by the loop.

        Returns
        -------
        tuple
        """
        path = (self.pose_desired, self.twist_desired, self.noise)
        setup = (self.platform.model.copy(), self.law(), out0, self.options())
        return (*stages, tuple(stage_data), path, setup, record)


def plan_run(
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
    actuator: str | Actuator | None = defaults.ACTUATOR,
    trigger_input: str = "held",
    estimator: str | Estimator | None = None,
    integral_gain: float = 0.0,
    plant_platform: StewartPlatform | None = None,
) -> RunPlan:
    """Validate a run's arguments once and resolve them into a :class:`RunPlan`.

    The parameters are :func:`etzd.simulate`'s (but ``compiled``), with the same meaning.

    Parameters
    ----------
    platform : StewartPlatform
    task : Task or str
    controller : Controller
    tau, duration : float
    plant : str or Plant
    jacobian : {"exact", "paper"}
    initial_pose : array_like (6,), optional
    sensor : Sensor, optional
    rng : numpy.random.Generator, optional
    check_task : bool
    actuator : str or Actuator
    trigger_input : {"held", "new"}
    estimator : str or Estimator, optional
    integral_gain : float
    plant_platform : StewartPlatform, optional

    Returns
    -------
    RunPlan

    Raises
    ------
    EtzdError
        On bad arguments (one line, naming the argument), before anything is allocated.
    TaskError, UnreachablePoseError, SingularityError, LegSpeedError
        When the task leaves the workspace (naming the time and the leg).
    """
    if not isinstance(platform, StewartPlatform):
        raise EtzdError(f"platform: expected a StewartPlatform, got {type(platform).__name__}")
    if not isinstance(controller, Controller):
        raise EtzdError(f"controller: expected an etzd controller (ZD, ETZD, ...), got {controller!r}")
    task = resolve_task(task)
    tau, duration, n = check_samples(task, tau, duration)
    check_rate(tau, controller.lam)
    integral_gain = check_integral_gain(tau, controller.lam, integral_gain)
    kind = check_jacobian(jacobian)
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
    noise = no_noise(n) if sensor is None else sensor.noise(n, rng)
    noise.setflags(write=False)
    return RunPlan(platform, plant_platform, task, controller, plant, actuator, estimator, sensor, tau, duration, n,
                   jacobian, kind, trigger_input, integral_gain, pose0, pose_d, twist_d, noise)  # fmt: skip
