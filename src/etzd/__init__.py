"""etzd: zeroing-dynamics (ZD) and event-triggered ZD (ETZD) motion control of Stewart platforms.

The public names below are imported on first use (PEP 562), so that ``import etzd`` and the
command line's ``--help`` load no numerical module; ``from etzd import simulate`` works as usual.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

# The version, defined here only: pyproject.toml reads it (tool.setuptools.dynamic).
__version__ = "0.1.0"

#: public name -> the submodule that defines it (a submodule itself when the value is None)
_LAZY: dict[str, str | None] = {
    "defaults": None,
    "tasks": None,
    "plugins": None,
    "stages": None,
    "StewartPlatform": "geometry",
    "simulate": "simulate",
    "run_plan": "simulate",
    "plan_run": "plan",
    "RunPlan": "plan",
    "simulate_continuous": "continuous",
    "RunConfig": "config",
    "Study": "batch",
    "SimulationResult": "results",
    **dict.fromkeys(
        ("ZD", "ETZD", "ETZDFloor", "ThresholdZD", "RelativeZD", "MixedZD", "DynamicZD", "Controller", "CONTROLLERS"),
        "controllers",
    ),
    **dict.fromkeys(
        (
            "Trigger",
            "AlwaysTrigger",
            "LyapunovTrigger",
            "LyapunovFloorTrigger",
            "ThresholdTrigger",
            "RelativeTrigger",
            "MixedTrigger",
            "DynamicTrigger",
            "signals",
        ),
        "triggers",
    ),
    **dict.fromkeys(("Actuator", "Hold", "FirstOrderHold", "FeedForwardHold", "ACTUATORS"), "actuators"),
    **dict.fromkeys(("MeanFeedForwardHold", "DecayingFeedForwardHold"), "feedforward"),
    "Sensor": "sensors",
    **dict.fromkeys(("Estimator", "ESTIMATORS", "kalman_gains"), "estimators"),
    "perturbed_platform": "calibration",
    "Plant": "plants",
    "PLANTS": "plants",
    "euler_rate_matrix": "kinematics",
    "rotation_matrix": "kinematics",
    **dict.fromkeys(
        (
            "EtzdError",
            "GeometryError",
            "ConfigError",
            "UnreachablePoseError",
            "SingularityError",
            "LegSpeedError",
            "ForwardKinematicsError",
            "TaskError",
            "SimulationError",
            "OutputError",
        ),
        "errors",
    ),
}

__all__ = [
    "__version__",
    "defaults",
    "tasks",
    "plugins",
    "stages",
    "StewartPlatform",
    "simulate",
    "run_plan",
    "plan_run",
    "RunPlan",
    "simulate_continuous",
    "RunConfig",
    "Study",
    "SimulationResult",
    "ZD",
    "ETZD",
    "ETZDFloor",
    "ThresholdZD",
    "RelativeZD",
    "MixedZD",
    "DynamicZD",
    "Controller",
    "CONTROLLERS",
    "Trigger",
    "AlwaysTrigger",
    "LyapunovTrigger",
    "LyapunovFloorTrigger",
    "ThresholdTrigger",
    "RelativeTrigger",
    "MixedTrigger",
    "DynamicTrigger",
    "signals",
    "Actuator",
    "Hold",
    "FirstOrderHold",
    "FeedForwardHold",
    "MeanFeedForwardHold",
    "DecayingFeedForwardHold",
    "ACTUATORS",
    "Sensor",
    "Estimator",
    "ESTIMATORS",
    "kalman_gains",
    "perturbed_platform",
    "Plant",
    "PLANTS",
    "euler_rate_matrix",
    "rotation_matrix",
    "EtzdError",
    "GeometryError",
    "ConfigError",
    "UnreachablePoseError",
    "SingularityError",
    "LegSpeedError",
    "OutputError",
    "ForwardKinematicsError",
    "TaskError",
    "SimulationError",
]


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name, "")
    if module == "":
        raise AttributeError(f"module 'etzd' has no attribute {name!r}")
    value = importlib.import_module(f".{name if module is None else module}", __name__)
    if module is not None:
        value = getattr(value, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


class _Package(types.ModuleType):
    """The package module: ``etzd.simulate`` stays the function when the submodule of that name loads."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name == "simulate" and isinstance(value, types.ModuleType):
            value = value.simulate
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package


if TYPE_CHECKING:  # the names as static analysers and IDEs see them
    from . import defaults, plugins, stages, tasks
    from .actuators import ACTUATORS, Actuator, FeedForwardHold, FirstOrderHold, Hold
    from .batch import Study
    from .calibration import perturbed_platform
    from .config import RunConfig
    from .continuous import simulate_continuous
    from .controllers import (
        CONTROLLERS,
        ETZD,
        ZD,
        Controller,
        DynamicZD,
        ETZDFloor,
        MixedZD,
        RelativeZD,
        ThresholdZD,
    )
    from .errors import (
        ConfigError,
        EtzdError,
        ForwardKinematicsError,
        GeometryError,
        LegSpeedError,
        OutputError,
        SimulationError,
        SingularityError,
        TaskError,
        UnreachablePoseError,
    )
    from .estimators import ESTIMATORS, Estimator, kalman_gains
    from .feedforward import DecayingFeedForwardHold, MeanFeedForwardHold
    from .geometry import StewartPlatform
    from .kinematics import euler_rate_matrix, rotation_matrix
    from .plan import RunPlan, plan_run
    from .plants import PLANTS, Plant
    from .results import SimulationResult
    from .sensors import Sensor
    from .simulate import run_plan, simulate
    from .triggers import (
        AlwaysTrigger,
        DynamicTrigger,
        LyapunovFloorTrigger,
        LyapunovTrigger,
        MixedTrigger,
        RelativeTrigger,
        ThresholdTrigger,
        Trigger,
        signals,
    )
