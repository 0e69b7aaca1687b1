"""The files and the report section of ``paper-mechanism``: the ranked CSV, the sweeps' CSV, the figure,
and the verdict in words."""

from __future__ import annotations

from collections.abc import Sequence

from ...batch.table import rows_to_csv
from ...plotting import plot_mechanism
from ..context import Context
from ..markdown import pct, section, table
from ..published import PAPER
from .score import _BOUNDS, _COUNTS, _SHARES, _TABLE2, MIN_DIP
from .variants import ADOPTED, CONTINUOUS, CROSS_MODELS, LITERAL, TWISTS, _measurement_text

__all__ = ["render_mechanism"]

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
        f"({grid['coarse_points']} in continuous time); noise seed 0. The closest noisy variants again with seeds "
        f"{', '.join(str(s) for s in grid['spread_seeds'][1:])}, at the paper's two settings only (the seed spread "
        "below compares update counts there; no λ sweep)."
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
