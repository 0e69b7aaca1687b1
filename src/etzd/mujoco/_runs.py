"""The ``"mujoco"`` plant's ``init`` and ``advance``: one :class:`HexapodSim` per run.

:func:`etzd.simulate` keeps a plant's ``params`` and ``state`` as float arrays and calls the
plant's functions with them; a MuJoCo model and its ``mjData`` are not arrays.  So :func:`init`
builds a fresh simulator for every run, files it here under a new run number and puts that
number in ``params[0]``; :func:`advance` finds the run's simulator by it.  The entry lives as long
as that ``params`` array (a ``weakref.finalize`` on it removes the entry when the run's arrays
are dropped), so runs never share a simulator -- in turn, interleaved or in threads -- and a
finished run leaves nothing behind.  The plant's ``state`` array is empty: the state is MuJoCo's.

This module does not import :mod:`etzd.plants`, which imports it lazily for the registered
``"mujoco"`` entry.
"""

from __future__ import annotations

import itertools
import weakref
from typing import TYPE_CHECKING

import numpy as np

from ..errors import EtzdError
from ._sim import STATUS_OK, HexapodSim

if TYPE_CHECKING:
    from ..geometry import StewartPlatform

__all__ = ["init", "advance", "PARAM_RUN", "active_runs"]

PARAM_RUN = 0  # params[PARAM_RUN]: the run number of the simulator in _RUNS

_RUNS: dict[int, HexapodSim] = {}
_NUMBERS = itertools.count(1)


def init(platform: StewartPlatform, pose0: np.ndarray, jacobian: int, **options) -> tuple[np.ndarray, ...]:
    """A fresh simulator assembled at rest at ``pose0`` (6,); ``(params, state, out0)`` of the run.

    ``jacobian`` (the controller's kind) does not concern a physical plant.  ``options`` go to
    :class:`HexapodSim` (``substeps`` and the :func:`~etzd.mujoco.model_xml` options); the
    control period is set by the first :func:`advance`.
    """
    sim = HexapodSim(platform, **options)
    sim.reset(pose0)
    number = next(_NUMBERS)
    params = np.array([float(number)])
    _RUNS[number] = sim
    weakref.finalize(params, _RUNS.pop, number, None)
    return params, np.zeros(0), sim.output()


def advance(params: np.ndarray, state: np.ndarray, k: int, applied: np.ndarray, tau: float, out: np.ndarray) -> int:
    """Hold the leg velocities ``applied`` (6,), m/s, for ``tau`` s; the output at ``t_(k+1)``.

    ``out`` (layout ``OUT_*``) gets the pose, its rate read from MuJoCo's velocities at the new
    state (what an ideal sensor reads: the servo lag and the sag included, not ``A^-1 u``)
    and the leg lengths.  Returns a status code of ``etzd._core.layout`` (0: ok).
    """
    try:
        sim = _RUNS[int(params[PARAM_RUN])]
    except KeyError:
        raise EtzdError("mujoco plant: these params belong to no live run (call the plant's init)") from None
    status = sim.step(applied, tau)
    if status == STATUS_OK:
        sim.output(out)
    return status


def active_runs() -> int:
    """Number of simulators alive (runs whose ``params`` are still referenced)."""
    return len(_RUNS)
