"""``report.md``: the reproduction's figures and the paper's numbers next to ours.

:func:`build_report` reads the summaries (``<name>.json``) that :mod:`etzd.experiments` wrote
into a folder and writes ``report.md`` beside them: the side-by-side table of the paper's
published numbers and ours under each model, a sentence for every difference, and one section
per experiment with its figure (relative links).  Every number of ours comes from the summaries;
only the paper's numbers (:data:`etzd.experiments.PAPER`) are constants.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ._io import atomic_write_text
from .errors import EtzdError

__all__ = ["build_report", "load_summaries"]

# What the paper says each figure shows (§3), to set beside what ours shows.
PAPER_CLAIMS = {
    "fig3": "the actual path almost coincides with the desired rhomboid path.",
    "fig4": "|e_pos| < 3×10⁻⁶ m, |e_ori| < 3×10⁻⁶ rad; ETZD updates 13080 times, 18.25% fewer than ZD's 16000.",
    "fig5": "the update count rises with γ; MAPE and AAPE fall and level off beyond a threshold; "
    "γ has little effect on MAOE and AAOE.",
    "fig6": "MAPE and MAOE of both controllers fall exponentially with λ, ETZD's slightly above ZD's; "
    "AAPE and AAOE of ZD and ETZD are indistinguishable.",
    "fig7": "ETZD's update count is high at small and at large λ, almost lowest at λ = 1000.",
    "table2": "ZD 16000 updates, ETZD 13080, with the errors of Table 2.",
    "fig8": "the actual trajectory almost coincides with the desired ellipse.",
    "fig9": "|e_pos| < 3×10⁻⁶ m, |e_ori| < 1.5×10⁻⁶ rad; ETZD updates 12440 times (77.75% of ZD's 16000).",
    "table-ellipse": "ETZD updates 12440 times (77.75%), |e_pos| < 3×10⁻⁶ m, |e_ori| < 1.5×10⁻⁶ rad.",
    "fig10": "as Figure 5, with a different growth rate of the update count.",
    "fig11": "as Figure 6: MAPE and MAOE fall exponentially with λ, ETZD's a little above ZD's.",
    "fig12": "ETZD's update count is lowest near λ = 2000; λ = 1960 balances errors and updates.",
    "models": "(not in the paper: the paper's numbers recomputed under the models of the table above).",
}


def load_summaries(folder: str | os.PathLike, order: Sequence[str]) -> dict[str, dict]:
    """The summaries ``<name>.json`` of the experiments ``order`` present in ``folder``, in that order."""
    folder = Path(folder)
    out = {}
    for name in order:
        path = folder / f"{name}.json"
        if path.is_file():
            try:
                out[name] = json.loads(path.read_text(encoding="utf-8"))
            except ValueError as exc:
                raise EtzdError(f"{path}: not a valid summary: {exc}") from None
    return out


# --------------------------------------------------------------------------------------------
# Formatting
# --------------------------------------------------------------------------------------------


def _e(value: Any, digits: int = 3) -> str:
    return "–" if value is None else f"{float(value):.{digits}e}"


def _pct(value: float) -> str:
    return f"{100.0 * value:.2f}%"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def _sensor_text(sensor: dict | None) -> str:
    if sensor is None:
        return "ideal (exact pose, twist of the held input)"
    twist = "backward difference of the measured poses" if sensor["twist"] == "difference" else "the ideal model"
    return (
        f"Gaussian noise σ = {sensor['position_std']:g} m on x, y, z and {sensor['orientation_std']:g} rad on "
        f"φ, θ, ψ, twist by {twist}, seed {sensor['seed']}"
    )


def _argmin_text(block: dict) -> str:
    at = block.get("at_paper_lambda")
    tail = f"; {at['update_count']} at λ = {at['lambda']:g}" if at else ""
    if block["min_update_count"] == block["max_update_count"]:
        return f"none ({block['min_update_count']} at every λ)"
    lams = block["argmin_lambda"]
    where = f"λ = {lams[0]:g}" + (f"–{lams[-1]:g}" if len(lams) > 1 else "")
    return f"{where} ({block['min_update_count']}{tail})"


def _where(block: dict) -> str:
    lam = block["argmin_lambda"][0]
    if block["min_update_count"] == block["max_update_count"]:
        return "is the same at every λ"
    if lam == block["grid_min"]:
        return (
            f"is lowest at the smallest λ of the grid (λ = {lam:g}, {block['min_update_count']} updates) and "
            f"rises to {block['max_update_count']}"
        )
    if lam == block["grid_max"]:
        return f"is lowest at the largest λ of the grid (λ = {lam:g})"
    return f"is lowest at λ = {lam:g} ({block['min_update_count']} updates), inside the grid"


# --------------------------------------------------------------------------------------------
# The side-by-side table
# --------------------------------------------------------------------------------------------


def _bound(value: float, bound: float) -> str:
    return f"{'yes' if value < bound else 'no'} ({value:.2e})"


def _comparison_rows(paper: dict, variants: Sequence[dict]) -> list[list[str]]:
    t2 = paper["table2"]
    rows: list[list[str]] = []
    for controller in ("ZD", "ETZD"):
        for metric, unit in (
            ("update_count", ""),
            ("MAPE", " (m)"),
            ("AAPE", " (m)"),
            ("MAOE", " (rad)"),
            ("AAOE", " (rad)"),
        ):
            cells = [f"rhomboid {controller} {metric}{unit}", _fmt(t2[controller][metric])]
            cells += [_fmt(v["numbers"]["rhomboid"][controller][metric]) for v in variants]
            rows.append(cells)
    rb = paper["rhomboid_bounds"]
    rows.append(
        ["rhomboid ETZD max\\|e_pos\\| < 3×10⁻⁶ m", "yes"]
        + [_bound(v["numbers"]["rhomboid"]["ETZD"]["MAPE"], rb["position"]) for v in variants]
    )
    rows.append(
        ["rhomboid ETZD max\\|e_ori\\| < 3×10⁻⁶ rad", "yes"]
        + [_bound(v["numbers"]["rhomboid"]["ETZD"]["MAOE"], rb["orientation"]) for v in variants]
    )
    el = paper["ellipse"]
    rows.append(
        ["ellipse ETZD update_count", _fmt(el["update_count"])]
        + [_fmt(v["numbers"]["ellipse"]["ETZD"]["update_count"]) for v in variants]
    )
    rows.append(
        ["ellipse ETZD share of ZD's updates", _pct(el["update_ratio"])]
        + [_pct(v["numbers"]["ellipse"]["ETZD"]["update_ratio"]) for v in variants]
    )
    rows.append(
        ["ellipse ETZD max\\|e_pos\\| < 3×10⁻⁶ m", "yes"]
        + [_bound(v["numbers"]["ellipse"]["ETZD"]["MAPE"], el["position"]) for v in variants]
    )
    rows.append(
        ["ellipse ETZD max\\|e_ori\\| < 1.5×10⁻⁶ rad", "yes"]
        + [_bound(v["numbers"]["ellipse"]["ETZD"]["MAOE"], el["orientation"]) for v in variants]
    )
    for task, gamma in (("rhomboid", 15), ("ellipse", 25)):
        rows.append(
            [f"{task}: λ with the fewest ETZD updates (γ = {gamma})", f"λ = {paper['argmin_lambda'][task]:g}"]
            + [_argmin_text(v["numbers"]["argmin"][task]) for v in variants]
        )
    return rows


def _fmt(value: Any) -> str:
    if isinstance(value, int):
        return str(value)
    return _e(value, 4)


def _grid_text(variants: Sequence[dict]) -> str:
    parts = []
    for v in variants:
        b = v["numbers"]["argmin"]["rhomboid"]
        e = v["numbers"]["argmin"]["ellipse"]
        parts.append(
            f"{v['label']}: {b['grid_points']} λ values in [{b['grid_min']:g}, {b['grid_max']:g}] (rhomboid), "
            f"{e['grid_points']} in [{e['grid_min']:g}, {e['grid_max']:g}] (ellipse)"
        )
    return "; ".join(parts)


# --------------------------------------------------------------------------------------------
# The differences, one sentence each
# --------------------------------------------------------------------------------------------


def _variant(variants: Sequence[dict], plant: str, noisy: bool, jacobian: str | None = None) -> dict | None:
    for v in variants:
        if v["plant"] == plant and (v["sensor"] is not None) == noisy and jacobian in (None, v["jacobian"]):
            return v
    return None


def _differences(summaries: dict[str, dict]) -> list[str]:
    models = summaries["models"]
    paper, variants = models["paper"], models["variants"]
    n = paper["samples"]
    t2 = paper["table2"]
    base = _variant(variants, "pose", False)
    noisy = _variant(variants, "pose", True)
    legs = _variant(variants, "legs", False, "exact")
    mismatched = _variant(variants, "legs", False, "paper")
    out = []
    if base is not None:
        r = base["numbers"]["rhomboid"]
        out.append(
            f"**Absolute errors.** The paper gives no equations for its paths, so our tasks are the project's "
            f'(DESIGN.md, "The two tasks") and absolute errors differ: on the paper\'s model our noise-free ZD '
            f"rhomboid MAPE is {_e(r['ZD']['MAPE'])} m against the paper's {_e(t2['ZD']['MAPE'])} m "
            f"({r['ZD']['MAPE'] / t2['ZD']['MAPE']:.2f}×) and MAOE {_e(r['ZD']['MAOE'])} rad against "
            f"{_e(t2['ZD']['MAOE'])} rad ({r['ZD']['MAOE'] / t2['ZD']['MAOE']:.2f}×); the same order of magnitude, "
            f"as both are the sampled loop's lag τ\\|r̈_d\\|/(2λ) on paths of similar size and speed."
        )
        out.append(_update_sentence(summaries, base, paper))
    if noisy is not None:
        out.append(_noise_sentence(noisy, base, paper))
    if base is not None and noisy is not None:
        out.append(_ratio_sentence(base, noisy, t2))
        out.append(_argmin_sentence(base, noisy, paper, variants))
    if base is not None and legs is not None:
        out.append(_model_sentence(base, legs))
    if legs is not None and mismatched is not None:
        out.append(_mismatch_sentence(legs, mismatched))
    zd = t2["ZD"]
    out.append(
        f"**Inconsistency in the paper.** Table 2 lists ZD AAPE = {zd['AAPE']:.6e} m > MAPE = {zd['MAPE']:.6e} m, "
        f"impossible with the paper's own definitions (an average of \\|e\\| over the samples and axes cannot exceed "
        f"its maximum); we do not reproduce it. The same AAPE agrees in five digits with ETZD's MAOE "
        f"({t2['ETZD']['MAOE']:.6e} rad), which suggests a copied cell; the paper does not say. Its update shares are "
        f"consistent: {t2['ETZD']['update_count']}/{n} = {_pct(t2['ETZD']['update_count'] / n)} "
        f'("18.25% less") and {paper["ellipse"]["update_count"]}/{n} = '
        f"{_pct(paper['ellipse']['update_count'] / n)}."
    )
    return [s for s in out if s]


def _noise_sentence(noisy: dict, base: dict | None, paper: dict) -> str:
    t2 = paper["table2"]
    rn, en = noisy["numbers"]["rhomboid"], noisy["numbers"]["ellipse"]
    n = rn["ZD"]["update_count"]
    saved_r, saved_e = 1 - rn["ETZD"]["update_count"] / n, 1 - en["ETZD"]["update_count"] / n
    paper_r, paper_e = 1 - t2["ETZD"]["update_count"] / paper["samples"], 1 - paper["ellipse"]["update_ratio"]
    compare = "smaller than" if saved_r < paper_r and saved_e < paper_e else "not uniformly smaller than"
    text = (
        f"**Sensor noise.** With the noisy sensor ({_sensor_text(noisy['sensor'])}) ETZD skips "
        f"{_pct(saved_r)} of the updates on the rhomboid (paper {_pct(paper_r)}) and {_pct(saved_e)} on the "
        f"ellipse (paper {_pct(paper_e)}), savings {compare} the paper's. The noise part of V̇ = e·ė is "
        f"n_k·(n_k − n_(k−1))/τ, positive on average, so noise alone keeps the trigger firing; J ≤ 0 comes from "
        f"the cross term −ε·(n_k − n_(k−1))/τ of random sign, which matters when the true lag ε is comparable to "
        f"σ"
    )
    if base is not None:
        lag_r, lag_e = base["numbers"]["rhomboid"]["ZD"]["MAPE"], base["numbers"]["ellipse"]["ZD"]["MAPE"]
        text += (
            f": hence fewer skips on the ellipse, whose noise-free lag is smaller (ZD MAPE {_e(lag_r)} m on the "
            f"rhomboid at λ = 50, {_e(lag_e)} m on the ellipse at λ = 100)"
        )
    return text + (
        f". Errors grow with noise (rhomboid MAPE: ZD {_e(rn['ZD']['MAPE'])} m, ETZD "
        f"{_e(rn['ETZD']['MAPE'])} m): ZD feeds the noise back through λe, and ETZD's held input also "
        f"lets the lag grow between updates."
    )


def _update_sentence(summaries: dict, base: dict, paper: dict) -> str:
    n = base["numbers"]["rhomboid"]["ZD"]["update_count"]
    r, e = base["numbers"]["rhomboid"]["ETZD"], base["numbers"]["ellipse"]["ETZD"]
    text = (
        f"**Update counts.** Noise-free, our ETZD recomputes the input at {r['update_count']} of {n} samples "
        f"({_pct(r['update_count'] / n)}) on the rhomboid and {e['update_count']} ({_pct(e['update_count'] / n)}) "
        f"on the ellipse, against the paper's {paper['table2']['ETZD']['update_count']} and "
        f"{paper['ellipse']['update_count']}. A literal sampled implementation of eq. (4)–(5) lags in steady state "
        f"by e ≈ τ r̈_d/(2λ), for which ė ≈ λe and J = V̇ + γV ≈ (λ + γ/2)\\|e\\|² > 0 whenever the path "
        f"accelerates"
    )
    lag = summaries.get("table2", {}).get("lag")
    if lag and lag.get("lag_ratio_median") is not None:
        text += (
            f"; measured on our ZD rhomboid run (λ = 50): \\|e\\| / (τ\\|r̈_d\\|/(2λ)) has median "
            f"{lag['lag_ratio_median']:.3f} (5–95%: {lag['lag_ratio_p05']:.3f}–{lag['lag_ratio_p95']:.3f}), and "
            f"J evaluated along that run (γ = {lag['gamma']:g}) is positive at "
            f"{_pct(lag['J_positive_fraction'])} of the samples"
        )
    return text + (
        ". The paper's lower counts need something its equations do not contain (noise, a different "
        "discretisation, or a different measured twist); it does not say which."
    )


def _ratio_sentence(base: dict, noisy: dict, t2: dict) -> str:
    def ratio(v: dict, m: str) -> float:
        block = v["numbers"]["rhomboid"]
        return block["ETZD"][m] / block["ZD"][m]

    block = base["numbers"]["rhomboid"]
    share = block["ETZD"]["update_count"] / block["ZD"]["update_count"]
    why = (
        (
            f" (updating at {_pct(share)} of the samples, ETZD behaves as ZD, which is also why its curves lie on "
            f"ZD's in Figures 5–7 and 10–12)"
        )
        if share > 0.98
        else ""
    )
    return (
        f"**ETZD vs ZD errors.** The paper's ETZD has {t2['ETZD']['MAPE'] / t2['ZD']['MAPE']:.2f}× ZD's MAPE "
        f"and {t2['ETZD']['MAOE'] / t2['ZD']['MAOE']:.2f}× its MAOE on the rhomboid; ours has "
        f"{ratio(base, 'MAPE'):.3f}× and {ratio(base, 'MAOE'):.3f}× noise-free{why}, and "
        f"{ratio(noisy, 'MAPE'):.2f}× and {ratio(noisy, 'MAOE'):.2f}× with noise."
    )


def _argmin_sentence(base: dict, noisy: dict, paper: dict, variants: Sequence[dict]) -> str:
    b, nz = base["numbers"]["argmin"], noisy["numbers"]["argmin"]
    interior = any(
        v["numbers"]["argmin"][t]["argmin_lambda"][0]
        not in (v["numbers"]["argmin"][t]["grid_min"], v["numbers"]["argmin"][t]["grid_max"])
        and v["numbers"]["argmin"][t]["min_update_count"] != v["numbers"]["argmin"][t]["max_update_count"]
        for v in variants
        for t in ("rhomboid", "ellipse")
    )
    return (
        f"**The λ with the fewest updates.** The paper finds λ = {paper['argmin_lambda']['rhomboid']:g} "
        f"(rhomboid, γ = 15) and λ = {paper['argmin_lambda']['ellipse']:g} (ellipse, γ = 25). Noise-free, our "
        f"rhomboid count {_where(b['rhomboid'])}, and our ellipse count {_where(b['ellipse'])}: the lag "
        f"e ≈ τr̈_d/(2λ) keeps J > 0 wherever r̈_d ≠ 0, whatever λ. With noise the rhomboid count "
        f"{_where(nz['rhomboid'])} and the ellipse count {_where(nz['ellipse'])}: a larger λ shrinks the lag "
        f"ε ∝ 1/λ against the fixed noise σ, so the always-positive noise part of J wins more often (see "
        f'"Sensor noise"). '
        + (
            "We find an interior minimum under at least one model."
            if interior
            else "We find no interior minimum under any of the models."
        )
    )


def _model_sentence(base: dict, legs: dict) -> str:
    worst, counts = 0.0, 0
    for task in ("rhomboid", "ellipse"):
        for controller in ("ZD", "ETZD"):
            a, b = base["numbers"][task][controller], legs["numbers"][task][controller]
            for m in ("MAPE", "AAPE", "MAOE", "AAOE"):
                worst = max(worst, abs(b[m] - a[m]) / abs(a[m]))
            counts = max(counts, abs(b["update_count"] - a["update_count"]))
    return (
        f"**Paper's vs consistent model.** Integrating the legs and recovering the pose by forward kinematics, "
        f"with the exact Jacobian, changes the noise-free errors above by at most {100 * worst:.1f}% and the "
        f"update counts by at most {counts}: each model is self-consistent (its controller inverts the Jacobian its "
        f"plant moves by), so what is left is the discretisation of the plant."
    )


def _mismatch_sentence(legs: dict, mismatched: dict) -> str:
    r_ok, r_bad = legs["numbers"]["rhomboid"]["ZD"], mismatched["numbers"]["rhomboid"]["ZD"]
    e_ok, e_bad = legs["numbers"]["ellipse"]["ZD"], mismatched["numbers"]["ellipse"]["ZD"]
    return (
        f"**The paper's Jacobian on the real plant.** Eq. (9) applies the angular-velocity Jacobian to Euler-angle "
        f"rates; the two differ by a factor E(q) that is first order in the angles. Driving the physical plant "
        f"(legs integrated, pose by forward kinematics) with it, ZD's MAOE grows from {_e(r_ok['MAOE'])} to "
        f"{_e(r_bad['MAOE'])} rad on the rhomboid ({r_bad['MAOE'] / r_ok['MAOE']:.0f}×) and from "
        f"{_e(e_ok['MAOE'])} to {_e(e_bad['MAOE'])} rad on the ellipse ({e_bad['MAOE'] / e_ok['MAOE']:.0f}×): "
        f"the paper's model hides this error because its plant uses the same approximate Jacobian as its controller."
    )


# --------------------------------------------------------------------------------------------
# Per-experiment sections
# --------------------------------------------------------------------------------------------


def _ours(name: str, s: dict) -> str:
    if "series" in s:
        param = "γ" if s["param"] == "gamma" else "λ"
        parts = []
        for controller, block in s["series"].items():
            first, last = block["first"], block["last"]
            key = s["param"]
            fewest = f"fewest {block['min_update_count']} at {param} = {block['argmin_update_count'][0]:g}"
            parts.append(
                f"{controller}: update count {first['update_count']} at {param} = {first[key]:g} → "
                f"{last['update_count']} at {param} = {last[key]:g} ({fewest}); "
                f"MAPE {_e(first['MAPE'])} → {_e(last['MAPE'])} m; MAOE {_e(first['MAOE'])} → "
                f"{_e(last['MAOE'])} rad"
            )
        return "; ".join(parts) + "."
    if "metrics" in s:
        m = s["metrics"]
        return (
            f"ETZD {m['update_count']} updates of {m['samples']} ({_pct(m['update_ratio'])}); max\\|e_pos\\| "
            f"{_e(m['MAPE'])} m, max\\|e_ori\\| {_e(m['MAOE'])} rad; AAPE {_e(m['AAPE'])} m, "
            f"AAOE {_e(m['AAOE'])} rad."
        )
    if name == "table2":
        rows = [
            [metric, _fmt(s["paper"][c][metric]), _fmt(s["ours"][c][metric])]
            for c in ("ZD", "ETZD")
            for metric in ("update_count", "MAPE", "AAPE", "MAOE", "AAOE")
        ]
        rows = [[f"{c} {r[0]}", r[1], r[2]] for c, r in zip(["ZD"] * 5 + ["ETZD"] * 5, rows, strict=True)]
        return "\n\n" + _table(["quantity", "paper", "ours"], rows)
    if name == "table-ellipse":
        et = s["ours"]["ETZD"]
        p = s["paper"]
        rows = [
            ["ETZD update count", str(p["update_count"]), str(et["update_count"])],
            ["share of ZD's updates", _pct(p["update_ratio"]), _pct(et["update_ratio"])],
            ["max\\|e_pos\\| (m)", f"< {p['position']:g}", _e(et["MAPE"])],
            ["max\\|e_ori\\| (rad)", f"< {p['orientation']:g}", _e(et["MAOE"])],
        ]
        return "\n\n" + _table(["quantity", "paper", "ours"], rows)
    if name == "models":
        return "see the side-by-side table above; the figures show ETZD's update count and errors over λ per model."
    return ""


def _section(name: str, s: dict) -> str:
    model = s["model"]
    lines = [f"### {name} — {s['section']}: {s['description']}", ""]
    for f in s["files"]:
        if f.endswith(".png"):
            lines += [f"![{name}]({f})", ""]
    if name != "models":
        duration = f", duration {model['duration']:g} s" if model["duration"] is not None else ""
        lines.append(
            f"Model: plant `{model['plant']}`, Jacobian `{model['jacobian']}`, sensor "
            f"{_sensor_text(model['sensor'])}, τ = {model['tau']:g} s{duration}."
        )
        lines.append("")
    if "grid" in s:
        g = s["grid"]
        fixed = ", ".join(f"{'γ' if k == 'gamma' else 'λ'} = {v:g}" for k, v in s["fixed"].items())
        lines += [
            f"Grid: {g['points']} values of {'γ' if s['param'] == 'gamma' else 'λ'} in [{g['min']:g}, "
            f"{g['max']:g}], {fixed}.",
            "",
        ]
    lines += [f"Paper: {PAPER_CLAIMS.get(name, '')}", "", f"Ours: {_ours(name, s)}", ""]
    data = [f for f in s["files"] if not f.endswith(".png")]
    lines += ["Files: " + ", ".join(f"[{f}]({f})" for f in data), ""]
    return "\n".join(lines)


def _header(summaries: dict[str, dict]) -> str:
    models = {json.dumps(s["model"], sort_keys=True) for n, s in summaries.items() if n != "models"}
    lines = [
        '# Reproduction of "Event-triggered zeroing dynamics for motion control of Stewart platform"',
        "",
        "Generated by `etzd reproduce` from the numbers computed in this folder: each figure's numbers are in the "
        "CSV beside it, every run's metrics in `runs/`, wall times in `timings.log` (kept out of the CSVs, which "
        "are byte-identical from one reproduction to the next).",
        "",
        "The figures use the paper's own model unless a section says otherwise: plant `pose` (forward Euler of "
        "ṙ = A⁻¹(r)u) with the paper's Jacobian, eq. (9), τ = 5×10⁻⁴ s, 8 s (16000 samples), start on the path. "
        "The paths are the project's (DESIGN.md), since the paper gives no equations. The paper gives the ranges "
        "of its sweeps, not their steps; ours are stated in each section.",
        "",
    ]
    if len(models) > 1:
        lines += [
            "Note: the experiments in this folder were run with different models or horizons; each section "
            "states its own.",
            "",
        ]
    return "\n".join(lines)


def build_report(folder: str | os.PathLike, order: Sequence[str]) -> Path:
    """Write ``<folder>/report.md`` from the summaries of the experiments ``order`` (the registry's
    names, in its order) found in ``folder``; return its path."""
    folder = Path(folder)
    summaries = load_summaries(folder, order)
    if not summaries:
        raise EtzdError(f"{folder}: no experiment summaries (<name>.json) to report on; run 'etzd reproduce' first")
    parts = [_header(summaries)]
    if "models" in summaries:
        models = summaries["models"]
        variants = models["variants"]
        header = ["quantity", "paper", *(f"ours: {v['label']}" for v in variants)]
        parts += [
            "## The paper's numbers next to ours",
            "",
            "Models: *paper model* = plant `pose`, Jacobian `paper` (the paper's, eq. 9); *consistent model* = plant "
            "`legs` (legs integrated, pose by forward kinematics), Jacobian `exact`; *the paper's Jacobian on the "
            "real plant* = plant `legs`, Jacobian `paper`. *+ noise* = "
            f"{_sensor_text(models['noise_sensor'])}. Rhomboid γ = 15, λ = 50; ellipse γ = 25, λ = 100.",
            "",
            _table(header, _comparison_rows(models["paper"], variants)),
            "",
            f"λ grids of the last two rows: {_grid_text(variants)}.",
            "",
            "### Differences, explained",
            "",
            *(f"- {s}" for s in _differences(summaries)),
            "",
        ]
    parts += ["## Figures and tables", ""]
    parts += [_section(name, s) for name, s in summaries.items()]
    path = folder / "report.md"
    atomic_write_text(path, "\n".join(parts).rstrip() + "\n")
    return path
