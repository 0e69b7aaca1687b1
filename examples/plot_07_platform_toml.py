"""
A custom platform from TOML, and its leg clearance
==================================================

A platform is a frozen :class:`etzd.StewartPlatform`: six base joints, six platform joints, the
home height, the stroke and the legs' speed limit.  A TOML file holds either the parameters of
:meth:`~etzd.StewartPlatform.symmetric` or explicit joints.  Here: a wider, lower hexapod with a
shorter stroke, how close its legs come to one another along a path
(:meth:`~etzd.StewartPlatform.leg_clearance`, the smallest distance between two leg segments), and
a run on it.
"""

# %%
# Write and read the file
# -----------------------
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import etzd

path = Path(tempfile.mkdtemp(prefix="etzd-platform-")) / "wide.toml"
path.write_text(
    'name = "wide"\n'
    "base_radius = 0.6\n"
    "platform_radius = 0.25\n"
    "base_half_angle_deg = 10\n"
    "platform_half_angle_deg = 20\n"
    "home_height = 0.45\n"
    "stroke = 0.2\n"
    "max_leg_speed = 0.4\n"
)
wide = etzd.StewartPlatform.from_toml(path)
print(wide.describe())

# %%
# Leg clearance along the ellipse
# -------------------------------
# ``leg_clearance`` takes one pose or a batch ``(..., 6)``.
task = etzd.tasks.ellipse()
t = np.linspace(0.0, task.duration, 801)
poses = task.pose(t)
default = etzd.StewartPlatform.default()
fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
for platform in (default, wide):
    clearance = platform.leg_clearance(poses)
    ax.plot(t, clearance * 1e3, label=f"{platform.name}: min {clearance.min() * 1e3:.1f} mm")
ax.set_xlabel("t (s)")
ax.set_ylabel("smallest leg-to-leg distance (mm)")
ax.set_title("ellipse task: leg clearance of two geometries")
ax.legend()

# %%
# Run on it
# ---------
# The path is checked against this platform's stroke and speed limit first.
result = etzd.simulate(wide, task, etzd.ZD(100))
print(f"ZD on 'wide': MAPE {result.metrics['MAPE']:.3e} m, MAOE {result.metrics['MAOE']:.3e} rad")
still = result.plot_platform(2.0)

# %%
# A geometry that cannot exist is refused with one line naming the problem.
try:
    etzd.StewartPlatform.symmetric(base_radius=0.5, platform_radius=0.3, home_height=-0.1)
except etzd.EtzdError as exc:
    print(type(exc).__name__, exc)
