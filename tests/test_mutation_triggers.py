"""Every built-in trigger's J on one hand-worked sample, and the Trigger classes' bounds, state and names.

The mutation target of ``triggers.py`` and ``_core/triggers.py``: each value below is worked out by
hand from the rule's formula, with every one of the six components taking part (the last one
decides each norm) so that a norm over five or seven slots gives another number.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import etzd.defaults
from etzd import (
    AlwaysTrigger,
    DynamicTrigger,
    LyapunovFloorTrigger,
    LyapunovTrigger,
    MixedTrigger,
    RelativeTrigger,
    ThresholdTrigger,
    Trigger,
    signals,
)
from etzd.errors import EtzdError
from etzd.triggers import MAX_STATE_SIZE

E = np.array([0.1, -0.2, 0.3, -0.4, 0.5, -0.6])  # e.e = 0.91, |e|_inf = 0.6 (last, negative)
E_DOT = np.array([2.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # e.e_dot = 0.2 - 0.6 = -0.4
U_HELD = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.2])
U_NEW = np.array([0.3, 0.0, 0.0, 0.0, 0.0, -0.9])  # |u_held - u_new|_inf = 1.1, |u_new|_inf = 0.9
LENGTHS = np.full(6, 5.0)


def _sig(**extra):
    parts = dict(e=E, e_dot=E_DOT, u_held=U_HELD, u_new=U_NEW, leg_lengths=LENGTHS)
    return signals(**{"t": 0.0, "tau": 0.01, "since": 2, **parts, **extra})


def _j(trigger, k=1, state=None, **extra):
    return trigger.value(trigger.new_state() if state is None else state, k, _sig(**extra))


# ----------------------------------------------------------------------------- J by hand


def test_always_is_one():
    assert _j(AlwaysTrigger()) == 1.0


def test_lyapunov_is_v_dot_plus_gamma_v():
    assert _j(LyapunovTrigger(2.0)) == pytest.approx(-0.4 + 2.0 * 0.91 / 2)  # 0.51
    # a decaying error (e_dot = -5 e): V_dot = -4.55, below gamma V = 0.91: no event
    assert _j(LyapunovTrigger(2.0), e_dot=-5.0 * E) == pytest.approx(-4.55 + 0.91)


def test_threshold_is_the_largest_error_less_epsilon():
    assert _j(ThresholdTrigger(0.25)) == pytest.approx(0.6 - 0.25)
    assert _j(ThresholdTrigger(0.75)) == pytest.approx(0.6 - 0.75)
    assert _j(ThresholdTrigger(0.25), e=np.zeros(6)) == pytest.approx(-0.25)


def test_lyapunov_floor_is_the_smaller_of_the_two():
    assert _j(LyapunovFloorTrigger(2.0, 0.25)) == pytest.approx(0.35)  # the floor decides
    assert _j(LyapunovFloorTrigger(2.0, 0.05)) == pytest.approx(0.51)  # eq. 4 decides
    assert _j(LyapunovFloorTrigger(2.0, 0.0), e_dot=-5.0 * E) == pytest.approx(-3.64)


def test_mixed_and_relative_bands():
    assert _j(MixedTrigger(0.5, 0.1)) == pytest.approx(1.1 - 0.45 - 0.1)
    assert _j(MixedTrigger(0.0, 0.0)) == pytest.approx(1.1)
    assert _j(RelativeTrigger(0.5)) == pytest.approx(1.1 - 0.45)
    # the held command equal to the law's: no gap, no event
    assert _j(MixedTrigger(0.5, 0.1), u_held=U_NEW) == pytest.approx(-0.55)


DYN = dict(sigma=0.5, delta=0.1, beta=10.0, theta=2.0, eta0=0.3)  # margin g = 0.45 + 0.1 - 1.1 = -0.55


def test_dynamic_at_k0_starts_from_eta0():
    trigger = DynamicTrigger(**DYN)
    state = trigger.new_state()
    assert _j(trigger, k=0, state=state) == pytest.approx(-(0.3 + 2.0 * -0.55))  # 0.8
    np.testing.assert_allclose(state, [0.3, 0.55, 1.1])
    assert _j(DynamicTrigger(**{**DYN, "eta0": 0.0}), k=0) == pytest.approx(1.1)
    assert DynamicTrigger(0.5, 0.1, 10.0, 2.0).eta0 == 0.0


@pytest.mark.parametrize(
    ("beta", "since", "eta"),
    [
        # a = exp(-0.1) = 0.904837418, b = (1 - a) / 10 = 0.009516258; the held gap 1.1 counts (since 2)
        (10.0, 2, 0.904837418 * 0.3 + 0.009516258 * (0.55 - 1.1)),
        # the previous sample updated (since 1): its gap is 0
        (10.0, 1, 0.904837418 * 0.3 + 0.009516258 * 0.55),
        # a slow filter, beta = 0.5: a = exp(-0.005) = 0.995012479, b = (1 - a) / 0.5 = 0.009975042 (not tau)
        (0.5, 2, 0.995012479 * 0.3 + 0.009975042 * (0.55 - 1.1)),
        # beta = 0: a = 1, b = tau
        (0.0, 2, 0.3 + 0.01 * (0.55 - 1.1)),
    ],
)
def test_dynamic_integrates_eta_exactly_over_one_period(beta, since, eta):
    trigger = DynamicTrigger(**{**DYN, "beta": beta})
    state = np.array([0.3, 0.55, 1.1])
    assert _j(trigger, k=1, state=state, since=since) == pytest.approx(-(eta + 2.0 * -0.55), rel=1e-8)
    np.testing.assert_allclose(state, [eta, 0.55, 1.1], rtol=1e-8)


def test_dynamic_theta_weighs_the_margin():
    state = np.array([0.3, 0.55, 1.1])
    j = _j(DynamicTrigger(**{**DYN, "theta": 4.0}), k=1, state=state)
    eta = 0.904837418 * 0.3 + 0.009516258 * (0.55 - 1.1)
    assert j == pytest.approx(-(eta + 4.0 * -0.55), rel=1e-8)


# ----------------------------------------------------------------------------- signals


def test_signals_places_every_part_and_the_scalars():
    parts = {
        name: np.arange(6.0) + 10 * i
        for i, name in enumerate(
            ["e", "e_dot", "pose", "twist", "u_held", "u_new", "leg_lengths", "pose_desired", "twist_desired"]
        )
    }
    sig = signals(t=1.5, tau=0.002, since=7, **parts)
    assert sig.shape == (70,)
    for i, name in enumerate(parts):
        np.testing.assert_array_equal(sig[6 * i : 6 * i + 6], parts[name], err_msg=name)
    assert (sig[54], sig[55], sig[56]) == (1.5, 0.002, 7.0)
    np.testing.assert_array_equal(sig[57:], 0.0)


def test_signals_broadcasts_a_scalar_and_leaves_none_at_zero():
    sig = signals(e=0.5, u_new=None)
    np.testing.assert_array_equal(sig[0:6], 0.5)
    np.testing.assert_array_equal(sig[6:54], 0.0)
    # t = 0, the default control period (the paper's 0.5 ms), no sample since the last update
    np.testing.assert_array_equal(sig[54:57], [0.0, 5e-4, 0.0])
    assert etzd.defaults.TAU == 5e-4


def test_signals_refuses_an_unknown_part():
    with pytest.raises(EtzdError, match="unknown part 'error'"):
        signals(error=np.zeros(6))


# ----------------------------------------------------------------------------- the classes


def test_interval_bounds():
    trigger = AlwaysTrigger(min_interval=3, max_interval=3)
    assert (trigger.min_interval, trigger.max_interval) == (3, 3)
    assert AlwaysTrigger(min_interval=50).max_interval == 0  # no heartbeat: any guard
    with pytest.raises(EtzdError, match="min_interval 4 is above max_interval 3"):
        AlwaysTrigger(min_interval=4, max_interval=3)
    with pytest.raises(EtzdError, match=r"min_interval: expected a whole number in \[1, "):
        AlwaysTrigger(min_interval=0)
    with pytest.raises(EtzdError, match=r"max_interval: expected a whole number in \[0, "):
        AlwaysTrigger(max_interval=-1)
    assert AlwaysTrigger(max_interval=1).max_interval == 1


@pytest.mark.parametrize(
    "make",
    [
        AlwaysTrigger,
        lambda: LyapunovTrigger(2.0),
        lambda: LyapunovFloorTrigger(2.0, 0.1),
        lambda: ThresholdTrigger(0.1),
        lambda: MixedTrigger(0.1, 0.1),
        lambda: RelativeTrigger(0.1),
        lambda: DynamicTrigger(0.1, 0.1, 1.0, 1.0),
    ],
)
def test_every_trigger_defaults_to_no_guard_and_no_heartbeat(make):
    trigger = make()
    assert (trigger.min_interval, trigger.max_interval) == (1, 0)
    trigger.set_intervals(4, 9)
    trigger.set_intervals()  # the defaults again
    assert (trigger.min_interval, trigger.max_interval) == (1, 0)


@pytest.mark.parametrize(
    ("trigger", "want"),
    [
        (Trigger(), {"trigger": "trigger"}),
        (AlwaysTrigger(), {"trigger": "always"}),
        (AlwaysTrigger(min_interval=2), {"trigger": "always", "min_interval": 2}),
        (AlwaysTrigger(max_interval=1), {"trigger": "always", "max_interval": 1}),
        (LyapunovTrigger(2.0, 3, 9), {"trigger": "lyapunov", "gamma": 2.0, "min_interval": 3, "max_interval": 9}),
        (LyapunovFloorTrigger(2.0, 0.0), {"trigger": "lyapunov-floor", "gamma": 2.0, "epsilon": 0.0}),
        (ThresholdTrigger(0.25), {"trigger": "threshold", "epsilon": 0.25}),
        (MixedTrigger(0.5, 0.1), {"trigger": "mixed", "sigma": 0.5, "delta": 0.1}),
        (RelativeTrigger(0.5), {"trigger": "relative", "sigma": 0.5}),
        (DynamicTrigger(**DYN), {"trigger": "dynamic", **DYN}),
    ],
)
def test_as_dict(trigger, want):
    assert trigger.as_dict() == want


@pytest.mark.parametrize(
    ("trigger", "text"),
    [
        (Trigger(), "trigger"),
        (AlwaysTrigger(), "always"),
        (LyapunovTrigger(2.0), "J = V_dot + 2 V > 0"),
        (LyapunovFloorTrigger(2.0, 0.25), "V_dot + 2 V > 0 and |e| > 0.25"),
        (ThresholdTrigger(0.25), "|e| > 0.25"),
        (MixedTrigger(0.5, 0.1), "|u_held - u_new| > 0.5 |u_new| + 0.1"),
        (RelativeTrigger(0.5), "|u_held - u_new| > 0.5 |u_new|"),
        (DynamicTrigger(**DYN), "eta + 2 (0.5 |u_new| + 0.1 - |u_held - u_new|) < 0"),
    ],
)
def test_describe(trigger, text):
    assert trigger.describe() == text


def test_which_triggers_need_the_command_and_how_much_state():
    needs = {type(t).__name__: t.needs_command for t in (AlwaysTrigger(), LyapunovTrigger(1.0), ThresholdTrigger(1.0))}
    assert not any(needs.values())
    assert MixedTrigger(0.1, 0.0).needs_command and RelativeTrigger(0.1).needs_command
    assert DynamicTrigger(**DYN).needs_command
    assert DynamicTrigger(**DYN).new_state().shape == (3,)
    assert LyapunovTrigger(1.0).new_state().shape == (1,)


@pytest.mark.parametrize(("size", "shape"), [(0, (1,)), (1, (1,)), (5, (5,)), (MAX_STATE_SIZE, (10**6,))])
def test_new_state_is_zeroed_and_at_least_one(size, shape):
    trigger = Trigger()
    trigger.state_size = size
    state = trigger.new_state()
    assert state.shape == shape and not state.any()


@pytest.mark.parametrize("size", [10**6 + 1, -1, 2.5])
def test_new_state_refuses_a_size_out_of_range(size):
    trigger = Trigger()
    trigger.state_size = size
    with pytest.raises(EtzdError, match="state_size"):
        trigger.new_state()


def test_invalid_rule_parameters_are_refused():
    for make in (
        lambda: LyapunovTrigger(0.0),
        lambda: ThresholdTrigger(0.0),
        lambda: RelativeTrigger(0.0),
        lambda: DynamicTrigger(0.1, 0.0, 1.0, 0.0),
        lambda: MixedTrigger(-0.1, 0.0),
    ):
        with pytest.raises(EtzdError):
            make()
    assert MixedTrigger(0.0, 0.0).sigma == 0.0 and DynamicTrigger(0.0, 0.0, 0.0, 1.0).beta == 0.0


class _FakeDispatcher:
    """What ``compiled`` looks for in a numba function: ``signatures`` and ``py_func``."""

    def __init__(self, signatures: bool, py_func: bool) -> None:
        if signatures:
            self.signatures = []
        if py_func:
            self.py_func = math.fabs


@pytest.mark.parametrize(("signatures", "py_func"), [(True, True), (True, False), (False, True)])
def test_compiled_needs_both_marks_of_a_numba_function(signatures, py_func):
    trigger = Trigger()
    trigger.kernel = _FakeDispatcher(signatures, py_func)
    assert trigger.compiled is (signatures and py_func)


def test_kernel_function_unbinds_a_class_attribute():
    def rule(params, state, k, sig):
        return float(k) + params[0]

    class Custom(Trigger):
        kernel = rule

    assert Custom().kernel_function is rule
    assert Custom().value(np.zeros(1), 4, np.zeros(70)) == 4.0


def test_exactly_the_rules_with_a_closed_form_between_samples_are_continuous():
    """zd, etzd, etzd-floor and threshold have a continuous form (J or |e| along the flow); the others do not,
    and ``simulate_continuous`` refuses them."""
    continuous = {
        AlwaysTrigger(): True,
        LyapunovTrigger(2.0): True,
        LyapunovFloorTrigger(2.0, 1e-6): True,
        ThresholdTrigger(1e-6): True,
        MixedTrigger(0.5, 0.1): False,
        RelativeTrigger(0.5): False,
        DynamicTrigger(**DYN): False,
        Trigger(): False,
    }
    assert {type(t).__name__: t.continuous for t in continuous} == {type(t).__name__: v for t, v in continuous.items()}
