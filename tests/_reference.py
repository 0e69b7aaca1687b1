"""The simplest per-sample numpy implementation of docs/design.md's sampled-data loop.

An independent oracle for :func:`etzd.simulate` (tests) and the baseline of
``benchmarks/bench_simulate.py``.  It uses only public API calls.
"""

from __future__ import annotations

import numpy as np


def reference_simulate(
    platform, task, controller, tau=5e-4, duration=8.0, plant="legs", jacobian="exact", initial_pose=None
):
    n = int(round(duration / tau))
    t = np.arange(n) * tau
    pose_d, twist_d = task.sample(t)
    pose = np.zeros(6) if initial_pose is None else np.array(initial_pose, dtype=float)
    lengths = platform.leg_lengths(pose)
    plant_kind = jacobian if plant == "pose" else "exact"
    controller.reset()
    u = np.zeros(6)
    out = {"pose_actual": np.zeros((n, 6)), "u": np.zeros((n, 6)), "updated": np.zeros(n, bool)}
    for k in range(n):
        out["pose_actual"][k] = pose
        twist = np.zeros(6) if k == 0 else np.linalg.solve(platform.jacobian(pose, plant_kind), u)
        e = pose_d[k] - pose
        e_dot = twist_d[k] - twist
        u, out["updated"][k] = controller.step(k, e, e_dot, twist_d[k], lambda at=pose: platform.jacobian(at, jacobian))
        out["u"][k] = u
        if plant == "pose":
            pose = pose + tau * np.linalg.solve(platform.jacobian(pose, jacobian), u)
        else:
            lengths = lengths + tau * u
            pose = platform.forward_kinematics(lengths, guess=pose)
    return out
