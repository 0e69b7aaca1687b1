"""The period-mean feed-forward holds' kernel (``_core/feedforward.py``) called directly, by hand.

The mutation target of ``_core/feedforward.py`` (``mutation/core_feedforward.toml``).  Over a period the
legs apply ``m(t_k) + c + f p`` with ``c + p = u - l_dot_d(t_k)`` sent on an update; with decay
``p = lambda (l_d(t_k) - l(r_hat)) + A(r_hat) r_d_dot - l_dot_d`` and ``f = (1 - tau lambda)^n``, ``n``
samples after the packet arrived.  The sender's belief (every packet arrives after the nominal delay)
goes into ``sig[SIG_BELIEVED]``, clipped at the speed limit.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

import etzd
from etzd._core import feedforward as F
from etzd._core import layout as L

PLATFORM = etzd.StewartPlatform.default()
TAU, LAM = 0.01, 20.0
RATIO = 1.0 - TAU * LAM  # 0.8
N = 6
RNG = np.random.default_rng(11)
TANGENT = RNG.uniform(-1, 1, (N, 6)) * 1e-2  # l_dot_d(t_k)
MEAN = TANGENT + RNG.uniform(-1, 1, (N, 6)) * 1e-3  # m(t_k)
LEGS_D = PLATFORM.home_leg_lengths + RNG.uniform(-1, 1, (N, 6)) * 1e-3  # l_d(t_k)
POSE = np.array([0.002, -0.001, 0.003, 0.02, -0.01, 0.015])  # the controller's estimate r_hat
TWIST_D = np.array([0.01, 0.02, -0.01, 0.05, -0.03, 0.02])
U = np.array([0.01, -0.02, 0.015, -0.005, 0.02, -0.01])


def _params(decay=False, delay=0, loss=0.0, vmax=math.inf):
    p = np.zeros(L.MFF_ROWS + L.MFF_ROW * N)
    p[L.ACT_MAX_SPEED] = vmax
    p[L.ACT_LMIN : L.ACT_LMIN + 6] = -math.inf
    p[L.ACT_LMAX : L.ACT_LMAX + 6] = math.inf
    p[L.ACT_DELAY], p[L.ACT_LOSS], p[L.ACT_SEED] = delay, loss, 0
    p[L.MFF_DECAY] = decay
    p[L.MFF_MODEL : L.MFF_MODEL + L.MODEL_SIZE] = PLATFORM.model
    p[L.MFF_ROWS :] = np.hstack([TANGENT, MEAN, LEGS_D]).ravel()
    return p


def _state(delay=0):
    return np.zeros(L.AST_LINE + delay * L.AST_SLOT + L.MST_TX_LINE + delay * L.AST_SLOT)


def _sig(k):
    sig = np.zeros(L.SIG_SIZE)
    sig[L.SIG_T], sig[L.SIG_TAU], sig[L.SIG_LAMBDA] = k * TAU, TAU, LAM
    sig[L.SIG_POSE : L.SIG_POSE + 6] = POSE
    sig[L.SIG_TWIST_D : L.SIG_TWIST_D + 6] = TWIST_D
    sig[L.SIG_LENGTHS : L.SIG_LENGTHS + 6] = PLATFORM.home_leg_lengths
    return sig


def _run(params, state, commands):
    applied, believed, flags = [], [], []
    for k, u in enumerate(commands):
        out, sig = np.full(6, np.nan), _sig(k)
        fresh = u is not None
        flags.append(F.mean_feedforward(params, state, k, sig, U * u if fresh else np.full(6, np.nan), fresh, out))
        applied.append(out)
        believed.append(sig[L.SIG_BELIEVED : L.SIG_BELIEVED + 6].copy())
    return np.array(applied), np.array(believed), flags


def _p(k, platform=PLATFORM):
    """The correction's part the error makes, by hand from the public kinematics."""
    e_l = LEGS_D[k] - platform.leg_lengths(POSE)
    return LAM * e_l + platform.jacobian(POSE, kind="exact") @ TWIST_D - TANGENT[k]


