"""Controllers and triggers on their own: eq. (2), (4), (5), and the step() API."""

from __future__ import annotations

import numpy as np
import pytest

from etzd import ETZD, ZD, AlwaysTrigger, LyapunovTrigger, signals
from etzd.errors import EtzdError


def test_lyapunov_trigger_is_eq4():
    e = np.array([1e-3, -2e-3, 0.5e-3, 0, 1e-3, 0])
    e_dot = np.array([-0.1, 0.05, 0, 0.01, -0.02, 0])
    gamma = 15.0
    expected = e @ e_dot + gamma * (e @ e) / 2
    trig = LyapunovTrigger(gamma)
    sig = signals(e=e, e_dot=e_dot)
    assert trig.value(trig.new_state(), 5, sig) == pytest.approx(expected, rel=1e-14)
    assert AlwaysTrigger().value(np.zeros(1), 5, sig) == 1.0


def test_step_computes_eq2_at_k0_and_holds_when_J_not_positive():
    ctrl = ETZD(lam=50, gamma=15)
    A = np.diag([1.0, 2, 3, 4, 5, 6])
    e = np.full(6, 1e-3)
    twist_d = np.full(6, 0.01)
    # k = 0: computed even though J < 0 (e_dot = -lambda e)
    u, recomputed = ctrl.step(0, e, -50 * e, twist_d, A)
    assert recomputed and ctrl.last_J < 0
    np.testing.assert_allclose(u, A @ (twist_d + 50 * e))
    calls = []

    def jacobian():
        calls.append(1)
        return 2 * A

    held, recomputed = ctrl.step(1, e, -50 * e, twist_d, jacobian)  # J = (gamma/2 - lambda)|e|^2 < 0
    assert not recomputed and not calls
    np.testing.assert_array_equal(held, u)
    new, recomputed = ctrl.step(2, e, +50 * e, twist_d, jacobian)  # error growing: J > 0
    assert recomputed and calls == [1]
    np.testing.assert_allclose(new, 2 * A @ (twist_d + 50 * e))
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.u, np.zeros(6))


def test_zd_always_recomputes():
    ctrl = ZD(10)
    for k in range(5):
        _, recomputed = ctrl.step(k, np.zeros(6), np.zeros(6), np.zeros(6), np.eye(6))
        assert recomputed


@pytest.mark.parametrize("bad", [0, -1, float("nan"), float("inf"), "50", True, None])
def test_parameters_are_validated(bad):
    with pytest.raises(EtzdError, match="lambda"):
        ZD(bad)
    with pytest.raises(EtzdError, match="gamma"):
        ETZD(50, bad)


def test_labels_and_dicts():
    assert ETZD(50, 15).label == "ETZD (λ=50, γ=15)"
    assert ETZD(50, 15).as_dict() == {"controller": "ETZD", "lambda": 50.0, "trigger": "lyapunov", "gamma": 15.0}
    assert repr(ZD(50)) == "ZD(lam=50)"
