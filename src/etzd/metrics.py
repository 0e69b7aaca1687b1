"""Tracking metrics of a run (paper §3.1; definitions fixed in docs/design.md)."""

from __future__ import annotations

import numpy as np

from ._core.jit import ensure_compiled
from ._core.layout import FLAG_SPEED, FLAG_STROKE
from ._core.summary import maxima_into

__all__ = ["AXES", "compute_metrics"]

AXES = ("x", "y", "z", "phi", "theta", "psi")


def compute_metrics(
    error: np.ndarray,
    updated: np.ndarray,
    u: np.ndarray,
    tau: float,
    command: np.ndarray | None = None,
    flags: np.ndarray | None = None,
    bytes_per_update: int = 48,
    upload_bytes: int = 0,
    update_count: int | None = None,
) -> dict:
    """Metrics of one run.

    Parameters
    ----------
    error : ndarray, shape (N, 6)
        ``r_d - r_a`` at every sample (m, rad).
    updated : ndarray of bool, shape (N,)
        Whether the input was recomputed at each sample.
    u : ndarray, shape (N, 6)
        Leg velocities applied at each sample, m/s.
    tau : float
        Control period, s.
    command : ndarray, shape (N, 6), optional
        The transmitted command (``u`` when omitted).
    flags : ndarray of int, shape (N,), optional
        The loop's per-sample bits (``etzd._core.layout.FLAG_*``).
    bytes_per_update, upload_bytes : int
        The actuator's byte model: bytes sent per update and once before the run.
    update_count : int, optional
        The number of updates when it is not the number of samples flagged in ``updated``: a
        continuous-time run (:func:`etzd.simulate_continuous`), where several can fall in one
        period.  The inter-event times stay those of the flagged samples.

    Returns
    -------
    dict
        ``update_count``; ``samples``; ``update_ratio``; ``MAPE`` / ``MAOE``: max
        over samples and the three position / orientation axes of ``|e|``;
        ``AAPE`` / ``AAOE``: the mean of ``|e|`` over samples and the three axes;
        ``max_abs_e_<axis>``; ``min_inter_event_time`` and
        ``mean_inter_event_time`` (s; ``None`` with fewer than two events);
        ``final_position_error`` / ``final_orientation_error`` (max ``|e|`` over
        the axes at the last sample); ``max_leg_speed`` (max applied ``|u|``, m/s);
        ``max_command_speed`` (max commanded ``|u|``); ``saturated_samples`` (samples at which
        a leg speed was clipped) and ``stroke_limited_samples``; ``bytes_per_update``,
        ``upload_bytes`` and ``bytes_sent = update_count * bytes_per_update + upload_bytes``
        (updates sent, lost ones included).
    """
    abs_e = np.abs(error)
    maxima = _maxima(abs_e, u, u if command is None else command)
    events = np.flatnonzero(updated)
    gaps = np.diff(events) * tau
    count = int(events.size) if update_count is None else int(update_count)
    out: dict = {
        "update_count": count,
        "samples": int(error.shape[0]),
        "update_ratio": float(count / error.shape[0]) if error.shape[0] else 0.0,
        "MAPE": float(maxima[:3].max()),
        "AAPE": float(abs_e[:, :3].mean()),
        "MAOE": float(maxima[3:6].max()),
        "AAOE": float(abs_e[:, 3:].mean()),
    }
    for i, axis in enumerate(AXES):
        out[f"max_abs_e_{axis}"] = float(maxima[i])
    out["min_inter_event_time"] = float(gaps.min()) if gaps.size else None
    out["mean_inter_event_time"] = float(gaps.mean()) if gaps.size else None
    out["final_position_error"] = float(abs_e[-1, :3].max())
    out["final_orientation_error"] = float(abs_e[-1, 3:].max())
    out["max_leg_speed"] = float(maxima[6])
    out["max_command_speed"] = float(maxima[7])
    bits = np.zeros(error.shape[0], dtype=np.int64) if flags is None else flags
    out["saturated_samples"] = int(np.count_nonzero(bits & FLAG_SPEED))
    out["stroke_limited_samples"] = int(np.count_nonzero(bits & FLAG_STROKE))
    out["bytes_per_update"] = int(bytes_per_update)
    out["upload_bytes"] = int(upload_bytes)
    out["bytes_sent"] = count * int(bytes_per_update) + int(upload_bytes)
    return out


def _maxima(abs_e: np.ndarray, u: np.ndarray, command: np.ndarray) -> np.ndarray:
    """The column maxima of ``abs_e`` (N, 6), then the largest ``|u|`` and ``|command|``: (8,).

    One compiled pass (:func:`etzd._core.summary.maxima_into`) over arrays of shape (N, 6), N >= 1;
    numpy's own reductions for any other shape (the same maxima).
    """
    arrays = [np.asarray(a, dtype=float) for a in (abs_e, u, command)]
    if any(a.ndim != 2 or a.shape[1] != 6 or a.shape[0] == 0 for a in arrays):
        abs_e, u, command = arrays
        return np.array([*abs_e.max(axis=0), np.abs(u).max(), np.abs(command).max()])
    out = np.empty(8)
    ensure_compiled(maxima_into)(*(a if a.flags.writeable else a.copy() for a in arrays), out)
    return out
