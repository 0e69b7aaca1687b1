"""The paper's figures and tables (paper §3): the published numbers, the experiment registry, the
experiments (§3.1 rhomboid, §3.2 ellipse, the model comparison) and ``report.md``.

Each experiment is registered under its name (``fig3`` ... ``fig12``, ``table2``, ``table-ellipse``,
``models``) with the paper section it reproduces and a one-line description.  It receives a
:class:`Context` (output folder, model, horizon, grid resolution, and a shared
:class:`etzd.batch.Runner`), writes its figure (PNG, SVG) and the CSV of every number plotted into
the output folder, returns a JSON-able summary, and renders its own section of ``report.md`` from it.
Figures that share runs (3/4, 6/7, 8/9, 11/12, the tables) share them through the runner: nothing
is simulated twice in one reproduction.
"""

from __future__ import annotations

# The experiment modules register their experiments on import, in the paper's order: §3.1, §3.2, models;
# then beyond the paper: pareto, paper-mechanism, realistic.
from . import rhomboid  # noqa: F401

# isort: split
from . import ellipse  # noqa: F401

# isort: split
from . import models  # noqa: F401

# isort: split
from . import pareto  # noqa: F401

# isort: split
from . import mechanism  # noqa: F401

# isort: split
from . import realistic_report  # noqa: F401

# isort: split
from .context import GRIDS, Context
from .lag import lag_analysis
from .models import MODEL_VARIANTS, NOISE_SENSOR
from .published import CLAIMS, ELLIPSE, PAPER, RHOMBOID
from .registry import EXPERIMENTS, Experiment, get, names
from .report import build_report, load_summaries
from .reproduce import Reproduction, reproduce, run, run_one

__all__ = [
    "Experiment",
    "EXPERIMENTS",
    "Context",
    "GRIDS",
    "PAPER",
    "CLAIMS",
    "RHOMBOID",
    "ELLIPSE",
    "NOISE_SENSOR",
    "MODEL_VARIANTS",
    "names",
    "get",
    "run",
    "run_one",
    "reproduce",
    "Reproduction",
    "build_report",
    "load_summaries",
    "lag_analysis",
]
