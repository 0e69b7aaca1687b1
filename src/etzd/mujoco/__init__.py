"""The ``"mujoco"`` plant: a multibody 6-UPS hexapod with velocity-servoed legs (optional extra).

Needs the ``mujoco`` package (``pip install 'etzd[mujoco]'``). :func:`model_xml` writes the
MJCF model of a :class:`~etzd.geometry.StewartPlatform`; :class:`HexapodSim` compiles it and
advances it one control period at a time, reporting blow-ups as status codes.
"""

from __future__ import annotations

from ._model import model_xml
from ._sim import (
    OUTPUT_SIZE,
    STATUS_BAD_ACCELERATION,
    STATUS_BAD_STATE,
    STATUS_CONSTRAINT,
    STATUS_MESSAGES,
    STATUS_NONFINITE,
    STATUS_OK,
    HexapodSim,
    pose_from_free_joint,
)

__all__ = [
    "model_xml",
    "HexapodSim",
    "pose_from_free_joint",
    "OUTPUT_SIZE",
    "STATUS_OK",
    "STATUS_NONFINITE",
    "STATUS_BAD_ACCELERATION",
    "STATUS_BAD_STATE",
    "STATUS_CONSTRAINT",
    "STATUS_MESSAGES",
]
