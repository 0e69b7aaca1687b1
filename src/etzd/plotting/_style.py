"""The look every etzd figure shares: the Okabe-Ito palette, the rc style, a new Agg figure, group colours."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

# Okabe & Ito (2008), "Color universal design".
_BLUE, _VERMILLION, _ORANGE, _SKY_BLUE = "#0072B2", "#D55E00", "#E69F00", "#56B4E9"
_GREEN, _PURPLE, _BLACK, _GREY = "#009E73", "#CC79A7", "#000000", "#999999"
CONTROLLER_COLORS = {"ZD": _BLUE, "ETZD": _VERMILLION}
_OTHER_COLORS = (_GREEN, _ORANGE, _PURPLE, _SKY_BLUE, _BLACK)

FORMATS = ("png", "svg", "pdf")
DPI = 150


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
            "svg.hashsalt": "etzd",  # the SVG's element ids the same in every save, not random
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


def _sci_y(ax: Axes) -> None:
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0), useMathText=True)
