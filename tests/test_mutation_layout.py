"""The layout's own invariants (``_core/layout.py``): codes that must differ do, and no two fields of a block overlap.

Part of the mutation target of ``_core/layout.py`` (``mutation/core_layout.toml``), beside the kernel tests
that read the offsets.  A status code shared by two failures would report one as the other, a
non-negative forward-kinematics code would read as an iteration count (callers test ``< 0``), and two
fields of one block at the same offset would overwrite each other.
"""

from __future__ import annotations

from etzd._core import layout as L
from etzd.stages import STATUS_USER


def _fields_apart(fields: dict[str, tuple[int, int]], size: int) -> None:
    """Each ``(offset, width)`` lies in ``[0, size)`` and no two of them overlap."""
    taken: dict[int, str] = {}
    for name, (offset, width) in fields.items():
        for slot in range(offset, offset + width):
            assert 0 <= slot < size, name
            assert slot not in taken, (name, taken.get(slot))
            taken[slot] = name


def test_the_check_codes_differ_and_ok_is_zero():
    codes = [L.CHECK_OK, L.CHECK_STROKE, L.CHECK_SINGULAR, L.CHECK_SPEED]
    assert L.CHECK_OK == 0 and len(set(codes)) == 4


def test_the_status_codes_differ_and_each_failure_has_its_message():
    failures = [
        L.STATUS_SINGULAR,
        L.STATUS_STROKE,
        L.STATUS_FK,
        L.STATUS_NONFINITE,
        L.STATUS_TRIGGER,
        L.STATUS_ACTUATOR,
        L.STATUS_PLANT,
    ]
    assert L.STATUS_OK == 0 and len(set(failures)) == 7 and L.STATUS_OK not in failures
    # the built-in codes each have a message; anything else is a code a plant registered, from STATUS_USER up
    # (the MuJoCo plant's 32-34, once etzd.mujoco is imported in this process)
    builtin = {code: message for code, message in L.STATUS_MESSAGES.items() if code < STATUS_USER}
    assert sorted(builtin) == sorted(failures)
    assert len(set(builtin.values())) == 7
    assert max(failures) < STATUS_USER


def test_the_forward_kinematics_failures_are_negative_and_differ():
    # a success is the iteration count, at least 1; callers tell a failure by its sign
    assert L.FK_NOT_CONVERGED < 0 and L.FK_SINGULAR < 0 and L.FK_NOT_CONVERGED != L.FK_SINGULAR
    assert L.KIND_PAPER != L.KIND_EXACT and min(L.KIND_PAPER, L.KIND_EXACT) >= 0  # -1 is "no Jacobian"


def test_the_continuous_runs_parameters_follow_the_model_without_overlap():
    fields = {
        "model": (0, L.MODEL_SIZE),
        "plant": (L.CT_PLANT, 1),
        "kind": (L.CT_KIND, 1),
        "twist kind": (L.CT_TWIST_KIND, 1),
        "lambda": (L.CT_LAMBDA, 1),
        "law": (L.CT_LAW, 1),
        "u": (L.CT_U, 6),
        "guess": (L.CT_GUESS, 6),
        "status": (L.CT_STATUS, 1),
        "tau": (L.CT_TAU, 1),
    }
    _fields_apart(fields, L.CT_SIZE)
    assert L.CT_PLANT_POSE != L.CT_PLANT_LEGS


def test_the_estimators_feed_forward_sources_differ():
    # the kernel tells the reported velocities from the path's by the code alone
    assert len({L.EST_FF_NONE, L.EST_FF_PATH, L.EST_FF_REPORTED}) == 3


def test_the_feed_forward_holds_state_after_the_delay_line_does_not_overlap():
    # offsets from the end of the built-in holds' delay line; the sender's own delay line comes last
    fields = {
        "received decay": (L.MST_RX_DECAY, 1),
        "believed decay": (L.MST_TX_DECAY, 1),
        "rotation": (L.MST_R, 9),
        "leg vectors": (L.MST_LV, 18),
        "lengths": (L.MST_LENS, 6),
        "Jacobian": (L.MST_A, 36),
        "believed packet": (L.MST_TX_HELD, 12),
    }
    _fields_apart(fields, L.MST_TX_LINE)
    _fields_apart({"occupied": (0, 1), "packet": (1, 12)}, L.AST_SLOT)


def test_the_adaptive_plants_state_does_not_overlap():
    fields = {
        "pose": (L.PST_POSE, 6),
        "lengths": (L.PST_LENGTHS, 6),
        "scratch": (L.PST_WORK, 216),
        "stages": (L.IVP_K, 42),
        "trial state": (L.IVP_Y_NEW, 6),
        "stage state": (L.IVP_Y_STAGE, 6),
        "steps": (L.IVP_STEPS, 1),
        "rejected": (L.IVP_REJECTED, 1),
        "evaluations": (L.IVP_NFEV, 1),
    }
    _fields_apart(fields, L.IVP_STATE_SIZE)
    assert L.PST_WORK + 216 <= L.PST_SIZE <= L.IVP_K
