"""The defaults of a run, defined once (docs/design.md): the API, the CLI, sweeps and the paper's registry use these."""

from __future__ import annotations

__all__ = ["TAU", "PLANT", "JACOBIAN", "ACTUATOR", "PAPER_MODEL"]

#: Control period, s (the paper's 5e-4 s).
TAU = 5e-4
#: The physically consistent plant and the exact Jacobian.
PLANT = "legs"
JACOBIAN = "exact"
#: Zero-order hold with the platform's speed and stroke limits.
ACTUATOR = "zoh"
#: The paper's own model (plant, Jacobian, actuator), the default of ``etzd reproduce``'s figures.
PAPER_MODEL = {"plant": "pose", "jacobian": "paper", "actuator": "ideal"}

#: The sensor fields' former command-line and CSV names, to their names now (the :class:`etzd.Sensor` fields):
#: the command line accepts them with a warning, a stored run's columns are read under the new names.
FORMER_SENSOR_NAMES = {
    "noise_position": "position_std",
    "noise_orientation": "orientation_std",
    "noise_legs": "leg_length_std",
}
