"""Running a :class:`etzd.RunConfig`: its objects built, its plan, the sampled or continuous-time run.

A mixin of :class:`etzd.RunConfig` (its methods are documented there).
"""

from __future__ import annotations

from typing import Any

from ._config_files import _file_digest, _perturbed_cached, load_platform, load_task
from .actuators import ACTUATORS
from .continuous import DISCRETISATIONS, simulate_continuous
from .controllers import CONTROLLERS
from .errors import EtzdError
from .estimators import Estimator
from .geometry import StewartPlatform
from .plan import RunPlan, plan_run
from .results import SimulationResult
from .sensors import Sensor
from .simulate import run_plan

__all__ = ["RunningMixin"]

# the fields a result's ``params`` takes from its configuration (the others the run's objects give)
_NAMED_FIELDS = (
    "task",
    "controller",
    "platform",
    "trigger_input",
    "discretisation",
    "estimator",
    "estimator_gain",
    "estimator_bias_gain",
    "integral_gain",
    "plant_platform",
    "calibration_error",
    "calibration_seed",
    "task_options",
)


def _json_field(value: Any) -> Any:
    if isinstance(value, Sensor):
        return value.as_dict()
    return dict(value) if isinstance(value, tuple) else value  # task_options: (name, value) pairs


class RunningMixin:
    """:class:`etzd.RunConfig`'s methods that build its objects and run it."""

    def build_actuator(self):
        """The actuator: the registered factory called with :attr:`channel`.

        Returns
        -------
        Actuator
        """
        return ACTUATORS.get(self.actuator)(**self.channel)

    def build_controller(self):
        factory = CONTROLLERS.get(self.controller)
        kwargs = dict(self.options)
        if self.gamma is not None:
            kwargs["gamma"] = self.gamma
        return factory(self.lam, **kwargs)

    def run(self, rng=None, check_task: bool = True) -> SimulationResult:
        """Build the platform, task, controller and actuator, and simulate.

        Parameters
        ----------
        rng : numpy.random.Generator, optional
            Source of the sensor noise; ``default_rng(sensor.seed)`` when omitted.
        check_task : bool
            Check the path against the workspace first (:func:`etzd.simulate`).

        Returns
        -------
        SimulationResult
            With ``result.config`` this configuration.
        """
        if self.discretisation != "sampled":
            result = self._run_continuous()
        else:
            result = run_plan(self.plan(rng, check_task))
        # the run's fields under their own names: what the objects cannot say (files, registry names,
        # the calibration) from this configuration, what they resolved (duration, pose) from the run
        result.params.update({name: _json_field(getattr(self, name)) for name in _NAMED_FIELDS})
        result.config = self
        return result

    def plan(self, rng=None, check_task: bool = True) -> RunPlan:
        """The run's validated plan (:func:`etzd.plan_run`): the objects built, the path sampled.

        Parameters
        ----------
        rng : numpy.random.Generator, optional
            Source of the sensor noise; ``default_rng(sensor.seed)`` when omitted.
        check_task : bool
            Check the path against the workspace first.

        Returns
        -------
        RunPlan

        Raises
        ------
        EtzdError
            For a continuous-time ``discretisation`` (:func:`etzd.simulate_continuous` runs those).
        """
        if self.discretisation != "sampled":
            raise EtzdError(f"plan: discretisation {self.discretisation!r} runs in continuous time, not a sampled plan")
        return plan_run(
            load_platform(self.platform),
            load_task(self.task, self.task_options),
            self.build_controller(),
            tau=self.tau,
            duration=self.duration,
            plant=self.plant,
            jacobian=self.jacobian,
            initial_pose=self.initial_pose,
            sensor=self.sensor,
            rng=rng,
            check_task=check_task,
            actuator=self.build_actuator(),
            trigger_input=self.trigger_input,
            estimator=self.build_estimator(),
            integral_gain=self.integral_gain,
            plant_platform=self.build_plant_platform(),
        )

    def build_estimator(self) -> Estimator:
        """The estimator of the ``estimator`` field with its gains.

        Returns
        -------
        Estimator
        """
        return Estimator(self.estimator, self.estimator_gain, self.estimator_bias_gain)

    def build_plant_platform(self) -> StewartPlatform | None:
        """The geometry the plant moves: ``plant_platform`` (or ``platform``) with the calibration error.

        Returns
        -------
        StewartPlatform or None
            None when that is the controller's own geometry.
        """
        if self.plant_platform is None and self.calibration_error == 0.0:
            return None
        source = self.platform if self.plant_platform is None else self.plant_platform
        digest = None if source is None else _file_digest(source, "a platform TOML file")
        return _perturbed_cached(source, digest, self.calibration_error, self.calibration_seed)

    def _run_continuous(self) -> SimulationResult:
        options = dict(DISCRETISATIONS[self.discretisation][1])
        options["min_dwell"] = options.pop("min_dwell_periods", 0.0) * self.tau
        return simulate_continuous(
            load_platform(self.platform),
            load_task(self.task, self.task_options),
            self.build_controller(),
            plant=self.plant,
            jacobian=self.jacobian,
            tau=self.tau,
            duration=self.duration,
            initial_pose=self.initial_pose,
            **options,
        )
