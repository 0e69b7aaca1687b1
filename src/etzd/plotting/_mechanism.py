"""The paper-mechanism search's figure."""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from ._save import _finish, save_figure
from ._style import _BLACK, _BLUE, _GREEN, _GREY, _VERMILLION, _new_figure, _style

if TYPE_CHECKING:
    pass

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
