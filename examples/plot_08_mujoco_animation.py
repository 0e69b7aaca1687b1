"""
The MuJoCo plant and an animation
=================================

``plant="mujoco"`` replaces the kinematic plant by a multibody model (``pip install
"etzd[mujoco]"``): six prismatic legs on universal and spherical joints, each a velocity servo,
gravity and a 2 kg payload.  The loop is the same; only the plant's step differs.  We compare ZD on
the kinematic and the multibody plant, look at the platform mid-path, and write the animation
``etzd animate`` makes (a GIF; 2 s of the path at 10 frames per second, to keep this short).
"""

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import etzd

platform = etzd.StewartPlatform.default()
runs = {
    plant: etzd.simulate(platform, "ellipse", etzd.ZD(100), plant=plant, duration=2.0) for plant in ("legs", "mujoco")
}
for plant, result in runs.items():
    print(f"{plant:>6}: MAPE {result.metrics['MAPE']:.3e} m, MAOE {result.metrics['MAOE']:.3e} rad")

# %%
# The position error on both plants
# ---------------------------------
# The servo's lag gives a start-up error while the path accelerates from rest; gravity gives a
# steady sink that ``lambda e`` cancels at a height error of about ``v_sink / lambda``.
fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
for plant, result in runs.items():
    ax.semilogy(result.t, abs(result.error[:, :3]).max(axis=1), label=plant)
ax.set_xlabel("t (s)")
ax.set_ylabel("max |e| over x, y, z (m)")
ax.set_title("ZD, lambda = 100, ellipse")
ax.legend()

# %%
# The platform at t = 1 s
# -----------------------
still = runs["mujoco"].plot_platform(1.0)

# %%
# The animation
# -------------
gif = runs["mujoco"].animate(Path(tempfile.mkdtemp(prefix="etzd-anim-")) / "ellipse.gif", fps=10)
print(gif.name, f"{gif.stat().st_size / 1e3:.0f} kB")
