"""etzd: zeroing-dynamics (ZD) and event-triggered ZD (ETZD) motion control of Stewart platforms."""

from __future__ import annotations

from . import defaults, tasks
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
    SimulationError,
    SingularityError,
    TaskError,
    UnreachablePoseError,
)
from .estimators import ESTIMATORS, Estimator, kalman_gains
from .geometry import StewartPlatform
from .kinematics import euler_rate_matrix, rotation_matrix
from .plants import PLANTS, Plant
from .results import SimulationResult
from .sensors import Sensor
from .simulate import simulate
from .triggers import (
    TRIGGERS,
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

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "StewartPlatform",
    "simulate",
    "simulate_continuous",
    "RunConfig",
    "Study",
    "defaults",
    "SimulationResult",
    "tasks",
    "ZD",
    "ETZD",
    "ETZDFloor",
    "ThresholdZD",
    "RelativeZD",
    "MixedZD",
    "DynamicZD",
    "Controller",
    "Trigger",
    "AlwaysTrigger",
    "LyapunovTrigger",
    "LyapunovFloorTrigger",
    "ThresholdTrigger",
    "RelativeTrigger",
    "MixedTrigger",
    "DynamicTrigger",
    "signals",
    "TRIGGERS",
    "CONTROLLERS",
    "Actuator",
    "Hold",
    "FirstOrderHold",
    "FeedForwardHold",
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
    "ForwardKinematicsError",
    "TaskError",
    "SimulationError",
]
