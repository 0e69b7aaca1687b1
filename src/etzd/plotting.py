"""Figures of the paper: one run (Figures 3-4, 8-9) and parameter sweeps (Figures 5-7, 10-12).

matplotlib is imported inside the functions, so ``import etzd`` stays light. Figures are built
with :class:`matplotlib.figure.Figure` on an Agg canvas, never through ``pyplot``: no global
figure registry, no backend switch, safe in threads and worker processes. Every file is written
atomically (temporary file in the same folder, then :func:`os.replace`).

Colours are the Okabe-Ito colour-blind-safe palette; ZD is always blue and ETZD always vermillion.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ._io import atomic_path
from .errors import EtzdError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_run", "plot_sweep", "plot_pareto", "plot_mechanism", "save_figure"]

# Okabe & Ito (2008), "Color universal design".
_BLUE, _VERMILLION, _ORANGE, _SKY_BLUE = "#0072B2", "#D55E00", "#E69F00", "#56B4E9"
_GREEN, _PURPLE, _BLACK, _GREY = "#009E73", "#CC79A7", "#000000", "#999999"
CONTROLLER_COLORS = {"ZD": _BLUE, "ETZD": _VERMILLION}
_OTHER_COLORS = (_GREEN, _ORANGE, _PURPLE, _SKY_BLUE, _BLACK)
# Per-axis lines (x/phi, y/theta, z/psi): colour and dash, so they stay apart in greyscale too.
_AXIS_STYLES = ((_BLACK, "-"), (_GREEN, "--"), (_PURPLE, "-."))
_METRIC_STYLES = (("-", "o"), ("--", "s"), (":", "^"), ("-.", "D"))

FORMATS = ("png", "svg", "pdf")
DPI = 150
DEFAULT_PANELS = (("update_count",), ("MAPE", "AAPE"), ("MAOE", "AAOE"))
_METRIC_UNITS = {"MAPE": "m", "AAPE": "m", "MAOE": "rad", "AAOE": "rad"}
_PARAM_LABELS = {"gamma": r"$\gamma$ (s$^{-1}$)", "lambda": r"$\lambda$ (s$^{-1}$)"}
_MAX_MARKERS = 40  # beyond this many points per line, markers only clutter

_POSITION_NAMES = ("X", "Y", "Z")
_ANGLE_NAMES = (r"\phi", r"\theta", r"\psi")


def _style():
    """The one rc context every etzd figure is drawn and saved under."""
    import matplotlib as mpl

    return mpl.rc_context(
        {
            "font.size": 10,
            "axes.titlesize": 10.5,
            "axes.labelsize": 10,
            "xtick.labelsize": 9,
            "ytick.labelsize": 9,
            "legend.fontsize": 8.5,
            "legend.framealpha": 0.85,
            "figure.titlesize": 12,
            "axes.grid": True,
            "grid.alpha": 0.35,
            "grid.linewidth": 0.6,
            "lines.linewidth": 1.3,
            "lines.markersize": 4,
            "axes.prop_cycle": mpl.cycler(color=[_BLUE, _VERMILLION, *_OTHER_COLORS]),
            "figure.dpi": DPI,
            "savefig.dpi": DPI,
            "svg.fonttype": "none",
        }
    )


def _new_figure(figsize: tuple[float, float]) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _group_colors(names: Sequence[str]) -> dict[str, str]:
    """ZD and ETZD get their fixed colours; other groups take the rest of the palette in order."""
    others = iter(_OTHER_COLORS * (1 + len(names) // len(_OTHER_COLORS)))
    return {name: CONTROLLER_COLORS.get(name.upper()) or next(others) for name in names}


def _controller_of(result: Any) -> str:
    """The controller name of a result: its ``controller`` attribute, else the label's first word."""
    controller = getattr(result, "controller", None)
    name = controller if isinstance(controller, str) else getattr(controller, "name", None)
    if not isinstance(name, str):
        name = re.split(r"[\s(:,]", str(getattr(result, "label", "")).strip(), maxsplit=1)[0]
    return name


# --------------------------------------------------------------------------------------------
# Atomic output
# --------------------------------------------------------------------------------------------


