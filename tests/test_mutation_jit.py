"""The numba glue (``_core/jit.py``): the options ``njit`` compiles with, lazy compilation, the stage signatures.

The mutation target of ``_core/jit.py`` (``mutation/core_jit.toml``), which runs this file compiled:
under ``NUMBA_DISABLE_JIT=1`` ``njit`` is the identity and every option is moot.
"""

from __future__ import annotations

import pytest

from etzd._core import jit

numba = pytest.importorskip("numba")
if numba.config.DISABLE_JIT:  # pragma: no cover - the suite and the mutation run use numba
    pytest.skip("the numba options matter only compiled", allow_module_level=True)
types = numba.types


def _plain(x):
    return x + 1.0


def test_njit_compiles_with_the_projects_options():
    f = jit.njit()(_plain)
    assert type(f._cache).__name__ == "FunctionCache"  # cached on disk (numba's NullCache otherwise)
    assert f.targetoptions["inline"] == "never"
    assert f.targetoptions["error_model"] == "numpy"
    assert "_nrt" not in f.targetoptions
    assert f.py_func is _plain and not hasattr(f, "etzd_signature")
    assert f.signatures == []  # no signature: compiled at the first call
    assert f(1.0) == 2.0
    g = jit.njit(inline=True, nrt=False)(_plain)
    assert g.targetoptions["inline"] == "always" and g.targetoptions["_nrt"] is False


def test_an_eager_signature_compiles_at_decoration():
    sig = types.float64(types.float64)
    f = jit.njit(sig)(_plain)
    assert len(f.signatures) == 1 and not hasattr(f, "etzd_signature")
    assert jit.ensure_compiled(f) is f


def test_a_lazy_signature_compiles_on_ensure_compiled_only():
    sig = types.float64(types.float64)
    f = jit.njit(sig, lazy=True)(_plain)
    assert f.signatures == [] and f.etzd_signature is sig
    assert jit.ensure_compiled(f) is f
    assert len(f.signatures) == 1 and f._can_compile is False  # no other specialisation afterwards
    assert jit.ensure_compiled(f) is f and len(f.signatures) == 1
    assert jit.ensure_compiled(_plain) is _plain  # a Python function as it is


def test_the_stage_signatures():
    vec = types.float64[::1]
    assert jit.HAVE_NUMBA is True
    assert jit.TRIGGER_SIG == types.float64(vec, vec, types.int64, vec)
    assert jit.ACTUATOR_SIG == types.int64(vec, vec, types.int64, vec, vec, types.boolean, vec)
    assert jit.PLANT_SIG == types.int64(vec, vec, types.int64, vec, types.float64, vec)
    assert jit.ESTIMATOR_SIG == types.int64(vec, vec, types.int64, vec, vec)
    trigger, actuator, plant, estimator, stage, path, setup, record = jit.LOOP_SIG.args
    assert trigger == types.FunctionType(jit.TRIGGER_SIG) and plant == types.FunctionType(jit.PLANT_SIG)
    assert actuator == types.FunctionType(jit.ACTUATOR_SIG) and estimator == types.FunctionType(jit.ESTIMATOR_SIG)
    assert stage == types.UniTuple(vec, 8)
    assert path == types.UniTuple(types.Array(types.float64, 2, "C", readonly=True), 3)
    assert setup == types.Tuple((vec, vec, vec, types.int64[::1]))
    assert record == types.Tuple((types.float64[:, ::1], types.int64[::1], types.int64[::1]))
    rule = (types.FunctionType(jit.TRIGGER_SIG), types.UniTuple(vec, 3))
    work = types.float64[:, :, ::1]
    assert jit.CT_TRIGGER_SIG.args == (types.float64, vec, vec, types.float64[:, ::1], work, *rule)
    assert jit.CT_ROWS_SIG.args[-2:] == rule and jit.CT_LAW_SIG.args[-2:] == rule
