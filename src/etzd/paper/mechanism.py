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
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..batch.table import record_row, rows_to_csv
from ..config import RunConfig
from ..plants import PLANTS
from ..plotting import plot_mechanism
from ..sensors import Sensor
from .context import Context
from .markdown import pct, section, table
from .published import ELLIPSE, PAPER, RHOMBOID
from .registry import experiment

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

#: Deviations of the measurement noise: m on positions and leg lengths, rad on angles (half decades).
SIGMAS = tuple(float(f"{10.0 ** (e / 2):.3g}") for e in range(-18, -9))
TWISTS = ("ideal", "difference", "filtered")
#: The models: the run configuration fields each sets.
MODELS: dict[str, dict[str, Any]] = {
    "paper model": {"plant": "pose", "jacobian": "paper"},
    "consistent model": {"plant": "legs", "jacobian": "exact"},
    "paper's Jacobian on the real plant": {"plant": "legs", "jacobian": "paper"},
    "paper model, RK45 per period": {"plant": "pose-rk45", "jacobian": "paper"},
    "MuJoCo plant": {"plant": "mujoco", "jacobian": "exact"},
}
#: Continuous-time runs of the paper's model (the trigger an event function), noise-free: the names of
#: :data:`etzd.continuous.DISCRETISATIONS` and their labels.
CONTINUOUS = {
    "continuous": "continuous time, the trigger an event function",
    "continuous-dwell": "continuous time, the trigger an event function silenced for one period after an update",
}
CROSS_MODELS = ("paper model", "consistent model")
#: The literal implementation: the paper's model, exact measurement, the sampled loop.
LITERAL = "paper model; exact, twist ideal"
#: The ``lambda`` grids of the sweeps (:data:`etzd.paper.GRIDS`); continuous-time runs sweep the coarse ones.
LAMBDA_GRIDS = {"rhomboid": "mechanism-rhomboid", "ellipse": "mechanism-ellipse"}
COARSE_GRIDS = {"rhomboid": "mechanism-coarse-rhomboid", "ellipse": "mechanism-coarse-ellipse"}
#: How many noise settings are refined in sigma, and the steps of the refinement (eighths of a decade).
REFINED = 3
REFINE_STEPS = (-3, -2, -1, 1, 2, 3)
#: How many of the closest noise settings under the paper's model the other models adopt (MuJoCo: one).
ADOPTED = 3
#: Seeds of the re-runs of the closest noisy variants (seed 0 is the grid's).
SPREAD_SEEDS = (1, 2, 3, 4)
SPREAD_VARIANTS = 5
_SETTINGS = {"rhomboid": RHOMBOID, "ellipse": ELLIPSE}
_COUNTS = {"rhomboid": PAPER["table2"]["ETZD"]["update_count"], "ellipse": PAPER["ellipse"]["update_count"]}
# the paper's counts as shares of its 16000 samples: what a run of another duration is compared with
_SHARES = {task: count / PAPER["samples"] for task, count in _COUNTS.items()}
# (task, error metric, the paper's bound)
_BOUNDS = (
    ("rhomboid", "MAPE", PAPER["rhomboid_bounds"]["position"]),
    ("rhomboid", "MAOE", PAPER["rhomboid_bounds"]["orientation"]),
    ("ellipse", "MAPE", PAPER["ellipse"]["position"]),
    ("ellipse", "MAOE", PAPER["ellipse"]["orientation"]),
)
_TABLE2 = ("MAPE", "AAPE", "MAOE", "AAOE")


@dataclass(frozen=True)
class Variant:
    """One plausible implementation: its label, what it varies and the run fields that make it."""

    label: str
    group: str
    model: str
    measurement: str = "exact"  # "exact", "pose" or "legs" (where the noise is)
    sigma: float = 0.0
    twist: str = "ideal"
    trigger_input: str = "held"
    discretisation: str = "sampled"
    seed: int = 0
    fields: dict = field(default_factory=dict, compare=False)

    @property
    def setting(self) -> tuple[str, float, str]:
        """The measurement setting (where the noise is, its sigma, the twist)."""
        return (self.measurement, self.sigma, self.twist)


def _sensor(measurement: str, sigma: float, twist: str, seed: int) -> Sensor | None:
    if measurement == "exact":
        return None if twist == "ideal" else Sensor(0.0, 0.0, twist, seed)
    if measurement == "pose":
        return Sensor(sigma, sigma, twist, seed)
    return Sensor(0.0, 0.0, twist, seed, leg_length_std=sigma)


