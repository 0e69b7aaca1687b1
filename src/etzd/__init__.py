"""etzd: zeroing-dynamics (ZD) and event-triggered ZD (ETZD) motion control of Stewart platforms."""

from __future__ import annotations

from .errors import (
    ConfigError,
    EtzdError,
    ForwardKinematicsError,
    GeometryError,
    SimulationError,
    SingularityError,
    TaskError,
    UnreachablePoseError,
)
from .geometry import StewartPlatform
from .kinematics import euler_rate_matrix, rotation_matrix

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "StewartPlatform",
    "euler_rate_matrix",
    "rotation_matrix",
    "EtzdError",
    "GeometryError",
    "ConfigError",
    "UnreachablePoseError",
    "SingularityError",
    "ForwardKinematicsError",
    "TaskError",
    "SimulationError",
]
