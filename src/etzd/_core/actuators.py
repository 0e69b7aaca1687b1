"""Kernels of the built-in holds (signature ``etzd._core.jit.ACTUATOR_SIG``).

Each hold is three steps, the first and last shared (inline helpers):

1. the sender encodes the update (zoh: ``u``; foh: ``u`` and its rate; feedforward: the
   correction ``c``) into the packet, and :func:`_channel` carries it to the receiver: a delay
   line of ``delay`` samples and a loss with probability ``loss`` per update, drawn by a
   counter-based hash of ``(seed, k)`` (deterministic, independent of everything else);
2. the receiver turns what it holds into the leg velocities over ``[t_k, t_k + tau)``;
3. :func:`_limits_into` clips them at the speed limit and stops a leg at its stroke.

Parameters ``layout.ACT_*``, state ``layout.AST_*`` (zeroed before every run).  With
``delay = 0`` and ``loss = 0`` the channel is a copy: the run equals the plain one bit for bit.
"""

from __future__ import annotations

from . import layout as L
from .jit import ACTUATOR_SIG, njit

STROKE_MARGIN = 1e-12  # m
_MASK32 = 0xFFFFFFFF


@njit(inline=True)
def _mix32(x):
    """A 32-bit integer hash (xor-shift-multiply; multipliers below 2^31, so int64 never overflows)."""
    x &= _MASK32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & _MASK32
    x ^= x >> 15
    x = (x * 0x2C1B3C6D) & _MASK32
    x ^= x >> 16
    return x


@njit(inline=True)
def loss_uniform(seed, k):
    """A uniform number in [0, 1) that depends only on ``(seed, k)`` (the channel's loss draw)."""
    return _mix32(_mix32(k) ^ _mix32(seed + 0x9E3779B9)) / 4294967296.0


@njit(inline=True)
def _channel(params, state, k, fresh, width):
    """Send the packet ``state[AST_PACKET:+width]`` (when ``fresh``); return whether one arrived.

    A packet that arrives at this sample is copied into ``state[AST_RX:+width]``; the receiver
    keeps its last one otherwise.  A lost update never enters the delay line.
    """
    if fresh and params[L.ACT_LOSS] > 0.0 and loss_uniform(int(params[L.ACT_SEED]), k) < params[L.ACT_LOSS]:
        fresh = False
    delay = int(params[L.ACT_DELAY])
    if delay == 0:
        if fresh:
            for i in range(width):
                state[L.AST_RX + i] = state[L.AST_PACKET + i]
        return fresh
    slot = L.AST_LINE + (k % delay) * L.AST_SLOT
    arrived = state[slot] != 0.0
    if arrived:
        for i in range(width):
            state[L.AST_RX + i] = state[slot + 1 + i]
    state[slot] = 1.0 if fresh else 0.0
    if fresh:
        for i in range(width):
            state[slot + 1 + i] = state[L.AST_PACKET + i]
    return arrived


@njit(inline=True)
def _limits_into(params, sig, applied):
    """Clip ``applied`` at the speed limit, stop a leg at its stroke (1e-12 m inside); FLAG_* bits.

    ``params`` (layout.ACT_*): the leg speed limit (m/s) and the stroke ``[lmin, lmax]`` (m) of each
    leg.  Infinite limits give the ideal hold of the paper.
    """
    inv_tau = 1.0 / sig[L.SIG_TAU]
    vmax = params[L.ACT_MAX_SPEED]
    flags = 0
    for i in range(6):
        v = applied[i]
        if v > vmax:
            v = vmax
            flags |= L.FLAG_SPEED
        elif v < -vmax:
            v = -vmax
            flags |= L.FLAG_SPEED
        length = sig[L.SIG_LENGTHS + i]
        # 1e-12 m inside the limit, so that rounding of l + tau v never lands past it
        hi = (params[L.ACT_LMAX + i] - STROKE_MARGIN - length) * inv_tau
        lo = (params[L.ACT_LMIN + i] + STROKE_MARGIN - length) * inv_tau
        if v > hi:
            v = hi
            flags |= L.FLAG_STROKE
        elif v < lo:
            v = lo
            flags |= L.FLAG_STROKE
        applied[i] = v
    return flags


@njit(ACTUATOR_SIG, lazy=True, nrt=False)
def hold(params, state, k, sig, command, fresh, applied):
    """Zero-order hold: the last command received, held; 6 floats per update."""
    if fresh:
        for i in range(6):
            state[L.AST_PACKET + i] = command[i]
    _channel(params, state, k, fresh, 6)
    for i in range(6):
        applied[i] = state[L.AST_RX + i]
    return _limits_into(params, sig, applied)


@njit(ACTUATOR_SIG, lazy=True, nrt=False)
def first_order_hold(params, state, k, sig, command, fresh, applied):
    """First-order hold: ``u`` and its rate over the last two updates, extrapolated; 12 floats per update.

    The sender's rate is ``(u_k - u_prev) / (t_k - t_prev)`` (zero at the first update).  The
    receiver extrapolates from the sample its packet arrived at, ``t_a``, and applies over
    ``[t_k, t_k + tau)`` the period's mean ``u + rate (t_k + tau / 2 - t_a)``.
    """
    t = sig[L.SIG_T]
    if fresh:
        have = state[L.AST_TX_HAVE] != 0.0
        span = t - state[L.AST_TX_T]
        for i in range(6):
            rate = (command[i] - state[L.AST_TX_PREV + i]) / span if have else 0.0
            state[L.AST_PACKET + i] = command[i]
            state[L.AST_PACKET + 6 + i] = rate
            state[L.AST_TX_PREV + i] = command[i]
        state[L.AST_TX_T] = t
        state[L.AST_TX_HAVE] = 1.0
    if _channel(params, state, k, fresh, 12):
        state[L.AST_RX_T] = t
    elapsed = t + 0.5 * sig[L.SIG_TAU] - state[L.AST_RX_T]
    for i in range(6):
        applied[i] = state[L.AST_RX + i] + state[L.AST_RX + 6 + i] * elapsed
    return _limits_into(params, sig, applied)


@njit(ACTUATOR_SIG, lazy=True, nrt=False)
def feedforward(params, state, k, sig, command, fresh, applied):
    """Feed-forward plus a held correction: ``applied = l_dot_d(t_k) + c``; 6 floats per update.

    ``params[ACT_FF + 6k : +6]`` is the buffered ``l_dot_d(t_k)``; an update sends
    ``c = u - l_dot_d(t_k)``, which the receiver holds.
    """
    ff = L.ACT_FF + 6 * k
    if fresh:
        for i in range(6):
            state[L.AST_PACKET + i] = command[i] - params[ff + i]
    _channel(params, state, k, fresh, 6)
    for i in range(6):
        applied[i] = params[ff + i] + state[L.AST_RX + i]
    return _limits_into(params, sig, applied)
