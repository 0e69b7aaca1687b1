"""The registered experiment ``realistic`` (``etzd reproduce``): the study of
:mod:`etzd.paper.realistic` on its reduced grid, its figure and its section of ``report.md``."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np

from .context import Context
from .markdown import sci, table
from .realistic import CONDITION_TEXT, CONDITIONS, LAMBDAS, REPRODUCE_GRIDS, TARGETS, realistic_study, study_configs
from .registry import experiment

__all__ = ["plot_realistic", "render_realistic", "realistic"]


def plot_realistic(studies: Sequence[dict], out_path: str | os.PathLike, formats: Sequence[str] = ("png",)):
    """One panel per condition: share of ZD's updates against MAPE / the reference's, every run of
    both tasks (circles rhomboid, squares ellipse), the best ones filled black, the target dashed."""
    from matplotlib.ticker import LogFormatter

    from ..plotting import save_figure
    from ..plotting._style import _new_figure

    conditions = list(dict.fromkeys(s["condition"] for s in studies))
    fig = _new_figure((3.2 * len(conditions) + 0.6, 3.6))
    axes = np.atleast_1d(fig.subplots(1, len(conditions), squeeze=False)[0])
    markers = {"rhomboid": "o", "ellipse": "s"}
    colors = {
        "zoh": "tab:blue",
        "feedforward": "tab:orange",
        "foh": "tab:green",
        "feedforward-mean": "tab:purple",
        "feedforward-decay": "tab:red",
    }
    for ax, condition in zip(axes, conditions, strict=True):
        share, bound = TARGETS[condition]
        for study in (s for s in studies if s["condition"] == condition):
            rows = [r for r in study["rows"] if r["error"] is None and r["controller"] != "zd"]
            for hold in dict.fromkeys(r["hold"] for r in rows):
                pts = [(100 * r["update_ratio"], r["MAPE_ratio"]) for r in rows if r["hold"] == hold]
                ax.scatter(
                    *zip(*pts, strict=True),
                    s=14,
                    marker=markers.get(study["task"], "^"),
                    alpha=0.55,
                    facecolors="none",
                    edgecolors=colors.get(hold, "k"),
                    label=f"{study['task']}, {hold}",
                )
            best = study["best"]
            if best is not None:
                ax.scatter(
                    [100 * best["update_ratio"]],
                    [best["MAPE_ratio"]],
                    label=f"{study['task']}: best",
                    s=60,
                    c="k",
                    marker=markers.get(study["task"], "^"),
                    zorder=5,
                )
        ax.axvline(100 * share, color="0.4", ls="--", lw=0.8)
        ax.axhline(bound, color="0.4", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        for axis in (ax.xaxis, ax.yaxis):  # label the minor ticks too where a panel spans under two decades
            axis.set_major_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.6)))
            axis.set_minor_formatter(LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.6)))
            axis.set_tick_params(which="minor", labelsize=7)
        ax.set_title(f"{condition}: ≤ {100 * share:g}% at ≤ {bound:g}x")
        ax.set_xlabel("updates, % of ZD's")
    axes[0].set_ylabel("MAPE / best ZD's under the condition")
    legend: dict = {}  # every label of every panel, once (a task's best may be in another panel only)
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            legend.setdefault(label, handle)
    if legend:
        axes[0].legend(list(legend.values()), list(legend), fontsize=7, loc="upper right")
    return save_figure(fig, out_path, formats)


# ------------------------------------------------------------------------------------ the experiment


def _verdict(study: dict) -> list[str]:
    best, target = study["best"], study["target"]
    goal = f"≤ {100 * target['max_update_ratio']:g}% at ≤ {target['max_MAPE_ratio']:g}x"
    ref = study["reference"]
    head = [study["condition"], study["task"], goal, f"{ref['label']}: {sci(ref['MAPE'])} m"]
    if best is None:
        return [*head, "none within the MAPE bound", "–", "–", "**not met**"]
    met = "met" if best["met"] else "**not met**"
    updates = f"{best['update_count']} ({100 * best['update_ratio']:.2f}%)"
    return [*head, best["label"], updates, f"{best['MAPE_ratio']:.2f}x", met]


def render_realistic(summary: dict) -> str:
    """The section: the figure, the conditions, the reduced grid, the best configuration per study."""
    lines = [f"### {summary['name']} — {summary['section']}: {summary['description']}", ""]
    lines += [f"![{summary['name']}]({f})\n" for f in summary["files"] if f.endswith(".png")]
    lines += [
        "The threshold trigger with each hold x estimator x integral gain under each condition; the reference is "
        "the best ZD under the same condition (lowest MAPE over the grid's holds, estimators and integral gains); "
        "the best configuration has the fewest updates within the MAPE bound. λ as in the paper's sections "
        "(rhomboid 50, ellipse 100), Jacobian `exact`, τ = 5e-4 s. Conditions:",
        "",
        *[f"- `{name}`: {CONDITION_TEXT[name]}" for name in CONDITIONS],
        "",
        "Reduced grid of this reproduction (`etzd pareto --condition ...` runs the full one, stated in "
        "docs/guide/realistic.md):",
        "",
        *[f"- `{name}`: {grid}" for name, grid in summary["grids"].items()],
        "",
        table(
            [
                "condition",
                "task",
                "target",
                "reference (best ZD)",
                "best configuration",
                "updates",
                "MAPE / ref",
                "met?",
            ],
            [_verdict(s) for s in summary["studies"]],
        ),
        "",
        "Files: " + ", ".join(f"[{f}]({f})" for f in summary["files"] if not f.endswith((".png", ".svg"))),
        "",
    ]
    return "\n".join(lines)


@experiment(
    "realistic",
    "Beyond the paper",
    "event-triggering under sensor noise, the MuJoCo plant, calibration error and a lossy channel (reduced grid)",
    render_realistic,
)
def realistic(ctx: Context) -> dict:
    from .mechanism import _mujoco_available

    conditions = [c for c in CONDITIONS if _mujoco_available() or CONDITIONS[c]["plant"] != "mujoco"]
    plan = [(task, condition) for condition in conditions for task in LAMBDAS]
    configs = []
    for task, condition in plan:
        zd, triggered = study_configs(task, condition, REPRODUCE_GRIDS[condition], ctx.tau, ctx.duration)
        configs += [*zd, *triggered]
    ctx.runner.metrics(configs, label="realistic")  # one batch; the studies recall them
    studies = []
    for task, condition in plan:
        study = realistic_study(task, condition, ctx.out, ctx.runner, REPRODUCE_GRIDS[condition], ctx.tau, ctx.duration)
        ctx.files += study["files"]
        studies.append(study)
    for path in plot_realistic(studies, ctx.out / "realistic.png", ctx.formats):
        ctx.files.append(path.name)
    return {
        "studies": [{k: v for k, v in s.items() if k != "rows"} for s in studies],
        "grids": {c: REPRODUCE_GRIDS[c].describe() for c in conditions},
        "skipped": [c for c in CONDITIONS if c not in conditions],
    }
