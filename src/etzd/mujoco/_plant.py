"""``etzd.mujoco.plant(**options)``: the ``"mujoco"`` plant with other model options."""

from __future__ import annotations

import inspect

from ..errors import EtzdError
from ..geometry import StewartPlatform
from ..plants import Plant
from ..stages import python_plant
from ._model import model_xml
from ._runs import MujocoRun

__all__ = ["plant", "OPTIONS"]

#: Options of :func:`plant`: the model's (:func:`model_xml`, but the period, which is the run's) and ``substeps``.
OPTIONS = (
    *(name for name in inspect.signature(model_xml).parameters if name not in ("platform", "timestep")),
    "hold_gravity",
)


def plant(**options) -> Plant:
    """The MuJoCo hexapod as a :class:`etzd.Plant` for :func:`etzd.simulate`.

    Parameters
    ----------
    **options
        ``substeps`` (MuJoCo steps per control period) and the model options of
        :func:`~etzd.mujoco.model_xml`: ``payload_mass``, ``payload_inertia``, ``gain``,
        ``armature``, ``force_range``, ``gravity``, ``leg_contacts``, ``solref``, ``solimp``,
        ``cylinder_mass``, ``rod_mass``, ``leg_radius``; ``hold_gravity`` (the drives hold the start
        pose's static leg forces, :class:`~etzd.mujoco.HexapodSim`).  The MuJoCo step is the run's
        ``tau / substeps``.

    Returns
    -------
    Plant
        Named ``"mujoco"`` with the defaults, ``"mujoco[gain=1e+09,...]"`` otherwise (the name is
        the run's ``params["plant"]``).  Every run builds its own simulator (a :class:`etzd.stages.PythonPlant`).

    Raises
    ------
    EtzdError
        An unknown option or a bad value (checked now, on the default platform).
    """
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise EtzdError(f"mujoco plant: unknown option(s) {', '.join(unknown)} (known: {', '.join(OPTIONS)})")
    model_options = {k: v for k, v in options.items() if k != "hold_gravity"}
    model_xml(StewartPlatform.default(), **model_options)
    if not isinstance(options.get("hold_gravity", False), bool):
        raise EtzdError(f"hold_gravity: expected True or False, got {options['hold_gravity']!r}")
    settings = ",".join(f"{key}={value!r}" for key, value in sorted(options.items()))
    name = f"mujoco[{settings}]" if options else "mujoco"
    description = "MuJoCo multibody hexapod, velocity-servoed legs" + (f" ({settings})" if options else "")
    return python_plant(MujocoRun, name, description, **options)
