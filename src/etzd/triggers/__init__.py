"""Event triggers: when the ZD law's command is recomputed and transmitted.

A trigger's ``kernel(params, state, k, sig) -> J`` is the first stage of the loop; the command is
recomputed and transmitted at ``k = 0``, and when ``J > 0`` once at least ``min_interval`` samples
passed since the last update (a Zeno guard; 1: none), and whenever ``max_interval`` samples passed
(a heartbeat; 0: none).  Both bounds are arguments of every trigger (and of every controller).
``sig`` (layout ``etzd._core.layout.SIG_*``) holds the error and its rate, the measured pose and
twist, the held command, the leg lengths, the desired pose and twist, ``t_k``, ``tau`` and the
samples since the last update; and, when the trigger sets ``needs_command = True``, the command the
law gives at this sample (``SIG_U_NEW``) -- which costs a Jacobian and the law at every sample: such
a trigger saves transmissions, not computation.  The kernel is a numba function compiled with
``etzd._core.jit.TRIGGER_SIG`` (the loop is then compiled) or a plain Python function of the
same arguments (the same loop then runs uncompiled).  ``state`` is a float array the trigger may
use as memory; it is zeroed by :meth:`etzd.Controller.reset` and before every run.

Norms are infinity norms: ``|e|`` is the largest of the six error components (m and rad mixed,
as MAPE and MAOE are), ``|u|`` the fastest leg (m/s).  Built-in rules (registered, each with the ZD law,
in the one rule registry :data:`etzd.CONTROLLERS`), with what a
sample costs besides measuring:

==================  ===================================================  ===========================
``always``          ``J = 1`` (ZD, eq. 2)                                law every sample
``lyapunov``        ``J = V_dot + gamma V`` (eq. 4, ETZD eq. 5)          12 multiply-adds
``lyapunov-floor``  ``min(V_dot + gamma V, |e| - epsilon)``              eq. 4 + 6 comparisons
``threshold``       ``|e| - epsilon`` (send-on-delta, Miskowicz 2006)    6 comparisons
``relative``        ``|u_held - u_new| - sigma |u_new|`` (Tabuada 2007)  Jacobian + law every sample
``mixed``           ``... - sigma |u_new| - delta`` (Donkers, Heemels)   Jacobian + law every sample
``dynamic``         mixed with a filter state (Girard 2015)              Jacobian + law + one exp
==================  ===================================================  ===========================
"""

from __future__ import annotations

from ._base import MAX_STATE_SIZE, Trigger, signals
from ._rules import (
    AlwaysTrigger,
    DynamicTrigger,
    LyapunovFloorTrigger,
    LyapunovTrigger,
    MixedTrigger,
    RelativeTrigger,
    ThresholdTrigger,
)

__all__ = [
    "signals",
    "Trigger",
    "AlwaysTrigger",
    "LyapunovTrigger",
    "LyapunovFloorTrigger",
    "ThresholdTrigger",
    "RelativeTrigger",
    "MixedTrigger",
    "DynamicTrigger",
    "MAX_STATE_SIZE",
]
