"""A :class:`etzd.RunConfig` described: its labels, its rule's parameters, its columns in a sweep's CSV.

A mixin of :class:`etzd.RunConfig` (its methods are documented there).
"""

from __future__ import annotations

import inspect

from ._config_options import factory_parameters
from .controllers import CONTROLLERS
from .sensors import Sensor

__all__ = ["TableMixin"]


class TableMixin:
    """:class:`etzd.RunConfig`'s labels and table columns."""

    def _task_arguments(self) -> str:
        return ", ".join(f"{name}={value!r}" for name, value in self.task_options)

    @property
    def controller_label(self) -> str:
        """The controller's display name (``ZD``, ``ETZD``, ...)."""
        return str(getattr(CONTROLLERS.get(self.controller), "name", self.controller))

    @property
    def label(self) -> str:
        gamma = "" if self.gamma is None else f", γ={self.gamma:g}"
        return f"{self.controller_label} (λ={self.lam:g}{gamma})"

    @property
    def parameters(self) -> dict:
        """Every parameter of the controller's factory that ran but ``lam`` and ``gamma``: the options,
        and the factory's defaults of the others (``{"epsilon": 2e-06, "max_interval": 0, ...}``)."""
        accepted = factory_parameters(CONTROLLERS.get(self.controller)) or {}
        values = {n: d for n, d in accepted.items() if n != "gamma" and d is not inspect.Parameter.empty}
        return dict(sorted({**values, **dict(self.options)}.items()))

    def columns(self) -> dict:
        """The configuration as the leading columns of a sweep's CSV.

        ``controller`` is the registry name (``"etzd"``), ``label`` the display name (``"ETZD"``),
        ``options`` every parameter of :attr:`parameters` (defaults included) as ``name=value;...``.

        Returns
        -------
        dict
            :data:`etzd.config.CONFIG_COLUMNS` to their values.
        """
        sensor = self.sensor or Sensor()
        return {
            "task": self.task if not self.task_options else f"{self.task}({self._task_arguments()})",
            "controller": self.controller,
            "actuator": self.actuator,
            "plant": self.plant,
            "jacobian": self.jacobian,
            "tau": self.tau,
            "duration": self.duration,
            "lambda": self.lam,
            "gamma": self.gamma,
            "position_std": sensor.position_std,
            "orientation_std": sensor.orientation_std,
            "twist": sensor.twist,
            "seed": None if self.sensor is None else sensor.seed,
            "options": ";".join(f"{name}={value!r}" for name, value in self.parameters.items()),
            "leg_length_std": sensor.leg_length_std,
            "delay": self.delay,
            "loss": self.loss,
            "twist_filter": sensor.twist_filter if sensor.twist == "filtered" else None,
            "trigger_input": self.trigger_input,
            "discretisation": self.discretisation,
            "label": self.controller_label,
            "loss_seed": self.loss_seed,
        }
