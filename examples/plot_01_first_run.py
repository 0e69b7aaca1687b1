"""
One run and its figures
=======================

The paper's first experiment (§3.1): ETZD with ``gamma = 15`` and ``lambda = 50`` tracks the
rhomboid path for 8 s at a control period of 0.5 ms.  We run it on the physically consistent model
(plant ``"legs"``, the exact Jacobian) and read the result: the update count, the error metrics and
the two figures the paper draws (its Figures 3 and 4).
"""

# %%
# Simulate
# --------
# :func:`etzd.simulate` takes a platform, a task, a controller and the model; everything else has
# a default (``tau = 5e-4`` s, the task's 8 s).
import numpy as np

import etzd

platform = etzd.StewartPlatform.default()
result = etzd.simulate(platform, etzd.tasks.rhomboid(), etzd.ETZD(lam=50, gamma=15), plant="legs", jacobian="exact")
print(f"{len(result.t)} samples, {result.update_count} updates ({result.update_count / len(result.t):.1%})")

# %%
# The metrics
# -----------
# MAPE/MAOE are the largest absolute position/orientation error over every sample and axis,
# AAPE/AAOE the mean (paper §3.1).
for name in ("update_count", "MAPE", "AAPE", "MAOE", "AAOE"):
    print(f"{name:>12}  {result.metrics[name]:.6g}")

# %%
# The arrays
# ----------
# One row per sample ``t_k``: row ``k`` is the state before the input of sample ``k`` acts.
print("t", result.t.shape, " pose_actual", result.pose_actual.shape, " updated", result.updated.shape)
print("largest |e| per axis:", np.abs(result.error).max(axis=0))

# %%
# The paper's figures
# -------------------
# ``result.plot()`` without a file prefix returns the two figures instead of saving them: the path
# (Figure 3 of the paper) and the errors with the update count (Figure 4).
figures = result.plot()
