"""The Pareto study's figure: update count (and bytes) against accuracy per trigger and hold."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ._save import _finish, save_figure
from ._style import _BLACK, _BLUE, _GREEN, _GREY, _ORANGE, _PURPLE, _SKY_BLUE, _VERMILLION, _new_figure, _style

if TYPE_CHECKING:
    from matplotlib.axes import Axes

_TRIGGER_COLORS = (_VERMILLION, _ORANGE, _GREEN, _SKY_BLUE, _PURPLE, _GREY)
_HOLD_MARKERS = ("o", "s", "^", "D", "v")


def _pareto_panel(ax: Axes, rows: Sequence[Mapping[str, Any]], x: str, front: str, styles: dict) -> None:
    colors, markers = styles["colors"], styles["markers"]
    groups: dict[tuple[str, str], list] = {}
    for row in rows:
        groups.setdefault((row["controller"], row["actuator"]), []).append(row)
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
    triggers = list(dict.fromkeys(r["controller"] for r in rows))
    holds = list(dict.fromkeys(r["actuator"] for r in rows))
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
