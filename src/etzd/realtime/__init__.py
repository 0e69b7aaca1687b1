"""The control loop off the simulator: a real-time runner, a drive interface, a signed UDP link.

:func:`run_realtime` runs the simulator's loop at a fixed period on a clock against a
:class:`HardwareInterface`: :class:`SimulatedHexapod` in process, or :class:`UdpHexapod`, the
client of a drive served by :class:`DriveServer` (``etzd serve``).  Packets are signed with
HMAC-SHA256 over a shared key (:func:`read_key`, :func:`new_key`); their format is documented in the
real-time guide.  Nothing here is imported by ``import etzd``.
"""

import importlib
from typing import TYPE_CHECKING, Any

#: public name -> the submodule that defines it; imported on first use, so that ``etzd.realtime.cli``
#: (the command line's parsers) loads no numerical module
_LAZY = {
    "UdpHexapod": "client",
    "SimulatedClock": "clock",
    "WallClock": "clock",
    **dict.fromkeys(("HardwareError", "HardwareInterface", "Measurement", "Session", "SimulatedHexapod"), "interface"),
    "new_key": "keys",
    "read_key": "keys",
    "RealtimeError": "runner",
    "run_realtime": "runner",
    "DriveServer": "server",
    "RealtimeResult": "timing",
    "RealtimeTiming": "timing",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


if TYPE_CHECKING:
    from .client import UdpHexapod
    from .clock import SimulatedClock, WallClock
    from .interface import HardwareError, HardwareInterface, Measurement, Session, SimulatedHexapod
    from .keys import new_key, read_key
    from .runner import RealtimeError, run_realtime
    from .server import DriveServer
    from .timing import RealtimeResult, RealtimeTiming

__all__ = [
    "run_realtime",
    "RealtimeError",
    "RealtimeResult",
    "RealtimeTiming",
    "HardwareInterface",
    "HardwareError",
    "Measurement",
    "Session",
    "SimulatedHexapod",
    "UdpHexapod",
    "DriveServer",
    "WallClock",
    "SimulatedClock",
    "read_key",
    "new_key",
]
