"""The registered experiment ``realistic`` (``etzd reproduce``): the general study of
:mod:`etzd.studies.realistic` on its reduced grid, its figure and its section of ``report.md``."""

from __future__ import annotations

from ..studies.realistic import (
    CONDITION_TEXT,
    CONDITIONS,
    LAMBDAS,
    REPRODUCE_GRIDS,
    STUDY_CONDITIONS,
    plot_realistic,
    realistic_study,
    study_configs,
)
from .context import Context
from .markdown import sci, table
from .registry import experiment

__all__ = ["plot_realistic", "render_realistic", "realistic"]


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
        "(rhomboid 50, ellipse 100), Jacobian `exact`, τ = 5e-4 s. `min_interval` is the firing rule's guard (at "
        "least that many samples between updates, so at most 1/min_interval of ZD's); `kalman-startup` is the "
        "filter whose gains start as the least-squares fit's (docs/guide/realistic.md). Conditions:",
        "",
        *[f"- `{name}`: {CONDITION_TEXT[name]}" for name in STUDY_CONDITIONS],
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


def _plan() -> list[tuple[str, str]]:
    """The (task, condition) pairs the experiment studies (without the MuJoCo extra, none on MuJoCo)."""
    from .mechanism import _mujoco_available

    conditions = [c for c in STUDY_CONDITIONS if _mujoco_available() or CONDITIONS[c]["plant"] != "mujoco"]
    return [(task, condition) for condition in conditions for task in LAMBDAS]


def _configs(ctx: Context) -> list:
    """Every run of the experiment (each study's ZD runs, then its triggered ones)."""
    configs = []
    for task, condition in _plan():
        zd, triggered = study_configs(task, condition, REPRODUCE_GRIDS[condition], ctx.tau, ctx.duration)
        configs += [*zd, *triggered]
    return configs


@experiment(
    "realistic",
    "Beyond the paper",
    "event-triggering under sensor noise, the MuJoCo plant, calibration error and a lossy channel (reduced grid)",
    render_realistic,
    kinds=_configs,
)
def realistic(ctx: Context) -> dict:
    plan = _plan()
    conditions = list(dict.fromkeys(condition for _, condition in plan))
    ctx.runner.metrics(_configs(ctx), label="realistic")  # one batch; the studies recall them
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
        "skipped": [c for c in STUDY_CONDITIONS if c not in conditions],
    }
