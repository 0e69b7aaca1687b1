"""
A custom trigger
================

A trigger is one function, ``kernel(params, state, k, sig) -> J``: the loop recomputes and
transmits the command when ``J > 0``.  ``sig`` holds what the loop measured at sample ``k`` (the
error, its rate, the held command, ...; :func:`etzd.signals` builds one by name).  Compiled with
numba at the loop's trigger signature (:func:`etzd.stages.trigger_kernel`), the kernel keeps the
whole run compiled; a plain Python function of the same arguments runs the very same loop
uncompiled (slower, identical results).  :mod:`etzd.stages` names the offsets of ``sig``.

Here: send-on-delta with a *relative* floor, ``|e| > epsilon + rho |e_at_last_update|``, which
remembers the error of the last update in its ``state``.
"""

# %%
import numpy as np

import etzd
from etzd import stages


@stages.trigger_kernel
def drift_kernel(params, state, k, sig):
    epsilon, rho = params[0], params[1]
    e = np.max(np.abs(sig[stages.SIG_E : stages.SIG_E + 6]))
    if sig[stages.SIG_SINCE] == 0.0:  # an update just happened: remember its error
        state[0] = e
    return e - (epsilon + rho * state[0])


class DriftTrigger(etzd.Trigger):
    """``|e| > epsilon + rho |e(t_last)|`` (infinity norms)."""

    name = "drift"
    kernel = drift_kernel
    state_size = 1

    def __init__(self, epsilon, rho):
        self.params = np.array([float(epsilon), float(rho)])


# %%
# Evaluate it once on a hand-made sample
# --------------------------------------
trigger = DriftTrigger(epsilon=2e-6, rho=0.5)
state = trigger.new_state()
print("J at |e| = 1 µm:", trigger.value(state, 10, etzd.signals(e=[1e-6, 0, 0, 0, 0, 0], since=3)))
print("J at |e| = 5 µm:", trigger.value(state, 10, etzd.signals(e=[5e-6, 0, 0, 0, 0, 0], since=3)))

# %%
# Run it with the first-order hold
# --------------------------------
platform = etzd.StewartPlatform.default()
controller = etzd.Controller(50, DriftTrigger(epsilon=2e-6, rho=0.5))
mine = etzd.simulate(platform, "rhomboid", controller, actuator="foh")
zd = etzd.simulate(platform, "rhomboid", etzd.ZD(50))
print(f"drift + foh: {mine.update_count} updates, MAPE {mine.metrics['MAPE']:.3e} m")
print(f"ZD:          {zd.update_count} updates, MAPE {zd.metrics['MAPE']:.3e} m")

# %%
# The updates cluster where the path accelerates (the rhomboid's corners).
figures = mine.plot()

# %%
# The same trigger on the multibody plant with a noisy sensor
# -----------------------------------------------------------
# The MuJoCo plant (``pip install "etzd[mujoco]"``: velocity-servoed legs, gravity, a payload) and
# Gaussian noise of 0.5 µm / 0.5 µrad on the measured pose, over 2 s of the path.  The servo's lag
# and the gravity sag keep ``|e|`` near 1e-5 m, above a 2 µm floor: that trigger then fires at every
# sample.  A floor above the plant's steady error lets it hold again.
noisy = etzd.Sensor(position_std=5e-7, orientation_std=5e-7, seed=1)
for epsilon in (2e-6, 3e-5):
    physical = etzd.simulate(
        platform,
        "rhomboid",
        etzd.Controller(50, DriftTrigger(epsilon, rho=0.5)),
        plant="mujoco",
        sensor=noisy,
        duration=2.0,
        actuator="foh",
    )
    print(
        f"MuJoCo, noisy, epsilon {epsilon:g} m: {physical.update_count} of {len(physical.t)} samples, "
        f"MAPE {physical.metrics['MAPE']:.3e} m"
    )
