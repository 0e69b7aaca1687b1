"""The paper's update counts, explained (not in the paper): which plausible implementation of its
equations reproduces ETZD's 13080 (rhomboid) and 12440 (ellipse) updates, if any.

Every variant is a run configuration -- options of the loop, the sensor and the plant, nothing
special-cased here -- run at the paper's two settings (rhomboid gamma = 15, lambda = 50 with ZD for
Table 2; ellipse gamma = 25, lambda = 100) and over lambda on :data:`LAMBDA_GRIDS`:

* measurement: exact, or Gaussian noise of deviation sigma (:data:`SIGMAS`, log-spaced) on the
  pose or on the leg lengths (pose by forward kinematics); the twist of the held input, the
  backward difference of the measured poses, or that difference low-pass filtered
  (:class:`etzd.Sensor`);
* discretisation: the sampled loop (forward Euler of the paper's model); the held input integrated
  by an adaptive Dormand-Prince 5(4) per period (plant ``"pose-rk45"``); a continuous-time run
  with the trigger as an event function (``RunConfig.discretisation``);
* model: the paper's, the consistent one, the paper's Jacobian on the real plant, MuJoCo;
* the trigger's ``e_dot`` from the held input or from the command just computed
  (``RunConfig.trigger_input``).

The noise settings cross the paper's and the consistent model with the three twists; the other
models run noise-free with each twist and with the :data:`ADOPTED` noise settings closest to the
paper under the paper's model.  Each noisy variant is drawn with seed 0; the closest ones are run
again with seeds 1-4 (:data:`SPREAD_SEEDS`).  The distance to the paper is :func:`distance`.

The modules: :mod:`.variants` (what is tried), :mod:`.score` (how close it comes), :mod:`.run` (the
runs and the registered experiment), :mod:`.report` (the files and the report's section).
"""

from __future__ import annotations

# the public names, and the ones the other experiments and the tests use
from .report import render_mechanism  # noqa: F401
from .run import _mujoco_available, mechanism  # noqa: F401
from .score import COUNT_SCALE, MIN_DIP, distance, interior_minimum  # noqa: F401
from .variants import (  # noqa: F401
    ADOPTED,
    CONTINUOUS,
    CROSS_MODELS,
    LAMBDA_GRIDS,
    LITERAL,
    MODELS,
    SIGMAS,
    SPREAD_SEEDS,
    TWISTS,
    Variant,
    _fixed_variants,
    cross_variants,
    make_variant,
    refined_variants,
)

__all__ = [
    "SIGMAS",
    "TWISTS",
    "MODELS",
    "LAMBDA_GRIDS",
    "ADOPTED",
    "SPREAD_SEEDS",
    "Variant",
    "cross_variants",
    "refined_variants",
    "distance",
    "interior_minimum",
    "mechanism",
]
