"""The parts of :mod:`etzd.stages` a plant needs without the plant registry: the base class of a plant
with Python state and the status codes a stage registers (:mod:`etzd.stages` is the public name).

It imports no registry, so a plant module (the MuJoCo plant's) can import it while
:mod:`etzd.plants` imports that plant lazily.
"""

from __future__ import annotations

import numpy as np

from ._core import layout as L
from .errors import EtzdError

__all__ = ["STATUS_USER", "register_status", "status_message", "PythonPlant"]

OUT_POSE, OUT_TWIST, OUT_LENGTHS = L.OUT_POSE, L.OUT_TWIST, L.OUT_LENGTHS

#: The first status code a plant may register (:func:`register_status`); lower ones are etzd's.
STATUS_USER = 32


def register_status(code: int, message: str) -> int:
    """Name a status code a plant (or any stage) returns to stop a run.

    Parameters
    ----------
    code : int
        ``>= STATUS_USER``, not yet registered.
    message : str
        One line: what happened (the run's :class:`etzd.SimulationError` quotes it).

    Returns
    -------
    int
        ``code``.

    Raises
    ------
    EtzdError
        A code below ``STATUS_USER`` or one already registered with another message.
    """
    if isinstance(code, bool) or not isinstance(code, (int, np.integer)) or code < STATUS_USER:
        raise EtzdError(f"register_status: expected a whole number >= {STATUS_USER}, got {code!r}")
    if not isinstance(message, str) or not message.strip() or "\n" in message:
        raise EtzdError(f"register_status: expected a one-line message, got {message!r}")
    known = L.STATUS_MESSAGES.get(int(code))
    if known is not None and known != message:
        raise EtzdError(f"register_status: code {int(code)} is already {known!r}")
    L.STATUS_MESSAGES[int(code)] = message
    return int(code)


def status_message(code: int) -> str:
    """What a status code means (``"unknown status <code>"`` for an unregistered one).

    Parameters
    ----------
    code : int

    Returns
    -------
    str
    """
    return L.STATUS_MESSAGES.get(int(code), f"unknown status {int(code)}")


class PythonPlant:
    """A plant with Python state (a physics engine): one instance per run.

    Subclass it and implement :meth:`step` (and :meth:`output`); :func:`python_plant` makes the
    :class:`etzd.Plant` that :func:`etzd.simulate` and the registries take.  The loop then runs its
    Python definition around the compiled control step, unless :meth:`compiled_step` offers the
    period as a compiled kernel (the MuJoCo plant's does): then the loop runs compiled.

    Parameters
    ----------
    platform : StewartPlatform
        The geometry the plant moves.
    pose0 : ndarray, shape (6,)
        The true pose at ``t = 0``.
    jacobian : int
        The controller's Jacobian kind (a physical plant ignores it).
    """

    def __init__(self, platform, pose0: np.ndarray, jacobian: int) -> None:
        self.platform = platform
        self.pose = np.array(pose0, dtype=float)
        self.closed = False

    def output(self, out: np.ndarray) -> None:
        """Write the output at the current state into ``out`` (``OUT_*``): pose, twist, leg lengths.

        Parameters
        ----------
        out : ndarray, shape (OUT_SIZE,)
        """
        out[OUT_POSE : OUT_POSE + 6] = self.pose
        out[OUT_TWIST : OUT_TWIST + 6] = 0.0
        out[OUT_LENGTHS : OUT_LENGTHS + 6] = self.platform.leg_lengths(self.pose)

    def step(self, k: int, applied: np.ndarray, tau: float, out: np.ndarray) -> int:
        """Advance one period with the leg velocities ``applied`` (6,) held; write ``out``.

        Parameters
        ----------
        k : int
            The sample the period starts at.
        applied : ndarray, shape (6,)
            m/s.
        tau : float
            s.
        out : ndarray, shape (OUT_SIZE,)

        Returns
        -------
        int
            ``STATUS_OK`` or a code of :func:`register_status`.
        """
        raise NotImplementedError(f"{type(self).__name__}.step")

    def compiled_step(self, tau: float):
        """Optionally, :meth:`step` as a compiled plant kernel, so that the run takes the compiled loop.

        Called once before a run that may be compiled; the default offers none (``None``): the
        loop's Python definition then calls :meth:`advance` every period.

        Parameters
        ----------
        tau : float
            The run's control period, s.

        Returns
        -------
        tuple or None
            ``(kernel, params, state)``: a numba function of the loop's plant signature that does
            what :meth:`step` does, bit for bit, and its float arrays; or ``None``.
        """
        return None

    def close(self) -> None:
        """Release what the run held (called once after the run, also when it fails): ``closed`` is then True."""
        self.closed = True

    def advance(self, params, state, k, applied, tau, out) -> int:
        """The loop's plant signature, calling :meth:`step`.

        Parameters
        ----------
        params, state : ndarray
            The loop's plant arrays (unused: the state is this object's).
        k : int
            The sample the period starts at.
        applied : ndarray, shape (6,)
            Leg velocities, m/s.
        tau : float
            Control period, s.
        out : ndarray, shape (OUT_SIZE,)
            Receives the output at ``t_(k+1)``.

        Returns
        -------
        int
            :meth:`step`'s status.
        """
        return self.step(k, applied, tau, out)
