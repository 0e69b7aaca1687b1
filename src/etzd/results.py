"""The result of one simulation: arrays one row per sample, metrics, export, plots."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from . import animation
from ._core import layout as L
from ._io import atomic_write_text, write_csv
from .errors import EtzdError
from .geometry import StewartPlatform
from .metrics import AXES, compute_metrics

__all__ = ["SimulationResult", "ARRAY_FIELDS"]

#: The per-sample arrays of a result: what a store keeps to rebuild it (:meth:`etzd.SimulationResult.from_arrays`).
ARRAY_FIELDS = (
    "pose_desired",
    "twist_desired",
    "pose_actual",
    "pose_measured",
    "u",
    "u_applied",
    "updated",
    "J",
    "leg_lengths",
    "flags",
)


@dataclass(eq=False)
class SimulationResult:
    """One run of :func:`etzd.simulate` (docs/design.md, "The sampled-data loop").

    Row ``k`` of every array belongs to sample ``t_k = k tau``: ``error[k]`` is
    ``r_d(t_k) - r_a(t_k)`` before the input of sample ``k`` acts, ``u[k]`` is
    the input held over ``[t_k, t_k + tau)`` and ``updated[k]`` whether it was
    recomputed at ``t_k``.  ``error`` is ``pose_desired - pose_actual``.

    Parameters
    ----------
    t : ndarray (N,)
        Sample times, s.
    pose_desired, twist_desired : ndarray (N, 6)
        ``r_d`` and ``r_d_dot`` (m, rad; m/s, rad/s).
    pose_actual, pose_measured : ndarray (N, 6)
        True pose and what the sensor reported.
    u : ndarray (N, 6)
        The transmitted leg-velocity command held over ``[t_k, t_k + tau)``, m/s.
    updated : ndarray of bool (N,)
        Whether the command was recomputed and transmitted at ``t_k``.
    J : ndarray (N,)
        The trigger's event function (eq. 4 for ETZD; 1 for ZD, which always fires).
    leg_lengths : ndarray (N, 6)
        True leg lengths, m.
    tau : float
        Control period, s.
    params : dict
        Everything that defines the run (task, controller, plant, ...).
    u_applied : ndarray (N, 6)
        What the actuator applied over that period (``u`` within the speed and stroke limits,
        for the default hold), m/s.
    flags : ndarray of int (N,)
        Bits per sample (``etzd._core.layout.FLAG_*``): updated, speed saturated, stroke limited.
    config : RunConfig or None
        The configuration that produced this result, when it was run from one.
    platform : StewartPlatform or None
        The platform it ran on (not serialised; None: unknown).
    event_times : ndarray (M,) or None
        A continuous-time run's update times, s (:func:`etzd.simulate_continuous`; not serialised);
        its count ``params["derived"]["events"]`` is the run's ``update_count``.
    """

    t: np.ndarray
    pose_desired: np.ndarray
    twist_desired: np.ndarray
    pose_actual: np.ndarray
    pose_measured: np.ndarray
    u: np.ndarray
    updated: np.ndarray
    J: np.ndarray
    leg_lengths: np.ndarray
    tau: float
    params: dict = field(default_factory=dict)
    u_applied: np.ndarray | None = None
    flags: np.ndarray | None = None
    config: Any = None  # the RunConfig that produced this result, when it was run from one
    platform: StewartPlatform | None = None  # the platform it ran on (not serialised; None: unknown)
    event_times: np.ndarray | None = None  # a continuous-time run's update times, s (not serialised)

    def __post_init__(self) -> None:
        if self.u_applied is None:
            self.u_applied = self.u
        if self.flags is None:
            self.flags = np.where(self.updated, L.FLAG_UPDATED, 0).astype(np.int64)

    @classmethod
    def from_record(cls, rec, flags, pose_desired, twist_desired, tau: float, params: dict) -> SimulationResult:
        """A result from the loop's record (layout ``etzd._core.layout.REC_*``).

        Parameters
        ----------
        rec : ndarray, shape (N, REC_SIZE)
            The loop's rows.
        flags : ndarray of int, shape (N,)
            The loop's flags per sample.
        pose_desired, twist_desired : ndarray, shape (N, 6)
            The path's samples.
        tau : float
            Control period, s.
        params : dict
            The run's parameters.

        Returns
        -------
        SimulationResult
        """

        def cols(offset: int) -> np.ndarray:
            return rec[:, offset : offset + 6]

        return cls(
            t=np.arange(rec.shape[0]) * tau,
            pose_desired=pose_desired,
            twist_desired=twist_desired,
            pose_actual=cols(L.REC_POSE),
            pose_measured=cols(L.REC_POSE_M),
            u=cols(L.REC_U),
            updated=(flags & L.FLAG_UPDATED) != 0,
            J=rec[:, L.REC_J],
            leg_lengths=cols(L.REC_LENGTHS),
            tau=tau,
            params=params,
            u_applied=cols(L.REC_U_APPLIED),
            flags=flags,
        )

    @classmethod
    def from_arrays(cls, arrays: dict, tau: float, params: dict | None = None) -> SimulationResult:
        """A result from its arrays (:data:`etzd.results.ARRAY_FIELDS`, as a store keeps them).

        Parameters
        ----------
        arrays : dict of str to ndarray
            Every array of :data:`etzd.results.ARRAY_FIELDS`, one row per sample.
        tau : float
            Control period, s.
        params : dict, optional
            The run's parameters.

        Returns
        -------
        SimulationResult
        """
        n = len(arrays["updated"])
        return cls(
            t=np.arange(n) * tau,
            tau=tau,
            params=dict(params or {}),
            **{name: np.asarray(arrays[name]) for name in ARRAY_FIELDS},
        )

    def derived(self, key: str, default: Any = None) -> Any:
        """A figure derived from the run's fields (``params["derived"]``: ``label``, ``bytes_per_update``,
        ``events``, ...), or from the top level of a result saved before they had a key of their own.

        Parameters
        ----------
        key : str
        default : object

        Returns
        -------
        object
        """
        derived = self.params.get("derived")
        if isinstance(derived, dict) and key in derived:
            return derived[key]
        return self.params.get(key, default)

    @property
    def controller(self) -> str:
        """The controller's display name (``ZD``, ``ETZD``, ...)."""
        return str(self.derived("controller_label", self.params.get("controller", "controller")))

    @property
    def saturated(self) -> np.ndarray:
        """Samples at which the actuator clipped a leg speed or stopped a leg at its stroke, (N,) bool."""
        return (self.flags & (L.FLAG_SPEED | L.FLAG_STROKE)) != 0

    @cached_property
    def error(self) -> np.ndarray:
        return self.pose_desired - self.pose_actual

    @cached_property
    def metrics(self) -> dict:
        """See :func:`etzd.metrics.compute_metrics`."""
        if self.t.size == 0:
            raise EtzdError("this result holds no samples")
        sizes = {k: self.derived(k) for k in ("bytes_per_update", "upload_bytes")}
        bytes_model = {k: int(v) for k, v in sizes.items() if v is not None}
        bytes_model["update_count"] = self.derived("events")  # a continuous-time run's count
        return compute_metrics(self.error, self.updated, self.u_applied, self.tau, self.u, self.flags, **bytes_model)

    @property
    def update_count(self) -> int:
        """Number of times the input was computed: the samples flagged in ``updated`` (ZD: every sample),
        or a continuous-time run's ``params["events"]`` (several can fall in one period)."""
        events = self.derived("events")
        return int(np.count_nonzero(self.updated)) if events is None else int(events)

    @property
    def label(self) -> str:
        return str(self.derived("label", "run"))

    @property
    def task_name(self) -> str:
        return str(self.params.get("task", "task"))

    def __len__(self) -> int:
        return int(self.t.size)

    # ------------------------------------------------------------------ export

    def columns(self) -> dict[str, np.ndarray]:
        """The per-sample arrays as named 1-D columns (the CSV's columns).

        Returns
        -------
        dict of str to ndarray, each shape (N,)
            ``t``; ``rd_*``, ``ra_*``, ``e_*`` per axis; ``u1..u6``, ``ua1..ua6``; ``updated``,
            ``saturated``, ``J``; ``l1..l6``.
        """
        cols: dict[str, np.ndarray] = {"t": self.t}
        for prefix, arr in (("rd_", self.pose_desired), ("ra_", self.pose_actual), ("e_", self.error)):
            cols.update({prefix + axis: arr[:, i] for i, axis in enumerate(AXES)})
        cols.update({f"u{i + 1}": self.u[:, i] for i in range(6)})
        cols.update({f"ua{i + 1}": self.u_applied[:, i] for i in range(6)})
        cols["updated"] = self.updated.astype(np.int64)
        cols["saturated"] = self.saturated.astype(np.int64)
        cols["J"] = self.J
        cols.update({f"l{i + 1}": self.leg_lengths[:, i] for i in range(6)})
        return cols

    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write one row per sample (deterministic ``%.17g`` text), atomically.

        Parameters
        ----------
        path : path-like
            The CSV file.

        Returns
        -------
        Path
            The file written.
        """
        return write_csv(path, self.columns(), int_columns=("updated", "saturated"))

    def summary(self) -> dict[str, Any]:
        """What :meth:`to_json` writes.

        Returns
        -------
        dict
            ``{"params", "metrics"}`` and, for a run made from a :class:`etzd.RunConfig`, its
            ``"config"`` (what ``etzd animate`` re-runs), with its files named unambiguously: by
            absolute path in ``"config"``, and by content in ``"inputs"`` (``{"task": "csv:<sha256>"}``,
            ``{"platform": <sha256>}``), so that a re-run of an edited file is refused, not silently
            another run.
        """
        out: dict[str, Any] = {"params": self.params, "metrics": self.metrics}
        if self.config is not None:
            config = self.config.resolved()
            out["config"] = config.to_dict()
            identity = config.identity()
            inputs = {k: identity[k] for k in ("task", "platform") if identity.get(k) != out["config"].get(k)}
            if inputs:
                out["inputs"] = inputs
        return out

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """The run's parameters and metrics as JSON (:meth:`summary`).

        Parameters
        ----------
        path : path-like, optional
            Where to write it, atomically; nothing is written when omitted.

        Returns
        -------
        str
            The JSON text.
        """
        text = json.dumps(self.summary(), indent=2, allow_nan=False) + "\n"
        if path is not None:
            atomic_write_text(path, text)
        return text

    def to_dataframe(self):
        """The per-sample columns as a pandas DataFrame (needs pandas).

        Returns
        -------
        pandas.DataFrame
            One row per sample, the columns of :meth:`columns`.

        Raises
        ------
        EtzdError
            When pandas is not installed.
        """
        try:
            import pandas as pd
        except ImportError:
            raise EtzdError("to_dataframe needs pandas: pip install pandas") from None
        return pd.DataFrame(self.columns())

    def plot(self, out_prefix: str | os.PathLike | None = None, formats=("png",)):
        """The paper's Figure 3-4 / 8-9 panels; see :func:`etzd.plotting.plot_run`.

        Parameters
        ----------
        out_prefix : path-like, optional
            Files ``{out_prefix}_pose.{fmt}`` and ``{out_prefix}_errors.{fmt}``; None returns the
            figures instead.
        formats : sequence of {"png", "svg", "pdf"}
            The file formats.

        Returns
        -------
        list of Path, or dict {"pose": Figure, "errors": Figure} when ``out_prefix`` is None
        """
        from .plotting import plot_run

        return plot_run(self, out_prefix, formats=formats)

    # ------------------------------------------------------------------ the platform in motion

    def animate(
        self, path: str | os.PathLike, platform: StewartPlatform | None = None, fps: float = 30, speed: float = 1.0
    ) -> Path:
        """Write a GIF or MP4 of the run; see :func:`etzd.animation.animate`.

        Parameters
        ----------
        path : path-like
            ``.gif`` (Pillow) or ``.mp4`` (needs ffmpeg).
        platform : StewartPlatform, optional
            The geometry to draw; by default the one the run used (``self.platform``, set by
            :func:`etzd.simulate`), else :meth:`etzd.StewartPlatform.default`.
        fps : float
            Frames per second.
        speed : float
            Simulated seconds per second of animation.

        Returns
        -------
        Path
            The file written.
        """
        return animation.animate(self, path, self._platform(platform), fps, speed)

    def plot_platform(self, t: float, platform: StewartPlatform | None = None):
        """A still of the platform at time ``t``; see :func:`etzd.animation.plot_platform`.

        Parameters
        ----------
        t : float
            Time, s; the nearest sample is drawn.
        platform : StewartPlatform, optional
            As in :meth:`animate`.

        Returns
        -------
        matplotlib.figure.Figure
        """
        return animation.plot_platform(self, t, self._platform(platform))

    def _platform(self, platform: StewartPlatform | None) -> StewartPlatform:
        if platform is not None:
            return platform
        return self.platform if self.platform is not None else StewartPlatform.default()
