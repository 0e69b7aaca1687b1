"""The channel (delay, loss) and the platform's limits around any hold: :class:`Channel`.

The built-in holds carry both in their kernels (``etzd._core.actuators``); :class:`Channel` puts a
user's hold behind the very same channel and limits, bit for bit (the public name is
:class:`etzd.stages.Channel`).
"""

from __future__ import annotations

import numpy as np

from ._core import actuators as _act
from ._core import layout as L
from .actuators import Actuator, Hold
from .errors import EtzdError

__all__ = ["Channel"]


class Channel(Hold):
    """Any hold behind the channel (delay, loss) and within the platform's limits.

    The inner hold's kernel gets the commands that arrive (``fresh``: one arrived at this sample,
    ``delay`` periods after it was sent, unless lost); what it applies is then clipped at the leg
    speed limit and stopped at the stroke, as the built-in holds are.

    Parameters
    ----------
    hold : Actuator
        The inner hold (its own kernel, parameters and state).
    limits : bool
        Enforce the speed limit and the stroke.
    delay, loss, seed
        As :class:`etzd.Hold`'s.
    """

    def __init__(self, hold: Actuator, limits: bool = True, delay: int = 0, loss: float = 0.0, seed: int = 0) -> None:
        if not isinstance(hold, Actuator):
            raise EtzdError(f"Channel: expected an etzd Actuator to wrap, got {hold!r}")
        super().__init__(limits, delay, loss, seed)
        self.inner = hold
        self.name = f"{hold.name}+channel"
        self.description = f"{hold.name} behind a channel (delay {self.delay}, loss {self.loss:g})"
        self.bytes_per_update = hold.bytes_per_update
        self._channel_state = L.AST_LINE + self.delay * L.AST_SLOT
        inner_kernel = hold.kernel_function
        split = self._channel_state
        channel = getattr(_act._channel, "py_func", _act._channel)
        limit = getattr(_act._limits_into, "py_func", _act._limits_into)

        def kernel(params, state, k, sig, command, fresh, applied):
            outer, inner_state = state[:split], state[split:]
            if fresh:
                outer[L.AST_PACKET : L.AST_PACKET + 6] = command
            arrived = channel(params, outer, k, fresh, 6)
            received = outer[L.AST_RX : L.AST_RX + 6].copy()
            flags = int(inner_kernel(params[L.ACT_SIZE :], inner_state, k, sig, received, arrived, applied))
            if flags < 0:
                return flags
            return flags | limit(params, sig, applied)

        self.kernel = kernel

    @property
    def state_size(self) -> int:  # type: ignore[override]
        return self._channel_state + max(int(self.inner.state_size), 1)

    def params(self, platform, tau: float, pose_desired=None, twist_desired=None) -> np.ndarray:
        inner = np.ascontiguousarray(self.inner.params(platform, tau, pose_desired, twist_desired), float)
        return np.concatenate([super().params(platform, tau, pose_desired, twist_desired), inner])

    def upload_bytes(self, samples: int) -> int:
        return self.inner.upload_bytes(samples)

    def as_dict(self) -> dict:
        out = super().as_dict()
        out["actuator"] = self.name
        out["inner"] = self.inner.as_dict()
        return out
