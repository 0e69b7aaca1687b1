"""Desired trajectories ("tasks"): pose ``r_d(t)`` and its analytic rate ``r_d_dot(t)``.

A :class:`Task` maps times ``t`` (s, shape ``(...)``) to poses
``[x, y, z, phi, theta, psi]`` (m, rad) of shape ``(..., 6)`` relative to the
home pose, and to their time derivatives (m/s, rad/s).  The simulator calls
:meth:`Task.sample` once with every sample time ``t_k = k tau``.

The paper (§3) shows an ellipse and a rhomboid but gives no equations; the
equations here are the project's, fixed in docs/design.md ("The two tasks").  Both
tasks make two circulations of period ``P = T / 2 = 4 s`` in the paper's
``T = 8 s`` and start at pose 0 at ``t = 0``.

Tasks are built by :func:`ellipse`, :func:`rhomboid`, :func:`from_function`
and :func:`from_csv`, or by name from the registry :data:`TASKS` via
:func:`get`.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from ._validate import (
    MAX_ANGLE,
    MAX_POSITION,
    MAX_RATE,
    MAX_TIME,
    POSE_COLUMNS,
    POSE_MAX_ABS,
    POSE_UNITS,
    env_limit,
    file_limit,
    one_line_text,
    positive_number,
    read_bounded,
    real_array,
    real_number,
)
from .errors import EtzdError, TaskError
from .registry import Registry

__all__ = [
    "POSE_COLUMNS",
    "TASKS",
    "Task",
    "ellipse",
    "rhomboid",
    "from_function",
    "from_csv",
    "names",
    "get",
]

# POSE_COLUMNS, the names of the six pose components in order (also the CSV columns after ``t``), is defined
# with their limits in the validation layer and re-exported here.

#: Shortest accepted period of an analytic task, s (a thousandth of the shortest control period anyone runs).
MIN_PERIOD = 1e-6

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


def _period(task: str, period) -> float:
    period = _time(period, f"task '{task}': period")
    if period < MIN_PERIOD:
        raise TaskError(f"task '{task}': period {period:g} s is below the limit {MIN_PERIOD:g} s")
    return period


def _amplitudes(task: str, lengths: dict, angles: dict) -> dict[str, float]:
    """Lengths within ``MAX_POSITION`` m and angles within ``MAX_ANGLE`` rad, as floats."""
    out = {
        k: real_number(f"task '{task}': {k}", v, TaskError, max_abs=MAX_POSITION, unit="m") for k, v in lengths.items()
    }
    for key, value in angles.items():
        out[key] = real_number(f"task '{task}': {key}", value, TaskError, max_abs=MAX_ANGLE, unit="rad")
    return out


# --- analytic tasks -------------------------------------------------------------------------------------------------


def _pure(fn: _FlatFunction, *key) -> _FlatFunction:
    """Mark ``fn`` as a pure function of the parameters ``key`` (floats): ``fn.samples_key``.

    Two functions with the same key give the same samples at the same times, so the simulator
    may keep them (:func:`etzd.simulate`).  The floats enter by their bits (``-0.0`` is not ``0.0``).
    """
    fn.samples_key = tuple(v.hex() if isinstance(v, float) else v for v in key)  # type: ignore[attr-defined]
    return fn


def _phase(t: np.ndarray, period: float) -> np.ndarray:
    """``2 pi t / period`` reduced to ``[0, 2 pi)``: numpy's sin and cos run twice as fast on it."""
    cycles = t * (1.0 / period)
    return (cycles - np.floor(cycles)) * (2.0 * math.pi)


