"""The ``"mujoco"`` plant's period as a compiled plant kernel: ``mj_step`` called from the compiled loop.

:func:`mujoco_advance` is :meth:`HexapodSim.step` then :meth:`HexapodSim.output` as one numba
function of the loop's plant signature (``PLANT_SIG``): it writes ``data.ctrl``, calls MuJoCo's own
``mj_step(m, d)`` ``substeps`` times -- the C function of the ``libmujoco`` the ``mujoco`` package
loaded, through its address -- then checks the warning counters, the state and the tip-anchor gaps
in the same order and writes the output with the same compiled arithmetic (:mod:`._kernels`).  A
MuJoCo run then takes the compiled loop like every other plant: no call into Python per period,
the same floating-point operations in the same order (the results are identical to the bit).

Everything the kernel needs is in its ``params`` (:func:`step_kernel`): the addresses of
``mj_step``, of the model and the data and of the buffers it reads and writes (MuJoCo's, fixed for
the life of the ``MjData``; stored as floats, exact below ``2**53``, checked) and the indices.
``state[0]`` is the sticky status (as :attr:`HexapodSim.status`).

What the bindings' ``mujoco.mj_step`` adds is the interception of MuJoCo's fatal errors
(``mju_error``, raised there as ``mujoco.FatalError``; here MuJoCo's default would print and end the
process).  A step of this model raises none: every failure the plant maps (a bad acceleration,
position or velocity, a non-finite control) is a warning counter, and the one fatal error a step
can meet, an arena overflow, needs a thousand times the memory a step uses (measured: 15 kB of the
default 14 MB arena).  ``simulate(..., compiled=False)`` steps through the bindings.
"""

from __future__ import annotations

import ctypes
import glob
import os

import mujoco
import numpy as np
from numba import carray, types
from numba.core import cgutils
from numba.extending import intrinsic

from .._core import layout as L
from .._core.jit import PLANT_SIG, njit
from ._kernels import output_into, state_status
from ._status import STATUS_BAD_ACCELERATION, STATUS_BAD_STATE

__all__ = ["mujoco_advance", "step_kernel"]

# The kernel's params: addresses, sizes and indices (floats), the 6 slides, home lengths, tip and anchor sites.
P_STEP, P_MODEL, P_DATA, P_CTRL, P_QPOS, P_QVEL, P_XPOS, P_WARN = range(8)
P_NQ, P_NSITE, P_SUBSTEPS, P_FREE_Q, P_FREE_V, P_HEIGHT, P_LIMIT = range(8, 15)
P_W_QACC, P_W_QPOS, P_W_QVEL, P_W_CTRL = range(15, 19)
P_NWARN = 19
P_SLIDE, P_HOME, P_TIPS, P_ANCHORS = 20, 26, 32, 38
P_SIZE = 44


def _pointer_codegen(context, builder, signature, args):
    """A pointer of the signature's return type to the address ``args[0]`` (a float)."""
    as_int = builder.fptoui(args[0], cgutils.intp_t)
    return builder.inttoptr(as_int, context.get_value_type(signature.return_type))


@intrinsic
def _f8_pointer(typingctx, address):
    """The ``double*`` at an address given as a float."""
    return types.CPointer(types.float64)(types.float64), _pointer_codegen


@intrinsic
def _i4_pointer(typingctx, address):
    """The ``int*`` at an address given as a float."""
    return types.CPointer(types.int32)(types.float64), _pointer_codegen


