"""Kernel of the period-mean feed-forward holds (signature ``etzd._core.jit.ACTUATOR_SIG``).

Parameters ``layout.ACT_*`` then ``layout.MFF_*``; state ``layout.AST_*`` then ``layout.MST_*``
(zeroed before every run).  Over ``[t_k, t_k + tau)`` the legs apply::

    applied = m(t_k) + c + f p,      c + p = u - l_dot_d(t_k)  (sent on an update)

``m(t_k) = (l_d(t_(k+1)) - l_d(t_k)) / tau`` is the period's mean leg rate of the path: legs that
integrate their rates then meet ``l_d`` at every sample, where ``l_dot_d(t_k)`` held over the
period falls behind by ``tau / 2`` of its change.  The law's command ``u`` feeds back around the
path's rate ``l_dot_d``, so an update applies ``u + m - l_dot_d``.

Without decay ``p = 0``: the whole correction is held.  With decay the part the error makes,
``p = lambda e_l + A(r_hat) r_d_dot - l_dot_d`` (``e_l = l_d(t_k) - l(r_hat)`` the leg-space error
of the controller's estimate, ``A e`` to first order; the second term the path's leg rates at the
estimate instead of on the path), decays as the zeroing dynamics ``e_dot = -lambda e`` (eq. 1) make
the error decay in the sampled loop, ``f = (1 - tau lambda)^n`` ``n`` samples after it arrived: a
legs-integrating plant then removes ``e_l`` and stops, where the held ``lambda e_l`` drives the
error on through zero.  ``c`` is held: the integral's part ``A lambda_I z``, and what the law's
command differs from ``A(r_hat) (r_d_dot + lambda e)`` by (``lambda (A e - e_l)``, second order in
``e``; the paper's Jacobian where the law uses it).

The sender's belief of what the legs apply goes into ``sig[SIG_BELIEVED]`` for the estimator: the
same sum with the packet the sender believes arrived, that is every packet it sent, ``delay``
samples later (the channel's nominal delay is known to it, its losses are not), clipped at the speed
limit.  It is what the legs apply unless the channel lost an update or a leg stopped at its stroke.

:func:`received_mean_feedforward` is the receiving end alone, for a drive across a real network: the
controller runs :func:`mean_feedforward` for the packet ``(c, p)``, the packet travels, and the drive's
sum is the same expression in the same order.
"""

from __future__ import annotations

from . import kinematics as K
from . import layout as L
from .actuators import _channel, _limits_into
from .jit import ACTUATOR_SIG, njit


@njit(nrt=False)  # not inlined: it runs only on an update, and its array views then cost no reference counting
def _proportional_into(params, state, base, k, sig, packet):
    """The correction's part that the error makes into ``packet[6:12]`` (m/s), of the controller's geometry:
    ``p = lambda (l_d(t_k) - l(r_hat)) + A(r_hat) r_d_dot(t_k) - l_dot_d(t_k)`` (``A`` the exact Jacobian)."""
    model = params[L.MFF_MODEL : L.MFF_MODEL + L.MODEL_SIZE]
    R = state[base + L.MST_R : base + L.MST_R + 9].reshape((3, 3))
    lv = state[base + L.MST_LV : base + L.MST_LV + 18].reshape((6, 3))
    lens = state[base + L.MST_LENS : base + L.MST_LENS + 6]
    A = state[base + L.MST_A : base + L.MST_A + 36].reshape((6, 6))
    K.legs_into(model, sig[L.SIG_POSE : L.SIG_POSE + 6], R, lv, lens, A, L.KIND_EXACT)
    row = L.MFF_ROWS + L.MFF_ROW * k
    lam = sig[L.SIG_LAMBDA]
    for i in range(6):
        rate = 0.0
        for j in range(6):
            rate += A[i, j] * sig[L.SIG_TWIST_D + j]
        packet[6 + i] = lam * (params[row + L.MFF_LEGS + i] - lens[i]) + rate - params[row + L.MFF_TANGENT + i]


