"""The analytic tasks, the ellipse and the rhomboid: closed-form poses and their exact derivatives.

The paper (§3) shows an ellipse and a rhomboid but gives no equations; the equations here are the
project's, fixed in docs/design.md ("The two tasks").
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import MAX_ANGLE, MAX_POSITION, real_number
from ..errors import TaskError
from ._task import Task, _FlatFunction, _time

#: Shortest accepted period of an analytic task, s (a thousandth of the shortest control period anyone runs).
MIN_PERIOD = 1e-6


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
