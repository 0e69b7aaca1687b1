"""The figures of a parameter sweep: metrics over gamma or lambda per controller (the paper's Figures 5-7, 10-12)."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import EtzdError
from ._save import _check_formats, _finish, _save_all
from ._style import FORMATS, _group_colors, _new_figure, _sci_y, _style

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

_METRIC_STYLES = (("-", "o"), ("--", "s"), (":", "^"), ("-.", "D"))

DEFAULT_PANELS = (("update_count",), ("MAPE", "AAPE"), ("MAOE", "AAOE"))
_METRIC_UNITS = {"MAPE": "m", "AAPE": "m", "MAOE": "rad", "AAOE": "rad"}
_PARAM_LABELS = {"gamma": r"$\gamma$ (s$^{-1}$)", "lambda": r"$\lambda$ (s$^{-1}$)"}
_MAX_MARKERS = 40  # beyond this many points per line, markers only clutter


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