def _measurement_text(measurement: str, sigma: float, twist: str) -> str:
    where = {"exact": "exact", "pose": f"pose noise σ = {sigma:g}", "legs": f"leg noise σ = {sigma:g} m"}[measurement]
    return f"{where}, twist {twist}"


def make_variant(model: str, group: str, measurement="exact", sigma=0.0, twist="ideal", **extra) -> Variant:
    """The variant of ``model`` with that measurement (``extra``: trigger_input, discretisation, seed)."""
    seed = extra.get("seed", 0)
    fields_ = {**MODELS[model], "sensor": _sensor(measurement, sigma, twist, seed)}
    label = f"{model}; {_measurement_text(measurement, sigma, twist)}"
    if extra.get("trigger_input", "held") != "held":
        fields_["trigger_input"] = extra["trigger_input"]
        label += "; trigger sees the command just computed"
    if extra.get("discretisation", "sampled") != "sampled":
        fields_["discretisation"] = extra["discretisation"]
        label += f"; {CONTINUOUS[extra['discretisation']]}"
    if seed:
        label += f"; seed {seed}"
    return Variant(label, group, model, measurement, sigma, twist, fields=fields_, **extra)


def cross_variants() -> list[Variant]:
    """The measurement x twist cross under the paper's and the consistent model."""
    settings = [("exact", 0.0)] + [(where, s) for where in ("pose", "legs") for s in SIGMAS]
    return [
        make_variant(model, "measurement", where, sigma, twist)
        for model in CROSS_MODELS
        for where, sigma in settings
        for twist in TWISTS
    ]


def refined_variants(entries: Sequence[dict]) -> list[Variant]:
    """Finer sigmas around the :data:`REFINED` noise settings of the paper's model whose counts come
    closest to the paper's (``D_counts``): ``sigma 10^(j/8)`` for ``j`` in :data:`REFINE_STEPS`, within
    the range of :data:`SIGMAS` and not on its grid."""
    noisy = [
        e
        for e in entries
        if e["group"] == "measurement" and e["model"] == "paper model" and e["measurement"] != "exact"
        and e["distance"]["counts"] is not None
    ]  # fmt: skip
    noisy.sort(key=lambda e: (e["distance"]["counts"], e["label"]))
    out = []
    for e in noisy[:REFINED]:
        for j in REFINE_STEPS:
            sigma = float(f"{e['sigma'] * 10.0 ** (j / 8):.3g}")
            if SIGMAS[0] <= sigma <= SIGMAS[-1] and sigma not in SIGMAS:
                out.append(make_variant("paper model", "measurement (refined)", e["measurement"], sigma, e["twist"]))
    return list(dict.fromkeys(out))


def _fixed_variants(mujoco: bool) -> list[Variant]:
    out = [
        make_variant(m, "model", twist=t)
        for m in ("paper's Jacobian on the real plant", "paper model, RK45 per period")
        for t in TWISTS
    ]
    if mujoco:
        out.append(make_variant("MuJoCo plant", "model"))
    out += [make_variant("paper model", "discretisation", discretisation=name) for name in CONTINUOUS]
    out += [make_variant(m, "trigger input", trigger_input="new") for m in CROSS_MODELS]
    return out


# --------------------------------------------------------------------------------------------
# The runs of a variant and its numbers
# --------------------------------------------------------------------------------------------


def _grids(variant: Variant) -> dict[str, str]:
    return LAMBDA_GRIDS if variant.discretisation == "sampled" else COARSE_GRIDS


def _specs(ctx: Context, variant: Variant) -> list[RunConfig]:
    """Rhomboid ZD and ETZD and ellipse ETZD at the paper's settings, then the two lambda sweeps."""
    fields_ = variant.fields
    rh, el = RHOMBOID, ELLIPSE
    specs = [
        ctx.spec("rhomboid", "ZD", rh["lam"], **fields_),
        ctx.spec("rhomboid", "ETZD", rh["lam"], rh["gamma"], **fields_),
        ctx.spec("ellipse", "ETZD", el["lam"], el["gamma"], **fields_),
    ]
    for task, grid in _grids(variant).items():
        specs += [ctx.spec(task, "ETZD", lam, _SETTINGS[task]["gamma"], **fields_) for lam in ctx.grid(grid)]
    return specs


