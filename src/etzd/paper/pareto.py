"""Beyond the paper, the registered experiment ``pareto``: the general Pareto study
(:mod:`etzd.studies.pareto`) on both tasks, noise-free and with :data:`etzd.paper.NOISE_SENSOR`, and
each target's best configuration re-run with that noisy sensor and over a channel with delay 2 and
loss 0.1 (:data:`CHANNEL`).

The study's names (:func:`~etzd.studies.pareto.pareto_study`, :data:`~etzd.studies.pareto.TRIGGER_GRID`,
...) are importable from here too.
"""

from __future__ import annotations

from collections.abc import Sequence

from ..errors import EtzdError
from ..studies import pareto as _study
from ..studies._pareto_front import _settings_of
from ..studies._pareto_grid import _config
from ..studies.pareto import FULL_POINTS, LAM, PARETO_MODEL, describe, pareto_configs, pareto_study
from .context import Context, sensor_dict
from .markdown import sci, sensor_text, table
from .models import NOISE_SENSOR
from .registry import experiment

__all__ = ["REPRODUCE_POINTS", "CHANNEL", "pareto"]

#: The channel the best configurations are re-run over: delay (control periods), loss probability.
CHANNEL = {"delay": 2, "loss": 0.1}
#: Points of each swept range in ``etzd reproduce``, noise-free and noisy (48 and 36 settings x 3 holds),
#: which keeps the whole reproduction within a minute on two cores; ``etzd pareto`` runs the full grid.
REPRODUCE_POINTS = {"noise-free": 4, "noisy": 3}


def _rerun(ctx: Context, task: str, best: dict, reference: dict, **model) -> dict:
    """The best configuration and ZD under ``model`` (sensor or channel): numbers and ratios."""
    specs = [
        _config(task, "zd", {}, "zoh", tau=ctx.tau, duration=ctx.duration, platform=ctx.platform, **model),
        _config(
            task,
            best["controller"],
            _settings_of(best),
            best["actuator"],
            tau=ctx.tau,
            duration=ctx.duration,
            platform=ctx.platform,
            **model,
        ),
    ]
    zd, run = (r["metrics"] for r in ctx.runner.metrics(specs, label=f"pareto {task} re-runs"))
    if zd is None or run is None:
        raise EtzdError(f"pareto {task}: a re-run of {describe(best)} failed")
    return {
        "update_count": run["update_count"],
        "bytes_sent": run["bytes_sent"],
        "MAPE": run["MAPE"],
        "MAPE_ratio_noise_free_zd": run["MAPE"] / reference["MAPE"],
        "zd_MAPE": zd["MAPE"],
        "MAPE_ratio_zd_same": run["MAPE"] / zd["MAPE"],
        "update_ratio": run["update_count"] / reference["update_count"],
    }


def _best_cells(best: dict | None) -> list[str]:
    if best is None:
        return ["none within the MAPE bound", "–", "–", "–", "–"]
    met = "met" if best["met"] else "**not met**"
    return [
        describe(best),
        f"{best['update_count']} ({100 * best['update_ratio']:.2f}%)",
        f"{best['MAPE_ratio']:.2f}x",
        str(best["bytes_sent"]),
        met,
    ]


def _robust_rows(study: dict) -> list[list[str]]:
    rows = []
    for name, block in study.get("robustness", {}).items():
        for what, r in block.items():
            rows.append(
                [
                    f"{study['task']}, {name}",
                    what,
                    f"{r['update_count']} ({100 * r['update_ratio']:.2f}%)",
                    f"{r['MAPE_ratio_zd_same']:.2f}x ({r['MAPE_ratio_noise_free_zd']:.2f}x)",
                    sci(r["zd_MAPE"]),
                    str(r["bytes_sent"]),
                ]
            )
    return rows


def _grid_text(studies: Sequence[dict]) -> str:
    sizes = {}
    for study in studies:
        variant = "noise-free" if study["sensor"] is None else "noisy"
        grid = study["grid"]
        sizes[variant] = f"{variant} {grid['points']} values, {grid['settings']} settings, {grid['runs']} runs per task"
    return "; ".join(sizes.values())


