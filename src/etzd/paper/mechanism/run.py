"""The runs of ``paper-mechanism``: each variant's run configurations, the numbers of its runs, and the
registered experiment that runs every variant, refines, adopts and re-seeds the closest ones."""

from __future__ import annotations

import importlib.util
from collections.abc import Sequence
from typing import Any

from ...batch.table import record_row
from ...config import RunConfig
from ...plants import PLANTS
from ..context import Context
from ..published import ELLIPSE, PAPER, RHOMBOID
from ..registry import experiment
from .report import _write, render_mechanism
from .score import _BOUNDS, _COUNTS, _TABLE2, _rank_key, _spread, _within, distance, interior_minimum
from .variants import (
    ADOPTED,
    COARSE_GRIDS,
    CROSS_MODELS,
    LAMBDA_GRIDS,
    REFINE_STEPS,
    REFINED,
    SIGMAS,
    SPREAD_SEEDS,
    SPREAD_VARIANTS,
    TWISTS,
    Variant,
    _fixed_variants,
    cross_variants,
    make_variant,
    refined_variants,
)

__all__ = ["mechanism"]

_SETTINGS = {"rhomboid": RHOMBOID, "ellipse": ELLIPSE}


def _grids(variant: Variant) -> dict[str, str]:
    return LAMBDA_GRIDS if variant.discretisation == "sampled" else COARSE_GRIDS


def _specs(ctx: Context, variant: Variant, sweeps: bool = True) -> list[RunConfig]:
    """Rhomboid ZD and ETZD and ellipse ETZD at the paper's settings, then (``sweeps``) the two lambda sweeps."""
    fields_ = variant.fields
    rh, el = RHOMBOID, ELLIPSE
    specs = [
        ctx.spec("rhomboid", "ZD", rh["lam"], **fields_),
        ctx.spec("rhomboid", "ETZD", rh["lam"], rh["gamma"], **fields_),
        ctx.spec("ellipse", "ETZD", el["lam"], el["gamma"], **fields_),
    ]
    if not sweeps:
        return specs
    for task, grid in _grids(variant).items():
        specs += [ctx.spec(task, "ETZD", lam, _SETTINGS[task]["gamma"], **fields_) for lam in ctx.grid(grid)]
    return specs


def _setting_numbers(rows: Sequence[dict]) -> dict[str, Any]:
    """The numbers of the three runs at the paper's settings (the first three of :func:`_specs`)."""
    zd, rh, el = rows[:3]
    failed = [r["error"] for r in rows[:3] if r["error"] is not None]
    return {
        "failed": failed[0] if failed else None,
        "counts": {"rhomboid": rh["update_count"], "ellipse": el["update_count"]},
        "shares": {"rhomboid": rh["update_ratio"], "ellipse": el["update_ratio"]},
        "table2": {"ZD": {m: zd[m] for m in _TABLE2}, "ETZD": {m: rh[m] for m in _TABLE2}},
        "ellipse": {m: el[m] for m in ("MAPE", "MAOE")},
    }


def _numbers(ctx: Context, variant: Variant, rows: Sequence[dict]) -> dict:
    out = {**_setting_numbers(rows), "sweeps": {}}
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


def _run(ctx: Context, variants: Sequence[Variant], label: str, sweeps: bool = True) -> list[dict]:
    """The numbers of every variant, all runs submitted at once (and recalled when stored); without
    ``sweeps``, only the runs at the paper's settings and their numbers (no sweeps, no distance)."""
    specs = [_specs(ctx, v, sweeps) for v in variants]
    flat = [s for group in specs for s in group]
    rows = [record_row(r) for r in ctx.runner.metrics(flat, label=label)]
    out, start = [], 0
    for variant, group in zip(variants, specs, strict=True):
        block = rows[start : start + len(group)]
        out.append(_numbers(ctx, variant, block) if sweeps else _setting_numbers(block))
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


def _kinds(ctx: Context) -> list[RunConfig]:
    """Runs of the kinds of compiled code the fixed variants bring (the continuous-time ones among them)."""
    return [spec for v in _fixed_variants(_mujoco_available()) for spec in _specs(ctx, v, sweeps=False)]


@experiment(
    "paper-mechanism",
    "§3.1-3.2",
    "which plausible implementation of the paper's equations reproduces its update counts (not in the paper)",
    lambda summary: render_mechanism(summary),
    kinds=_kinds,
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
    # their counts at the paper's settings: the spread needs no sweep
    spread_numbers = _run(ctx, spread_variants, "paper-mechanism seeds", sweeps=False)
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
            "runs": sum(len(_specs(ctx, v)) for v in [*cross, *fixed, *refined, *extra])
            + sum(len(_specs(ctx, v, sweeps=False)) for v in spread_variants),
            "refined": REFINED,
            "refine_steps": list(REFINE_STEPS),
            "mujoco": mujoco,
            "spread_seeds": [0, *SPREAD_SEEDS],
        },
    }


def _mujoco_available() -> bool:
    """Whether the MuJoCo plant can run (the optional extra ``etzd[mujoco]`` is installed)."""
    return "mujoco" in PLANTS and importlib.util.find_spec("mujoco") is not None