def ellipse(
    period: float = 4.0,
    a: float = 0.12,
    b: float = 0.08,
    c: float = 0.02,
    *,
    phi_amp: float = 0.05,
    theta_amp: float = 0.03,
    psi_amp: float = 0.08,
    duration: float | None = None,
) -> Task:
    """Elliptical task (project's equations, docs/design.md; the paper gives none).

    With ``s = 2 pi t / P``::

        x = a (cos s - 1)      y = b sin s      z = c sin s
        phi = phi_amp sin s    theta = theta_amp (1 - cos s)    psi = psi_amp sin s

    so ``x`` spans ``[-2a, 0]``, ``|y| <= b``, and the pose is 0 at ``t = 0``.
    The twist is the analytic derivative (factor ``2 pi / P``).

    Parameters
    ----------
    period : float
        ``P``, s, one circulation (default ``T / 2 = 4 s``: two circulations in 8 s).
    a, b, c : float
        Semi-axes along x and y and the z amplitude, m.
    phi_amp, theta_amp, psi_amp : float
        Angle amplitudes, rad.
    duration : float or None
        Task duration, s; None: two circulations, ``2 P``.

    Returns
    -------
    Task
    """
    p = _amplitudes("ellipse", dict(a=a, b=b, c=c), dict(phi_amp=phi_amp, theta_amp=theta_amp, psi_amp=psi_amp))
    period = _period("ellipse", period)
    omega = 2.0 * math.pi / period
    a, b, c = p["a"], p["b"], p["c"]
    phi_amp, theta_amp, psi_amp = p["phi_amp"], p["theta_amp"], p["psi_amp"]

    # Column by column: numpy broadcasting over a trailing axis of 6 is several times slower.
    def pose(t: np.ndarray) -> np.ndarray:
        s = _phase(t, period)
        sin_s, cos_s = np.sin(s), np.cos(s)
        out = np.empty((t.size, 6))
        out[:, 0] = a * (cos_s - 1.0)
        out[:, 1] = b * sin_s
        out[:, 2] = c * sin_s
        out[:, 3] = phi_amp * sin_s
        out[:, 4] = theta_amp * (1.0 - cos_s)
        out[:, 5] = psi_amp * sin_s
        return out

    def twist(t: np.ndarray) -> np.ndarray:
        s = _phase(t, period)
        sin_s, cos_s = omega * np.sin(s), omega * np.cos(s)
        out = np.empty((t.size, 6))
        out[:, 0] = -a * sin_s
        out[:, 1] = b * cos_s
        out[:, 2] = c * cos_s
        out[:, 3] = phi_amp * cos_s
        out[:, 4] = theta_amp * sin_s
        out[:, 5] = psi_amp * cos_s
        return out

    key = (period, a, b, c, phi_amp, theta_amp, psi_amp)
    return Task(
        name="ellipse",
        description=(
            f"ellipse {2 * a:g} x {2 * b:g} m in x, y; z within ±{c:g} m, the angles ±{phi_amp:g}, "
            f"±{theta_amp:g}, ±{psi_amp:g} rad; period {period:g} s"
        ),
        pose_fn=_pure(pose, "ellipse pose", *key),
        twist_fn=_pure(twist, "ellipse twist", *key),
        duration=2.0 * period if duration is None else duration,
    )


