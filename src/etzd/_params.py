"""A run's parameters as a result carries them: :class:`etzd.RunConfig`'s fields under its names.

:func:`run_params` builds ``SimulationResult.params`` from a run's objects (the sampled loop, the
continuous-time simulator and the real-time runner call it through :class:`etzd.RunPlan`);
:meth:`etzd.RunConfig.run` then sets the fields only a configuration knows (files, the rule's
registered name, the calibration).  docs/design.md, "One description of a run".
"""

from __future__ import annotations

from .actuators import Actuator
from .controllers import Controller

__all__ = ["run_params", "controller_name", "actuator_name"]


def _registry_name(registry, entry_type: type, fallback: str) -> str:
    """The name a registry gives a class (its factory), else ``fallback``."""
    by_path = registry.paths()  # entries not yet imported are not looked up (which would import them)
    for name in registry.names():
        if name not in by_path and registry.get(name) is entry_type:
            return name
    return fallback


def controller_name(controller: Controller) -> str:
    """A controller's rule name: its registry name (``"etzd"`` for :class:`etzd.ETZD`), else its trigger's.

    Parameters
    ----------
    controller : Controller

    Returns
    -------
    str
    """
    from .controllers import CONTROLLERS

    return _registry_name(CONTROLLERS, type(controller), controller.trigger.name)


def actuator_name(actuator: Actuator) -> str:
    """A hold's registry name: ``"ideal"`` for the unlimited zero-order hold, else its name.

    Parameters
    ----------
    actuator : Actuator

    Returns
    -------
    str
    """
    from .actuators import Hold

    if type(actuator) is Hold and not actuator.limits:
        return "ideal"
    return actuator.name


def run_params(task, controller, plant, actuator, jacobian, tau, duration, n, pose0, sensor, platform, *,
               trigger_input="held", estimator=None, integral_gain=0.0, plant_platform=None,
               discretisation="sampled") -> dict:  # fmt: skip
    """Everything that defines a run, JSON-able, under :class:`etzd.RunConfig`'s field names.

    Every field of a run's description is a key (``task``, ``controller``, ``lam``, ``gamma``,
    ``options``, ``actuator``, ..., ``calibration_seed``; docs/design.md, "Glossary"), with the run's
    value; what follows from them (the display label, the trigger's name, the hold's limits, the
    byte model, the sample count) is under ``"derived"``.  A run from a :class:`etzd.RunConfig`
    has its exact fields (:meth:`etzd.RunConfig.run`); a run of objects names its platforms by their
    ``name`` and leaves the calibration error, which its plant geometry already holds, None.

    Returns
    -------
    dict
    """
    rule = controller.trigger.as_dict()
    rule.pop("trigger")
    gamma = rule.pop("gamma", None)
    options = {**rule, "min_interval": controller.trigger.min_interval, "max_interval": controller.trigger.max_interval}
    channel = {"delay": 0, "loss": 0.0, "loss_seed": 0}
    hold = actuator.as_dict()
    channel.update({k: hold[k] for k in channel if k in hold})
    active = estimator is not None and estimator.active
    return {
        "task": task.name,
        "controller": controller_name(controller),
        "lam": controller.lam,
        "gamma": gamma,
        "options": dict(sorted(options.items())),
        "actuator": actuator_name(actuator),
        "plant": plant.name,
        "jacobian": jacobian,
        "sensor": None if sensor is None else sensor.as_dict(),
        "tau": tau,
        "duration": duration,
        "initial_pose": pose0.tolist(),
        "platform": platform.name,
        **channel,
        "trigger_input": trigger_input,
        "discretisation": discretisation,
        "estimator": estimator.kind if active else "none",
        "estimator_gain": estimator.gain if active else None,
        "estimator_bias_gain": estimator.bias_gain if active else None,
        "integral_gain": integral_gain,
        "plant_platform": None if plant_platform is None or plant_platform is platform else plant_platform.name,
        "calibration_error": 0.0 if plant_platform is None or plant_platform is platform else None,
        "calibration_seed": None,
        "task_options": None,
        "derived": {
            "label": controller.label,
            "controller_label": controller.name,
            "trigger": controller.trigger.name,
            "limits": bool(getattr(actuator, "limits", True)),
            "bytes_per_update": int(actuator.bytes_per_update),
            "upload_bytes": int(actuator.upload_bytes(n)),
            "samples": n,
        },
    }
