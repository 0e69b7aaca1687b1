"""What an experiment runs in: the output folder, the model, the horizon, the grids, the shared runner.

By default the figures use the paper's own model (plant ``"pose"``, Jacobian ``"paper"``), the
noise-free sensor, tau = 5e-4 s and the task's 8 s.  Full-resolution grids (the paper gives only
the ranges): gamma in (0, 100] step 1 (Figure 5) and (0, 50] step 0.5 (Figure 10); lambda in
(0, 2000] and (0, 2500] step 10 (Figures 6-7, 11-12).  ``points`` replaces every grid by that
many evenly spaced points of the same range (tests use 3).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import astuple, dataclass, field
from pathlib import Path

from .. import defaults
from .._validate import integer
from ..batch.runner import Runner
from ..batch.table import record_row
from ..batch.values import MAX_VALUES
from ..config import RunConfig
from ..errors import EtzdError
from ..plotting import save_figure
from ..sensors import Sensor

__all__ = ["Context", "GRIDS", "FORMATS", "sensor_dict", "make_context"]

# (range end, full-resolution number of points) of each sweep.
GRIDS = {
    "fig5": (100.0, 100),
    "fig10": (50.0, 100),
    "fig6": (2000.0, 200),
    "fig11": (2500.0, 250),
    "models-rhomboid": (2000.0, 40),
    "models-ellipse": (2500.0, 50),
    "mechanism-rhomboid": (2000.0, 10),
    "mechanism-ellipse": (2500.0, 10),
    "mechanism-coarse-rhomboid": (2000.0, 4),
    "mechanism-coarse-ellipse": (2500.0, 4),
}
FORMATS = ("png", "svg")


@dataclass
class Context:
    """What an experiment needs: where to write, which model, how fine, and the shared runner.

    Parameters
    ----------
    out : Path
        Output folder (created).
    runner : Runner
        Computes or recalls runs; shared by the experiments of one reproduction.
    duration : float or None
        Simulated time, s (None: the task's 8 s).
    points : int or None
        Points of every sweep grid (None: full resolution, see :data:`GRIDS`).
    plant, jacobian, actuator : str
        Model of the figures (default the paper's: ``"pose"``, ``"paper"``, the ideal hold ``"ideal"``).
    sensor : tuple or None
        The fields of a :class:`etzd.Sensor` in order (``(position_std, orientation_std, twist,
        seed, ...)``), or None (ideal).
    tau : float
        Control period, s.
    formats : sequence of str
        Figure formats.
    platform : str or None
        Path of the platform TOML every run uses; None: the default platform.
    files : list of str
        The files an experiment wrote (filled as it writes them).
    """

    out: Path
    runner: Runner
    duration: float | None = None
    points: int | None = None
    plant: str = defaults.PAPER_MODEL["plant"]
    jacobian: str = defaults.PAPER_MODEL["jacobian"]
    actuator: str = defaults.PAPER_MODEL["actuator"]
    sensor: tuple | None = None
    tau: float = defaults.TAU
    formats: Sequence[str] = FORMATS
    platform: str | None = None
    files: list[str] = field(default_factory=list)

    def spec(self, task: str, controller: str, lam: float, gamma: float | None = None, **model) -> RunConfig:
        """A run at this context's model and horizon.

        Parameters
        ----------
        task, controller : str
            Registered names.
        lam : float
            ``lambda``, 1/s.
        gamma : float, optional
            ETZD's trigger parameter, 1/s.
        **model
            Overrides of ``plant``, ``jacobian``, ``actuator``, ``sensor``, ``platform``.

        Returns
        -------
        RunConfig
        """
        base = {
            "plant": self.plant,
            "jacobian": self.jacobian,
            "actuator": self.actuator,
            "sensor": self.sensor,
            "platform": self.platform,
        }
        return RunConfig(task, controller, lam, gamma, tau=self.tau, duration=self.duration, **{**base, **model})

    def grid(self, name: str) -> list[float]:
        """The sweep values of a grid: ``points`` evenly spaced values in (0, end].

        Parameters
        ----------
        name : str
            A key of :data:`GRIDS`.

        Returns
        -------
        list of float
        """
        end, full = GRIDS[name]
        count = full if self.points is None else self.points
        return [float(f"{end * i / count:.12g}") for i in range(1, count + 1)]

    def model(self) -> dict:
        return {
            "plant": self.plant,
            "jacobian": self.jacobian,
            "actuator": self.actuator,
            "sensor": sensor_dict(self.sensor),
            "tau": self.tau,
            "duration": self.duration,
        }

    def model_title(self) -> str:
        noise = "" if self.sensor is None else ", noisy sensor"
        return f"plant {self.plant!r}, Jacobian {self.jacobian!r}{noise}"

    def path(self, name: str) -> Path:
        self.files.append(name)
        return self.out / name

    def figure(self, fig, stem: str) -> None:
        for path in save_figure(fig, self.out / stem, self.formats):
            self.files.append(path.name)

    def sweep_rows(self, specs: Sequence[RunConfig], label: str) -> list[dict]:
        rows = [record_row(r) for r in self.runner.metrics(specs, label=label)]
        failed = [r for r in rows if r["error"] is not None]
        if failed:
            raise EtzdError(f"{label}: {len(failed)} of {len(rows)} runs failed; first: {failed[0]['error']}")
        return rows


def sensor_dict(sensor: tuple | None) -> dict | None:
    """The fields of the sensor ``Sensor(*sensor)`` (:meth:`etzd.Sensor.as_dict`), or None."""
    return None if sensor is None else Sensor(*sensor).as_dict()


def make_context(out: str | os.PathLike, runner: Runner, options: dict) -> Context:
    """A validated context from the options of :func:`etzd.paper.reproduce` (one error names the bad one)."""
    known = {"duration", "points", "plant", "jacobian", "actuator", "sensor", "tau", "formats", "platform"}
    unknown = sorted(set(options) - known)
    if unknown:
        raise EtzdError(f"unknown experiment option {unknown[0]!r} (known: {', '.join(sorted(known))})")
    points = options.get("points")
    if points is not None:
        points = integer("points", points, minimum=1)
        if points > MAX_VALUES:
            raise EtzdError(f"points: {points} is above the limit of {MAX_VALUES} points per sweep grid")
    sensor = options.get("sensor")
    if sensor is not None and not isinstance(sensor, tuple):
        sensor = astuple(sensor)
    ctx = Context(Path(out), runner, **{**options, "sensor": sensor})
    if sensor is not None:
        Sensor(*sensor)  # validates
    ctx.spec("rhomboid", "ZD", 1.0)  # plant, Jacobian, actuator, tau, duration: validated once, up front
    return ctx
