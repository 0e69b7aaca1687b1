"""The task object: a desired pose ``r_d(t)`` and twist ``r_d_dot(t)`` as validated functions of time."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._validate import (
    MAX_RATE,
    MAX_TIME,
    POSE_COLUMNS,
    POSE_MAX_ABS,
    POSE_UNITS,
    one_line_text,
    positive_number,
    real_array,
)
from ..errors import TaskError

# Times up to t_end * (1 + tol) (absolute tol below t_end = 1) are accepted and clamped to t_end,
# so that k * tau rounding at the last sample is not an error.
_T_END_TOL = 1e-9

_FlatFunction = Callable[[np.ndarray], np.ndarray]


def _end_tolerance(t_end: float) -> float:
    return _T_END_TOL * max(1.0, abs(t_end))


@dataclass(frozen=True)
class Task:
    """A desired trajectory: pose and twist as functions of time.

    Parameters
    ----------
    name : str
        Short identifier, used in error messages.
    description : str
        One line.
    pose_fn, twist_fn : callable
        Vectorised functions mapping validated times, a float array of shape
        ``(n,)`` in s, to arrays of shape ``(n, 6)``: the pose (m, rad) and its
        time derivative (m/s, rad/s).  Use :func:`from_function` for callables
        that are not vectorised.
    duration : float
        Duration of a run of this task, s (the paper's ``T = 8 s``).
    t_end : float or None
        Last time at which the task is defined, s; None: defined for all
        ``t >= 0``.  ``duration`` must not exceed it.
    """

    name: str
    description: str
    pose_fn: _FlatFunction = field(repr=False, compare=False)
    twist_fn: _FlatFunction = field(repr=False, compare=False)
    duration: float = 8.0
    t_end: float | None = None

    def __post_init__(self) -> None:
        one_line_text("task name", self.name, TaskError)
        one_line_text(f"task '{self.name}': description", self.description, TaskError, max_length=1000, empty=True)
        if not (callable(self.pose_fn) and callable(self.twist_fn)):
            raise TaskError(f"task '{self.name}': pose_fn and twist_fn must be callable")
        duration = _time(self.duration, f"task '{self.name}': duration")
        object.__setattr__(self, "duration", duration)
        if self.t_end is not None:
            t_end = _time(self.t_end, f"task '{self.name}': t_end")
            object.__setattr__(self, "t_end", t_end)
            if duration > t_end + _end_tolerance(t_end):
                raise TaskError(f"task '{self.name}': duration {duration} s exceeds t_end = {t_end} s")

    def pose(self, t) -> np.ndarray:
        """Desired pose ``r_d(t)``.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Times, s; finite, ``>= 0`` and ``<= t_end``.

        Returns
        -------
        ndarray, shape (..., 6)
            ``[x, y, z, phi, theta, psi]``, m and rad.
        """
        flat, shape = self._check_times(t)
        return self._evaluate(self.pose_fn, "pose", flat).reshape(shape + (6,))

    def twist(self, t) -> np.ndarray:
        """Desired twist ``r_d_dot(t)``, the analytic time derivative of :meth:`pose`.

        Parameters
        ----------
        t : float or array_like, shape (...)
            Times, s; finite, ``>= 0`` and ``<= t_end``.

        Returns
        -------
        ndarray, shape (..., 6)
            m/s and rad/s (Euler-angle rates, not the angular velocity).
        """
        flat, shape = self._check_times(t)
        return self._evaluate(self.twist_fn, "twist", flat).reshape(shape + (6,))

    def sample(self, t) -> tuple[np.ndarray, np.ndarray]:
        """Pose and twist at all times ``t`` at once (what the simulator calls).

        Parameters
        ----------
        t : array_like, shape (n,) (or any shape (...))
            Times, s; finite, ``>= 0`` and ``<= t_end``.

        Returns
        -------
        pose, twist : ndarray, shape (n, 6)

        Raises
        ------
        TaskError
            A time is out of range, or the task gives a non-finite or
            misshaped value (the message names the task and the first bad time).
        """
        flat, shape = self._check_times(t)
        pose = self._evaluate(self.pose_fn, "pose", flat)
        twist = self._evaluate(self.twist_fn, "twist", flat)
        return pose.reshape(shape + (6,)), twist.reshape(shape + (6,))

    def _check_times(self, t) -> tuple[np.ndarray, tuple[int, ...]]:
        arr = real_array(f"task '{self.name}': times", t, TaskError)
        flat = arr.reshape(-1)
        bad = np.flatnonzero(~np.isfinite(flat))
        if bad.size:
            raise TaskError(f"task '{self.name}': time {flat[bad[0]]} (index {bad[0]}) is not finite")
        if flat.size and flat.min() < 0.0:
            i = int(np.argmax(flat < 0.0))
            raise TaskError(f"task '{self.name}': time {flat[i]} s (index {i}) is negative; tasks start at t = 0")
        if self.t_end is not None and flat.size and flat.max() > self.t_end:
            i = int(np.argmax(flat > self.t_end + _end_tolerance(self.t_end)))
            if flat[i] > self.t_end + _end_tolerance(self.t_end):
                raise TaskError(
                    f"task '{self.name}': time {flat[i]} s (index {i}) is beyond the task's end t_end = {self.t_end} s"
                )
            flat = np.minimum(flat, self.t_end)
        if flat.size and flat.max() > MAX_TIME:
            i = int(np.argmax(flat > MAX_TIME))
            raise TaskError(f"task '{self.name}': time {flat[i]:g} s (index {i}) is beyond the limit {MAX_TIME:g} s")
        return flat, arr.shape

    def _evaluate(self, fn: _FlatFunction, what: str, t: np.ndarray) -> np.ndarray:
        span = f"t = {t[0]} s" if t.size == 1 else f"t in [{t.min()}, {t.max()}] s" if t.size else "no times"
        try:
            result = fn(t)
        except TaskError:
            raise
        except Exception as exc:
            raise TaskError(f"task '{self.name}': {what} failed for {span}: {_one_line(exc)}") from exc
        out = real_array(f"task '{self.name}': {what} for {span}", result, TaskError, wanted=f"({t.size}, 6)")
        if out.shape != (t.size, 6):
            first = f" (first t = {t[0]} s)" if t.size else ""
            raise TaskError(
                f"task '{self.name}': {what} has shape {out.shape} for {t.size} times{first}, expected {(t.size, 6)}"
            )
        finite = np.isfinite(out)
        if not finite.all():
            row, col = np.argwhere(~finite)[0]
            raise TaskError(
                f"task '{self.name}': {what} is not finite at t = {t[row]} s ({POSE_COLUMNS[col]} = {out[row, col]})"
            )
        limit = POSE_MAX_ABS if what == "pose" else MAX_RATE
        over = np.abs(out) > limit
        if over.any():
            row, col = np.argwhere(over)[0]
            unit = POSE_UNITS[col] if what == "pose" else POSE_UNITS[col] + "/s"
            bound = limit[col] if what == "pose" else limit
            raise TaskError(
                f"task '{self.name}': {what} {POSE_COLUMNS[col]} = {out[row, col]:g} at t = {t[row]} s "
                f"is beyond the limit |value| <= {bound:g} {unit}"
            )
        return out


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _time(value, what: str) -> float:
    """A duration or time > 0 and <= ``MAX_TIME`` s."""
    return positive_number(what, value, TaskError, maximum=MAX_TIME, unit="s")