#: An interior minimum of the update count over lambda must lie this share of the samples below both
#: ends of the sweep (a dip of a few updates in a flat curve is noise, not a minimum).
MIN_DIP = 0.02


def interior_minimum(lams: Sequence[float], counts: Sequence[int | None], samples: int) -> float | None:
    """The lambda of the fewest updates when that minimum is inside the grid, at least
    :data:`MIN_DIP` of the ``samples`` below both ends; else None (also when a run failed)."""
    if len(counts) < 3 or any(c is None for c in counts):
        return None
    low = min(counts)
    if min(counts[0], counts[-1]) - low < MIN_DIP * samples:
        return None
    return float(lams[counts.index(low)])


def _numbers(ctx: Context, variant: Variant, rows: Sequence[dict]) -> dict:
    zd, rh, el = rows[:3]
    failed = [r["error"] for r in rows[:3] if r["error"] is not None]
    out: dict[str, Any] = {
        "failed": failed[0] if failed else None,
        "counts": {"rhomboid": rh["update_count"], "ellipse": el["update_count"]},
        "shares": {"rhomboid": rh["update_ratio"], "ellipse": el["update_ratio"]},
        "table2": {"ZD": {m: zd[m] for m in _TABLE2}, "ETZD": {m: rh[m] for m in _TABLE2}},
        "ellipse": {m: el[m] for m in ("MAPE", "MAOE")},
        "sweeps": {},
    }
    start = 3
    for task, grid in _grids(variant).items():
        lams = ctx.grid(grid)
        block = rows[start : start + len(lams)]
        start += len(lams)
        counts = [r["update_count"] for r in block]
        out["sweeps"][task] = {
            "lambda": lams,
            "update_count": counts,
            "MAPE": [r["MAPE"] for r in block],
            "interior_minimum": interior_minimum(lams, counts, max(r["samples"] or 0 for r in block)),
            "failed": sum(r["error"] is not None for r in block),
        }
    out["distance"] = distance(out, {task: ctx.grid(grid)[-1] for task, grid in LAMBDA_GRIDS.items()})
    return out


#: The relative count difference that weighs as much as a missing minimum over lambda in :func:`distance`.
COUNT_SCALE = 0.1


def distance(numbers: dict, grid_end: dict[str, float]) -> dict:
    """The distance to the paper's numbers, ``D = D_counts + D_bounds + D_lambda`` (0: all reproduced).

    Each part is 1 for a plain miss: a count 10% off, an error bound exceeded tenfold, no minimum over
    lambda on one task.

    * ``D_counts = (|s_r / 0.8175 - 1| + |s_e / 0.7775 - 1|) / 0.1``: the relative differences of ETZD's
      update counts as shares of the samples (13080 and 12440 of 16000 in the paper), per 10%;
    * ``D_bounds``: over the four error bounds the paper states (rhomboid max|e_pos| and max|e_ori|
      below 3e-6; ellipse below 3e-6 and 1.5e-6), the decades by which a bound is exceeded,
      ``max(0, log10(value / bound))``;
    * ``D_lambda``: per task, ``|lambda* - lambda_paper| / grid end`` when the sweep's update count has an
      interior minimum at ``lambda*``, else 1 (the paper: 1000 rhomboid, 2000 ellipse).

    A variant whose runs at the paper's settings fail has no distance (None) and ranks last.
    """
    if numbers["failed"] is not None:
        return {"counts": None, "bounds": None, "lambda": None, "total": None}
    counts = sum(abs(numbers["shares"][t] / _SHARES[t] - 1.0) for t in _SHARES) / COUNT_SCALE
    values = {("rhomboid", m): numbers["table2"]["ETZD"][m] for m in ("MAPE", "MAOE")}
    values.update({("ellipse", m): numbers["ellipse"][m] for m in ("MAPE", "MAOE")})
    bounds = sum(max(0.0, math.log10(values[(t, m)] / b)) for t, m, b in _BOUNDS)
    lam = 0.0
    for task, block in numbers["sweeps"].items():
        at = block["interior_minimum"]
        lam += 1.0 if at is None else abs(at - PAPER["argmin_lambda"][task]) / grid_end[task]
    return {"counts": counts, "bounds": bounds, "lambda": lam, "total": counts + bounds + lam}