@njit(inline=True)
def _believed_arrival(params, state, base, k, fresh):
    """Whether a packet reaches the legs now as the sender sees the channel: after its ``delay``, never
    lost; it is copied to ``state[base + MST_TX_HELD]``."""
    held = base + L.MST_TX_HELD
    delay = int(params[L.ACT_DELAY])
    if delay == 0:
        if fresh:
            for i in range(12):
                state[held + i] = state[L.AST_PACKET + i]
        return fresh
    slot = base + L.MST_TX_LINE + (k % delay) * L.AST_SLOT
    arrived = state[slot] != 0.0
    if arrived:
        for i in range(12):
            state[held + i] = state[slot + 1 + i]
    state[slot] = 1.0 if fresh else 0.0
    if fresh:
        for i in range(12):
            state[slot + 1 + i] = state[L.AST_PACKET + i]
    return arrived


@njit(ACTUATOR_SIG, lazy=True, nrt=False)
def mean_feedforward(params, state, k, sig, command, fresh, applied):
    """The period-mean feed-forward plus the held (and, with decay, the decaying) correction; FLAG_* bits."""
    row = L.MFF_ROWS + L.MFF_ROW * k
    base = L.AST_LINE + int(params[L.ACT_DELAY]) * L.AST_SLOT
    packet = state[L.AST_PACKET : L.AST_PACKET + 12]
    if fresh:
        if params[L.MFF_DECAY] != 0.0:
            _proportional_into(params, state, base, k, sig, packet)
        for i in range(6):
            packet[i] = command[i] - params[row + L.MFF_TANGENT + i] - packet[6 + i]
    if _believed_arrival(params, state, base, k, fresh):
        state[base + L.MST_TX_DECAY] = 1.0
    if _channel(params, state, k, fresh, 12):
        state[base + L.MST_RX_DECAY] = 1.0
    f_rx = state[base + L.MST_RX_DECAY]
    f_tx = state[base + L.MST_TX_DECAY]
    believed = base + L.MST_TX_HELD
    vmax = params[L.ACT_MAX_SPEED]
    for i in range(6):
        mean = params[row + L.MFF_MEAN + i]
        applied[i] = mean + state[L.AST_RX + i] + f_rx * state[L.AST_RX + 6 + i]
        rate = mean + state[believed + i] + f_tx * state[believed + 6 + i]
        sig[L.SIG_BELIEVED + i] = min(vmax, max(-vmax, rate))
    ratio = 1.0 - sig[L.SIG_TAU] * sig[L.SIG_LAMBDA]
    state[base + L.MST_RX_DECAY] = f_rx * ratio
    state[base + L.MST_TX_DECAY] = f_tx * ratio
    return _limits_into(params, sig, applied)


@njit(ACTUATOR_SIG, lazy=True, nrt=False)
def received_mean_feedforward(params, state, k, sig, command, fresh, applied):
    """The receiving end alone of :func:`mean_feedforward` (a drive's): ``command`` is a packet the sender's
    kernel made, ``(c, p)`` (12 floats, m/s; ``state[AST_PACKET:+12]`` there), held from its arrival
    (``fresh``) on, with its decay restarted; the legs apply ``m(t_k) + c + f p``, ``f`` decaying by
    ``1 - tau lambda`` a sample (``lambda`` from ``sig[SIG_LAMBDA]``); FLAG_* bits.  The parameters are
    :func:`mean_feedforward`'s (only the limits and the rows' ``m`` are read); no delay, no loss: the
    network is the channel."""
    row = L.MFF_ROWS + L.MFF_ROW * k
    decay = L.AST_LINE + L.MST_RX_DECAY
    if fresh:
        for i in range(12):
            state[L.AST_RX + i] = command[i]
        state[decay] = 1.0
    f_rx = state[decay]
    for i in range(6):
        applied[i] = params[row + L.MFF_MEAN + i] + state[L.AST_RX + i] + f_rx * state[L.AST_RX + 6 + i]
    state[decay] = f_rx * (1.0 - sig[L.SIG_TAU] * sig[L.SIG_LAMBDA])
    return _limits_into(params, sig, applied)
