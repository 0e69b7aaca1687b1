"""numba glue: ``njit`` and the function-pointer types of pluggable loop pieces.

numba is a core dependency, but etzd stays importable (and correct, only
slower) without it: ``njit`` then returns the plain Python function, which
keeps a ``py_func`` attribute so that callers can treat both cases alike.

Triggers, actuators, plants and estimators are passed to the one simulation loop as
first-class functions.  Declaring their signatures explicitly (``FunctionType``) is what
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

__all__ = [
    "HAVE_NUMBA",
    "njit",
    "ensure_compiled",
    "TRIGGER_SIG",
    "ACTUATOR_SIG",
    "PLANT_SIG",
    "ESTIMATOR_SIG",
    "LOOP_SIG",
]


def njit(
    signature: Any = None, inline: bool = False, lazy: bool = False, nrt: bool = True
) -> Callable[[Callable], Callable]:
    """Compile with ``numba.njit(cache=True)`` when numba is present.

    ``inline=True`` inlines the function into its compiled callers (numba IR
    inlining), for the small kernels of the inner loop.  ``lazy=True`` with a
    ``signature`` compiles (or loads from the cache) on the first
    :func:`ensure_compiled`, not at import: ``import etzd`` then compiles
    nothing, and a run compiles only the stages it uses.  Division by zero
    gives inf or nan (numpy's error model; the kernels check finiteness)
    rather than raising.

    ``nrt=False`` compiles without numba's reference counting: every array view
    (``a[i]``, ``a[i:j]``, ``reshape``) then costs nothing, where it otherwise costs two
    atomic operations -- most of the loop's time before.  Only for a kernel that allocates
    no array and returns none (its views live no longer than the caller's arrays); an
    ``inline=True`` kernel takes its caller's setting.
    """

    def wrap(func: Callable) -> Callable:
        if not HAVE_NUMBA:
            func.py_func = func  # type: ignore[attr-defined]
            return func
        options = {"cache": True, "inline": "always" if inline else "never", "error_model": "numpy"}
        if not nrt:
            options["_nrt"] = False
        eager = signature is not None and not lazy
        compiled = numba.njit(signature, **options)(func) if eager else numba.njit(**options)(func)
        if not hasattr(compiled, "py_func"):  # NUMBA_DISABLE_JIT=1 returns the function itself
            compiled.py_func = compiled
        elif lazy:
            compiled.etzd_signature = signature
        return compiled

    return wrap


def ensure_compiled(function: Any) -> Any:
    """Compile a ``lazy`` kernel for its signature if it is not yet; return it (any other function as it is)."""
    signature = getattr(function, "etzd_signature", None)
    if signature is not None and not function.signatures:
        function.compile(signature)
        # as numba does for an eager signature: no further specialisations, so that a call with
        # other argument types converts them (functions to FunctionType) or fails, and the disk
        # cache never holds a version typed on some caller's function
        function.disable_compile()
    return function


if HAVE_NUMBA:
    _f8 = types.float64
    _i8 = types.int64
    _vec = types.float64[::1]
    _mat = types.float64[:, ::1]
    _rmat = types.Array(types.float64, 2, "C", readonly=True)
    _ivec = types.int64[::1]
    _work = types.float64[:, :, ::1]
    #: ``J = trigger(params, state, k, sig)``: an event when ``J > 0`` (``sig``: layout.SIG_*).
    TRIGGER_SIG = _f8(_vec, _vec, _i8, _vec)
    #: ``flags = actuator(params, state, k, sig, command, fresh, applied)``: write into ``applied`` (6)
    #: what the legs do over ``[t_k, t_k + tau)``; ``flags >= 0`` (layout.FLAG_*), ``< 0`` a failure.
    ACTUATOR_SIG = _i8(_vec, _vec, _i8, _vec, _vec, types.boolean, _vec)
    #: ``status = plant(params, state, k, applied, tau, out)``: advance one period, write ``out`` (layout.OUT_*).
    PLANT_SIG = _i8(_vec, _vec, _i8, _vec, _f8, _vec)
    #: ``status = estimator(params, state, k, model, sig)``: replace the measured pose in ``sig`` by the
    #: estimate (and ``e``, and a measured twist by the estimator's); ``sig[SIG_U_HELD]`` is the command
    #: held over the last period.
    ESTIMATOR_SIG = _i8(_vec, _vec, _i8, _vec, _vec)
    #: ``rows = run_loop(trigger, actuator, plant, estimator, stage, path, setup, record)``, the tuples'
    #: slots named in ``layout`` (``STAGE_*``, ``PATH_*``, ``SETUP_*``, ``RECORD_*``).
    LOOP_SIG = _i8(
        types.FunctionType(TRIGGER_SIG),
        types.FunctionType(ACTUATOR_SIG),
        types.FunctionType(PLANT_SIG),
        types.FunctionType(ESTIMATOR_SIG),
        types.UniTuple(_vec, 8),  # stage: the trigger's, actuator's, plant's, estimator's params and state
        types.UniTuple(_rmat, 3),  # path: pose_desired, twist_desired, noise (N, layout.NOISE_SIZE)
        types.Tuple((_vec, _vec, _vec, _ivec)),  # setup: model, law, plant output at t_0, options
        types.Tuple((_mat, _ivec, _ivec)),  # record: rec, flags, status (code, step)
    )
    #: The continuous-time simulation's trigger: its kernel, then ``rule = (params, state, sig)``.
    _ct_rule = (types.FunctionType(TRIGGER_SIG), types.UniTuple(_vec, 3))
    #: ``J = trigger_value(t, y, ctx, grid, work, kernel, rule)`` (``etzd._core.ivp``).
    CT_TRIGGER_SIG = _f8(_f8, _vec, _vec, _mat, _work, *_ct_rule)
    #: ``rows = rows_into(times, states, u_before, ctx, grid, work, poses, lengths, J, kernel, rule)``.
    CT_ROWS_SIG = _i8(_vec, _mat, _mat, _vec, _mat, _work, _mat, _mat, _vec, *_ct_rule)
    #: ``(rows, events, status, t) = run_events(ctx, grid, work, y0, times, tol, min_dwell, max_per_sample,
    #: states, u_before, u_after, event_times, kernel, rule)`` (``etzd._core.events``).
    CT_EVENTS_SIG = types.Tuple((_i8, _i8, _i8, _f8))(
        _vec, _mat, _work, _vec, _vec, _vec, _f8, _i8, _mat, _mat, _mat, _vec, *_ct_rule
    )
    #: ``(rows, evaluations, status, t) = run_law(ctx, grid, work, y0, times, tol, states, u_before, u_after,
    #: kernel, rule)``.
    CT_LAW_SIG = types.Tuple((_i8, _i8, _i8, _f8))(_vec, _mat, _work, _vec, _vec, _vec, _mat, _mat, _mat, *_ct_rule)
else:  # pragma: no cover
    CT_TRIGGER_SIG = CT_ROWS_SIG = CT_EVENTS_SIG = CT_LAW_SIG = None
    TRIGGER_SIG = ACTUATOR_SIG = PLANT_SIG = ESTIMATOR_SIG = LOOP_SIG = None
