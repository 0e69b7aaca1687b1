"""Figures: one run (Figures 3-4, 8-9), parameter sweeps (Figures 5-7, 10-12), the Pareto study, the mechanism search.

matplotlib is imported inside the functions, so ``import etzd`` stays light. Figures are built
with :class:`matplotlib.figure.Figure` on an Agg canvas, never through ``pyplot``: no global
figure registry, no backend switch, safe in threads and worker processes. Every file is written
atomically (temporary file in the same folder, then :func:`os.replace`).

Colours are the Okabe-Ito colour-blind-safe palette; ZD is always blue and ETZD always vermillion.

The modules behind this package: ``_style`` (palette, rc style, a new figure), ``_save`` (formats and
atomic files), and one module per family of figures: ``_run`` (one run), ``_sweep`` (parameter sweeps),
``_pareto`` (the Pareto study) and ``_mechanism`` (the paper-mechanism search).
"""

from __future__ import annotations

from ._mechanism import plot_mechanism
from ._pareto import plot_pareto
from ._run import plot_run
from ._save import save_figure
from ._sweep import plot_sweep

__all__ = ["plot_run", "plot_sweep", "plot_pareto", "plot_mechanism", "save_figure"]
