"""The MuJoCo plant's own status codes, registered with the loop (:func:`etzd.stages.register_status`)."""

from __future__ import annotations

from .._stage_base import STATUS_USER, register_status

__all__ = ["STATUS_BAD_ACCELERATION", "STATUS_BAD_STATE", "STATUS_CONSTRAINT"]

STATUS_BAD_ACCELERATION = register_status(
    STATUS_USER, "the physics engine found a bad acceleration (unstable: more armature or less gain)"
)
STATUS_BAD_STATE = register_status(STATUS_USER + 1, "the physics engine found a bad position or velocity (unstable)")
STATUS_CONSTRAINT = register_status(
    STATUS_USER + 2, "a leg tip separated from its platform anchor (the constraints failed)"
)
