"""Tasks from a user's callables of time, vectorised or scalar."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._validate import real_array
from ..errors import TaskError
from ._task import Task, _one_line, _time


class _UserFunction:
    """Adapts a user callable of t, vectorised ``(n,) -> (n, 6)`` or scalar ``float -> (6,)``, to the former.

    Whether the callable is vectorised is decided once, by a call with 7 times
    (a count that cannot be mistaken for the 6 pose components, as a scalar
    callable building ``np.array([f(t), ...])`` from an array would give
    shape ``(6, n)``); later calls still fall back to per-sample evaluation if
    the vectorised call fails or gives the wrong shape.
    """

    def __init__(self, fn: Callable, task: str, what: str, probe_end: float):
        self.fn, self.task, self.what = fn, task, what
        self.probe = np.linspace(0.0, probe_end, 7)
        self.vectorised: bool | None = None

    def __call__(self, t: np.ndarray) -> np.ndarray:
        if self.vectorised is None:
            self.vectorised = self._vectorised_call(self.probe) is not None
        if self.vectorised:
            out = self._vectorised_call(t)
            if out is not None:
                return out
        return self._per_sample(t)

    def _vectorised_call(self, t: np.ndarray) -> np.ndarray | None:
        try:
            result = self.fn(t.copy())
        except Exception:  # a scalar-only callable: the per-sample calls run it (and report its errors)
            return None
        if np.shape(result) != (t.size, 6):
            return None
        span = f"t in [{t.min()}, {t.max()}] s" if t.size else "no times"
        return real_array(f"task '{self.task}': {self.what} function for {span}", result, TaskError, wanted="(n, 6)")

    def _per_sample(self, t: np.ndarray) -> np.ndarray:
        out = np.empty((t.size, 6))
        for i, ti in enumerate(t.tolist()):
            try:
                value = self.fn(ti)
            except Exception as exc:
                raise TaskError(
                    f"task '{self.task}': {self.what} function failed at t = {ti} s: {_one_line(exc)}"
                ) from exc
            row = real_array(f"task '{self.task}': {self.what} function at t = {ti} s", value, TaskError, wanted="(6,)")
            if row.shape != (6,):
                raise TaskError(
                    f"task '{self.task}': {self.what} function returned shape {row.shape} at t = {ti} s, "
                    "expected (6,) (or (n, 6) for n times)"
                )
            out[i] = row
        return out


def from_function(
    pose_fn: Callable,
    twist_fn: Callable,
    name: str = "custom",
    description: str = "user-defined task",
    duration: float = 8.0,
    t_end: float | None = None,
) -> Task:
    """Task from user callables of time.

    Each callable may be vectorised (array of shape ``(n,)`` in s -> array
    ``(n, 6)``) or scalar (float -> ``(6,)``): the vectorised call is tried
    first, and per-sample calls are used if it raises or gives another shape.
    Errors raised by the callables, wrong shapes and non-finite values become
    :class:`~etzd.errors.TaskError` naming the task and the time.

    Parameters
    ----------
    pose_fn : callable
        ``t -> [x, y, z, phi, theta, psi]``, m and rad.
    twist_fn : callable
        ``t -> d/dt pose``, m/s and rad/s; should be the exact derivative of
        ``pose_fn`` (it is not checked).
    name : str
    description : str
        One line.
    duration : float
        Run duration, s.
    t_end : float or None
        Last time at which the callables are defined, s; None: all ``t >= 0``.

    Returns
    -------
    Task
    """
    if not (callable(pose_fn) and callable(twist_fn)):
        raise TaskError(f"task '{name}': pose_fn and twist_fn must be callable")
    duration = _time(duration, f"task '{name}': duration")
    t_end = None if t_end is None else _time(t_end, f"task '{name}': t_end")
    probe_end = duration if t_end is None else t_end
    return Task(
        name=name,
        description=description,
        pose_fn=_UserFunction(pose_fn, name, "pose", probe_end),
        twist_fn=_UserFunction(twist_fn, name, "twist", probe_end),
        duration=duration,
        t_end=t_end,
    )
