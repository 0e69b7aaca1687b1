"""numba glue: ``njit`` and the function-pointer types of pluggable loop pieces.

numba is a core dependency, but etzd stays importable (and correct, only
slower) without it: ``njit`` then returns the plain Python function, which
keeps a ``py_func`` attribute so that callers can treat both cases alike.

Triggers and plants are passed to the one simulation loop as first-class
functions.  Declaring their signatures explicitly (``FunctionType``) is what
lets numba cache the compiled loop on disk: a loop typed on the concrete
dispatcher of its argument would be recompiled in every process.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

try:  # pragma: no cover - exercised by the environment, not by a test
    import numba
    from numba import types

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover
    numba = None
    types = None
    HAVE_NUMBA = False

__all__ = ["HAVE_NUMBA", "njit", "TRIGGER_SIG", "ADVANCE_SIG", "LOOP_SIG"]


def njit(signature: Any = None, inline: bool = False) -> Callable[[Callable], Callable]:
    """Compile with ``numba.njit(cache=True)`` when numba is present.

    ``inline=True`` inlines the function into its compiled callers (numba IR
    inlining), for the small kernels of the inner loop.
    """

    def wrap(func: Callable) -> Callable:
        if not HAVE_NUMBA:
            func.py_func = func  # type: ignore[attr-defined]
            return func
        options = {"cache": True, "inline": "always" if inline else "never"}
        compiled = numba.njit(**options)(func) if signature is None else numba.njit(signature, **options)(func)
        if not hasattr(compiled, "py_func"):  # NUMBA_DISABLE_JIT=1 returns the function itself
            compiled.py_func = compiled
        return compiled

    return wrap


if HAVE_NUMBA:
    _f8 = types.float64
    _i8 = types.int64
    _vec = types.float64[::1]
    _mat = types.float64[:, ::1]
    _rmat = types.Array(types.float64, 2, "C", readonly=True)
    _bvec = types.boolean[::1]
    _ivec = types.int64[::1]
    #: event function ``J = trigger(params, state, k, e, e_dot)``; fires when ``J > 0``.
    TRIGGER_SIG = _f8(_vec, _vec, _i8, _vec, _vec)
    #: ``status = advance(model, pose, lengths, u, tau, twist, work)``: move the state over one period
    #: and write the twist the held ``u`` produces at the new state; 0 on success; ``work`` (6, 6, 6).
    _work = types.float64[:, :, ::1]
    ADVANCE_SIG = _i8(_vec, _vec, _vec, _vec, _f8, _vec, _work)
    LOOP_SIG = _i8(
        types.FunctionType(TRIGGER_SIG),
        types.FunctionType(ADVANCE_SIG),
        _vec,  # model
        _vec,  # trigger params
        _vec,  # trigger state
        _rmat,  # pose_desired (N, 6), read-only
        _rmat,  # twist_desired (N, 6), read-only
        _mat,  # measurement noise (N, 6)
        types.boolean,  # twist by backward difference
        _f8,  # lambda
        _f8,  # tau
        _vec,  # initial pose
        _vec,  # initial leg lengths
        _mat,  # out: pose_actual
        _mat,  # out: pose_measured
        _mat,  # out: u
        _bvec,  # out: updated
        _vec,  # out: J
        _mat,  # out: leg lengths
        _ivec,  # out: status (code, step)
    )
else:  # pragma: no cover
    TRIGGER_SIG = ADVANCE_SIG = LOOP_SIG = None
