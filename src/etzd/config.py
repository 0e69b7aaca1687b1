"""One description of a run: a frozen, JSON-able :class:`RunConfig` (docs/design.md, "One description of a run").

``etzd.simulate`` takes objects (a platform, a task, a controller); a :class:`RunConfig` names them
(registered names or files) with every other choice of the run, so that the API, ``etzd run``,
``etzd sweep`` and ``etzd reproduce`` describe a run the same way.  Its :meth:`RunConfig.to_dict`
is the run's identity in stores and reports; :meth:`RunConfig.run` builds the objects and simulates.
A CSV task and a registered custom task, controller, actuator or plant are named like the built-ins.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

from . import defaults, tasks
from ._config_files import _file_digest, _is_file_task, load_platform, load_task
from ._config_options import _accepts, _check_options, _options, _sensor, factory_parameters, takes_gamma
from ._config_run import RunningMixin
from ._config_table import TableMixin
from ._validate import (
    MAX_GAIN,
    MAX_SAMPLES,
    MAX_TIME,
    non_negative_number,
    positive_number,
    real_number,
    sample_count,
    whole_number,
)
from .actuators import ACTUATORS
from .continuous import CONTINUOUS_PLANTS, DISCRETISATIONS
from .controllers import CONTROLLERS
from .errors import ConfigError, EtzdError
from .estimators import Estimator
from .plan import TRIGGER_INPUTS, check_integral_gain, check_jacobian, check_rate
from .plants import PLANTS
from .sensors import Sensor

__all__ = ["RunConfig", "CONFIG_COLUMNS", "load_platform", "load_task", "factory_parameters", "takes_gamma"]


_REALISM_FIELDS = (
    "estimator",
    "estimator_gain",
    "estimator_bias_gain",
    "integral_gain",
    "plant_platform",
    "calibration_error",
    "calibration_seed",
)

# fields left out of the identity at their defaults: a neutral field never changes the key of a run that does not use it
_OMITTED_DEFAULTS = {
    "delay": 0,
    "loss": 0.0,
    "loss_seed": 0,
    "trigger_input": "held",
    "discretisation": "sampled",
    "estimator": "none",
    "estimator_gain": 0.02,
    "estimator_bias_gain": 0.0,
    "integral_gain": 0.0,
    "plant_platform": None,
    "calibration_error": 0.0,
    "calibration_seed": 0,
    "task_options": {},
}


@dataclass(frozen=True)
class RunConfig(RunningMixin, TableMixin):
    """Everything that defines one run, by name.

    Parameters
    ----------
    task : str
        A registered task (``etzd tasks``) or the path of a task CSV file.
    controller : str
        A registered controller (``etzd.CONTROLLERS``: ``"zd"``, ``"etzd"``, ``"etzd-floor"``,
        ``"threshold"``, ``"relative"``, ``"mixed"``, ``"dynamic"``, or a plug-in's), matched
        case-insensitively.
    lam : float
        ``lambda``, 1/s.
    gamma : float or None
        ETZD's trigger parameter, 1/s; required by a controller that takes one, refused by one that
        takes none (``etzd.config.takes_gamma``).
    options : tuple of (name, value)
        Further keyword arguments of the controller's factory (``epsilon``, ``sigma``, ...,
        ``min_interval``, ``max_interval``); each must be one of its parameters, and every parameter
        without a default must be given.
    actuator, plant, jacobian : str
        Registered actuator (``etzd.ACTUATORS``: ``"zoh"``, ``"ideal"``, ``"foh"``, ``"feedforward"``),
        plant (``etzd.PLANTS``: ``"legs"``, ``"pose"``, ``"pose-rk45"``, ``"mujoco"``), Jacobian kind
        (``"exact"``, ``"paper"``).
    sensor : Sensor or None
        Measurement model (a dict of its fields is accepted); None: ideal.
    tau : float
        Control period, s.
    duration : float or None
        Simulated time, s; None: the task's.
    initial_pose : tuple of 6 floats or None
        True pose at ``t = 0``; None: home.
    platform : str or None
        Path of a platform TOML file; None: :meth:`StewartPlatform.default`.
    delay : int
        Control periods between the controller and the legs (the actuator's channel, :class:`etzd.Hold`).
    loss : float
        Probability in [0, 1) that an update is lost on the way (the legs keep the last one received).
    loss_seed : int
        Seed of the loss draws.
    trigger_input : {"held", "new"}
        Which input the trigger's ``e_dot`` belongs to (:func:`etzd.simulate`): the held one
        (docs/design.md) or the command just computed.
    discretisation : str
        ``"sampled"``: the sampled loop (:func:`etzd.simulate`); or a continuous-time run of
        :data:`etzd.continuous.DISCRETISATIONS` (:func:`etzd.simulate_continuous`: a trigger with a
        continuous form, plant ``"pose"`` or ``"legs"``, the ideal actuator and sensor).
    estimator : {"none", "kalman", "kalman-startup"}
        What the law and the trigger see of the pose (:class:`etzd.Estimator`).
    estimator_gain, estimator_bias_gain : float
        The ``kalman`` estimator's gains ``g`` (on the pose) and ``g_d`` (on the bias), per sample.
    integral_gain : float
        ``lambda_I``, 1/s^2, of the integration-enhanced law (0: eq. 2).
    plant_platform : str or None
        Path of the TOML file of the geometry the plant moves; None: ``platform``'s.
    calibration_error : float
        Standard deviation, m, of a seeded error on every joint coordinate of the plant's geometry
        (:func:`etzd.perturbed_platform`); the law, feed-forward and estimator keep the
        nominal one.
    calibration_seed : int
        Seed of that error.
    task_options : tuple of (name, value)
        Keyword arguments of a registered task's factory (``{"period": 2.0, "a": 0.1}`` for the
        ellipse; a mapping is accepted), each one of its parameters; none for a CSV task.  The
        sweep's ``task`` column then reads ``ellipse(a=0.1, period=2.0)``.

    Notes
    -----
    The channel fields are passed to the actuator's factory (every built-in hold takes
    ``delay``, ``loss``, ``seed``).  At their defaults they are left out of :meth:`to_dict`, and so
    are ``trigger_input``, ``discretisation``, the estimator's fields, the integral gain and the
    calibration's: a field added with a neutral default never changes the identity (and store key)
    of a run that does not use it.
    """

    task: str
    controller: str = "etzd"
    lam: float = 50.0
    gamma: float | None = None
    options: tuple = ()
    actuator: str = defaults.ACTUATOR
    plant: str = defaults.PLANT
    jacobian: str = defaults.JACOBIAN
    sensor: Sensor | None = None
    tau: float = defaults.TAU
    duration: float | None = None
    initial_pose: tuple | None = None
    platform: str | None = field(default=None)
    delay: int = 0
    loss: float = 0.0
    loss_seed: int = 0
    trigger_input: str = "held"
    discretisation: str = "sampled"
    estimator: str = "none"
    estimator_gain: float = 0.02
    estimator_bias_gain: float = 0.0
    integral_gain: float = 0.0
    plant_platform: str | None = None
    calibration_error: float = 0.0
    calibration_seed: int = 0
    task_options: tuple = ()

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if isinstance(self.task, os.PathLike):
            set_(self, "task", os.fspath(self.task))
        if not isinstance(self.task, str) or not self.task:
            raise EtzdError(f"task: expected a task name or a CSV path, got {self.task!r}")
        if not _is_file_task(self.task):
            tasks.TASKS.get(self.task)
        set_(self, "controller", CONTROLLERS.canonical(str(self.controller)))
        factory = CONTROLLERS.get(self.controller)
        set_(self, "lam", positive_number("lambda", self.lam, maximum=MAX_GAIN, unit="1/s"))
        if not _accepts(factory, "gamma"):
            if self.gamma is not None:
                raise EtzdError(f"gamma: the {self.controller} controller takes no gamma (only etzd and etzd-floor do)")
        elif self.gamma is None:
            raise EtzdError(f"gamma is required for the {self.controller} controller")
        else:
            set_(self, "gamma", positive_number("gamma", self.gamma, maximum=MAX_GAIN, unit="1/s"))
        set_(self, "options", _options(self.options))
        set_(self, "task_options", _options(self.task_options, "task_options", ()))
        if self.task_options:
            load_task(self.task, self.task_options)  # an option the task's factory takes, a value it accepts
        _check_options(self.controller, factory, dict(self.options))
        set_(self, "actuator", ACTUATORS.canonical(str(self.actuator)))
        set_(self, "plant", PLANTS.canonical(str(self.plant)))
        check_jacobian(self.jacobian)
        set_(self, "sensor", _sensor(self.sensor))
        set_(self, "tau", positive_number("tau", self.tau))
        if self.duration is not None:
            set_(self, "duration", positive_number("duration", self.duration, maximum=MAX_TIME, unit="s"))
            sample_count(self.duration, self.tau)
        if self.initial_pose is not None:
            pose = tuple(real_number("initial_pose", v) for v in self.initial_pose)
            if len(pose) != 6:
                raise EtzdError(f"initial_pose: expected 6 numbers, got {len(pose)}")
            set_(self, "initial_pose", pose)
        if self.platform is not None:
            set_(self, "platform", str(self.platform))
        set_(self, "delay", whole_number("delay", self.delay, 0, MAX_SAMPLES))
        set_(self, "loss", real_number("loss", self.loss))
        if not 0.0 <= self.loss < 1.0:
            raise EtzdError(f"loss: expected a probability in [0, 1), got {self.loss!r}")
        set_(self, "loss_seed", whole_number("loss_seed", self.loss_seed, 0, 2**32 - 1))
        if self.trigger_input not in TRIGGER_INPUTS:
            raise EtzdError(f"trigger_input: expected one of {', '.join(TRIGGER_INPUTS)}, got {self.trigger_input!r}")
        self._check_realism()
        self._check_discretisation()
        if self.channel and not all(_accepts(ACTUATORS.get(self.actuator), k) for k in self.channel):
            raise EtzdError(f"actuator {self.actuator!r} takes no delay, loss or seed")
        check_rate(self.tau, self.lam)

    def _check_realism(self) -> None:
        set_ = object.__setattr__
        estimator = Estimator(self.estimator, self.estimator_gain, self.estimator_bias_gain)
        set_(self, "estimator", estimator.kind)
        set_(self, "estimator_gain", estimator.gain)
        set_(self, "estimator_bias_gain", estimator.bias_gain)
        set_(self, "integral_gain", check_integral_gain(self.tau, self.lam, self.integral_gain))
        if self.plant_platform is not None:
            set_(self, "plant_platform", str(self.plant_platform))
        set_(self, "calibration_error", non_negative_number("calibration_error", self.calibration_error, unit="m"))
        set_(self, "calibration_seed", whole_number("calibration_seed", self.calibration_seed, 0, 2**63 - 1))

    @property
    def realistic(self) -> bool:
        """Whether an estimator, the integral action or a plant geometry of its own is set."""
        return any(getattr(self, name) != _OMITTED_DEFAULTS[name] for name in _REALISM_FIELDS)

    def _check_discretisation(self) -> None:
        if self.discretisation not in DISCRETISATIONS:
            raise EtzdError(
                f"discretisation: expected one of {', '.join(DISCRETISATIONS)}, got {self.discretisation!r}"
            )
        if self.discretisation == "sampled":
            return
        what = f"discretisation {self.discretisation!r}"
        trigger = self.build_controller().trigger
        if not (trigger.continuous and trigger.compiled):
            raise EtzdError(
                f"{what} runs a controller whose trigger has a continuous form (zd, etzd, etzd-floor, threshold), "
                f"not {self.controller!r}"
            )
        if self.plant not in CONTINUOUS_PLANTS:
            raise EtzdError(f"{what} integrates plant {' or '.join(map(repr, CONTINUOUS_PLANTS))}, not {self.plant!r}")
        if self.realistic:
            raise EtzdError(f"{what} takes no estimator, integral gain, plant platform or calibration error")
        if self.actuator != "ideal" or self.channel or self.sensor is not None or self.trigger_input != "held":
            raise EtzdError(
                f"{what} holds the input ideally and measures exactly: actuator 'ideal', no sensor or channel"
            )

    # -------------------------------------------------------------------- identity

    def to_dict(self) -> dict:
        """The JSON-able fields (:meth:`from_dict` reads them back).

        Returns
        -------
        dict
            Every field, the channel fields, ``trigger_input`` and ``discretisation`` left out at
            their defaults.
        """
        # every field is immutable (names, numbers, tuples) but these four, converted below: no deep copy
        data = {name: getattr(self, name) for name in _FIELD_NAMES}
        data["sensor"] = None if self.sensor is None else self.sensor.as_dict()
        data["options"] = dict(self.options)
        data["task_options"] = dict(self.task_options)
        data["initial_pose"] = None if self.initial_pose is None else list(self.initial_pose)
        for name, default in _OMITTED_DEFAULTS.items():
            if data[name] == default:
                del data[name]
        return data

    @property
    def channel(self) -> dict:
        """The actuator factory's channel arguments that differ from the defaults (``delay``, ``loss``, ``seed``)."""
        values = {"delay": self.delay, "loss": self.loss, "seed": self.loss_seed}
        defaults_ = {"delay": 0, "loss": 0.0, "seed": 0}
        return {k: v for k, v in values.items() if v != defaults_[k]}

    @classmethod
    def from_dict(cls, data: dict, source: str = "<dict>") -> RunConfig:
        """A configuration from :meth:`to_dict`'s fields.

        Parameters
        ----------
        data : dict
            The fields.
        source : str
            What the fields came from, named in error messages.

        Returns
        -------
        RunConfig

        Raises
        ------
        ConfigError
            Naming ``source`` and the field, for an unknown field or a bad value.
        """
        if not isinstance(data, dict):
            raise ConfigError(f"{source}: expected a table of run fields")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigError(f"{source}: unknown field {unknown[0]!r} (known: {', '.join(sorted(known))})")
        values = dict(data)
        if isinstance(values.get("options"), dict):
            values["options"] = tuple(values["options"].items())
        if isinstance(values.get("task_options"), dict):
            values["task_options"] = tuple(values["task_options"].items())
        try:
            return cls(**values)
        except (EtzdError, TypeError) as exc:
            raise ConfigError(f"{source}: {exc}") from None

    def resolved(self) -> RunConfig:
        """This configuration with the task's duration filled in and file paths made absolute.

        Returns
        -------
        RunConfig
        """
        duration = load_task(self.task, self.task_options).duration if self.duration is None else self.duration
        sample_count(duration, self.tau)
        task = str(Path(self.task).resolve()) if _is_file_task(self.task) else self.task
        platform = None if self.platform is None else str(Path(self.platform).resolve())
        plant_platform = None if self.plant_platform is None else str(Path(self.plant_platform).resolve())
        if type(duration) is float and (task, duration, platform, plant_platform) == (
            self.task,
            self.duration,
            self.platform,
            self.plant_platform,
        ):
            return self  # resolved already: a copy would be checked again for nothing (a batch resolves every run)
        return replace(self, task=task, duration=float(duration), platform=platform, plant_platform=plant_platform)

    def identity(self) -> dict:
        """:meth:`to_dict` with files named by their content (a moved file names the same run).

        Returns
        -------
        dict
            A task CSV as ``"csv:<sha256>"``, a platform TOML by its SHA-256.
        """
        data = self.to_dict()
        if _is_file_task(self.task):
            data["task"] = "csv:" + _file_digest(self.task, "a task CSV file")
        data["platform"] = None if self.platform is None else _file_digest(self.platform, "a platform TOML file")
        if self.plant_platform is not None:
            data["plant_platform"] = _file_digest(self.plant_platform, "a platform TOML file")
        return data

    def key(self) -> str:
        """A short hash of :meth:`identity`: the run's name in a store.

        Returns
        -------
        str
            20 hexadecimal digits.
        """
        text = json.dumps(self.identity(), sort_keys=True, allow_nan=False)
        return hashlib.sha1(text.encode()).hexdigest()[:20]


_FIELD_NAMES = tuple(f.name for f in fields(RunConfig))

#: The leading columns of a sweep's CSV (:meth:`etzd.RunConfig.columns`).
CONFIG_COLUMNS = tuple(RunConfig("rhomboid", "zd").columns())
