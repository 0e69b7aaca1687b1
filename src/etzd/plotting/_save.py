"""Writing figures: the formats, each file atomically, under the etzd style."""

from __future__ import annotations

import os
from collections.abc import Sequence
from contextvars import ContextVar
from pathlib import Path
from typing import TYPE_CHECKING

from .._io import atomic_path
from ..errors import EtzdError
from ._style import DPI, FORMATS, _style

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: What saves the figures instead of :func:`save_figure` itself, in this thread: a reproduction's
#: ``etzd.paper._figures.DeferredFigures`` while one runs, else None.
DEFERRED: ContextVar = ContextVar("etzd_deferred_figures", default=None)


#: No date in the files (matplotlib stamps SVG and PDF with the time of the save), so that one figure
#: saved twice gives the same bytes.
_METADATA = {"svg": {"Date": None}, "pdf": {"CreationDate": None}}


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
        fig.savefig(handle, format=fmt, dpi=DPI, metadata=_METADATA.get(fmt))
    return path


def _finish(fig: Figure) -> Figure:
    """Lay ``fig`` out under the style, so its ticks exist and are styled even if saved outside it.

    Inside a reproduction (``DEFERRED`` set) it only marks ``fig``: the forked process that saves it
    lays it out first (:func:`_save_all`), and this one goes on to the next experiment."""
    # The first constrained-layout pass sizes margins for the tick labels of the axes before
    # they are resized; the pass of the next draw or save then settles, so no label is clipped.
    if DEFERRED.get() is not None:  # inside a reproduction: the process that saves it lays it out
        fig._etzd_layout_pending = True
        return fig
    fig.get_layout_engine().execute(fig)
    return fig


def _save_all(fig: Figure, stem: Path, formats: Sequence[str]) -> list[Path]:
    """Save ``fig`` once per format, after the layout :func:`_finish` left pending, if any.  The first save
    lays it out; the others keep that layout, since a constrained-layout pass costs about as much as the
    drawing itself (the figure's engine is back after)."""
    engine = fig.get_layout_engine()
    if getattr(fig, "_etzd_layout_pending", False):
        fig._etzd_layout_pending = False
        engine.execute(fig)
    paths = []
    try:
        for fmt in formats:
            paths.append(_save_atomic(fig, stem.with_name(f"{stem.name}.{fmt}"), fmt))
            if engine is not None:
                fig.set_layout_engine("none")
    finally:
        if engine is not None:
            fig.set_layout_engine(engine)
    return paths


def save_figure(fig: Figure, out_path: str | os.PathLike[str], formats: Sequence[str] = ("png",)) -> list[Path]:
    """Save a figure returned by :func:`plot_run` / :func:`plot_sweep` (``out_path=None``).

    Under the etzd style, atomically, once per format.  Inside a reproduction
    (:func:`etzd.paper.reproduce`, :func:`etzd.paper.run`), a forked process writes the files while
    the reproduction goes on; they are all written when it returns.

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
    deferred = DEFERRED.get()
    if deferred is not None:
        return deferred.save(fig, stem, chosen)
    return _save_here(fig, stem, chosen)


def _save_here(fig: Figure, stem: Path, formats: tuple[str, ...]) -> list[Path]:
    """:func:`save_figure` in this process, ``formats`` checked."""
    with _style():
        return _save_all(fig, stem, formats)
