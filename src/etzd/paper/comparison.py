"""The report's comparison of the ``models`` experiment: the side-by-side table of the paper's
published numbers and ours under each model, a sentence for every difference, and the experiment's
own section.  Every number of ours comes from the summaries; the paper's from its summary too."""

from __future__ import annotations

from collections.abc import Sequence

from .markdown import fmt, pct, sci, section, sensor_text, table

__all__ = ["comparison", "render_models"]


def render_models(summary: dict) -> str:
    """The ``models`` experiment's section (its numbers are in the comparison above it)."""
    ours = "see the side-by-side table above; the figures show ETZD's update count and errors over λ per model."
    return section(summary, ours, model=False)


def comparison(summaries: dict[str, dict]) -> str:
    """The side-by-side table and the differences, explained (the report's part before the sections)."""
    models = summaries["models"]
    variants = models["variants"]
    header = ["quantity", "paper", *(f"ours: {v['label']}" for v in variants)]
    parts = [
        "## The paper's numbers next to ours",
        "",
        "Models: *paper model* = plant `pose`, Jacobian `paper` (the paper's, eq. 9); *consistent model* = plant "
        "`legs` (legs integrated, pose by forward kinematics), Jacobian `exact`; *the paper's Jacobian on the "
        "real plant* = plant `legs`, Jacobian `paper`. *+ noise* = "
        f"{sensor_text(models['noise_sensor'])}. Rhomboid γ = 15, λ = 50; ellipse γ = 25, λ = 100.",
        "",
        table(header, _comparison_rows(models["paper"], variants)),
        "",
        f"λ grids of the last two rows: {_grid_text(variants)}.",
        "",
        "### Differences, explained",
        "",
        *(f"- {s}" for s in _differences(summaries)),
        "",
    ]
    return "\n".join(parts)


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
            cells = [f"rhomboid {controller} {metric}{unit}", fmt(t2[controller][metric])]
            cells += [fmt(v["numbers"]["rhomboid"][controller][metric]) for v in variants]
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
        ["ellipse ETZD update_count", fmt(el["update_count"])]
        + [fmt(v["numbers"]["ellipse"]["ETZD"]["update_count"]) for v in variants]
    )
    rows.append(
        ["ellipse ETZD share of ZD's updates", pct(el["update_ratio"])]
        + [pct(v["numbers"]["ellipse"]["ETZD"]["update_ratio"]) for v in variants]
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
            f'(docs/design.md, "The two tasks") and absolute errors differ: on the paper\'s model our noise-free ZD '
            f"rhomboid MAPE is {sci(r['ZD']['MAPE'])} m against the paper's {sci(t2['ZD']['MAPE'])} m "
            f"({r['ZD']['MAPE'] / t2['ZD']['MAPE']:.2f}×) and MAOE {sci(r['ZD']['MAOE'])} rad against "
            f"{sci(t2['ZD']['MAOE'])} rad ({r['ZD']['MAOE'] / t2['ZD']['MAOE']:.2f}×); the same order of magnitude, "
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
        f"consistent: {t2['ETZD']['update_count']}/{n} = {pct(t2['ETZD']['update_count'] / n)} "
        f'("18.25% less") and {paper["ellipse"]["update_count"]}/{n} = '
        f"{pct(paper['ellipse']['update_count'] / n)}."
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
        f"**Sensor noise.** With the noisy sensor ({sensor_text(noisy['sensor'])}) ETZD skips "
        f"{pct(saved_r)} of the updates on the rhomboid (paper {pct(paper_r)}) and {pct(saved_e)} on the "
        f"ellipse (paper {pct(paper_e)}), savings {compare} the paper's. The noise part of V̇ = e·ė is "
        f"n_k·(n_k − n_(k−1))/τ, positive on average, so noise alone keeps the trigger firing; J ≤ 0 comes from "
        f"the cross term −ε·(n_k − n_(k−1))/τ of random sign, which matters when the true lag ε is comparable to "
        f"σ"
    )
    if base is not None:
        lag_r, lag_e = base["numbers"]["rhomboid"]["ZD"]["MAPE"], base["numbers"]["ellipse"]["ZD"]["MAPE"]
        text += (
            f": hence fewer skips on the ellipse, whose noise-free lag is smaller (ZD MAPE {sci(lag_r)} m on the "
            f"rhomboid at λ = 50, {sci(lag_e)} m on the ellipse at λ = 100)"
        )
    return text + (
        f". Errors grow with noise (rhomboid MAPE: ZD {sci(rn['ZD']['MAPE'])} m, ETZD "
        f"{sci(rn['ETZD']['MAPE'])} m): ZD feeds the noise back through λe, and ETZD's held input also "
        f"lets the lag grow between updates."
    )


def _update_sentence(summaries: dict, base: dict, paper: dict) -> str:
    n = base["numbers"]["rhomboid"]["ZD"]["update_count"]
    r, e = base["numbers"]["rhomboid"]["ETZD"], base["numbers"]["ellipse"]["ETZD"]
    text = (
        f"**Update counts.** Noise-free, our ETZD recomputes the input at {r['update_count']} of {n} samples "
        f"({pct(r['update_count'] / n)}) on the rhomboid and {e['update_count']} ({pct(e['update_count'] / n)}) "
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
            f"{pct(lag['J_positive_fraction'])} of the samples"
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
            f" (updating at {pct(share)} of the samples, ETZD behaves as ZD, which is also why its curves lie on "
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
        f"(legs integrated, pose by forward kinematics) with it, ZD's MAOE grows from {sci(r_ok['MAOE'])} to "
        f"{sci(r_bad['MAOE'])} rad on the rhomboid ({r_bad['MAOE'] / r_ok['MAOE']:.0f}×) and from "
        f"{sci(e_ok['MAOE'])} to {sci(e_bad['MAOE'])} rad on the ellipse ({e_bad['MAOE'] / e_ok['MAOE']:.0f}×): "
        f"the paper's model hides this error because its plant uses the same approximate Jacobian as its controller."
    )
