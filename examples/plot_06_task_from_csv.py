"""
A custom task from a CSV file
=============================

A task is a desired pose and twist over time.  :func:`etzd.tasks.from_csv` reads sampled poses
(columns ``t,x,y,z,phi,theta,psi``, s, m and rad) and interpolates them by cubic splines, the twist
the splines' derivative.  Registered under a name (``etzd.tasks.TASKS.add``), it runs like the
built-in ones, also from the command line (``etzd run --task my_path.csv`` reads the file directly).
"""

# %%
# Write a figure-of-eight path
# ----------------------------
import tempfile
from pathlib import Path

import numpy as np

import etzd

t = np.linspace(0.0, 4.0, 401)
s = 2 * np.pi * t / 4.0
poses = np.column_stack(
    [
        0.05 * np.sin(s),
        0.03 * np.sin(2 * s),
        0.01 * (1 - np.cos(s)),
        0.02 * np.sin(s),
        np.zeros_like(s),
        0.05 * np.sin(s),
    ]
)
folder = Path(tempfile.mkdtemp(prefix="etzd-task-"))
csv = folder / "eight.csv"
np.savetxt(csv, np.column_stack([t, poses]), delimiter=",", header="t,x,y,z,phi,theta,psi", comments="", fmt="%.9f")
print(csv.read_text().splitlines()[:3])

# %%
# Read it, check it, run it
# -------------------------
# The path is checked against the platform's stroke, conditioning and leg speed before the run.
task = etzd.tasks.from_csv(csv, name="eight")
print(task.name, task.duration, "s")
platform = etzd.StewartPlatform.default()
result = etzd.simulate(platform, task, etzd.ETZD(lam=100, gamma=25))
print(f"{result.update_count} updates, MAPE {result.metrics['MAPE']:.3e} m, MAOE {result.metrics['MAOE']:.3e} rad")
# Noise-free, ETZD's trigger fires at every sample here too: the loop's steady lag behind an
# accelerating path makes ``J = V_dot + gamma V`` positive (see the user guide's findings).
figures = result.plot()

# %%
# Register it by name
# -------------------
# A registered factory is what :class:`etzd.RunConfig`, sweeps and the CLI look tasks up in.
etzd.tasks.TASKS.add("eight", lambda: etzd.tasks.from_csv(csv, name="eight"), "a figure of eight", replace=True)
config = etzd.RunConfig("eight", "zd", lam=100)
print(config.run().metrics["update_count"], "updates for ZD")

# %%
# A bad file gets one line naming the file, the line and the problem.
bad = folder / "bad.csv"
bad.write_text("t,x,y,z,phi,theta,psi\n0,0,0,0,0,0,0\n0.1,0,0,zero,0,0,0\n")
try:
    etzd.tasks.from_csv(bad)
except etzd.TaskError as exc:
    print(exc)
