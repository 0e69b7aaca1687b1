"""What a real-time run measures besides the simulator's metrics: its timing and its traffic.

Per sample ``k`` (``N`` samples; the clock's ``t_k = t_0 + k tau``):

* wake-up jitter: when the runner woke for sample ``k``, minus ``t_k`` (>= 0), s;
* compute time: from that wake-up to the end of sample ``k``'s work (read, measurement, trigger,
  law, write), s;
* a deadline miss: sample ``k``'s work ended after ``t_(k+1)``;
* the lag: ``k`` minus the drive's step read at sample ``k`` (a stale reading: not 0).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import atomic_path, write_csv
from ..results import SimulationResult

__all__ = ["RealtimeTiming", "RealtimeResult"]


def _us(values: np.ndarray, q: float) -> float:
    return float(np.percentile(values, q) * 1e6) if values.size else 0.0


@dataclass
class RealtimeTiming:
    """Timing and traffic of one real-time run.

    Parameters
    ----------
    jitter : ndarray (N,)
        Wake-up jitter of each sample, s.
    compute : ndarray (N,)
        Compute time of each sample, s.
    missed : ndarray of bool (N,)
        Deadline misses.
    lag : ndarray of int (N,)
        ``k`` minus the drive's step read at sample ``k`` (0: the matching step; 1: the step before).
    counts : dict
        ``packets_sent`` (update packets), ``other_packets``, ``bytes_sent`` (every byte sent),
        ``drive_rows_unseen`` and ``applied_unknown`` (rows whose true pose, or applied velocities,
        the drive never reported: the controller's reading, or its command, stands in), the
        clock (``"wall"``, ``"ideal"`` or ``"simulated, with stalls"``) and the drive's own counts (``drive``).
    """

    jitter: np.ndarray
    compute: np.ndarray
    missed: np.ndarray
    lag: np.ndarray
    counts: dict = field(default_factory=dict)

    @classmethod
    def from_log(cls, log, rows: int, tau_ns: int, t0: int, hardware, clock, unseen: dict) -> RealtimeTiming:
        due = t0 + np.arange(rows, dtype=np.int64) * tau_ns
        wake = log.wake[:rows]
        done = log.done[:rows]
        counts = {
            "clock": getattr(clock, "name", "ideal" if getattr(clock, "ideal", False) else "wall"),
            "packets_sent": int(hardware.packets_sent),
            "other_packets": int(hardware.other_packets),
            "bytes_sent": int(hardware.bytes_sent),
            **unseen,
            "drive": dict(hardware.drive_stats),
        }
        return cls(
            jitter=(wake - due) * 1e-9,
            compute=np.maximum(done - wake, 0) * 1e-9,
            missed=done > due + tau_ns,
            lag=np.arange(rows) - log.step[:rows],
            counts=counts,
        )

    def summary(self) -> dict:
        """The figures: misses, jitter and compute percentiles (us), stale readings, the counts.

        Returns
        -------
        dict
            ``periods``, ``deadline_misses``, ``miss_fraction``, ``jitter_p50_us`` / ``_p99_us`` /
            ``_max_us``, ``compute_p50_us`` / ``_p99_us`` / ``_max_us``, ``stale_readings``, then ``counts``.
        """
        n = int(self.missed.size)
        return {
            "periods": n,
            "deadline_misses": int(self.missed.sum()),
            "miss_fraction": float(self.missed.mean()) if n else 0.0,
            "jitter_p50_us": _us(self.jitter, 50),
            "jitter_p99_us": _us(self.jitter, 99),
            "jitter_max_us": _us(self.jitter, 100),
            "compute_p50_us": _us(self.compute, 50),
            "compute_p99_us": _us(self.compute, 99),
            "compute_max_us": _us(self.compute, 100),
            "stale_readings": int(np.count_nonzero(self.lag)),
            **self.counts,
        }

    def to_csv(self, path: str | os.PathLike) -> Path:
        """One row per sample: ``k, jitter_us, compute_us, missed, lag``.

        Parameters
        ----------
        path : str or os.PathLike
            The CSV file.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        cols = {
            "k": np.arange(self.missed.size),
            "jitter_us": self.jitter * 1e6,
            "compute_us": self.compute * 1e6,
            "missed": self.missed.astype(np.int64),
            "lag": self.lag,
        }
        return write_csv(path, cols, int_columns=("k", "missed", "lag"))

    def plot(self, path: str | os.PathLike, tau: float) -> Path:
        """The timing figure: the wake-up jitter histogram and the compute time per period.

        Parameters
        ----------
        path : str or os.PathLike
            The image file (PNG).
        tau : float
            The run's period, s.

        Returns
        -------
        pathlib.Path
            ``path``.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
        jitter_us = self.jitter * 1e6
        left.hist(jitter_us, bins=100, log=True, color="tab:blue")
        left.axvline(np.percentile(jitter_us, 99) if jitter_us.size else 0.0, color="tab:red", ls="--", label="p99")
        left.set_xlabel("wake-up jitter (us)")
        left.set_ylabel("periods")
        left.set_title(f"wake-up jitter, {self.missed.size} periods")
        left.legend()
        k = np.arange(self.compute.size)
        right.plot(k * tau, self.compute * 1e6, lw=0.5, color="tab:green", label="compute")
        right.axhline(tau * 1e6, color="tab:red", ls="--", label=f"period {tau * 1e6:g} us")
        misses = np.flatnonzero(self.missed)
        right.plot(misses * tau, self.compute[misses] * 1e6, "rx", ms=4,
                   label=f"deadline misses ({misses.size}): woke late + compute > period")  # fmt: skip
        right.set_xlabel("t (s)")
        right.set_ylabel("compute time per period (us)")
        right.set_yscale("log")
        right.legend(loc="lower right", fontsize=8)
        fig.tight_layout()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            with atomic_path(path) as tmp, open(tmp, "wb") as handle:
                fig.savefig(handle, format="png", dpi=110)
        finally:
            plt.close(fig)
        return path


@dataclass(eq=False)
class RealtimeResult(SimulationResult):
    """A :class:`etzd.SimulationResult` of a real-time run, with its ``timing``.

    Row ``j`` holds the drive's own step ``j`` (its pose, leg lengths and applied velocities) and the
    controller's sample ``j`` (``pose_measured``, ``u``, ``updated``, ``J``).

    Parameters
    ----------
    t, pose_desired, twist_desired, pose_actual, pose_measured, u, updated, J, leg_lengths : ndarray
        As :class:`etzd.SimulationResult`.
    tau, params, u_applied, flags, config, platform, event_times : object
        As :class:`etzd.SimulationResult`.
    timing : RealtimeTiming or None
        The run's timing and traffic.
    """

    timing: RealtimeTiming | None = None

    def summary(self) -> dict:
        out = super().summary()
        if self.timing is not None:
            out["timing"] = self.timing.summary()
        return out