def _within(numbers: dict, tolerance: float = 0.02) -> bool:
    """Both ETZD update counts within ``tolerance`` of the paper's."""
    if numbers["failed"] is not None:
        return False
    return all(abs(numbers["shares"][t] / _SHARES[t] - 1.0) <= tolerance for t in _SHARES)


def _run(ctx: Context, variants: Sequence[Variant], label: str) -> list[dict]:
    """The numbers of every variant, all runs submitted at once (and recalled when stored)."""
    specs = [_specs(ctx, v) for v in variants]
    flat = [s for group in specs for s in group]
    rows = [record_row(r) for r in ctx.runner.metrics(flat, label=label)]
    out, start = [], 0
    for variant, group in zip(variants, specs, strict=True):
        out.append(_numbers(ctx, variant, rows[start : start + len(group)]))
        start += len(group)
    return out


def _entry(variant: Variant, numbers: dict) -> dict:
    return {
        "label": variant.label,
        "group": variant.group,
        "model": variant.model,
        "measurement": variant.measurement,
        "sigma": variant.sigma,
        "twist": variant.twist,
        "trigger_input": variant.trigger_input,
        "discretisation": variant.discretisation,
        "plant": variant.fields.get("plant"),
        "jacobian": variant.fields.get("jacobian"),
        "seed": variant.seed,
        "within_2pct": _within(numbers),
        **numbers,
    }


def _rank_key(entry: dict) -> tuple:
    total = entry["distance"]["total"]
    return (math.inf if total is None else total, entry["label"])


@experiment(
    "paper-mechanism",
    "§3.1-3.2",
    "which plausible implementation of the paper's equations reproduces its update counts (not in the paper)",
    lambda summary: render_mechanism(summary),
)
def mechanism(ctx: Context) -> dict:
    mujoco = _mujoco_available()
    cross = cross_variants()
    fixed = _fixed_variants(mujoco)
    numbers = _run(ctx, [*cross, *fixed], "paper-mechanism")
    entries = [_entry(v, n) for v, n in zip([*cross, *fixed], numbers, strict=True)]
    # the noise settings whose counts come closest to the paper's, refined in sigma
    refined = refined_variants(entries)
    entries += [_entry(v, n) for v, n in zip(refined, _run(ctx, refined, "paper-mechanism refined"), strict=True)]
    # the noise settings closest to the paper under the paper's model, adopted by the other models
    paper_noisy = sorted(
        (e for e in entries if e["model"] == "paper model" and e["group"].startswith("measurement")),
        key=_rank_key,
    )
    adopted = [(e["measurement"], e["sigma"], e["twist"]) for e in paper_noisy if e["measurement"] != "exact"]
    adopted = adopted[:ADOPTED]
    others = ["paper's Jacobian on the real plant", "paper model, RK45 per period"]
    extra = [make_variant(m, "model", *s) for m in others for s in adopted]
    if mujoco and adopted:
        extra.append(make_variant("MuJoCo plant", "model", *adopted[0]))
    entries += [_entry(v, n) for v, n in zip(extra, _run(ctx, extra, "paper-mechanism models"), strict=True)]
    ranked = sorted(entries, key=_rank_key)
    # the closest noisy variants again with other seeds
    noisy = [e for e in ranked if e["measurement"] != "exact"][:SPREAD_VARIANTS]
    spread_variants = [
        make_variant(e["model"], e["group"], e["measurement"], e["sigma"], e["twist"], seed=s)
        for e in noisy
        for s in SPREAD_SEEDS
    ]
    spread_numbers = _run(ctx, spread_variants, "paper-mechanism seeds")
    spread = []
    for i, e in enumerate(noisy):
        block = spread_numbers[i * len(SPREAD_SEEDS) : (i + 1) * len(SPREAD_SEEDS)]
        spread.append(_spread(e, block))
    _write(ctx, ranked)
    return {
        "variants": ranked,
        "spread": spread,
        "paper": {"counts": _COUNTS, "argmin_lambda": PAPER["argmin_lambda"], "bounds": [list(b) for b in _BOUNDS]},
        "grid": {
            "sigmas": list(SIGMAS),
            "twists": list(TWISTS),
            "cross_models": list(CROSS_MODELS),
            "lambda": {task: ctx.grid(grid) for task, grid in LAMBDA_GRIDS.items()},
            "coarse_points": len(ctx.grid(COARSE_GRIDS["rhomboid"])),
            "variants": len(entries),
            "duration": ctx.duration or PAPER["samples"] * ctx.tau,
            "runs": sum(len(_specs(ctx, v)) for v in [*cross, *fixed, *refined, *extra, *spread_variants]),
            "refined": REFINED,
            "refine_steps": list(REFINE_STEPS),
            "mujoco": mujoco,
            "spread_seeds": [0, *SPREAD_SEEDS],
        },
    }


