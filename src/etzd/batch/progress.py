"""The progress bar of long commands: runs done, rate and time left, on stderr (tqdm)."""

from __future__ import annotations

import sys

from tqdm import tqdm

__all__ = ["progress_bar"]


def progress_bar(total: int, label: str = "runs", enabled: bool = True, stream=None) -> tqdm:
    """A tqdm bar over ``total`` runs, drawn only when ``enabled`` and ``stream`` (default stderr) is a terminal.

    Use as a context manager; ``bar.update(n)`` after each ``n`` finished runs.

    Parameters
    ----------
    total : int
        Runs to do.
    label : str
        The bar's label.
    enabled : bool
        Draw it at all.
    stream : file-like, optional
        Where to draw; stderr when omitted.

    Returns
    -------
    tqdm.tqdm
    """
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    active = bool(enabled and total > 0 and isatty is not None and isatty())
    return tqdm(
        total=total,
        desc=label,
        unit="run",
        file=stream,
        disable=not active,
        dynamic_ncols=True,
        mininterval=0.1,
        bar_format="{desc:<14} {bar} {n_fmt}/{total_fmt} [{elapsed}<{remaining}, {rate_fmt}]",
    )
