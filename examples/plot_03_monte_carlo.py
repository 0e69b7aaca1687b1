"""
Monte Carlo with a confidence band
==================================

With a noisy sensor, a run's update count and errors depend on the noise drawn.  A
:class:`etzd.Study` with ``seeds`` runs every grid point once per sensor seed and summarises each
point: mean, standard deviation and a 95% Student-t interval of the mean for every metric.
:func:`etzd.plotting.plot_sweep` draws the mean with the interval as a band.

Here: ETZD on the ellipse, lambda from 20 to 2000, Gaussian noise of 1 µm / 1 µrad on the measured
pose with the twist taken by backward difference, 5 seeds per point, 1 s runs (the paper's runs
are 8 s; ``etzd sweep ... --seeds 0:20`` runs the full study).
"""

# %%
from concurrent.futures import ThreadPoolExecutor

import etzd
from etzd.plotting import plot_sweep

noisy = etzd.Sensor(position_std=1e-6, orientation_std=1e-6, twist="difference")
lams = [20, 50, 100, 200, 500, 1000, 2000]
configs = [etzd.RunConfig("ellipse", "etzd", lam=lam, gamma=25, sensor=noisy, duration=1.0) for lam in lams]
with ThreadPoolExecutor(1) as serial:
    table = etzd.Study(configs, seeds=range(5)).run(executor=serial, progress=False)
print(f"{len(table.rows)} runs, {len(table.summary)} grid points")

# %%
# One summary row per grid point
# ------------------------------
for point in table.summary:
    low, high = point["update_count_ci_low"], point["update_count_ci_high"]
    print(
        f"lambda {point['lambda']:>4g}: {point['update_count_mean']:7.1f} updates "
        f"(95% CI {low:.1f} .. {high:.1f}), MAPE {point['MAPE_mean']:.3e} m"
    )

# %%
# The band
# --------
# :func:`~etzd.plotting.plot_sweep` draws the column named after each metric; the mean goes there,
# and ``band`` gives the templates of the interval's columns.
metrics = ("update_count", "MAPE")
rows = [{**point, **{m: point[f"{m}_mean"] for m in metrics}} for point in table.summary]
fig = plot_sweep(rows, "lambda", None, metrics=[[m] for m in metrics], log_x=True, band=("{}_ci_low", "{}_ci_high"))