@intrinsic
def _call_step(typingctx, function, model, data):
    """``function(model, data)`` for a C ``void f(const void*, void*)`` at an address (all floats)."""
    sig = types.void(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        void_p = cgutils.voidptr_t
        fnty = cgutils.ir.FunctionType(cgutils.ir.VoidType(), [void_p, void_p])
        fn = builder.inttoptr(builder.fptoui(args[0], cgutils.intp_t), fnty.as_pointer())
        m = builder.inttoptr(builder.fptoui(args[1], cgutils.intp_t), void_p)
        d = builder.inttoptr(builder.fptoui(args[2], cgutils.intp_t), void_p)
        builder.call(fn, [m, d])
        return context.get_dummy_value()

    return sig, codegen


@njit(PLANT_SIG, lazy=True)
def mujoco_advance(params, state, k, applied, tau, out):
    """One control period of :class:`~etzd.mujoco.HexapodSim` (``step`` then ``output``), compiled.

    Parameters
    ----------
    params : ndarray
        :func:`step_kernel`'s (``P_*``).
    state : ndarray, shape (1,)
        The sticky status.
    k : int
        The sample the period starts at (unused).
    applied : ndarray, shape (6,)
        Leg velocities, m/s, into ``data.ctrl``.
    tau : float
        The control period, s (set by :func:`step_kernel`; unused here).
    out : ndarray, shape (OUT_SIZE,)
        Receives the output at ``t_(k+1)`` when the period went well.

    Returns
    -------
    int
        The status :meth:`HexapodSim.step` returns.
    """
    if state[0] != 0.0:
        return int(state[0])
    ctrl = carray(_f8_pointer(params[P_CTRL]), 6)
    for i in range(6):
        ctrl[i] = applied[i]
    for _ in range(int(params[P_SUBSTEPS])):
        _call_step(params[P_STEP], params[P_MODEL], params[P_DATA])
    warn = carray(_i4_pointer(params[P_WARN]), 2 * int(params[P_NWARN]))  # warning i's count at warn[2 i]
    nq, nsite = int(params[P_NQ]), int(params[P_NSITE])
    qpos = carray(_f8_pointer(params[P_QPOS]), nq)
    site_xpos = carray(_f8_pointer(params[P_XPOS]), (nsite, 3))
    tips, anchors = params[P_TIPS : P_TIPS + 6], params[P_ANCHORS : P_ANCHORS + 6]
    if warn[2 * int(params[P_W_QACC])] != 0:
        status = STATUS_BAD_ACCELERATION
    elif warn[2 * int(params[P_W_QPOS])] != 0 or warn[2 * int(params[P_W_QVEL])] != 0:
        status = STATUS_BAD_STATE
    elif warn[2 * int(params[P_W_CTRL])] != 0:
        status = L.STATUS_NONFINITE
    else:
        status = state_status(qpos, site_xpos, tips, anchors, params[P_LIMIT])
    state[0] = status
    if status == L.STATUS_OK:
        qvel = carray(_f8_pointer(params[P_QVEL]), int(params[P_FREE_V]) + 6)
        output_into(qpos, qvel, int(params[P_FREE_Q]), int(params[P_FREE_V]), params[P_SLIDE : P_SLIDE + 6],
                    params[P_HOME : P_HOME + 6], params[P_HEIGHT], out)  # fmt: skip
    return status


def _loaded_mj_step() -> int | None:
    """The address of ``mj_step`` in the ``libmujoco`` the ``mujoco`` package loaded, or None.

    Only a library already loaded from the package's own folder is taken (``RTLD_NOLOAD``):
    never another copy of MuJoCo found on the system.
    """
    noload = getattr(os, "RTLD_NOLOAD", None)
    if noload is None:  # no such dlopen flag (Windows): the Python path
        return None
    for path in sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*"))):
        try:
            library = ctypes.CDLL(path, mode=noload)
        except OSError:
            continue
        return ctypes.cast(library.mj_step, ctypes.c_void_p).value
    return None


def _address(array: np.ndarray) -> int:
    return array.__array_interface__["data"][0]


def step_kernel(sim, tau: float):
    """:func:`mujoco_advance` with the ``params`` and ``state`` of ``sim`` at the period ``tau`` (set now).

    Parameters
    ----------
    sim : HexapodSim
        Reset; it must outlive the run (the kernel reads and writes its buffers).
    tau : float
        The control period, s.

    Returns
    -------
    tuple or None
        ``(mujoco_advance, params, state)``; None without the loaded library or with an address
        a float does not hold exactly (the run then steps ``sim`` from Python).
    """
    from ._sim import _WARN_CTRL, _WARN_QACC, _WARN_STATE, SEPARATION_LIMIT

    step = _loaded_mj_step()
    m, d = sim.model, sim.data
    addresses = (step, m._address, d._address, _address(d.ctrl), _address(d.qpos), _address(d.qvel),
                 _address(d.site_xpos), _address(d.warning.number))  # fmt: skip
    if step is None or any(int(float(a)) != a for a in addresses) or d.ctrl.shape != (6,):
        return None
    sim.set_period(tau)
    p = np.zeros(P_SIZE)
    p[P_STEP : P_WARN + 1] = addresses
    p[P_NQ], p[P_NSITE], p[P_SUBSTEPS], p[P_NWARN] = m.nq, m.nsite, sim.substeps, len(d.warning)
    p[P_FREE_Q], p[P_FREE_V], p[P_HEIGHT], p[P_LIMIT] = sim._free_q, sim._free_v, sim._height, SEPARATION_LIMIT
    p[P_W_QACC], p[P_W_QPOS], p[P_W_QVEL], p[P_W_CTRL] = _WARN_QACC, _WARN_STATE[0], _WARN_STATE[1], _WARN_CTRL
    p[P_SLIDE : P_SLIDE + 6], p[P_HOME : P_HOME + 6] = sim._slide_q, sim.home_lengths
    p[P_TIPS : P_TIPS + 6], p[P_ANCHORS : P_ANCHORS + 6] = sim._tips, sim._anchors
    state = np.array([float(sim.status)])
    return mujoco_advance, p, state