def render_pareto(summary: dict) -> str:
    """The section: figures, model and grid, the best configuration per target, the re-runs."""
    first = summary["studies"][0]
    grid = first["grid"]
    lines = [f"### {summary['name']} — {summary['section']}: {summary['description']}", ""]
    lines += [f"![{summary['name']}]({f})\n" for f in summary["files"] if f.endswith(".png")]
    lines += [
        f"Model: λ = {summary['lambda']:g}, plant `legs`, Jacobian `exact` (this experiment's own, whatever the "
        f"reproduction's model), τ = {first['model']['tau']:g} s, {first['model']['duration']:g} s; ZD with "
        "the zero-order hold is the reference of every ratio. Noisy variant: sensor "
        f"{sensor_text(summary['studies'][1]['sensor'])}, ratios to ZD under the same sensor.",
        "",
        f"Grid: each trigger's swept range at log-spaced values x {len(grid['holds'])} holds "
        f"({', '.join(grid['holds'])}), plus ZD: {_grid_text(summary['studies'])} (`etzd pareto` runs "
        f"{FULL_POINTS} values per range). On the front: no other run with at most its updates (or bytes) and at "
        "most its MAPE.",
        "",
        "Ours, the best configuration for each target (fewest updates within the MAPE bound):",
        "",
    ]
    rows = []
    for study in summary["studies"]:
        variant = "noise-free" if study["sensor"] is None else "noisy sensor"
        ref = study["reference"]
        for name, target in study["targets"].items():
            rows.append([study["task"], variant, name, *_best_cells(target["best"])])
        zd = [f"ZD + zoh (reference, MAPE {sci(ref['MAPE'])} m)", str(ref["update_count"]), "1.00x"]
        rows.append([study["task"], variant, "–", *zd, str(ref["bytes_sent"]), "–"])
    lines += [table(["task", "sensor", "target", "configuration", "updates", "MAPE / ZD", "bytes", "met?"], rows)]
    lines += [
        "",
        "The noise-free best configurations re-run with the noisy sensor and over a channel with delay 2 and loss "
        "0.1 (MAPE against ZD under the same sensor or channel; in brackets, against noise-free ZD). Under the "
        "delay the legs get no command for the first two periods, so a path that starts moving (the ellipse) "
        "starts with an error that dominates ZD's own MAPE:",
        "",
        table(
            ["task, target", "condition", "updates", "MAPE / ZD", "ZD's MAPE under it (m)", "bytes"],
            [r for s in summary["studies"] for r in _robust_rows(s)],
        ),
        "",
        "Files: " + ", ".join(f"[{f}]({f})" for f in summary["files"] if not f.endswith(".png")),
        "",
    ]
    return "\n".join(lines)


def _variants(ctx: Context) -> list[tuple]:
    """The studies' (task, sensor, points): each task noise-free and with the noisy sensor."""
    variants = [
        (task, sensor, REPRODUCE_POINTS["noise-free" if sensor is None else "noisy"])
        for task in ("rhomboid", "ellipse")
        for sensor in (None, NOISE_SENSOR)
    ]
    return [(t, s, p if ctx.points is None else min(ctx.points, p)) for t, s, p in variants]


def _configs(ctx: Context) -> list:
    """Every grid's runs, in the studies' order."""
    model = {"duration": ctx.duration, "tau": ctx.tau, **({} if ctx.platform is None else {"platform": ctx.platform})}
    return [c for t, s, p in _variants(ctx) for c in pareto_configs(t, p, sensor=s, **model)]


@experiment(
    "pareto",
    "Beyond the paper",
    "every trigger x hold at λ=50: update count and bytes vs MAPE, Pareto fronts, best per target",
    render_pareto,
    kinds=_configs,
)
def pareto(ctx: Context) -> dict:
    variants = _variants(ctx)
    # Every grid in one batch (one pool, no idle tail between grids); the studies then recall them.
    ctx.runner.metrics(_configs(ctx), label="pareto")
    studies = []
    for task, sensor, points in variants:
        extra = {} if ctx.platform is None else {"platform": ctx.platform}
        done = pareto_study(task, ctx.out, ctx.runner, sensor, points, ctx.duration, ctx.tau, ctx.formats, **extra)
        ctx.files += [done.csv.name, done.json.name] + [p.name for p in done.figures]
        study = {"task": task, "sensor": sensor_dict(sensor), **done.summary}
        if sensor is None:
            study["robustness"] = _robustness(ctx, task, done.summary)
        studies.append(study)
    return {"studies": studies, "lambda": LAM, "pareto_model": PARETO_MODEL, "channel": CHANNEL}


def _robustness(ctx: Context, task: str, summary: dict) -> dict:
    """Each target's best configuration re-run with the noisy sensor and over :data:`CHANNEL`."""
    out = {}
    for name, target in summary["targets"].items():
        best = target["best"]
        if best is not None:
            out[name] = {
                "noisy sensor": _rerun(ctx, task, best, summary["reference"], sensor=NOISE_SENSOR),
                "delay 2, loss 0.1": _rerun(ctx, task, best, summary["reference"], **CHANNEL),
            }
    return out


def __getattr__(name: str):
    """The general study's names (``etzd.studies.pareto.__all__``) are importable from here too."""
    if name in _study.__all__:
        return getattr(_study, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