def _check_formats(formats: Sequence[str]) -> tuple[str, ...]:
    if isinstance(formats, str):
        formats = (formats,)
    chosen = tuple(dict.fromkeys(f.lower().lstrip(".") for f in formats))
    bad = [f for f in chosen if f not in FORMATS]
    if not chosen or bad:
        raise EtzdError(f"formats: expected a non-empty subset of {FORMATS}, got {tuple(formats)!r}")
    return chosen


def _save_atomic(fig: Figure, path: Path, fmt: str) -> Path:
    """Write ``fig`` to ``path`` atomically (:func:`etzd._io.atomic_path`)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:
        fig.savefig(handle, format=fmt, dpi=DPI)
    return path


def _finish(fig: Figure) -> Figure:
    """Lay ``fig`` out under the style, so its ticks exist and are styled even if saved outside it."""
    # The first constrained-layout pass sizes margins for the tick labels of the axes before
    # they are resized; the pass of the next draw or save then settles, so no label is clipped.
    fig.get_layout_engine().execute(fig)
    return fig


def _save_all(fig: Figure, stem: Path, formats: Sequence[str]) -> list[Path]:
    return [_save_atomic(fig, stem.with_name(f"{stem.name}.{fmt}"), fmt) for fmt in formats]


# --------------------------------------------------------------------------------------------
# One run: Figures 3-4 / 8-9
# --------------------------------------------------------------------------------------------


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


def _sci_y(ax: Axes) -> None:
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0), useMathText=True)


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


# --------------------------------------------------------------------------------------------
# Sweeps: Figures 5-7 / 10-12
# --------------------------------------------------------------------------------------------


def _check_table(
    table: Sequence[Mapping[str, Any]],
    param: str,
    group: str,
    panels: Sequence[Sequence[str]],
    band: tuple[str, str] | None = None,
) -> None:
    if len(table) == 0:
        raise EtzdError("plot_sweep: the table is empty")
    needed = {param, group, *(m for panel in panels for m in panel)}
    if band is not None:
        needed |= {edge.format(m) for edge in band for panel in panels for m in panel}
    for i, row in enumerate(table):
        missing = sorted(needed - set(row))
        if missing:
            raise EtzdError(f"plot_sweep: row {i} lacks {missing}; it has {sorted(row)}")
    tasks = sorted({str(row["task"]) for row in table if "task" in row})
    if len(tasks) > 1 and group != "task":
        raise EtzdError(f"plot_sweep: the table mixes tasks {tasks}; plot one task at a time")


def _check_panels(metrics: Sequence[Sequence[str]]) -> tuple[tuple[str, ...], ...]:
    panels = tuple((panel,) if isinstance(panel, str) else tuple(panel) for panel in metrics)
    if not panels or any(len(panel) == 0 for panel in panels):
        raise EtzdError(f"plot_sweep: metrics must be a non-empty sequence of non-empty panels, got {metrics!r}")
    return panels


def _series(table: Sequence[Mapping[str, Any]], param: str, group: str, metric: str) -> dict[str, tuple]:
    """``{group: (param values, metric values)}``, sorted by param; repeated param values are averaged."""
    series: dict[str, dict[float, list[float]]] = {}
    for i, row in enumerate(table):
        try:
            x, y = float(row[param]), np.nan if row[metric] is None else float(row[metric])
        except (TypeError, ValueError) as exc:
            raise EtzdError(f"plot_sweep: row {i}: {param} and {metric} must be numbers ({exc})") from exc
        series.setdefault(str(row[group]), {}).setdefault(x, []).append(y)
    return {
        name: (np.array(sorted(points)), np.array([np.mean(points[x]) for x in sorted(points)]))
        for name, points in series.items()
    }


def _group_order(names: Sequence[str]) -> list[str]:
    """ZD first, then ETZD, then the rest alphabetically."""
    rank = {"ZD": 0, "ETZD": 1}
    return sorted(names, key=lambda name: (rank.get(name.upper(), 2), name))


def _panel_ylabel(panel: Sequence[str]) -> str:
    if tuple(panel) == ("update_count",):
        return "control update count"
    units = {_METRIC_UNITS.get(metric) for metric in panel}
    kind = {"m": "position error (m)", "rad": "orientation error (rad)"}
    return kind[units.pop()] if len(units) == 1 and None not in units else ", ".join(panel)


def _sweep_panel(
    ax: Axes,
    table: Sequence[Mapping[str, Any]],
    param: str,
    group: str,
    panel: Sequence[str],
    colors: Mapping[str, str],
    log_y: bool | None,
    band: tuple[str, str] | None = None,
) -> None:
    for index, metric in enumerate(panel):
        dash, marker = _METRIC_STYLES[index % len(_METRIC_STYLES)]
        series = _series(table, param, group, metric)
        edges = None if band is None else [_series(table, param, group, edge.format(metric)) for edge in band]
        for name in _group_order(list(series)):
            x, y = series[name]
            if edges is not None and x.size == 1:  # a band of one point is an error bar
                low, high = edges[0][name][1], edges[1][name][1]
                ax.errorbar(x, y, yerr=[y - low, high - y], color=colors[name], capsize=4, linestyle="none")
            elif edges is not None:
                ax.fill_between(x, edges[0][name][1], edges[1][name][1], color=colors[name], alpha=0.2, linewidth=0)
            # ZD is drawn first and wider, so an ETZD line lying on it leaves a visible blue rim.
            width, size = (2.6, 6.5) if name.upper() == "ZD" else (1.3, 4.0)
            ax.plot(
                x,
                y,
                color=colors[name],
                linestyle=dash,
                linewidth=width,
                markersize=size,
                marker=marker if x.size <= _MAX_MARKERS else None,
                label=name if len(panel) == 1 else f"{name} {metric}",
            )
    _scale_y(ax, panel, log_y)
    ax.set_ylabel(_panel_ylabel(panel))
    ax.legend(loc="best")


def _scale_y(ax: Axes, panel: Sequence[str], log_y: bool | None) -> None:
    """Log scale if asked, or by default for error panels whose data spans at least a decade."""
    from matplotlib.ticker import MaxNLocator

    values = np.concatenate([np.asarray(line.get_ydata(), dtype=float) for line in ax.get_lines()])
    positive = values[np.isfinite(values) & (values > 0)]
    counts = tuple(panel) == ("update_count",)
    if log_y is None:
        log_y = not counts and positive.size > 0 and positive.max() >= 10.0 * positive.min()
    if log_y and positive.size > 0:
        ax.set_yscale("log")
    elif counts:
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    else:
        _sci_y(ax)
        if positive.size == values[np.isfinite(values)].size:
            ax.set_ylim(bottom=0.0)  # non-negative errors: show their size against zero


def plot_sweep(
    table: Sequence[Mapping[str, Any]],
    param: str,
    out_path: str | os.PathLike[str] | None,
    metrics: Sequence[Sequence[str]] = DEFAULT_PANELS,
    group: str | None = None,
    log_x: bool = False,
    log_y: bool | None = None,
    title: str | None = None,
    formats: Sequence[str] = ("png",),
    band: tuple[str, str] | None = None,
) -> list[Path] | Figure:
    """Plot metrics over a swept parameter, one line per group (paper Figures 5-7, 10-12).

    Parameters
    ----------
    table : sequence of dict
        One row per run with keys ``group`` (e.g. ``controller``: "ZD" / "ETZD"), ``param`` and every
        metric named in ``metrics``; an optional ``task`` key must take one value. Rows that share a
        group and a parameter value are averaged.
    param : str
        Swept parameter, e.g. "gamma" (Figures 5, 10) or "lambda" (Figures 6-7, 11-12).
    out_path : path-like or None
        Output file; its suffix is replaced by each format's (``fig.png`` -> ``fig.svg``). Parent
        folders are created. None returns the figure.
    metrics : sequence of sequence of str
        One panel per inner sequence, default ``(("update_count",), ("MAPE", "AAPE"), ("MAOE", "AAOE"))``.
    group : str or None
        Row key whose values give the lines; ZD is always blue and ETZD vermillion.  None: the
        controller's display name ``label`` when the rows have one (a sweep's table), else ``controller``.
    log_x : bool
        Logarithmic parameter axis.
    log_y : bool or None
        Logarithmic metric axes. None (default): log for error panels whose values span a decade or
        more (errors fall exponentially in λ, paper Figures 6 and 11), linear otherwise and for counts.
    title : str, optional
        Figure heading; default names the task and the parameter.
    formats : sequence of {"png", "svg", "pdf"}
    band : (str, str), optional
        Keys of a band's lower and upper edge drawn around each line, as templates of the metric's
        name, e.g. ``("{}_ci_low", "{}_ci_high")`` (a Monte Carlo sweep's 95% interval of the mean).

    Returns
    -------
    list of Path written, or the Figure when ``out_path`` is None.
    """
    if group is None:
        group = "label" if table and all("label" in row for row in table) else "controller"
    panels = _check_panels(metrics)
    chosen = _check_formats(formats)
    _check_table(table, param, group, panels, band)
    colors = _group_colors(_group_order(list({str(row[group]) for row in table})))
    with _style():
        ncols = 2 if len(panels) == 4 else len(panels)  # four panels as the paper's 2 x 2 (Figures 6, 11)
        nrows = -(-len(panels) // ncols)
        fig = _new_figure((4.3 * ncols, 3.9 * nrows))
        axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True).ravel()
        for letter, ax, panel in zip("abcdefghijklmnopqrstuvwxyz", axes, panels, strict=False):
            _sweep_panel(ax, table, param, group, panel, colors, log_y, band)
            ax.set_title(f"({letter}) " + " & ".join(_metric_title(m) for m in panel))
            ax.set_xlabel(_PARAM_LABELS.get(param, param))
            if log_x:
                ax.set_xscale("log")
        if len(colors) > 3 and all(len(panel) == 1 for panel in panels):
            # many groups: one legend for the figure, below the panels, instead of one over each curve set
            handles, labels = axes[0].get_legend_handles_labels()
            for ax in axes:
                if ax.get_legend() is not None:
                    ax.get_legend().remove()
            fig.legend(handles, labels, loc="outside lower center", ncols=len(labels))
        fig.suptitle(title if title is not None else _sweep_heading(table, param))
        _finish(fig)
        if out_path is None:
            return fig
        path = Path(out_path)
        return _save_all(fig, path.with_suffix("") if path.suffix.lstrip(".").lower() in FORMATS else path, chosen)


def _metric_title(metric: str) -> str:
    return "control update count" if metric == "update_count" else metric


def _sweep_heading(table: Sequence[Mapping[str, Any]], param: str) -> str:
    tasks = sorted({str(row["task"]) for row in table if "task" in row})
    symbol = {"gamma": "γ", "lambda": "λ"}.get(param, param)
    return f"{tasks[0] + ': ' if len(tasks) == 1 else ''}metrics over {symbol}"


def save_figure(fig: Figure, out_path: str | os.PathLike[str], formats: Sequence[str] = ("png",)) -> list[Path]:
    """Save a figure returned by :func:`plot_run` / :func:`plot_sweep` (``out_path=None``).

    Under the etzd style, atomically, once per format.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    out_path : path-like
        The file; its suffix is replaced by each format's.
    formats : sequence of {"png", "svg", "pdf"}
        The formats to write.

    Returns
    -------
    list of Path
        The files written.
    """
    chosen = _check_formats(formats)
    path = Path(out_path)
    stem = path.with_suffix("") if path.suffix.lstrip(".").lower() in FORMATS else path
    with _style():
        return _save_all(fig, stem, chosen)


# --------------------------------------------------------------------------------------------
# Updates (and bytes) against accuracy: the Pareto study
# --------------------------------------------------------------------------------------------

_TRIGGER_COLORS = (_VERMILLION, _ORANGE, _GREEN, _SKY_BLUE, _PURPLE, _GREY)
_HOLD_MARKERS = ("o", "s", "^", "D", "v")


def _pareto_panel(ax: Axes, rows: Sequence[Mapping[str, Any]], x: str, front: str, styles: dict) -> None:
    colors, markers = styles["colors"], styles["markers"]
    groups: dict[tuple[str, str], list] = {}
    for row in rows:
        groups.setdefault((row["trigger"], row["hold"]), []).append(row)
    for (trigger, hold), group in groups.items():
        ax.scatter(
            [r["MAPE"] for r in group], [r[x] for r in group], s=22, marker=markers[hold], color=colors[trigger],
            alpha=0.75, lw=0,
        )  # fmt: skip
    on_front = sorted((r for r in rows if r[front]), key=lambda r: r["MAPE"])
    if on_front:
        ax.step([r["MAPE"] for r in on_front], [r[x] for r in on_front], where="post", color=_BLACK, lw=1.0, zorder=3)
        ax.scatter(
            [r["MAPE"] for r in on_front], [r[x] for r in on_front], s=60, facecolors="none", edgecolors=_BLACK,
            lw=1.0, zorder=4, label="Pareto front",
        )  # fmt: skip
    reference = styles["reference"]
    ax.scatter(reference["MAPE"], reference[x], s=140, marker="*", color=_BLUE, zorder=5, label="ZD (reference)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    if x == "update_count":
        _target_boxes(ax, reference, styles["targets"])
    ax.set_xlabel("MAPE (m)")
    ax.set_ylabel({"update_count": "update count", "bytes_sent": "bytes sent"}[x])


def _target_boxes(ax: Axes, reference: Mapping[str, Any], targets: Sequence[tuple[str, float, float]]) -> None:
    """Each target's corner: at most ``share`` of ZD's updates at at most ``ratio`` x ZD's MAPE."""
    (x0, _), (y0, _) = ax.get_xlim(), ax.get_ylim()
    for (label, share, ratio), dash in zip(targets, ("--", ":", "-."), strict=False):
        x, y = ratio * reference["MAPE"], share * reference["update_count"]
        ax.plot([x0, x, x], [y, y, y0], ls=dash, color=_GREY, lw=1.0, zorder=2)
        # At the corner's far (left) end, where the front has few points to hide.
        ax.annotate(label, (x0, y), xytext=(4, 3), textcoords="offset points", fontsize=7.5, color=_GREY)
    ax.set_xlim(left=x0)
    ax.set_ylim(bottom=y0)


def plot_pareto(
    rows: Sequence[Mapping[str, Any]],
    reference: Mapping[str, Any],
    out_path: str | os.PathLike[str] | None = None,
    title: str = "",
    formats: Sequence[str] = ("png",),
    targets: Sequence[tuple[str, float, float]] = (),
):
    """Update count (left) and bytes sent (right) against MAPE, log-log, one colour per trigger and
    one marker per hold; the front (``front_updates``, ``front_bytes``) circled and joined, ZD a star.

    Parameters
    ----------
    rows : sequence of dict
        One per run, with ``trigger``, ``hold``, ``MAPE``, ``update_count``, ``bytes_sent`` and the
        two front flags.
    reference : dict
        ZD's ``MAPE``, ``update_count`` and ``bytes_sent``.
    out_path : path-like, optional
        The file (its suffix replaced per format); None returns the figure.
    title : str
        The figure's heading.
    formats : sequence of {"png", "svg", "pdf"}
        The formats to write.
    targets : sequence of (str, float, float)
        ``(label, share of ZD's updates, MAPE / ZD's MAPE)`` corners drawn dashed on the left panel.

    Returns
    -------
    list of Path written, or the Figure when ``out_path`` is None
    """
    from matplotlib.lines import Line2D

    rows = [r for r in rows if r.get("MAPE") is not None]
    triggers = list(dict.fromkeys(r["trigger"] for r in rows))
    holds = list(dict.fromkeys(r["hold"] for r in rows))
    styles = {
        "colors": dict(zip(triggers, _TRIGGER_COLORS * len(triggers), strict=False)),
        "markers": dict(zip(holds, _HOLD_MARKERS * len(holds), strict=False)),
        "reference": reference,
        "targets": targets,
    }
    with _style():
        fig = _new_figure((11.0, 4.8))
        axes = fig.subplots(1, 2)
        _pareto_panel(axes[0], rows, "update_count", "front_updates", styles)
        _pareto_panel(axes[1], rows, "bytes_sent", "front_bytes", styles)
        trigger_handles = [Line2D([], [], ls="", marker="o", color=styles["colors"][t], label=t) for t in triggers]
        hold_handles = [Line2D([], [], ls="", marker=styles["markers"][h], color=_GREY, label=h) for h in holds]
        first = axes[0].legend(handles=trigger_handles, title="trigger", loc="upper right")
        axes[0].add_artist(first)
        axes[0].legend(loc="lower left")
        axes[1].legend(handles=hold_handles, title="hold", loc="upper right")
        if title:
            fig.suptitle(title)
        _finish(fig)
        if out_path is None:
            return fig
        return save_figure(fig, out_path, formats)


# --------------------------------------------------------------------------------------------
# The paper-mechanism search
# --------------------------------------------------------------------------------------------

_TWIST_COLORS = {"ideal": _BLUE, "difference": _VERMILLION, "filtered": _GREEN}
_MODEL_DASHES = ("-", "--", ":", "-.")


def plot_mechanism(
    entries: Sequence[Mapping[str, Any]],
    paper_shares: Mapping[str, float],
    models: Sequence[str],
    twists: Sequence[str],
    out_path: str | os.PathLike[str] | None = None,
    formats: Sequence[str] = ("png",),
):
    """ETZD's updates (% of the samples) against the noise deviation: rows = task, columns = where the
    noise is (pose, leg lengths); one colour per twist, one dash per model; the paper's share dashed
    black, each twist's noise-free share a dotted line of its colour.

    Parameters
    ----------
    entries : sequence of dict
        Each with ``model``, ``measurement`` (``"exact"``, ``"pose"``, ``"legs"``), ``sigma``,
        ``twist`` and ``shares`` (``{task: update count / samples, or None}``).
    paper_shares : dict of str to float
        The paper's update share per task (its rows, in order).
    models : sequence of str
        The models drawn, one dash each.
    twists : sequence of str
        The twists drawn, one colour each.
    out_path : path-like, optional
        The file (its suffix replaced per format); None returns the figure.
    formats : sequence of {"png", "svg", "pdf"}
        The formats to write.

    Returns
    -------
    list of Path written, or the Figure when ``out_path`` is None
    """
    tasks = list(paper_shares)
    with _style():
        fig = _new_figure((10.5, 7.0))
        axes = fig.subplots(len(tasks), 2, sharex=True, squeeze=False)
        for row, task in enumerate(tasks):
            for col, (where, name) in enumerate((("pose", "noise on the pose"), ("legs", "noise on the leg lengths"))):
                ax = axes[row, col]
                for twist in twists:
                    for dash, model in zip(_MODEL_DASHES, models, strict=False):
                        line = sorted(
                            (e["sigma"], 100.0 * e["shares"][task])
                            for e in entries
                            if e["model"] == model
                            and e["twist"] == twist
                            and e["measurement"] == where
                            and e["shares"][task] is not None
                        )
                        if line:
                            color = _TWIST_COLORS.get(twist, _GREY)
                            sigmas, shares = zip(*line, strict=True)
                            ax.plot(sigmas, shares, ls=dash, marker="o", color=color, label=f"{model}, twist {twist}")
                    exact = [
                        e["shares"][task]
                        for e in entries
                        if e["model"] == models[0] and e["twist"] == twist and e["measurement"] == "exact"
                    ]
                    if exact and exact[0] is not None:
                        ax.axhline(100.0 * exact[0], ls=":", lw=1.0, color=_TWIST_COLORS.get(twist, _GREY))
                share = 100.0 * paper_shares[task]
                ax.axhline(share, ls="--", lw=1.2, color=_BLACK, label=f"paper ({share:.2f}%)")
                ax.set_xscale("log")
                ax.set_title(f"{task}: {name}")
                ax.set_ylabel("ETZD updates (% of samples)")
                if row == len(tasks) - 1:
                    ax.set_xlabel(r"noise deviation $\sigma$ (m, rad)")
        axes[0, 0].legend(loc="lower left", fontsize=7.5)
        fig.suptitle("ETZD's updates under measurement noise (dotted: noise-free, per twist)")
        _finish(fig)
        if out_path is None:
            return fig
        return save_figure(fig, out_path, formats)
