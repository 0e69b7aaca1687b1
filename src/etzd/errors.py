"""Exceptions raised by etzd.

Every error a user can cause is a subclass of :class:`EtzdError`, itself a
:class:`ValueError`, and carries a one-line message that names what is wrong
and where (the field, the leg, the time step).
"""

from __future__ import annotations

__all__ = [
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
]


class EtzdError(ValueError):
    """Base class of every error etzd raises on bad input or failed computation."""


class GeometryError(EtzdError):
    """The platform description is malformed (coincident or collinear joints, ...)."""


class ConfigError(EtzdError):
    """A configuration file is unreadable or a field in it is invalid."""


class UnreachablePoseError(EtzdError):
    """A pose needs a leg length outside that leg's stroke."""


class SingularityError(EtzdError):
    """A pose is singular or too close to a singularity (condition number too large)."""


class LegSpeedError(EtzdError):
    """A path needs a leg to move faster than the platform's leg speed limit."""


class ForwardKinematicsError(EtzdError):
    """Newton iteration for the forward kinematics did not converge."""


class TaskError(EtzdError):
    """A task (desired trajectory) is malformed or leaves the workspace."""


class SimulationError(EtzdError):
    """A simulation failed part-way; ``result`` holds the samples computed before it.

    Parameters
    ----------
    message : str
        One line naming the step and what went wrong.
    result : SimulationResult, optional
        The rows before the failing step.
    step : int, optional
        The failing sample's index.
    """

    def __init__(self, message: str, result: object | None = None, step: int | None = None):
        super().__init__(message)
        self.result = result
        self.step = step


class OutputError(EtzdError):
    """An output path holds something etzd does not replace (a folder, FIFO, device), or cannot be made."""
