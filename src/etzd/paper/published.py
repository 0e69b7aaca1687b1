"""What the paper publishes, in one place: its parameters, its numbers (§3.1 Table 2 and text; §3.2
text) and what it says each figure shows.  Everything else in the report is computed."""

from __future__ import annotations

from typing import Any

__all__ = ["PAPER", "CLAIMS", "RHOMBOID", "ELLIPSE"]

#: The paper's parameters of the two tasks (§3.1, §3.2).
RHOMBOID = {"lam": 50.0, "gamma": 15.0}
ELLIPSE = {"lam": 100.0, "gamma": 25.0}

#: The numbers the paper publishes (§3.1 Table 2 and text; §3.2 text).
PAPER: dict[str, Any] = {
    "table2": {
        "ZD": {
            "update_count": 16000,
            "MAPE": 2.785563e-6,
            "AAPE": 2.827976e-6,
            "MAOE": 1.088682e-6,
            "AAOE": 5.521308e-7,
        },
        "ETZD": {
            "update_count": 13080,
            "MAPE": 3.062545e-6,
            "AAPE": 1.313731e-6,
            "MAOE": 2.827936e-6,
            "AAOE": 5.566368e-7,
        },
    },
    "rhomboid_bounds": {"position": 3e-6, "orientation": 3e-6},
    "ellipse": {"update_count": 12440, "update_ratio": 0.7775, "position": 3e-6, "orientation": 1.5e-6},
    "argmin_lambda": {"rhomboid": 1000.0, "ellipse": 2000.0},
    "samples": 16000,
}

#: What the paper says each figure and table shows (§3), to set beside what ours shows.
CLAIMS = {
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
    "paper-mechanism": "ETZD updates 13080 times on the rhomboid and 12440 on the ellipse, fewest near λ = 1000 and "
    "λ = 2000; the paper does not say how the pose was measured or how the plant was integrated.",
}
