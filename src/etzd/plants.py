"""Plants: how the platform moves under the leg velocities the actuator applies.

A plant is the third stage of the loop.  It owns a state of its own size and is described by
:class:`Plant`:

``init(platform, pose0, jacobian) -> (params, state, out0)``
    its parameters, its initial state at the true pose ``pose0`` and its output there
    (``out0``, layout ``etzd._core.layout.OUT_*``: pose, twist, leg lengths; twist zero);
``advance(params, state, k, applied, tau, out) -> status``
    move the state over ``[t_k, t_k + tau)`` with the leg velocities ``applied`` (6,) held,
    and write the output at the new state: the pose, the pose rate ``applied`` produces there
    (what an ideal sensor reads at ``t_(k+1)``, docs/design.md step 1) and the leg lengths.  A numba
    function compiled with ``etzd._core.jit.PLANT_SIG`` runs in the compiled loop; a plain Python
    function runs in the loop's Python definition.

Built-in plants (docs/design.md, "Plants"):

``"pose"``
    the paper's model, ``r_{k+1} = r_k + tau A^-1(r_k) u_k`` (forward Euler of eq. 9 inverted),
    with the run's Jacobian kind.
``"legs"``
    physically consistent: ``lbar_{k+1} = lbar_k + tau u_k``, then ``r_{k+1} = FK(lbar_{k+1})``
    by Newton iteration warm-started at ``r_k``; its twist is the exact ``A_exact^-1(r) u``.
``"pose-rk45"``
    the paper's model integrated as MATLAB's ``ode45`` would: ``r_dot = A^-1(r) u`` with ``u``
    held over ``[t_k, t_k + tau]``, by Dormand-Prince 5(4) exactly as ``scipy.integrate.RK45``
    (adaptive steps, restarted at every sample), at ode45's default tolerances ``rtol = 1e-3``,
    ``atol = 1e-6``; :func:`rk45_plant` makes one with other tolerances.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._core import ivp
from ._core import layout as L
from ._core import plants as kernels
from ._validate import positive_number
from .errors import EtzdError
from .registry import Registry

__all__ = ["Plant", "PLANTS", "get_plant", "kinematic_init", "rk45_plant"]


def kinematic_init(platform, pose0: np.ndarray, jacobian: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``init`` of the built-in kinematic plants.

    Parameters
    ----------
    platform : StewartPlatform
        The platform of the run.
    pose0 : ndarray, shape (6,)
        The true pose at ``t = 0``, m and rad.
    jacobian : int
        The Jacobian kind's code (``etzd._core.layout``).

    Returns
    -------
    params : ndarray
        ``[model..., kind]``.
    state : ndarray
        The plant's state (layout ``PST_*``): the pose and the leg lengths.
    out : ndarray
        Its first output (layout ``OUT_*``): pose, twist (zero) and leg lengths.
    """
    params = np.empty(L.PLANT_PARAMS_SIZE)
    params[: L.MODEL_SIZE] = platform.model
    params[L.PLANT_KIND] = jacobian
    lengths = platform.leg_lengths(pose0)
    state = np.zeros(L.PST_SIZE)
    state[L.PST_POSE : L.PST_POSE + 6] = pose0
    state[L.PST_LENGTHS : L.PST_LENGTHS + 6] = lengths
    out = np.zeros(L.OUT_SIZE)
    out[L.OUT_POSE : L.OUT_POSE + 6] = pose0
    out[L.OUT_LENGTHS : L.OUT_LENGTHS + 6] = lengths
    return params, state, out


