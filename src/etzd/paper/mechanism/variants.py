"""The variants of ``paper-mechanism``: the plausible implementations of the paper's equations, each a
set of run configuration fields (the model, the measurement and its noise, the twist, the trigger's
input, the discretisation)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ...sensors import Sensor

__all__ = [
    "SIGMAS",
    "TWISTS",
    "MODELS",
    "CONTINUOUS",
    "CROSS_MODELS",
    "LITERAL",
    "LAMBDA_GRIDS",
    "COARSE_GRIDS",
    "REFINED",
    "REFINE_STEPS",
    "ADOPTED",
    "SPREAD_SEEDS",
    "SPREAD_VARIANTS",
    "Variant",
    "make_variant",
    "cross_variants",
    "refined_variants",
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
