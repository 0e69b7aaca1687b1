"""The public stage API: write a trigger, a hold, a plant or an estimator for the one loop.

The loop (docs/design.md, "The sampled-data loop") calls four stages per sample, each a function of
``(params, state)`` float vectors that the stage owns:

* trigger: ``J = f(params, state, k, sig)``, an event when ``J > 0`` (:func:`trigger_kernel`);
* actuator: ``flags = f(params, state, k, sig, command, fresh, applied)``, writing into ``applied``
  (6) what the legs do (:func:`actuator_kernel`);
* plant: ``status = f(params, state, k, applied, tau, out)`` (:func:`plant_kernel`, or a
  :class:`PythonPlant`);
* estimator: ``status = f(params, state, k, model, sig)`` (:func:`estimator_kernel`).

A decorated kernel is compiled by numba with the loop's signature (and cached on disk when its
module is a file), so the loop stays compiled; an undecorated Python function of the same
arguments runs the same loop uncompiled.  The vectors a stage reads and writes have named offsets
here: ``SIG_*`` (what the trigger and the actuator see at a sample, :func:`view` and
:func:`etzd.signals` by name), ``OUT_*`` (a plant's output), ``FLAG_*`` (an actuator's flags),
``STATUS_*`` (why a run stops; :func:`register_status` adds a plant's own), ``MODEL_*`` (the
platform's model vector).  :class:`Channel` wraps any hold in the channel (delay, loss) and the
platform's limits.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable

import numpy as np

from ._core import layout as L
from ._core.jit import ACTUATOR_SIG, ESTIMATOR_SIG, HAVE_NUMBA, PLANT_SIG, TRIGGER_SIG, njit
from ._stage_base import STATUS_USER, PythonPlant, register_status, status_message
from .channel import Channel
from .errors import EtzdError
from .plants import Plant
from .triggers import signals
from .triggers._base import _SIGNAL_SLOTS

__all__ = [
    "trigger_kernel",
    "actuator_kernel",
    "plant_kernel",
    "estimator_kernel",
    "view",
    "signals",
    "PythonPlant",
    "python_plant",
    "register_status",
    "status_message",
    "Channel",
    "STATUS_USER",
    "SIG_E",
    "SIG_E_DOT",
    "SIG_POSE",
    "SIG_TWIST",
    "SIG_U_HELD",
    "SIG_U_NEW",
    "SIG_LENGTHS",
    "SIG_POSE_D",
    "SIG_TWIST_D",
    "SIG_T",
    "SIG_TAU",
    "SIG_SINCE",
    "SIG_INTEGRAL",
    "SIG_BELIEVED",
    "SIG_LAMBDA",
    "SIG_SIZE",
    "OUT_POSE",
    "OUT_TWIST",
    "OUT_LENGTHS",
    "OUT_SIZE",
    "FLAG_UPDATED",
    "FLAG_SPEED",
    "FLAG_STROKE",
    "STATUS_OK",
    "STATUS_PLANT",
    "STATUS_NONFINITE",
    "MODEL_A",
    "MODEL_B",
    "MODEL_C",
    "MODEL_LMIN",
    "MODEL_LMAX",
    "MODEL_SIZE",
]

# The named offsets of the vectors a stage sees (``etzd._core.layout`` is their one definition).
SIG_E, SIG_E_DOT, SIG_POSE, SIG_TWIST = L.SIG_E, L.SIG_E_DOT, L.SIG_POSE, L.SIG_TWIST
SIG_U_HELD, SIG_U_NEW, SIG_LENGTHS = L.SIG_U_HELD, L.SIG_U_NEW, L.SIG_LENGTHS
SIG_POSE_D, SIG_TWIST_D, SIG_T, SIG_TAU, SIG_SINCE = L.SIG_POSE_D, L.SIG_TWIST_D, L.SIG_T, L.SIG_TAU, L.SIG_SINCE
SIG_INTEGRAL, SIG_BELIEVED, SIG_LAMBDA, SIG_SIZE = L.SIG_INTEGRAL, L.SIG_BELIEVED, L.SIG_LAMBDA, L.SIG_SIZE
OUT_POSE, OUT_TWIST, OUT_LENGTHS, OUT_SIZE = L.OUT_POSE, L.OUT_TWIST, L.OUT_LENGTHS, L.OUT_SIZE
FLAG_UPDATED, FLAG_SPEED, FLAG_STROKE = L.FLAG_UPDATED, L.FLAG_SPEED, L.FLAG_STROKE
STATUS_OK, STATUS_PLANT, STATUS_NONFINITE = L.STATUS_OK, L.STATUS_PLANT, L.STATUS_NONFINITE
MODEL_A, MODEL_B, MODEL_C, MODEL_LMIN, MODEL_LMAX = L.OFF_A, L.OFF_B, L.OFF_C, L.OFF_LMIN, L.OFF_LMAX
MODEL_SIZE = L.MODEL_SIZE


def _kernel(signature, what: str) -> Callable[[Callable], Callable]:
    def decorate(func: Callable) -> Callable:
        if not callable(func):
            raise EtzdError(f"{what}: expected a function, got {func!r}")
        source = inspect.getsourcefile(func) if inspect.isfunction(func) else None
        cache = source is not None and os.path.isfile(source)  # a notebook's or exec's function compiles uncached
        if not HAVE_NUMBA:
            return njit()(func)
        import numba

        compiled = numba.njit(signature, cache=cache, error_model="numpy")(func)
        if not hasattr(compiled, "py_func"):  # NUMBA_DISABLE_JIT=1
            compiled.py_func = compiled
        return compiled

    return decorate


def trigger_kernel(func: Callable) -> Callable:
    """Compile ``J = func(params, state, k, sig)`` as a trigger kernel (an event when ``J > 0``).

    Parameters
    ----------
    func : callable
        Reads ``sig`` (offsets ``SIG_*``), may keep memory in ``state``; returns a float.

    Returns
    -------
    callable
        A numba function with the loop's trigger signature (the function itself without numba).
    """
    return _kernel(TRIGGER_SIG, "trigger_kernel")(func)


def actuator_kernel(func: Callable) -> Callable:
    """Compile ``flags = func(params, state, k, sig, command, fresh, applied)`` as a hold's kernel.

    Parameters
    ----------
    func : callable
        Writes into ``applied`` (6,) the leg velocities over ``[t_k, t_k + tau)`` from the
        transmitted ``command`` (6,) (``fresh``: transmitted at this sample); returns ``FLAG_*``
        bits (``>= 0``) or a negative number to stop the run.

    Returns
    -------
    callable
    """
    return _kernel(ACTUATOR_SIG, "actuator_kernel")(func)


def plant_kernel(func: Callable) -> Callable:
    """Compile ``status = func(params, state, k, applied, tau, out)`` as a plant's ``advance``.

    Parameters
    ----------
    func : callable
        Moves ``state`` over one period with ``applied`` (6,) held and writes the output at the
        new state into ``out`` (offsets ``OUT_*``); returns ``STATUS_OK`` or a registered code.

    Returns
    -------
    callable
    """
    return _kernel(PLANT_SIG, "plant_kernel")(func)


def estimator_kernel(func: Callable) -> Callable:
    """Compile ``status = func(params, state, k, model, sig)`` as an estimator stage.

    Parameters
    ----------
    func : callable
        Replaces the measured pose in ``sig`` (and ``e``; a measured twist) by its estimate;
        ``sig[SIG_U_HELD]`` is the command held over the last period.

    Returns
    -------
    callable
    """
    return _kernel(ESTIMATOR_SIG, "estimator_kernel")(func)


def view(sig: np.ndarray, name: str) -> np.ndarray:
    """The 6-vector ``name`` of a ``sig`` vector, as a view (writing it writes ``sig``).

    Parameters
    ----------
    sig : ndarray, shape (SIG_SIZE,)
    name : str
        ``e``, ``e_dot``, ``pose``, ``twist``, ``u_held``, ``u_new``, ``leg_lengths``,
        ``pose_desired``, ``twist_desired``, ``integral`` or ``believed`` (what a hold reports it
        applies).

    Returns
    -------
    ndarray, shape (6,)
    """
    if name not in _SIGNAL_SLOTS:
        raise EtzdError(f"view: unknown signal {name!r} (known: {', '.join(_SIGNAL_SLOTS)})")
    return sig[_SIGNAL_SLOTS[name] : _SIGNAL_SLOTS[name] + 6]


def python_plant(plant_class: type, name: str, description: str = "", **options) -> Plant:
    """The :class:`etzd.Plant` of a :class:`PythonPlant` subclass: ``plant_class(platform, pose0,
    jacobian, **options)`` is built for every run.

    Parameters
    ----------
    plant_class : type
        A subclass of :class:`PythonPlant`.
    name, description : str
        The plant's name (the run's ``params["plant"]``) and one line.
    **options
        Passed to ``cls`` for every run.

    Returns
    -------
    Plant
    """
    if not (isinstance(plant_class, type) and issubclass(plant_class, PythonPlant)):
        raise EtzdError(f"python_plant: expected a subclass of etzd.stages.PythonPlant, got {plant_class!r}")
    return Plant(name, description, advance=None, start=_Start(plant_class, options))


class _Start:
    """A picklable per-run factory (``Plant.start``): pool workers rebuild it by class path."""

    def __init__(self, cls: type, options: dict) -> None:
        self.cls, self.options = cls, options

    def __call__(self, platform, pose0, jacobian) -> PythonPlant:
        return self.cls(platform, pose0, jacobian, **self.options)