def _spread(entry: dict, numbers: Sequence[dict]) -> dict:
    """ETZD's counts of ``entry`` over seed 0 and :data:`SPREAD_SEEDS`: each seed's, mean, deviation."""
    out: dict[str, Any] = {"label": entry["label"], "within_2pct_every_seed": entry["within_2pct"]}
    for task in _COUNTS:
        counts = [entry["counts"][task], *(n["counts"][task] for n in numbers)]
        if any(c is None for c in counts):
            out[task] = {"counts": counts, "mean": None, "std": None}
            continue
        mean = sum(counts) / len(counts)
        std = math.sqrt(sum((c - mean) ** 2 for c in counts) / (len(counts) - 1))
        out[task] = {"counts": counts, "mean": mean, "std": std}
    out["within_2pct_every_seed"] = entry["within_2pct"] and all(_within(n) for n in numbers)
    return out


def _mujoco_available() -> bool:
    """Whether the MuJoCo plant can run (the optional extra ``etzd[mujoco]`` is installed)."""
    return "mujoco" in PLANTS and importlib.util.find_spec("mujoco") is not None


# --------------------------------------------------------------------------------------------
# Files and the report
# --------------------------------------------------------------------------------------------

_CSV = (
    "rank",
    "label",
    "group",
    "model",
    "plant",
    "jacobian",
    "discretisation",
    "measurement",
    "sigma",
    "twist",
    "trigger_input",
    "seed",
    "rhomboid_update_count",
    "ellipse_update_count",
    *(f"rhomboid_{c}_{m}" for c in ("ZD", "ETZD") for m in _TABLE2),
    "ellipse_ETZD_MAPE",
    "ellipse_ETZD_MAOE",
    "rhomboid_argmin_lambda",
    "ellipse_argmin_lambda",
    "D_counts",
    "D_bounds",
    "D_lambda",
    "D",
    "within_2pct",
    "failed",
)


def _csv_row(rank: int, e: dict) -> dict:
    d = e["distance"]
    return {
        "rank": rank,
        **{k: e[k] for k in ("label", "group", "model", "plant", "jacobian", "discretisation", "measurement")},
        **{k: e[k] for k in ("sigma", "twist", "trigger_input", "seed")},
        "rhomboid_update_count": e["counts"]["rhomboid"],
        "ellipse_update_count": e["counts"]["ellipse"],
        **{f"rhomboid_{c}_{m}": e["table2"][c][m] for c in ("ZD", "ETZD") for m in _TABLE2},
        "ellipse_ETZD_MAPE": e["ellipse"]["MAPE"],
        "ellipse_ETZD_MAOE": e["ellipse"]["MAOE"],
        "rhomboid_argmin_lambda": e["sweeps"]["rhomboid"]["interior_minimum"],
        "ellipse_argmin_lambda": e["sweeps"]["ellipse"]["interior_minimum"],
        "D_counts": d["counts"],
        "D_bounds": d["bounds"],
        "D_lambda": d["lambda"],
        "D": d["total"],
        "within_2pct": int(e["within_2pct"]),
        "failed": e["failed"],
    }


def _write(ctx: Context, ranked: Sequence[dict]) -> None:
    rows_to_csv([_csv_row(i + 1, e) for i, e in enumerate(ranked)], ctx.path("paper-mechanism.csv"), _CSV)
    sweeps = [
        {"label": e["label"], "task": task, "lambda": lam, "update_count": n, "MAPE": mape}
        for e in ranked
        for task, block in e["sweeps"].items()
        for lam, n, mape in zip(block["lambda"], block["update_count"], block["MAPE"], strict=True)
    ]
    rows_to_csv(sweeps, ctx.path("paper-mechanism-sweeps.csv"), ["label", "task", "lambda", "update_count", "MAPE"])
    cross = [e for e in ranked if e["group"].startswith("measurement")]
    ctx.figure(plot_mechanism(cross, _SHARES, CROSS_MODELS, TWISTS), "paper-mechanism")


