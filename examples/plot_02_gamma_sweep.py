"""
A gamma sweep and a lambda sweep
================================

The paper's Figures 5 and 6: how ETZD's update count and errors depend on the trigger parameter
``gamma`` and on the gain ``lambda``.  A :class:`etzd.Study` runs a list of
:class:`etzd.RunConfig` (here serially in this process); :func:`etzd.plotting.plot_sweep` draws the
table.  To stay within the gallery's time budget the runs last 2 s (a quarter of the paper's 8 s)
and the grids are coarse; ``etzd sweep --param gamma --values 1:100:1`` gives the full one.
"""

# %%
# gamma from 1 to 100
# -------------------
from concurrent.futures import ThreadPoolExecutor

import etzd
from etzd.plotting import plot_sweep

gammas = [1, 2, 5, 10, 15, 20, 30, 50, 70, 100]
configs = [
    etzd.RunConfig("rhomboid", "etzd", lam=50, gamma=g, plant="pose", jacobian="paper", actuator="ideal", duration=2.0)
    for g in gammas
]
with ThreadPoolExecutor(1) as serial:
    table = etzd.Study(configs).run(executor=serial, progress=False)
for row in table:
    print(f"gamma {row['gamma']:>5g}: {row['update_count']:>5} updates, MAPE {row['MAPE']:.3e} m")

# %%
# Noise-free, the literal ETZD loop fires at nearly every sample whatever ``gamma``: the sampled loop
# lags an accelerating path, which makes ``J = V_dot + gamma V`` positive (the user guide's
# "Triggers and holds").  The paper's counts fall much faster with ``gamma``.

# %%
# The table's rows carry every metric; one panel per metric group.
fig_gamma = plot_sweep(
    table.rows, "gamma", None, metrics=[["update_count"], ["MAPE", "AAPE"], ["MAOE", "AAOE"]], log_x=True
)

# %%
# lambda, ZD against ETZD
# -----------------------
# The errors fall as ``1 / lambda``: in steady state the sampled loop lags the path by
# ``tau r_d_ddot / (2 lambda)``.
lams = [20, 50, 100, 200, 500, 1000, 2000]
configs = [
    etzd.RunConfig("ellipse", c, lam=lam, gamma=g, plant="pose", jacobian="paper", actuator="ideal", duration=2.0)
    for c, g in (("zd", None), ("etzd", 25))
    for lam in lams
]
with ThreadPoolExecutor(1) as serial:
    table = etzd.Study(configs).run(executor=serial, progress=False)
fig_lambda = plot_sweep(table.rows, "lambda", None, metrics=[["update_count"], ["MAPE"], ["MAOE"]], log_x=True)