def test_without_decay_the_whole_correction_is_held():
    applied, believed, flags = _run(_params(), _state(), [1.0, None, None, 2.0, None, None])
    c0, c3 = U - TANGENT[0], 2 * U - TANGENT[3]
    expected = [MEAN[0] + c0, MEAN[1] + c0, MEAN[2] + c0, MEAN[3] + c3, MEAN[4] + c3, MEAN[5] + c3]
    np.testing.assert_allclose(applied, expected, rtol=1e-13, atol=1e-17)
    np.testing.assert_allclose(believed, expected, rtol=1e-13, atol=1e-17)
    assert flags == [0] * N


def test_nothing_before_the_first_update_but_the_mean():
    applied, believed, _ = _run(_params(decay=True), _state(), [None, None, 1.0])
    np.testing.assert_array_equal(applied[:2], MEAN[:2])
    np.testing.assert_array_equal(believed[:2], MEAN[:2])


def test_with_decay_the_proportional_part_decays_as_zd():
    applied, believed, _ = _run(_params(decay=True), _state(), [1.0, None, None, 1.0, None, None])
    p0, p3 = _p(0), _p(3)
    c0, c3 = U - TANGENT[0] - p0, U - TANGENT[3] - p3
    assert np.max(np.abs(p0)) > 1e-3  # the decaying part is not negligible
    expected = [
        MEAN[0] + c0 + p0,
        MEAN[1] + c0 + RATIO * p0,
        MEAN[2] + c0 + RATIO**2 * p0,
        MEAN[3] + c3 + p3,
        MEAN[4] + c3 + RATIO * p3,
        MEAN[5] + c3 + RATIO**2 * p3,
    ]
    np.testing.assert_allclose(applied, expected, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(believed, expected, rtol=1e-12, atol=1e-16)


def test_decay_through_a_delay_starts_at_the_arrival():
    applied, believed, _ = _run(_params(decay=True, delay=2), _state(2), [1.0, None, None, None, None, None])
    p0 = _p(0)
    c0 = U - TANGENT[0] - p0
    expected = [MEAN[0], MEAN[1], MEAN[2] + c0 + p0, MEAN[3] + c0 + RATIO * p0, MEAN[4] + c0 + RATIO**2 * p0]
    np.testing.assert_allclose(applied[:5], expected, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(believed[:5], expected, rtol=1e-12, atol=1e-16)


def test_a_lost_update_is_believed_applied():
    applied, believed, _ = _run(_params(decay=True, delay=1, loss=1.0), _state(1), [1.0, None, 1.0, None])
    np.testing.assert_array_equal(applied, MEAN[:4])  # every packet lost
    p0, p2 = _p(0), _p(2)
    c0, c2 = U - TANGENT[0] - p0, U - TANGENT[2] - p2
    expected = [MEAN[0], MEAN[1] + c0 + p0, MEAN[2] + c0 + RATIO * p0, MEAN[3] + c2 + p2]
    np.testing.assert_allclose(believed, expected, rtol=1e-12, atol=1e-16)


def test_the_belief_and_the_legs_are_clipped_at_the_speed_limit():
    vmax = 0.012
    applied, believed, flags = _run(_params(vmax=vmax), _state(), [1.0, None])
    raw = MEAN[:2] + U - TANGENT[0]
    assert np.any(np.abs(raw) > vmax) and np.any(np.abs(raw) < vmax)
    np.testing.assert_allclose(applied, np.clip(raw, -vmax, vmax), rtol=1e-13, atol=1e-17)
    np.testing.assert_allclose(believed, np.clip(raw, -vmax, vmax), rtol=1e-13, atol=1e-17)
    assert flags == [L.FLAG_SPEED, L.FLAG_SPEED]


def test_the_proportional_part_into_its_packet_slots():
    params, state = _params(decay=True), _state()
    packet = np.full(12, 5.0)
    F._proportional_into(params, state, L.AST_LINE, 3, _sig(3), packet)
    np.testing.assert_allclose(packet[6:], _p(3), rtol=1e-12, atol=1e-16)
    np.testing.assert_array_equal(packet[:6], 5.0)


def test_the_proportional_part_of_joints_off_the_platforms_plane():
    # With b'_z != 0 every entry of the rotation enters the leg vectors, its last row included: the
    # rotation's scratch must not overlap the leg vectors' (written while the rotation is still read).
    lifted = PLATFORM.platform_joints + np.array([0.0, 0.0, 0.02]) * np.array([1, -1, 1, -1, 1, -1])[:, None]
    platform = dataclasses.replace(PLATFORM, platform_joints=lifted)
    params, state = _params(decay=True), _state()
    params[L.MFF_MODEL : L.MFF_MODEL + L.MODEL_SIZE] = platform.model
    packet = np.full(12, 5.0)
    F._proportional_into(params, state, L.AST_LINE, 3, _sig(3), packet)
    np.testing.assert_allclose(packet[6:], _p(3, platform), rtol=1e-12, atol=1e-16)


def test_an_update_every_sample_through_a_delay_of_two():
    applied, believed, _ = _run(_params(decay=True, delay=2), _state(2), [1.0, 0.5, -1.0, 2.0, 1.5, -0.5])
    scale = [1.0, 0.5, -1.0, 2.0, 1.5, -0.5]
    expected = [MEAN[0], MEAN[1]]
    for k in range(2, N):  # the packet of k - 2 arrives at k: its whole correction, not yet decayed
        expected.append(MEAN[k] + scale[k - 2] * U - TANGENT[k - 2])
    np.testing.assert_allclose(applied, expected, rtol=1e-12, atol=1e-16)
    np.testing.assert_allclose(believed, expected, rtol=1e-12, atol=1e-16)


def test_a_delay_line_slot_that_nothing_was_sent_in_delivers_nothing():
    applied, _, _ = _run(_params(decay=True, delay=2), _state(2), [1.0, None, 2.0, None, None, None])
    p0, p2 = _p(0), _p(2)
    c0, c2 = U - TANGENT[0] - p0, 2 * U - TANGENT[2] - p2
    expected = [MEAN[0], MEAN[1], MEAN[2] + c0 + p0, MEAN[3] + c0 + RATIO * p0, MEAN[4] + c2 + p2]
    expected.append(MEAN[5] + c2 + RATIO * p2)
    np.testing.assert_allclose(applied, expected, rtol=1e-12, atol=1e-16)


def test_the_receiving_end_alone_applies_the_senders_packets():
    # A drive's half: the packets (c, p) the sender's kernel made, held from their arrival, p decaying by
    # 1 - tau lambda a sample; the same sum in the same order as the whole kernel's, so the same bits.
    params = _params(decay=True)
    commands = [1.0, None, None, 2.0, None, None]
    sender, whole, packets = _state(), np.full((N, 6), np.nan), np.full((N, 12), np.nan)
    for k in range(N):
        fresh = commands[k] is not None
        F.mean_feedforward(params, sender, k, _sig(k), U * (commands[k] if fresh else np.nan), fresh, whole[k])
        if fresh:
            packets[k] = sender[L.AST_PACKET : L.AST_PACKET + 12]
    receiver, applied = _state(), np.full((N, 6), np.nan)
    for k in range(N):
        fresh = commands[k] is not None
        flags = F.received_mean_feedforward(params, receiver, k, _sig(k), packets[k], fresh, applied[k])
        assert flags == 0
    np.testing.assert_array_equal(applied, whole)
    p0, p3 = _p(0), _p(3)
    c0, c3 = U - TANGENT[0] - p0, 2 * U - TANGENT[3] - p3
    expected = [MEAN[0] + c0 + p0, MEAN[1] + c0 + RATIO * p0, MEAN[2] + c0 + RATIO**2 * p0]
    expected += [MEAN[3] + c3 + p3, MEAN[4] + c3 + RATIO * p3, MEAN[5] + c3 + RATIO**2 * p3]
    np.testing.assert_allclose(applied, expected, rtol=1e-12, atol=1e-16)
    assert receiver[L.AST_LINE + L.MST_RX_DECAY] == RATIO * RATIO * RATIO  # three samples' decay since k = 3


def test_the_receiving_end_clips_at_the_speed_limit():
    vmax = 0.012
    params, receiver, applied = _params(vmax=vmax), _state(), np.full((2, 6), np.nan)
    packet = np.concatenate([U - TANGENT[0], np.zeros(6)])
    flags = [F.received_mean_feedforward(params, receiver, k, _sig(k), packet, k == 0, applied[k]) for k in range(2)]
    raw = MEAN[:2] + U - TANGENT[0]
    assert np.any(np.abs(raw) > vmax) and np.any(np.abs(raw) < vmax)
    np.testing.assert_allclose(applied, np.clip(raw, -vmax, vmax), rtol=1e-13, atol=1e-17)
    assert flags == [L.FLAG_SPEED, L.FLAG_SPEED]