def _count_cell(entry: dict, task: str) -> str:
    n = entry["counts"][task]
    if n is None:
        return "fails"
    return f"{n} ({100.0 * (entry['shares'][task] / _SHARES[task] - 1.0):+.1f}%)"


def _argmin_cell(entry: dict) -> str:
    cells = []
    for task in ("rhomboid", "ellipse"):
        at = entry["sweeps"][task]["interior_minimum"]
        cells.append("none" if at is None else f"{at:g}")
    return " / ".join(cells)


def _bounds_cell(entry: dict) -> str:
    if entry["failed"] is not None:
        return "–"
    met = 0
    for task, metric, bound in _BOUNDS:
        value = entry["table2"]["ETZD"][metric] if task == "rhomboid" else entry["ellipse"][metric]
        met += value < bound
    return f"{met}/4"


def _ranking_rows(entries: Sequence[dict], ranks: Sequence[int]) -> list[list[str]]:
    rows = []
    for rank, e in zip(ranks, entries, strict=True):
        total = e["distance"]["total"]
        rows.append(
            [
                str(rank),
                e["label"],
                _count_cell(e, "rhomboid"),
                _count_cell(e, "ellipse"),
                _bounds_cell(e),
                _argmin_cell(e),
                "–" if total is None else f"{total:.3f}",
            ]
        )
    return rows


_HEADER = [
    "rank",
    "variant",
    "rhomboid updates (vs 13080)",
    "ellipse updates (vs 12440)",
    "bounds met",
    "λ minimum (r / e)",
    "D",
]
TOP = 15


def _grid_text(grid: dict) -> str:
    lams = grid["lambda"]
    sigmas = ", ".join(f"{s:g}" for s in grid["sigmas"])
    skipped = "" if grid["mujoco"] else " (MuJoCo is not installed: its variants were skipped)"
    return (
        f"Grid: {grid['variants']} variants, {grid['runs']} runs of {grid['duration']:g} s. Measurement exact, or "
        f"Gaussian noise σ ∈ {{{sigmas}}} (m on positions and leg lengths, rad on angles) on the pose or on the leg "
        f"lengths, crossed with the twist ({', '.join(grid['twists'])}; the filter's time constant 5 ms) under the "
        f"{' and the '.join(grid['cross_models'])}; the {grid['refined']} noise settings of the paper's model whose "
        "counts come closest to the paper's refined in σ by eighths of a decade "
        f"({', '.join(f'{j:+d}' for j in grid['refine_steps'])}). The other models noise-free with each twist, "
        "and with the "
        f"{ADOPTED} noise settings closest to the paper under the paper's model{skipped}. The paper's model in "
        "continuous time (scipy's RK45 at ode45's default tolerances, compiled; the trigger an event function), "
        "plain and with the trigger silenced for one period after each update. The trigger seeing the command just "
        "computed. Each variant runs ZD and ETZD on the rhomboid (γ = 15, λ = 50), ETZD on the ellipse (γ = 25, "
        f"λ = 100), and ETZD over λ ∈ {{{lams['rhomboid'][0]:g}, …, {lams['rhomboid'][-1]:g}}} (rhomboid) and "
        f"{{{lams['ellipse'][0]:g}, …, {lams['ellipse'][-1]:g}}} (ellipse), {len(lams['rhomboid'])} points each "
        f"({grid['coarse_points']} in continuous time); noise seed 0."
    )


def render_mechanism(summary: dict) -> str:
    """The experiment's section: the grid, the metric, the ranking, the verdict and the seed spread."""
    variants = summary["variants"]
    literal = next(e for e in variants if e["label"] == LITERAL)
    rank_of = {e["label"]: i + 1 for i, e in enumerate(variants)}
    top = variants[:TOP]
    shown = [*top, *([] if literal in top else [literal])]
    lines = [
        _grid_text(summary["grid"]),
        "",
        "Distance to the paper, each part 1 for a plain miss: D = (|s_r/81.75% − 1| + |s_e/77.75% − 1|) / 10% (s: "
        "ETZD's update count as a share of the samples; the paper: 13080 and 12440 of 16000) + the decades by which "
        "each of the four stated error bounds is exceeded + per task |λ* − λ_paper| / (grid end) when the update "
        "count has an interior minimum at λ* over the λ sweep, else 1 (the paper: λ = 1000 rhomboid, 2000 ellipse). "
        "D = 0 reproduces everything.",
        "",
        table(_HEADER, _ranking_rows(shown, [rank_of[e["label"]] for e in shown])),
        "",
        *_verdict(summary),
        "",
    ]
    return section(summary, "\n".join(lines), model=False)


