"""The figures of one run: pose and errors over time, the 3-D path, the updates (the paper's Figures 3-4, 8-9)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import EtzdError
from ._save import _check_formats, _finish, _save_all
from ._style import (
    _BLACK,
    _GREEN,
    _GREY,
    _PURPLE,
    CONTROLLER_COLORS,
    _controller_of,
    _group_colors,
    _new_figure,
    _sci_y,
    _style,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# Per-axis lines (x/phi, y/theta, z/psi): colour and dash, so they stay apart in greyscale too.
_AXIS_STYLES = ((_BLACK, "-"), (_GREEN, "--"), (_PURPLE, "-."))

_POSITION_NAMES = ("X", "Y", "Z")
_ANGLE_NAMES = (r"\phi", r"\theta", r"\psi")


def _run_arrays(result: Any) -> dict[str, np.ndarray]:
    """Validate the arrays of a result and return them as float / bool numpy arrays."""
    try:
        arrays = {
            name: np.asarray(getattr(result, name), dtype=float)
            for name in ("t", "pose_desired", "pose_actual", "error")
        }
        arrays["updated"] = np.asarray(result.updated, dtype=bool)
    except AttributeError as exc:
        raise EtzdError(f"plot_run: result lacks an attribute ({exc})") from exc
    n = arrays["t"].shape[0] if arrays["t"].ndim == 1 else -1
    if n < 2:
        raise EtzdError(f"plot_run: result.t must have shape (N,) with N >= 2, got {arrays['t'].shape}")
    for name, shape in (("pose_desired", (n, 6)), ("pose_actual", (n, 6)), ("error", (n, 6)), ("updated", (n,))):
        if arrays[name].shape != shape:
            raise EtzdError(f"plot_run: result.{name} must have shape {shape}, got {arrays[name].shape}")
    return arrays


def _plot_axes(ax: Axes, t: np.ndarray, values: np.ndarray, labels: Sequence[str]) -> None:
    for column, label, (color, dash) in zip(values.T, labels, _AXIS_STYLES, strict=True):
        ax.plot(t, column, color=color, linestyle=dash, label=label)
    low, high = ax.get_ylim()
    ax.set_ylim(low, high + 0.22 * (high - low))  # headroom for the legend, clear of the curves
    ax.set_xlim(t[0], t[-1] + (t[-1] - t[-2]))  # the run covers [t_0, t_N)
    ax.legend(loc="upper right", ncols=3)


def _pose_figure(data: dict[str, np.ndarray], color: str, heading: str) -> Figure:
    fig = _new_figure((12.0, 5.8))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.35, 1.0))
    ax_p = fig.add_subplot(grid[0, 0])
    ax_q = fig.add_subplot(grid[1, 0], sharex=ax_p)
    t, desired, actual = data["t"], data["pose_desired"], data["pose_actual"]
    _plot_axes(ax_p, t, desired[:, :3], [f"$p_{n}$" for n in _POSITION_NAMES])
    ax_p.set(title="(a) desired positions", ylabel="position (m)")
    ax_p.tick_params(labelbottom=False)
    _plot_axes(ax_q, t, desired[:, 3:], [f"$q_{n}$" for n in _ANGLE_NAMES])
    ax_q.set(title="(b) desired orientations", xlabel="t (s)", ylabel="angle (rad)")
    fig.align_ylabels([ax_p, ax_q])
    _path_3d(fig.add_subplot(grid[:, 1], projection="3d"), desired, actual, color)
    fig.suptitle(heading)
    return fig


def _path_3d(ax: Axes, desired: np.ndarray, actual: np.ndarray, color: str) -> None:
    from matplotlib.ticker import MaxNLocator

    ax.plot(*desired[:, :3].T, color=_GREY, linewidth=3.2, alpha=0.8, label="desired path")
    ax.plot(*actual[:, :3].T, color=color, linewidth=1.1, linestyle="--", label="actual trajectory")
    ax.scatter(*desired[0, :3], color=_BLACK, s=18, depthshade=False, label="start", zorder=5)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    limits = _path_limits(desired, actual)
    for set_limits, (low, high) in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), limits, strict=True):
        set_limits(low, high)
    ax.set(xlabel="x (m)", ylabel="y (m)", zlabel="z (m)", title="(c) desired path and actual trajectory")
    ax.set_box_aspect((1.0, 1.0, 0.75), zoom=0.76)
    ax.tick_params(labelsize=8)
    ax.zaxis.set_tick_params(pad=8)  # at the default pad the z tick marks hide the minus signs
    ax.zaxis.labelpad = 12
    ax.legend(loc="upper left")


#: Each axis of the 3-D path panel spans at least this share of the path's largest extent.
PATH_AXIS_SHARE = 0.2


def _path_limits(desired: np.ndarray, actual: np.ndarray) -> list[tuple[float, float]]:
    """x, y, z limits around both curves, each axis spanning at least :data:`PATH_AXIS_SHARE` of the
    desired path's largest extent: an axis the path barely moves along is not zoomed onto the
    tracking error (a 20 nm error then looks like the gap it is, not like a metre)."""
    points = np.concatenate([desired[:, :3], actual[:, :3]])
    points = points[np.all(np.isfinite(points), axis=1)]
    if points.size == 0:
        return [(-1.0, 1.0)] * 3
    low, high = points.min(axis=0), points.max(axis=0)
    floor = PATH_AXIS_SHARE * float(np.ptp(desired[:, :3], axis=0).max()) / 2.0
    half = np.maximum((high - low) / 2.0 * 1.05, max(floor, 1e-6))
    mid = (low + high) / 2.0
    return [(float(m - h), float(m + h)) for m, h in zip(mid, half, strict=True)]


def _sci_text(value: float) -> str:
    """``2.29e-06`` as mathtext ``2.29×10⁻⁶``."""
    if not np.isfinite(value) or value == 0.0:
        return f"{value:g}"
    exponent = int(np.floor(np.log10(abs(value))))
    return rf"{value / 10.0**exponent:.2f}$\times 10^{{{exponent}}}$"


def _metric_text(metrics: Mapping[str, Any], names: Sequence[str], unit: str) -> str:
    parts = [f"{name} {_sci_text(float(metrics[name]))} {unit}" for name in names if metrics.get(name) is not None]
    return f" ({', '.join(parts)})" if parts else ""


def _errors_figure(
    data: dict[str, np.ndarray], metrics: Mapping[str, Any], color: str, label: str, heading: str
) -> Figure:
    fig = _new_figure((12.0, 5.8))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.35, 1.0))
    ax_p = fig.add_subplot(grid[0, 0])
    ax_q = fig.add_subplot(grid[1, 0], sharex=ax_p)
    t, error = data["t"], data["error"]
    _plot_axes(ax_p, t, error[:, :3], [f"$e_{n}$" for n in _POSITION_NAMES])
    ax_p.set(title="(a) position errors" + _metric_text(metrics, ("MAPE", "AAPE"), "m"), ylabel="error (m)")
    ax_p.tick_params(labelbottom=False)
    _plot_axes(ax_q, t, error[:, 3:], [f"$e_{n}$" for n in _ANGLE_NAMES])
    ax_q.set(title="(b) orientation errors" + _metric_text(metrics, ("MAOE", "AAOE"), "rad"), xlabel="t (s)")
    ax_q.set_ylabel("error (rad)")
    for ax in (ax_p, ax_q):
        _sci_y(ax)
    fig.align_ylabels([ax_p, ax_q])
    _update_panel(fig.add_subplot(grid[:, 1]), t, data["updated"], color, label)
    fig.suptitle(heading)
    return fig


def _update_panel(ax: Axes, t: np.ndarray, updated: np.ndarray, color: str, label: str) -> None:
    count = np.cumsum(updated)
    n = updated.size
    ax.plot(
        t,
        np.arange(1, n + 1),
        color=CONTROLLER_COLORS["ZD"],
        linestyle="--",
        linewidth=1.6,
        label=f"ZD: every sample, k+1 ({n})",
    )
    ax.plot(t, count, color=color, label=f"{label} ({count[-1]})")
    share = 100.0 * count[-1] / n
    ax.set(
        title=f"(c) control update count: {count[-1]} of {n} ({share:.2f}%)",
        xlabel="t (s)",
        ylabel="cumulative update count",
    )
    ax.set_ylim(0, n * 1.04)
    ax.set_xlim(t[0], t[-1] + (t[-1] - t[-2]))
    ax.legend(loc="upper left")


def plot_run(
    result: Any,
    out_prefix: str | os.PathLike[str] | None = None,
    formats: Sequence[str] = ("png",),
    title: str | None = None,
) -> list[Path] | dict[str, Figure]:
    """Plot one simulation as the paper's Figures 3-4 (rhomboid) / 8-9 (ellipse).

    Parameters
    ----------
    result : simulation result
        Has ``t`` (N,) s; ``pose_desired``, ``pose_actual``, ``error`` (N, 6) as
        ``[x, y, z, phi, theta, psi]`` (m, rad); ``updated`` (N,) bool; ``metrics`` (dict with
        ``MAPE``, ``AAPE``, ``MAOE``, ``AAOE``, shown when present); ``label``, ``task_name`` str.
    out_prefix : path-like or None
        Files are ``{out_prefix}_pose.{fmt}`` and ``{out_prefix}_errors.{fmt}``; parent folders are
        created. None returns the figures instead.
    formats : sequence of {"png", "svg", "pdf"}
    title : str, optional
        Figure heading; default ``"{task_name}: {label}"``.

    Returns
    -------
    list of Path, or dict {"pose": Figure, "errors": Figure} when ``out_prefix`` is None.
        "pose": desired positions, desired orientations, 3D desired path vs actual trajectory.
        "errors": position errors (m), orientation errors (rad), cumulative update count vs ZD's k+1.
    """
    chosen = _check_formats(formats)
    data = _run_arrays(result)
    label = str(getattr(result, "label", "") or _controller_of(result) or "run")
    heading = title if title is not None else f"{getattr(result, 'task_name', '') or 'task'}: {label}"
    color = _group_colors([_controller_of(result)])[_controller_of(result)]
    metrics = getattr(result, "metrics", None) or {}
    with _style():
        figures = {
            "pose": _finish(_pose_figure(data, color, heading)),
            "errors": _finish(_errors_figure(data, metrics, color, label, heading)),
        }
        if out_prefix is None:
            return figures
        prefix = Path(out_prefix)
        return [
            path
            for name, fig in figures.items()
            for path in _save_all(fig, prefix.with_name(f"{prefix.name}_{name}"), chosen)
        ]
