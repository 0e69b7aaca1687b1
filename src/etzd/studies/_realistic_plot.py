"""The figure of the realistic-conditions study (:func:`etzd.studies.realistic.plot_realistic`)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

__all__ = ["plot_realistic"]


def plot_realistic(studies: Sequence[dict], out_path: str | os.PathLike, formats: Sequence[str] = ("png",)):
    """The study's figure: one panel per condition, each run's share of ZD's updates against its MAPE
    over the reference's, both tasks (circles rhomboid, squares ellipse), the best ones filled black,
    the target dashed.

    Parameters
    ----------
    studies : sequence of dict
        What :func:`etzd.studies.realistic.realistic_study` returns, one per task and condition.
    out_path : str or os.PathLike
        The figure's path; each format's suffix replaces its own.
    formats : sequence of str
        Image formats ("png", "svg", ...).

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    from matplotlib.ticker import LogFormatter

    from ..plotting import save_figure
    from ..plotting._style import _new_figure

    conditions = list(dict.fromkeys(s["condition"] for s in studies))
    fig = _new_figure((3.2 * len(conditions) + 0.6, 3.6))
    axes = np.atleast_1d(fig.subplots(1, len(conditions), squeeze=False)[0])
    markers = {"rhomboid": "o", "ellipse": "s"}
    colors = {
        "zoh": "tab:blue",
        "feedforward": "tab:orange",
        "foh": "tab:green",
        "feedforward-mean": "tab:purple",
        "feedforward-decay": "tab:red",
    }
    for ax, condition in zip(axes, conditions, strict=True):
        share, bound = next(
            (s["target"]["max_update_ratio"], s["target"]["max_MAPE_ratio"])
            for s in studies
            if s["condition"] == condition
        )
        for study in (s for s in studies if s["condition"] == condition):
            rows = [r for r in study["rows"] if r["error"] is None and r["controller"] != "zd"]
            for hold in dict.fromkeys(r["actuator"] for r in rows):
                pts = [(100 * r["update_ratio"], r["MAPE_ratio"]) for r in rows if r["actuator"] == hold]
                ax.scatter(
                    *zip(*pts, strict=True),
                    s=14,
                    marker=markers.get(study["task"], "^"),
                    alpha=0.55,
                    facecolors="none",
                    edgecolors=colors.get(hold, "k"),
                    label=f"{study['task']}, {hold}",
                )
            best = study["best"]
            if best is not None:
                ax.scatter(
                    [100 * best["update_ratio"]],
                    [best["MAPE_ratio"]],
                    label=f"{study['task']}: best",
                    s=60,
                    c="k",
                    marker=markers.get(study["task"], "^"),
                    zorder=5,
                )
        ax.axvline(100 * share, color="0.4", ls="--", lw=0.8)
        ax.axhline(bound, color="0.4", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):  # label the minor ticks too where a panel spans under two decades
            axis.set_major_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.6)))
            axis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.6)))
            axis.set_tick_params(which="minor", labelsize=7)
        ax.set_title(f"{condition}: ≤ {100 * share:g}% at ≤ {bound:g}x")
        ax.set_xlabel("updates, % of ZD's")
    axes[0].set_ylabel("MAPE / best ZD's under the condition")
    legend: dict = {}  # every label of every panel, once (a task's best may be in another panel only)
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    if legend:
        axes[0].legend(list(legend.values()), list(legend), fontsize=7, loc="upper right")
    return save_figure(fig, out_path, formats)
