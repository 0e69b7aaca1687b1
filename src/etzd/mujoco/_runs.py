"""The ``"mujoco"`` plant's run: one :class:`HexapodSim` per run, a :class:`etzd.stages.PythonPlant`.

:func:`etzd.simulate` builds a fresh :class:`MujocoRun` for every run (``Plant.start``): runs never
share a simulator -- in turn, interleaved or in threads -- and a finished run leaves nothing behind
(:meth:`MujocoRun.close` drops it).  The state is MuJoCo's, not a float array of the loop's.

This module does not import :mod:`etzd.plants`, which imports it lazily for the registered
``"mujoco"`` entry.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._stage_base import PythonPlant
from ._sim import STATUS_OK, HexapodSim

if TYPE_CHECKING:
    from ..geometry import StewartPlatform

__all__ = ["MujocoRun"]


class MujocoRun(PythonPlant):
    """A fresh simulator assembled at rest at ``pose0`` (6,), stepped by the loop.

    ``jacobian`` (the controller's kind) does not concern a physical plant.  ``options`` go to
    :class:`HexapodSim` (``substeps``, ``hold_gravity`` and the :func:`~etzd.mujoco.model_xml`
    options); the control period is set by the first :meth:`step`.
    """

    def __init__(self, platform: StewartPlatform, pose0: np.ndarray, jacobian: int, **options) -> None:
        super().__init__(platform, pose0, jacobian)
        self.sim: HexapodSim | None = HexapodSim(platform, **options)
        self.sim.reset(pose0)

    def output(self, out: np.ndarray) -> None:
        """The pose, its rate from MuJoCo's velocities and the leg lengths into ``out`` (``OUT_*``)."""
        self.sim.output(out)

    def step(self, k: int, applied: np.ndarray, tau: float, out: np.ndarray) -> int:
        """Hold the leg velocities ``applied`` (6,), m/s, for ``tau`` s; the output at ``t_(k+1)``.

        ``out`` gets the pose, its rate read from MuJoCo's velocities at the new state (what an
        ideal sensor reads: the servo lag and the sag included, not ``A^-1 u``) and the leg
        lengths.  Returns a status code (0: ok; the engine's failures, registered by
        :mod:`etzd.mujoco`).
        """
        status = self.sim.step(applied, tau)
        if status == STATUS_OK:
            self.sim.output(out)
        return status

    def compiled_step(self, tau: float):
        """:meth:`step` as the compiled kernel of :mod:`etzd.mujoco._compiled` (``mj_step`` called from it).

        Parameters
        ----------
        tau : float
            The run's control period, s (set now, as the first :meth:`step` would).

        Returns
        -------
        tuple or None
            ``(kernel, params, state)``, or ``None`` where MuJoCo's library or numba is not at hand.
        """
        from .._core.jit import HAVE_NUMBA

        if not HAVE_NUMBA:
            return None
        from ._compiled import step_kernel

        return step_kernel(self.sim, tau)

    def close(self) -> None:
        self.sim = None
        super().close()