@dataclass(frozen=True)
class Plant:
    """A plant for :func:`etzd.simulate`: a name, a one-line description, ``init`` and ``advance``.

    ``advance`` is a numba function compiled with ``PLANT_SIG`` (the run is then compiled when
    the trigger and the actuator are too), or a plain Python function of the same arguments.

    Parameters
    ----------
    name : str
        The plant's name (in a result's ``params``).
    description : str
        One line.
    advance : callable
        ``status = advance(params, state, k, applied, tau, out)``: one control period.
    init : callable
        ``params, state, out = init(platform, pose0, jacobian)`` before a run
        (:func:`etzd.plants.kinematic_init` by default).
    start : callable, optional
        For a plant with Python state: ``start(platform, pose0, jacobian)`` returns a fresh
        :class:`etzd.stages.PythonPlant` for each run, whose ``advance`` and ``output`` replace
        ``advance`` and ``init`` (:func:`etzd.stages.python_plant` makes such a plant).
    """

    name: str
    description: str
    advance: Any
    init: Callable = kinematic_init
    start: Callable | None = None

    @property
    def compiled(self) -> bool:
        return self.start is None and hasattr(self.advance, "signatures") and hasattr(self.advance, "py_func")

    @property
    def keeps_jacobian(self) -> bool:
        """Whether the state keeps ``A(r)`` at the output pose as the ``pose`` and ``legs`` plants do
        (``etzd._core.plants._factor``), which the loop's law then reuses at that pose."""
        return self.start is None and self.init is kinematic_init and self.advance in _KEEPS_JACOBIAN


PLANTS: Registry[Plant] = Registry("plant")
_KEEPS_JACOBIAN = (kernels.pose_plant, kernels.legs_plant)
PLANTS.add("pose", Plant("pose", "the paper's model: forward Euler of r_dot = A^-1(r) u", kernels.pose_plant))
PLANTS.add(
    "legs",
    Plant("legs", "legs integrated exactly, pose by warm-started Newton forward kinematics", kernels.legs_plant),
)


def rk45_plant(rtol: float = 1e-3, atol: float = 1e-6) -> Plant:
    """The plant ``"pose-rk45"`` with other tolerances (scipy's RK45, restarted every period).

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerances of the integrator (> 0; MATLAB's and scipy's defaults
        1e-3 and 1e-6).  ``atol`` is in the pose's units (m and rad).

    Returns
    -------
    Plant
        Named ``"pose-rk45"`` at the default tolerances.
    """
    rtol = positive_number("rtol", rtol, maximum=1.0)
    atol = positive_number("atol", atol, maximum=1.0)

    def init(platform, pose0: np.ndarray, jacobian: int):
        params, state, out = kinematic_init(platform, pose0, jacobian)
        params = np.concatenate([params, [rtol, atol]])
        state = np.concatenate([state, np.zeros(L.IVP_STATE_SIZE - L.PST_SIZE)])
        return params, state, out

    name = "pose-rk45" if (rtol, atol) == (1e-3, 1e-6) else f"pose-rk45(rtol={rtol:g}, atol={atol:g})"
    return Plant(
        name, f"the paper's model by scipy's RK45 per period, rtol {rtol:g}, atol {atol:g}", ivp.rk45_plant, init
    )


PLANTS.add("pose-rk45", rk45_plant())


def get_plant(plant: str | Plant) -> Plant:
    """Look a plant up by name (``"pose"``, ``"legs"``, ``"mujoco"``), or pass a :class:`Plant` through.

    Parameters
    ----------
    plant : str or Plant
        A name of :data:`etzd.PLANTS` or a plant.

    Returns
    -------
    Plant
    """
    if isinstance(plant, Plant):
        return plant
    return PLANTS.get(plant)


# "mujoco" (docs/design.md, "Plants"): an optional extra, imported when a run first uses it, so that
# ``import etzd`` never imports MuJoCo.  etzd.mujoco.plant(**options) makes one with other options.
def _mujoco_start(platform, pose0: np.ndarray, jacobian: int):
    try:
        from .mujoco._runs import MujocoRun
    except ModuleNotFoundError as exc:
        if exc.name != "mujoco":
            raise
        raise EtzdError("plant 'mujoco' needs MuJoCo: pip install 'etzd[mujoco]'") from None
    return MujocoRun(platform, pose0, jacobian)


PLANTS.add(
    "mujoco",
    Plant("mujoco", "MuJoCo multibody hexapod, velocity-servoed legs", advance=None, start=_mujoco_start),
)
