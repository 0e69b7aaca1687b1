"""A reproduction's figures saved by a forked process while this one goes on to the next experiment.

Rendering a figure (PNG and SVG) costs this process about a second, while the workers of the pool
wait for the next batch; a forked process renders it instead, on the core the pool leaves idle
between batches.  The targets are checked here first (a folder or a FIFO in the way is refused at
once, with the usual error), one figure is rendered at a time, and an error of the rendering
process is raised here when the next figure is saved or when :meth:`BackgroundFigures.wait` is
called, which the reproduction does before it returns.  Where no process can fork, figures are
saved in this process.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Sequence
from pathlib import Path

from .._io import check_output_path
from ..errors import OutputError
from ..plotting import save_figure
from ..plotting._save import _check_formats

__all__ = ["BackgroundFigures"]


def _forget_fonts() -> None:
    """Drop the fonts inherited from the parent: a FreeType face reads its file through a descriptor
    whose offset parent and child share, so both reading glyphs at once corrupts them.  matplotlib
    empties its font cache at a fork; the laid-out mathtext it keeps still holds the parent's faces."""
    from matplotlib import font_manager, mathtext

    font_manager._get_font.cache_clear()
    parsed = getattr(mathtext.MathTextParser, "_parse_cached", None)
    if parsed is not None and hasattr(parsed, "cache_clear"):
        parsed.cache_clear()


def _render(fig, stem: Path, formats: tuple[str, ...], conn) -> None:
    """The forked process: save the figure, send None or the error."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's; this one finishes its files
    try:
        _forget_fonts()
        save_figure(fig, stem, formats)
        conn.send(None)
    except BaseException as exc:  # every failure goes back to the parent
        try:
            conn.send(exc)
        except Exception:  # an exception that does not pickle: its text
            conn.send(OutputError(f"{stem}: {type(exc).__name__}: {exc}"))
    finally:
        conn.close()


class BackgroundFigures:
    """Saves figures in a forked process, one at a time (see the module's docstring)."""

    def __init__(self) -> None:
        self._pending: tuple | None = None  # (process, connection, stem)

    @staticmethod
    def available() -> bool:
        """Whether figures can be rendered by a forked process here."""
        return "fork" in multiprocessing.get_all_start_methods()

    def save(self, fig, stem: str | os.PathLike, formats: Sequence[str]) -> list[Path]:
        """Save ``fig`` once per format, as :func:`etzd.plotting.save_figure` does, in a forked process.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure (not used by this process afterwards).
        stem : path-like
            The files' path without a suffix.
        formats : sequence of str
            The formats.

        Returns
        -------
        list of Path
            The files being written, in the formats' order.
        """
        chosen = _check_formats(formats)
        stem = Path(stem)
        paths = [stem.with_name(f"{stem.name}.{fmt}") for fmt in chosen]
        for path in paths:
            check_output_path(path)
        self.wait()
        if not self.available():
            return save_figure(fig, stem, chosen)
        context = multiprocessing.get_context("fork")
        receive, send = context.Pipe(duplex=False)
        process = context.Process(target=_render, args=(fig, stem, chosen, send), name="etzd-figure", daemon=True)
        process.start()
        send.close()
        self._pending = (process, receive, stem)
        return paths

    def wait(self) -> None:
        """Wait for the figure being saved; raise its error, if it failed.

        Raises
        ------
        Exception
            What saving the figure raised (an :class:`~etzd.errors.OutputError` if the process ended
            without saying).
        """
        if self._pending is None:
            return
        process, receive, stem = self._pending
        self._pending = None
        try:
            error = receive.recv()
        except EOFError:
            error = OutputError(f"{stem}: the process saving this figure ended without finishing")
        finally:
            receive.close()
            process.join()
        if error is not None:
            raise error
