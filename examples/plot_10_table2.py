"""
The paper's Table 2, side by side
=================================

Table 2 of the paper (§3.1) lists ZD's and ETZD's update counts and errors on the rhomboid
(``lambda = 50``, ``gamma = 15``, 8 s at ``tau = 0.5`` ms).  We recompute it under the paper's own
model (plant ``"pose"``, the paper's Jacobian, an ideal hold) and under the physically consistent
one, and set both beside the published numbers (:data:`etzd.paper.PAPER`).  ``etzd reproduce
--only table2`` writes the same comparison into ``report.md``.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

import etzd
from etzd.paper import PAPER, RHOMBOID

models = {
    "paper's model": dict(plant="pose", jacobian="paper", actuator="ideal"),
    "consistent model": dict(plant="legs", jacobian="exact", actuator="zoh"),
}
metrics = ("update_count", "MAPE", "AAPE", "MAOE", "AAOE")
ours = {
    (model, name): etzd.RunConfig("rhomboid", name.lower(), lam=RHOMBOID["lam"], gamma=gamma, **kw).run()
    for model, kw in models.items()
    for name, gamma in (("ZD", None), ("ETZD", RHOMBOID["gamma"]))
}

# %%
# The table
# ---------
print(f"{'':24}" + "".join(f"{m:>14}" for m in metrics))
for name in ("ZD", "ETZD"):
    print(f"{name + ', paper':24}" + "".join(f"{PAPER['table2'][name][m]:>14.6g}" for m in metrics))
    for model in models:
        values = ours[model, name].metrics
        print(f"{name + ', ' + model:24}" + "".join(f"{values[m]:>14.6g}" for m in metrics))

# %%
# Ours over the paper's
# ---------------------
# Ratios of our numbers to the published ones, per metric (1: the same).  ZD's published AAPE
# exceeds its MAPE, which a mean and a maximum of the same samples cannot do.
fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained", sharey=True)
width = 0.38
for ax, name in zip(axes, ("ZD", "ETZD"), strict=True):
    x = np.arange(len(metrics))
    for i, model in enumerate(models):
        ratio = [ours[model, name].metrics[m] / PAPER["table2"][name][m] for m in metrics]
        ax.bar(x + (i - 0.5) * width, ratio, width, label=model)
    ax.axhline(1.0, color="0.3", lw=0.8)
    ax.set_xticks(x, metrics, rotation=30)
    ax.set_yscale("log")
    ax.set_title(name)
axes[0].set_ylabel("ours / paper")
axes[1].legend()