def _verdict(summary: dict) -> list[str]:
    variants = summary["variants"]
    within = [e for e in variants if e["within_2pct"]]
    spread = {s["label"]: s for s in summary["spread"]}
    literal = next(e for e in variants if e["label"] == LITERAL)
    best = variants[0]
    out = [
        f"The literal implementation (paper model, exact measurement, sampled loop) updates "
        f"{literal['counts']['rhomboid']} and {literal['counts']['ellipse']} times (D = "
        f"{literal['distance']['total']:.3f}, rank {variants.index(literal) + 1} of {len(variants)}).",
        "",
    ]
    if within:
        names = "; ".join(f"**{e['label']}** ({e['counts']['rhomboid']}, {e['counts']['ellipse']})" for e in within)
        out.append(f"**Within 2% of both counts: {len(within)} variant(s)**: {names}.")
        steady = [e for e in within if spread.get(e["label"], {}).get("within_2pct_every_seed")]
        noisy = [e for e in within if e["measurement"] != "exact"]
        if noisy:
            out.append(
                f"Of the noisy ones, {len(steady)} stay within 2% at every seed of the spread below "
                f"({', '.join(str(s) for s in summary['grid']['spread_seeds'])})."
            )
    else:
        out.append(
            f"**No variant reproduces both counts within 2%.** The closest is **{best['label']}** "
            f"({_count_cell(best, 'rhomboid')}, {_count_cell(best, 'ellipse')}, D = {best['distance']['total']:.3f})."
        )
    exact = [e for e in variants if e["measurement"] == "exact" and e["trigger_input"] == "held" and not e["failed"]]
    if exact:
        closest = min(exact, key=lambda e: e["distance"]["counts"])
        low = {t: min(e["counts"][t] for e in exact) for t in _COUNTS}
        out += [
            "",
            f"Noise-free variants ({len(exact)} that run: every model, discretisation and twist) update at least "
            f"{low['rhomboid']} (rhomboid) and {low['ellipse']} (ellipse) times; the closest to both counts is "
            f"{closest['label']} ({_count_cell(closest, 'rhomboid')}, {_count_cell(closest, 'ellipse')}).",
        ]
    out += ["", _discretisation_text(variants), "", _lambda_text(variants)]
    outcomes = []
    for e in (e for e in variants if e["trigger_input"] == "new"):
        outcomes.append(
            f"{e['model']}: the first input, held, drives the platform off its path ({e['failed'].split(';')[0]})"
            if e["failed"]
            else f"{e['model']}: {e['counts']['rhomboid']} and {e['counts']['ellipse']} updates"
        )
    if outcomes:
        out += [
            "",
            "With the trigger seeing the command just computed, e_dot = −λe and J = (γ/2 − λ)|e|² is negative "
            f"whenever λ > γ/2, so ETZD updates at t = 0 only: {'; '.join(outcomes)}.",
        ]
    out.append("")
    out.append(_implication(summary, within))
    if summary["spread"]:
        out += [
            "",
            f"Seed spread of the closest noisy variants (ETZD update counts, seeds {summary['grid']['spread_seeds']}):",
            "",
        ]
        rows = []
        for s in summary["spread"]:
            cells = [s["label"]]
            for task in ("rhomboid", "ellipse"):
                block = s[task]
                cells.append(
                    "fails"
                    if block["mean"] is None
                    else f"{block['mean']:.0f} ± {block['std']:.0f} ({', '.join(str(c) for c in block['counts'])})"
                )
            cells.append("yes" if s["within_2pct_every_seed"] else "no")
            rows.append(cells)
        out.append(table(["variant", "rhomboid", "ellipse", "within 2% at every seed"], rows))
    return out


