"""Markdown pieces of ``report.md``: number formats, tables, the sensor's description, and the frame
of an experiment's section (heading, figures, model, the paper's claim, ours, files)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .published import CLAIMS

__all__ = ["sci", "pct", "fmt", "table", "sensor_text", "section"]


def sci(value: Any, digits: int = 3) -> str:
    return "–" if value is None else f"{float(value):.{digits}e}"


def pct(value: float) -> str:
    return f"{100.0 * value:.2f}%"


def fmt(value: Any) -> str:
    """An integer as is, anything else in 5-digit scientific notation."""
    if isinstance(value, int):
        return str(value)
    return sci(value, 4)


def table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def sensor_text(sensor: dict | None) -> str:
    if sensor is None:
        return "ideal (exact pose, twist of the held input)"
    twist = {
        "difference": "backward difference of the measured poses",
        "filtered": f"filtered backward difference (time constant {sensor.get('twist_filter', 0.0):g} s)",
    }.get(sensor["twist"], "the ideal model")
    legs = sensor.get("leg_length_std", 0.0)
    legs_text = f", σ = {legs:g} m on the leg lengths (pose by forward kinematics)" if legs else ""
    return (
        f"Gaussian noise σ = {sensor['position_std']:g} m on x, y, z and {sensor['orientation_std']:g} rad on "
        f"φ, θ, ψ{legs_text}, twist by {twist}, seed {sensor['seed']}"
    )


def section(summary: dict, ours: str, grid: str | None = None, model: bool = True) -> str:
    """An experiment's section: heading, figures, model line (unless ``model`` is False), ``grid``,
    the paper's claim, ``ours`` and the data files, from the experiment's summary."""
    name = summary["name"]
    lines = [f"### {name} — {summary['section']}: {summary['description']}", ""]
    for f in summary["files"]:
        if f.endswith(".png"):
            lines += [f"![{name}]({f})", ""]
    if model:
        m = summary["model"]
        duration = f", duration {m['duration']:g} s" if m["duration"] is not None else ""
        lines.append(
            f"Model: plant `{m['plant']}`, Jacobian `{m['jacobian']}`, sensor "
            f"{sensor_text(m['sensor'])}, τ = {m['tau']:g} s{duration}."
        )
        lines.append("")
    if grid is not None:
        lines += [grid, ""]
    lines += [f"Paper: {CLAIMS.get(name, '')}", "", f"Ours: {ours}", ""]
    data = [f for f in summary["files"] if not f.endswith(".png")]
    lines += ["Files: " + ", ".join(f"[{f}]({f})" for f in data), ""]
    return "\n".join(lines)
