"""The ``"mujoco"`` plant: a multibody 6-UPS hexapod with velocity-servoed legs (optional extra).

Needs the ``mujoco`` package (``pip install 'etzd[mujoco]'``). :func:`model_xml` writes the
MJCF model of a :class:`~etzd.geometry.StewartPlatform`; :class:`HexapodSim` compiles it and
advances it one control period at a time, reporting blow-ups as the loop's status codes
(``etzd._core.layout``); :func:`plant` makes it a plant of :func:`etzd.simulate`
(``plant="mujoco"`` is that plant with the default options).
"""

from __future__ import annotations

try:
    import mujoco  # noqa: F401
except ModuleNotFoundError as exc:  # the one message a user sees, from here or from plant="mujoco"
    if exc.name != "mujoco":
        raise
    raise ModuleNotFoundError("etzd.mujoco needs MuJoCo: pip install 'etzd[mujoco]'", name="mujoco") from None

from ._model import model_xml  # noqa: E402
from ._plant import OPTIONS, plant  # noqa: E402
from ._sim import (  # noqa: E402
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
    "plant",
    "OPTIONS",
    "pose_from_free_joint",
    "OUTPUT_SIZE",
    "STATUS_OK",
    "STATUS_NONFINITE",
    "STATUS_BAD_ACCELERATION",
    "STATUS_BAD_STATE",
    "STATUS_CONSTRAINT",
    "STATUS_MESSAGES",
]