def _outcome(entry: dict) -> str:
    if entry["failed"]:
        return f"fails ({entry['failed'].split(';')[0]})"
    return f"{entry['counts']['rhomboid']} and {entry['counts']['ellipse']} updates"


def _discretisation_text(variants: Sequence[dict]) -> str:
    """How the discretisation alone moves the counts (the paper's model, exact measurement, ideal twist)."""
    exact = {
        e["discretisation"] if e["plant"] != "pose-rk45" else "rk45": e
        for e in variants
        if e["measurement"] == "exact" and e["twist"] == "ideal" and e["trigger_input"] == "held"
        and e["jacobian"] == "paper" and e["plant"] in ("pose", "pose-rk45")
    }  # fmt: skip
    parts = [f"forward Euler (the sampled loop) {_outcome(exact['sampled'])}"]
    if "rk45" in exact:
        parts.append(f"the held input integrated by RK45 per period {_outcome(exact['rk45'])}")
    for name, text in CONTINUOUS.items():
        if name in exact:
            parts.append(f"{text} {_outcome(exact[name])}")
    return "Discretisation alone (the paper's model, exact measurement): " + "; ".join(parts) + "."


def _lambda_text(variants: Sequence[dict]) -> str:
    """Which variants have the paper's interior minimum of the update count over lambda."""
    both = [e for e in variants if all(b["interior_minimum"] is not None for b in e["sweeps"].values())]
    paper_lam = PAPER["argmin_lambda"]
    at_paper = [
        e
        for e in both
        if all(
            abs(e["sweeps"][t]["interior_minimum"] - paper_lam[t]) <= 0.1 * lam
            for t, lam in (("rhomboid", 2000.0), ("ellipse", 2500.0))
        )
    ]
    exact = [e for e in both if e["measurement"] == "exact"]
    text = (
        f"An interior minimum of the update count over λ (at least {pct(MIN_DIP)} of the samples below both ends) "
        f"on both tasks: {len(both)} of {len(variants)} variants, {len(exact)} of them noise-free"
    )
    if at_paper:
        text += (
            f"; {len(at_paper)} within a tenth of the λ range of the paper's λ = {paper_lam['rhomboid']:g} and "
            f"{paper_lam['ellipse']:g}, e.g. {at_paper[0]['label']} (λ = "
            f"{at_paper[0]['sweeps']['rhomboid']['interior_minimum']:g} and "
            f"{at_paper[0]['sweeps']['ellipse']['interior_minimum']:g})"
        )
    return text + "."


def _implication(summary: dict, within: Sequence[dict]) -> str:
    variants = [e for e in summary["variants"] if e["failed"] is None]
    noisy = [e for e in variants if e["measurement"] != "exact"]
    exact = [e for e in variants if e["measurement"] == "exact"]
    by_counts = sorted(noisy, key=lambda e: (e["distance"]["counts"], e["label"]))
    if within:
        settings = sorted({_measurement_text(e["measurement"], e["sigma"], e["twist"]) for e in within})
        ingredient = (
            "measurement noise, which the paper's equations and its §3 do not mention"
            if all(e["measurement"] != "exact" for e in within)
            else "an implementation choice the paper does not describe"
        )
        return (
            f"What it implies: the published counts are reached only with {ingredient} ({'; '.join(settings)}). "
            "ETZD's published savings (18.25% and 22.25% of ZD's updates) are then a property of that choice, not "
            "of the trigger on the paper's equations, and they move with it: the figure shows how steeply the "
            "counts change with σ."
        )
    text = (
        "What it implies: none of these implementations of the paper's equations gives both of its update "
        "counts within 2%; the counts need an ingredient the paper does not report, or an implementation "
        "different from all of these."
    )
    if by_counts and exact:
        best_exact = min(exact, key=lambda e: e["distance"]["counts"])
        best = by_counts[0]
        if best["distance"]["counts"] < best_exact["distance"]["counts"]:
            text += (
                f" Of the ingredients tried, measurement noise moves the counts nearest: {best['label']} gives "
                f"{_count_cell(best, 'rhomboid')} and {_count_cell(best, 'ellipse')}, against "
                f"{_count_cell(best_exact, 'rhomboid')} and {_count_cell(best_exact, 'ellipse')} for the closest "
                "noise-free variant. The counts depend steeply on σ and differently on the two paths (the figure), "
                "so a noise level that gives one of the paper's counts misses the other."
            )
    return text