def _quintic(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rest-to-rest ``s(u) = 10u^3 - 15u^4 + 6u^5`` and ``ds/du = 30u^2 (1 - u)^2``."""
    u2 = u * u
    return u2 * u * (10.0 + u * (-15.0 + 6.0 * u)), 30.0 * u2 * (1.0 - u) ** 2


def rhomboid(
    period: float = 4.0,
    d1: float = 0.16,
    d2: float = 0.10,
    *,
    z_amp: float = 0.01,
    phi_amp: float = 0.04,
    theta_amp: float = 0.04,
    psi_amp: float = 0.06,
    duration: float | None = None,
) -> Task:
    """Rhomboidal task (project's equations, docs/design.md; the paper gives none).

    XY visits the vertices ``(0, 0) -> (d1/2, d2/2) -> (d1, 0) -> (d1/2, -d2/2)
    -> (0, 0)``, each edge in ``P/4`` with the rest-to-rest quintic
    ``s(u) = 10u^3 - 15u^4 + 6u^5``, ``u`` the local time on the edge (edge
    index ``floor(4t/P) mod 4``), so the XY velocity is zero at the vertices.
    With ``w = 2 pi / P``::

        z = z_amp (1 - cos w t)    phi = phi_amp sin w t
        theta = theta_amp sin 2 w t    psi = psi_amp sin w t

    The pose is 0 at ``t = 0``; the twist is the analytic derivative.

    Parameters
    ----------
    period : float
        ``P``, s, one circulation (default ``T / 2 = 4 s``: two circulations in 8 s).
    d1, d2 : float
        Diagonals of the rhombus along x and y, m.
    z_amp : float
        z amplitude, m.
    phi_amp, theta_amp, psi_amp : float
        Angle amplitudes, rad.
    duration : float or None
        Task duration, s; None: two circulations, ``2 P``.

    Returns
    -------
    Task
    """
    p = _amplitudes(
        "rhomboid", dict(d1=d1, d2=d2, z_amp=z_amp), dict(phi_amp=phi_amp, theta_amp=theta_amp, psi_amp=psi_amp)
    )
    period = _period("rhomboid", period)
    omega = 2.0 * math.pi / period
    half1, half2 = p["d1"] / 2, p["d2"] / 2
    # Edge k runs from vertex k to vertex k + 1 (mod 4); columns: start x, start y, step x, step y.
    vertices = np.array([[0.0, 0.0], [half1, half2], [p["d1"], 0.0], [half1, -half2]])
    edge_table = np.hstack([vertices, np.roll(vertices, -1, axis=0) - vertices]).T.copy()
    edge_rate = 4.0 / period  # du/dt
    z_amp, phi_amp, theta_amp, psi_amp = p["z_amp"], p["phi_amp"], p["theta_amp"], p["psi_amp"]

    def edges(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Edge table columns at each time, shape (4, n), and the local time u in [0, 1)."""
        q = edge_rate * t
        whole = np.floor(q)
        k = whole.astype(np.intp) & 3  # mod 4; float remainder is several times slower
        return np.take(edge_table, k, axis=1), q - whole

    def pose(t: np.ndarray) -> np.ndarray:
        (x0, y0, dx, dy), u = edges(t)
        s, _ = _quintic(u)
        wt = _phase(t, period)
        sin_w, cos_w = np.sin(wt), np.cos(wt)
        out = np.empty((t.size, 6))
        out[:, 0] = x0 + s * dx
        out[:, 1] = y0 + s * dy
        out[:, 2] = z_amp * (1.0 - cos_w)
        out[:, 3] = phi_amp * sin_w
        out[:, 4] = theta_amp * 2.0 * sin_w * cos_w  # sin 2wt
        out[:, 5] = psi_amp * sin_w
        return out

    def twist(t: np.ndarray) -> np.ndarray:
        (_, _, dx, dy), u = edges(t)
        _, ds = _quintic(u)
        speed = edge_rate * ds
        wt = _phase(t, period)
        sin_w, cos_w = np.sin(wt), np.cos(wt)
        out = np.empty((t.size, 6))
        out[:, 0] = speed * dx
        out[:, 1] = speed * dy
        out[:, 2] = z_amp * omega * sin_w
        out[:, 3] = phi_amp * omega * cos_w
        out[:, 4] = theta_amp * 2.0 * omega * (cos_w - sin_w) * (cos_w + sin_w)  # d/dt sin 2wt
        out[:, 5] = psi_amp * omega * cos_w
        return out

    key = (period, p["d1"], p["d2"], z_amp, phi_amp, theta_amp, psi_amp)
    return Task(
        name="rhomboid",
        description=(
            f"rhombus with diagonals {p['d1']:g} x {p['d2']:g} m in x, y; z within ±{z_amp:g} m, the angles "
            f"±{phi_amp:g}, ±{theta_amp:g}, ±{psi_amp:g} rad; period {period:g} s"
        ),
        pose_fn=_pure(pose, "rhomboid pose", *key),
        twist_fn=_pure(twist, "rhomboid twist", *key),
        duration=2.0 * period if duration is None else duration,
    )


# --- user tasks -----------------------------------------------------------------------------------------------------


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


_CSV_COLUMNS = ("t",) + POSE_COLUMNS
_CSV_MIN_ROWS = 4
_CSV_MAX_ABS = (MAX_TIME,) + tuple(POSE_MAX_ABS)
_CSV_UNITS = ("s",) + POSE_UNITS
#: Largest accepted task CSV, bytes (64 MiB: 10^6 rows of seven 9-character numbers).  ``ETZD_MAX_FILE_MIB``
#: raises it.
MAX_TASK_FILE_BYTES = 64 * 2**20
#: Largest accepted number of data rows in a task CSV: parsing 10^6 rows takes a few seconds and the
#: spline through them 200 MB.  The environment variable :data:`TASK_ROWS_ENV` raises it.
MAX_TASK_ROWS = 10**6
TASK_ROWS_ENV = "ETZD_MAX_TASK_ROWS"
#: Smallest accepted step between two CSV times, s: with |pose| within its limits the spline's slopes
#: then stay below 1e13 and its coefficients far from overflow.
MIN_TIME_STEP = 1e-9
# A plain decimal number: no digit separators ("1_0"), no non-ASCII digits, no hexadecimal.
_DECIMAL = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NOT_DECIMAL_CHARACTER = re.compile(r"[^0-9eE+\-. \t]")


def from_csv(path: str | os.PathLike, name: str | None = None, duration: float | None = None) -> Task:
    """Task from a CSV of sampled poses, interpolated by cubic splines.

    The first row is a header naming exactly the columns
    ``t,x,y,z,phi,theta,psi`` in any order (missing, duplicate or extra
    columns are rejected; surrounding spaces are ignored).  Each further
    non-blank line holds finite plain decimal numbers, in s, m and rad, with
    ``|t| <= 1e6`` s, ``|x|, |y|, |z| <= 1e3`` m and angles ``<= 1e3`` rad.
    There must be at least 4 rows and at most ``MAX_TASK_ROWS`` (10^6); ``t`` must
    start at exactly 0 and increase by at least ``MIN_TIME_STEP`` (1e-9 s) per row.
    The file may hold at most ``MAX_TASK_FILE_BYTES`` (64 MiB) of UTF-8 text (a
    leading byte-order mark is ignored).

    Between samples the pose is a :class:`scipy.interpolate.CubicSpline`
    (``bc_type='not-a-knot'``, which needs no end derivatives and is exact
    for cubics) through each column, and the twist is the spline's first
    derivative.  The task is defined on ``[0, t_end]``, ``t_end`` the last time.

    Parameters
    ----------
    path : str or PathLike
    name : str or None
        Task name; None: the file's stem.
    duration : float or None
        Run duration, s; None: ``t_end``.

    Returns
    -------
    Task

    Raises
    ------
    TaskError
        One line naming the file and, where it applies, the line and column.
    """
    label = str(path)
    lines = _read_csv_lines(path, label)
    columns = _csv_header(lines, label)
    times, poses = _csv_rows(lines[1:], columns, label)
    if times.size < _CSV_MIN_ROWS:
        raise TaskError(f"{label}: need at least {_CSV_MIN_ROWS} data rows, got {times.size}")
    spline = CubicSpline(times, poses, axis=0, bc_type="not-a-knot")
    if not np.all(np.isfinite(spline.c)):  # unreachable within the limits above; never a silent inf
        raise TaskError(f"{label}: the spline through the samples overflows (samples too close or too large)")
    velocity = spline.derivative()
    t_end = float(times[-1])
    return Task(
        name=Path(path).stem if name is None else name,
        description=f"cubic spline through {times.size} samples of {label} (t in [0, {t_end:g}] s)",
        pose_fn=spline,
        twist_fn=velocity,
        duration=t_end if duration is None else duration,
        t_end=t_end,
    )


def _read_csv_lines(path, label: str) -> list[tuple[int, list[str]]]:
    """Non-blank CSV records with their (1-based) line numbers; bounded in bytes and rows."""
    text = read_bounded(path, "a task CSV file", TaskError, max_bytes=file_limit(MAX_TASK_FILE_BYTES))
    try:
        max_rows = int(env_limit(TASK_ROWS_ENV, MAX_TASK_ROWS, "rows"))
    except EtzdError as exc:
        raise TaskError(str(exc)) from None
    if text.count("\n") > max_rows and _count_records(text) > max_rows + 1:
        raise TaskError(
            f"{label}: more than {max_rows} data rows, the limit for a task CSV (set {TASK_ROWS_ENV} to raise it)"
        )
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        records = [(reader.line_num, row) for row in reader if "".join(row).strip()]
    except csv.Error as exc:
        raise TaskError(f"{label}:{reader.line_num}: not CSV: {_one_line(exc)}") from None
    if not records:
        raise TaskError(f"{label}: empty file (expected a header row '{','.join(_CSV_COLUMNS)}')")
    return records


def _count_records(text: str) -> int:
    return sum(1 for line in text.splitlines() if line.strip())


def _csv_header(lines: list[tuple[int, list[str]]], label: str) -> list[str]:
    line, header = lines[0]
    columns = [cell.strip() for cell in header]
    expected = ",".join(_CSV_COLUMNS)
    for column in columns:
        if column not in _CSV_COLUMNS:
            raise TaskError(f"{label}:{line}: unexpected column {_shown(column)} (header must name exactly {expected})")
        if columns.count(column) > 1:
            raise TaskError(f"{label}:{line}: duplicate column {column!r}")
    for column in _CSV_COLUMNS:
        if column not in columns:
            raise TaskError(f"{label}:{line}: missing column {column!r} (header must name exactly {expected})")
    return columns


def _shown(text: str) -> str:
    return repr(text) if len(text) <= 40 else repr(text[:40]) + "..."


def _csv_rows(lines: list[tuple[int, list[str]]], columns: list[str], label: str) -> tuple[np.ndarray, np.ndarray]:
    """The samples, columns in ``_CSV_COLUMNS`` order: vectorised when all is well, else row by row to the error."""
    values = _csv_table(lines, columns)
    if values is None:
        _csv_first_error(lines, columns, label)
        raise AssertionError("unreachable: the row-by-row pass finds the error the vectorised pass saw")
    return values[:, 0], values[:, 1:]


def _csv_table(lines: list[tuple[int, list[str]]], columns: list[str]) -> np.ndarray | None:
    """All rows parsed and checked at once (10^6 rows in about a second), or None if any check fails."""
    width = len(columns)
    if any(len(row) != width for _, row in lines):
        return None
    cells = [cell for _, row in lines for cell in row]
    if _NOT_DECIMAL_CHARACTER.search("".join(cells)):  # "1_0", "nan", non-ASCII digits, ...
        return None
    try:  # what float() parses from these characters alone is a plain decimal number
        with np.errstate(over="ignore"):
            table = np.array(cells, dtype=np.float64).reshape(len(lines), width)
    except ValueError:
        return None
    values = table[:, [columns.index(c) for c in _CSV_COLUMNS]]
    if not np.all(np.abs(values) <= np.array(_CSV_MAX_ABS)):  # also catches 1e400, parsed as inf
        return None
    t = values[:, 0]
    if t.size and (t[0] != 0.0 or not np.all(np.diff(t) >= MIN_TIME_STEP)):
        return None
    return values


def _csv_first_error(lines: list[tuple[int, list[str]]], columns: list[str], label: str) -> None:
    """Raise the error of the first bad row, in row order (a slow pass run only when there is one)."""
    order = [columns.index(c) for c in _CSV_COLUMNS]
    previous = None
    for line, row in lines:
        if len(row) != len(columns):
            raise TaskError(f"{label}:{line}: expected {len(columns)} fields, got {len(row)}")
        values = [_csv_number(row[k], label, line, j) for j, k in enumerate(order)]
        t = values[0]
        if previous is None and t != 0.0:
            raise TaskError(f"{label}:{line}: column 't': the first time must be 0, got {row[order[0]].strip()!r}")
        if previous is not None and t <= previous:
            raise TaskError(f"{label}: t must be strictly increasing (line {line}: {t:g} after {previous:g})")
        if previous is not None and t - previous < MIN_TIME_STEP:
            raise TaskError(
                f"{label}:{line}: column 't': step {t - previous:g} s from the previous row "
                f"is below the limit {MIN_TIME_STEP:g} s"
            )
        previous = t


def _csv_number(text: str, label: str, line: int, j: int) -> float:
    column, cell = _CSV_COLUMNS[j], text.strip()
    try:
        number = float(cell)
    except ValueError:
        raise TaskError(f"{label}:{line}: column {column!r}: {_shown(cell)} is not a number") from None
    if not math.isfinite(number):
        raise TaskError(f"{label}:{line}: column {column!r}: {_shown(cell)} is not finite")
    if not _DECIMAL.fullmatch(cell):
        raise TaskError(f"{label}:{line}: column {column!r}: {_shown(cell)} is not a plain decimal number")
    if abs(number) > _CSV_MAX_ABS[j]:
        raise TaskError(
            f"{label}:{line}: column {column!r}: {_shown(cell)} is beyond the limit "
            f"|value| <= {_CSV_MAX_ABS[j]:g} {_CSV_UNITS[j]}"
        )
    return number


# --- registry -------------------------------------------------------------------------------------------------------

#: The paper's tasks (§3), by name: each entry builds the task with its default parameters.  A task
#: registered here (``TASKS.add("mine", factory)``) is run, swept and reproduced by name like these.
TASKS: Registry[Callable[[], Task]] = Registry("task", TaskError)
TASKS.add("ellipse", ellipse, "two circulations of an ellipse with a rolling, pitching, yawing platform")
TASKS.add("rhomboid", rhomboid, "two circulations of a rhomboid, quintic rest-to-rest edges")


def names() -> list[str]:
    """Names of the registered tasks, sorted.

    Returns
    -------
    list of str
    """
    return sorted(TASKS)


def get(name: str) -> Task:
    """The registered task ``name`` with its default parameters.

    Parameters
    ----------
    name : str
        A name of :data:`TASKS`.

    Returns
    -------
    Task

    Raises
    ------
    TaskError
        ``name`` is not registered (the message lists the known names), or its factory raised or
        returned something other than a :class:`Task` (one line naming the task).
    """
    factory = TASKS.get(name)
    try:
        task = factory()
    except EtzdError:
        raise
    except Exception as exc:  # a user's factory: its failure is named, not shown as a traceback
        reason = (str(exc).splitlines() or [""])[0][:200]
        raise TaskError(f"task {name!r}: its factory raised {type(exc).__name__}: {reason}") from exc
    if not isinstance(task, Task):
        raise TaskError(f"task {name!r}: its factory returned a {type(task).__name__}, not a Task")
    return task
