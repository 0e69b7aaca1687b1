"""The built-in holds' kernels called directly, against values worked out by hand.

The mutation target of ``_core/actuators.py`` (``mutation/core_actuators.toml``): the zero-order,
first-order and feed-forward holds, their channel (delay line, loss) and their limits (speed, stroke).
Every leg gets its own numbers, so that a wrong index or sign gives another value.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from etzd._core import actuators as A
from etzd._core import layout as L

TAU = 0.01
LEGS = np.array([0.50, 0.52, 0.54, 0.56, 0.58, 0.60])  # leg lengths at t_k, m
LMIN = LEGS - 0.1
LMAX = LEGS + 0.2  # each leg 0.1 m above its stroke's bottom and 0.2 m below its top
U = np.array([1.0, -2.0, 3.0, -4.0, 5.0, -6.0])


def _params(vmax=math.inf, delay=0, loss=0.0, seed=0, ff=None, lmin=-math.inf, lmax=math.inf):
    rows = np.zeros((0, 6)) if ff is None else np.asarray(ff, dtype=float)
    p = np.zeros(L.ACT_SIZE + rows.size)
    p[L.ACT_MAX_SPEED] = vmax
    p[L.ACT_LMIN : L.ACT_LMIN + 6] = lmin
    p[L.ACT_LMAX : L.ACT_LMAX + 6] = lmax
    p[L.ACT_DELAY], p[L.ACT_LOSS], p[L.ACT_SEED] = delay, loss, seed
    p[L.ACT_FF :] = rows.ravel()
    return p


def _state(delay=0):
    return np.zeros(L.AST_LINE + delay * L.AST_SLOT)


def _sig(k):
    sig = np.zeros(L.SIG_SIZE)
    sig[L.SIG_T] = k * TAU
    sig[L.SIG_TAU] = TAU
    sig[L.SIG_LENGTHS : L.SIG_LENGTHS + 6] = LEGS
    return sig


def _run(kernel, params, state, commands):
    """``applied`` and the flags of each sample; ``commands[k]`` is None where no update is sent."""
    out, flags = [], []
    for k, u in enumerate(commands):
        applied = np.full(6, np.nan)
        fresh = u is not None
        command = np.asarray(u, dtype=float) if fresh else np.full(6, np.nan)  # a stale command is never read
        flags.append(kernel(params, state, k, _sig(k), command, fresh, applied))
        out.append(applied.copy())
    return np.array(out), flags


# ----------------------------------------------------------------------------- zero-order hold


def test_zoh_holds_the_last_command_and_is_zero_before_the_first():
    applied, flags = _run(A.hold, _params(), _state(), [None, U, None, None, 2 * U, None])
    np.testing.assert_array_equal(applied, [0 * U, U, U, U, 2 * U, 2 * U])
    assert flags == [0] * 6


def test_speed_limit_clips_each_leg_and_flags_only_a_clip():
    vmax = 3.0
    applied, flags = _run(A.hold, _params(vmax=vmax), _state(), [U, [3.0, -3.0, 2.5, -2.5, 0.0, 1.0]])
    np.testing.assert_array_equal(applied[0], [1.0, -2.0, 3.0, -3.0, 3.0, -3.0])
    assert flags[0] == L.FLAG_SPEED
    np.testing.assert_array_equal(applied[1], [3.0, -3.0, 2.5, -2.5, 0.0, 1.0])
    assert flags[1] == 0  # exactly at the limit is not a clip


def test_stroke_stops_a_leg_just_inside_its_limit():
    up = np.array([30.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # leg 0: 0.5 + 0.01 * 30 = 0.8 > 0.7
    down = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -20.0])  # leg 5: 0.6 - 0.2 = 0.4 < 0.5
    inside = np.array([19.0, -9.0, 19.0, -9.0, 19.0, -9.0])  # 0.19 up or 0.09 down: within stroke
    for u, leg in ((up, 0), (down, 5)):
        applied, flags = _run(A.hold, _params(lmin=LMIN, lmax=LMAX), _state(), [u])
        assert flags == [L.FLAG_STROKE]
        reached = LEGS + TAU * applied[0]
        assert LMIN[leg] < reached[leg] < LMAX[leg]
        limit = LMAX[leg] if u[leg] > 0 else LMIN[leg]
        assert abs(reached[leg] - limit) < 2e-12  # stopped at the limit, 1e-12 m inside
        others = np.arange(6) != leg
        np.testing.assert_array_equal(applied[0][others], u[others])
    applied, flags = _run(A.hold, _params(lmin=LMIN, lmax=LMAX), _state(), [inside])
    assert flags == [0]
    np.testing.assert_array_equal(applied[0], inside)


def test_a_rate_exactly_at_the_stroke_stop_is_not_a_stop():
    # the largest rate that keeps leg 0 1e-12 m inside its top and leg 5 inside its bottom, as the rule states
    u = np.zeros(6)
    u[0] = (LMAX[0] - A.STROKE_MARGIN - LEGS[0]) * (1.0 / TAU)
    u[5] = (LMIN[5] + A.STROKE_MARGIN - LEGS[5]) * (1.0 / TAU)
    applied, flags = _run(A.hold, _params(lmin=LMIN, lmax=LMAX), _state(), [u])
    assert flags == [0]
    np.testing.assert_array_equal(applied[0], u)


def test_each_leg_has_its_own_stroke():
    lmin = LEGS - np.array([0.01, 0.02, 0.03, 0.04, 0.05, 0.06])
    lmax = LEGS + np.array([0.06, 0.05, 0.04, 0.03, 0.02, 0.01])
    for sign, limit in ((1.0, lmax), (-1.0, lmin)):
        applied, flags = _run(A.hold, _params(lmin=lmin, lmax=lmax), _state(), [np.full(6, 100.0 * sign)])
        assert flags == [L.FLAG_STROKE]
        np.testing.assert_allclose(LEGS + TAU * applied[0], limit, rtol=0, atol=2e-12)


def test_speed_and_stroke_flags_together():
    u = np.array([50.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # clipped to 25, then 0.5 + 0.25 > 0.7: stopped
    applied, flags = _run(A.hold, _params(vmax=25.0, lmin=LMIN, lmax=LMAX), _state(), [u])
    assert flags == [L.FLAG_SPEED | L.FLAG_STROKE]
    assert applied[0][0] == pytest.approx(20.0, abs=1e-9)


# ----------------------------------------------------------------------------- channel


def test_a_delay_of_two_samples():
    applied, _ = _run(A.hold, _params(delay=2), _state(2), [U, None, 2 * U, None, None, 3 * U, None, None])
    zero = 0 * U
    np.testing.assert_array_equal(applied, [zero, zero, U, U, 2 * U, 2 * U, 2 * U, 3 * U])


def test_a_delay_of_three_samples_with_updates_in_a_row():
    commands = [U, 2 * U, 3 * U, None, None, None, None]
    applied, _ = _run(A.hold, _params(delay=3), _state(3), commands)
    zero = 0 * U
    np.testing.assert_array_equal(applied, [zero, zero, zero, U, 2 * U, 3 * U, 3 * U])


def test_a_lost_update_is_never_applied():
    applied, _ = _run(A.hold, _params(loss=1.0), _state(), [U, None, 2 * U])
    np.testing.assert_array_equal(applied, np.zeros((3, 6)))
    applied, _ = _run(A.hold, _params(delay=1, loss=1.0), _state(1), [U, None, 2 * U, None])
    np.testing.assert_array_equal(applied, np.zeros((4, 6)))


def test_loss_follows_the_seeded_draw():
    loss, seed = 0.5, 7
    draws = [A.loss_uniform(seed, k) for k in range(40)]
    kept = [k for k in range(40) if draws[k] >= loss]
    assert 5 < len(kept) < 35  # both outcomes occur
    commands = [U * (k + 1) for k in range(40)]
    applied, _ = _run(A.hold, _params(loss=loss, seed=seed), _state(), commands)
    last = np.zeros(6)
    for k in range(40):
        if k in kept:
            last = U * (k + 1)
        np.testing.assert_array_equal(applied[k], last)


def test_an_update_is_lost_when_its_draw_is_below_the_loss_probability():
    draw = A.loss_uniform(7, 3)  # a loss probability equal to the draw: the draw is not below it, not lost
    commands = [None, None, None, U, None]
    applied, _ = _run(A.hold, _params(loss=draw, seed=7), _state(), commands)
    np.testing.assert_array_equal(applied[3:], [U, U])
    applied, _ = _run(A.hold, _params(loss=np.nextafter(draw, 1.0), seed=7), _state(), commands)
    np.testing.assert_array_equal(applied[3:], np.zeros((2, 6)))


def test_loss_uniform_is_a_fixed_hash_in_the_unit_interval():
    # the xor-shift-multiply hash of (seed, k), worked out once; a loss pattern is reproducible across versions
    assert A._mix32(0) == 0
    for x in (1, 2, 12345, 0xFFFFFFFF, 0x1_0000_0003):
        assert A._mix32(x) == _mix32_reference(x)
    for seed, k in ((0, 0), (7, 3), (2**31, 10**6)):
        mixed = _mix32_reference(_mix32_reference(k) ^ _mix32_reference(seed + 0x9E3779B9))
        assert A.loss_uniform(seed, k) == mixed / 2**32
    draws = np.array([A.loss_uniform(3, k) for k in range(4000)])
    assert draws.min() >= 0.0 and draws.max() < 1.0
    assert abs(draws.mean() - 0.5) < 0.02 and abs((draws < 0.25).mean() - 0.25) < 0.03


def _mix32_reference(x: int) -> int:
    """The hash as specified: mask to 32 bits; ``x ^= x >> 16; x *= 0x7FEB352D; x ^= x >> 15;
    x *= 0x2C1B3C6D; x ^= x >> 16``, every product taken modulo 2^32."""
    x %= 2**32
    x ^= x >> 16
    x = (x * 0x7FEB352D) % 2**32
    x ^= x >> 15
    x = (x * 0x2C1B3C6D) % 2**32
    return x ^ (x >> 16)


# ----------------------------------------------------------------------------- first-order hold


def test_foh_extrapolates_from_the_arrival_with_the_period_mean():
    # k=0 (t=0): u = U, no rate yet; k=2 (t=0.02): u = 3U, rate (3U - U) / 0.02 = 100 U
    applied, _ = _run(A.first_order_hold, _params(), _state(), [U, None, 3 * U, None, None])
    np.testing.assert_allclose(applied[0], U, rtol=1e-14)
    np.testing.assert_allclose(applied[1], U, rtol=1e-14)
    np.testing.assert_allclose(applied[2], 3 * U + 100 * U * 0.005, rtol=1e-12)  # mean over [t_2, t_2 + tau)
    np.testing.assert_allclose(applied[3], 3 * U + 100 * U * 0.015, rtol=1e-12)
    np.testing.assert_allclose(applied[4], 3 * U + 100 * U * 0.025, rtol=1e-12)


def test_foh_rate_is_over_the_time_between_updates():
    # updates at k = 1 (t=0.01) and k = 4 (t=0.04): rate (U - 2U) / 0.03
    applied, _ = _run(A.first_order_hold, _params(), _state(), [None, 2 * U, None, None, U, None])
    np.testing.assert_array_equal(applied[0], 0 * U)
    np.testing.assert_allclose(applied[1], 2 * U, rtol=1e-14)
    rate = -U / 0.03
    np.testing.assert_allclose(applied[4], U + rate * 0.005, rtol=1e-12)
    np.testing.assert_allclose(applied[5], U + rate * 0.015, rtol=1e-12)


def test_foh_through_a_delay_extrapolates_from_the_arrival():
    # sent at k=0 and k=1 (rate 100 U), delay 1: the second arrives at k=2 and is extrapolated from t_2
    applied, _ = _run(A.first_order_hold, _params(delay=1), _state(1), [U, 2 * U, None, None])
    np.testing.assert_array_equal(applied[0], 0 * U)
    np.testing.assert_allclose(applied[1], U, rtol=1e-14)
    np.testing.assert_allclose(applied[2], 2 * U + 100 * U * 0.005, rtol=1e-12)
    np.testing.assert_allclose(applied[3], 2 * U + 100 * U * 0.015, rtol=1e-12)


def test_foh_is_limited():
    applied, flags = _run(A.first_order_hold, _params(vmax=2.5), _state(), [U])
    np.testing.assert_array_equal(applied[0], [1.0, -2.0, 2.5, -2.5, 2.5, -2.5])
    assert flags == [L.FLAG_SPEED]


# ----------------------------------------------------------------------------- feed-forward hold


def test_feedforward_plays_the_path_plus_the_held_correction():
    ff = np.outer(np.arange(1.0, 6.0), [0.1, 0.2, 0.3, 0.4, 0.5, 0.6])  # l_dot_d(t_k), rows k = 0..4
    applied, _ = _run(A.feedforward, _params(ff=ff), _state(), [U, None, None, 2 * U, None])
    c0 = U - ff[0]
    c3 = 2 * U - ff[3]
    np.testing.assert_allclose(applied, [ff[0] + c0, ff[1] + c0, ff[2] + c0, ff[3] + c3, ff[4] + c3], rtol=1e-14)


def test_feedforward_through_a_delay_and_the_limits():
    ff = np.full((3, 6), 1.0)
    applied, flags = _run(A.feedforward, _params(vmax=3.0, delay=1, ff=ff), _state(1), [U, None, None])
    np.testing.assert_array_equal(applied[0], ff[0])  # nothing arrived: the path alone
    np.testing.assert_array_equal(applied[1], [1.0, -2.0, 3.0, -3.0, 3.0, -3.0])  # U through the speed limit
    assert flags == [0, L.FLAG_SPEED, L.FLAG_SPEED]
