"""The gallery's image scraper for etzd's figures.

etzd draws on Agg canvases of its own and never through pyplot, so sphinx-gallery's matplotlib
scraper, which asks pyplot for its figures, does not see them.  After each block of an example this
scraper saves every figure the example holds in a variable (directly, or in a dict, list or tuple)
that it has not saved before.  Figures that pyplot manages are left to the matplotlib scraper,
which runs after this one (it closes them).
"""

from __future__ import annotations

from typing import Any

from matplotlib.figure import Figure
from sphinx_gallery.scrapers import figure_rst

# The figures already saved, per example file (kept alive, so that no new figure reuses an id).
_SEEN: dict[str, dict[int, Figure]] = {}


def _figures_in(value: Any) -> list[Figure]:
    if isinstance(value, Figure):
        return [value]
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, (list, tuple)):
        return [v for v in value if isinstance(v, Figure)]
    return []


def etzd_figures(block, block_vars: dict, gallery_conf: dict, **kwargs: Any) -> str:
    """Save the example's new etzd figures and return their reST (sphinx-gallery's scraper interface).

    Parameters
    ----------
    block : tuple
        The executed block.
    block_vars : dict
        The block's variables: ``example_globals``, ``image_path_iterator``, ``src_file``.
    gallery_conf : dict
        The gallery's configuration.
    **kwargs
        Unused.

    Returns
    -------
    str
        The reST of the saved images (empty when there are none).
    """
    seen = _SEEN.setdefault(str(block_vars["src_file"]), {})
    paths = []
    for value in list(block_vars["example_globals"].values()):
        for fig in _figures_in(value):
            if id(fig) in seen:
                continue
            seen[id(fig)] = fig
            if getattr(fig.canvas, "manager", None) is not None:  # pyplot's: the matplotlib scraper saves it
                continue
            path = next(block_vars["image_path_iterator"])
            fig.savefig(path)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
