"""Kernel of the ``kalman-startup`` estimator (signature :data:`etzd._core.jit.ESTIMATOR_SIG`).

The ``kalman`` filter of :mod:`etzd._core.estimators` with time-varying gains: at sample ``k`` (the
``k + 1``-th measurement) the gains are the larger of the steady-state ones, ``g`` and ``g_d``, and
the expanding-memory ones, those of the Kalman filter that starts from a diffuse prior (nothing known
of the pose or the bias at ``k = 0``) and no process noise, i.e. the least-squares fit of the
per-coordinate model ``r_(k+1) = r_k + tau (A^-1 v_k + d)`` to every measurement so far::

    with a bias state (g_d > 0):  g_k = max(g, 2 (2k + 1) / ((k + 1)(k + 2))),  g_d,k = max(g_d, 6 / ((k + 1)(k + 2)))
    without (g_d = 0):            g_k = max(g, 1 / (k + 1))

(Bar-Shalom, Li and Kirubarajan, *Estimation with Applications to Tracking and Navigation*, 2001,
the alpha-beta filter's initialisation.)  The fit's gains fall as ``4 / k`` and ``6 / k^2``: they meet
``g = 0.02`` after about 200 samples and ``g_d = 5e-4`` after about 110 (0.1 s and 55 ms at
``tau = 5e-4`` s); from there on the filter is the steady-state one.
"""

from __future__ import annotations

from . import layout as L
from .estimators import kalman_first, kalman_step
from .jit import ESTIMATOR_SIG, njit


@njit(inline=True)
def startup_gains(k, gain, bias_gain):
    """``(g_k, g_d,k)`` at sample ``k >= 1`` from the steady-state ``gain`` and ``bias_gain`` (per sample)."""
    n = k + 1.0
    if bias_gain > 0.0:
        return max(gain, 2.0 * (2.0 * k + 1.0) / (n * (n + 1.0))), max(bias_gain, 6.0 / (n * (n + 1.0)))
    return max(gain, 1.0 / n), 0.0


@njit(ESTIMATOR_SIG, lazy=True, nrt=False)
def kalman_startup(params, state, k, model, sig):
    """The ``kalman`` kernel with the gains of :func:`startup_gains`; the estimate into ``sig``.

    ``params``: ``layout.EST_*`` (``EST_GAIN``, ``EST_BIAS_GAIN`` the steady-state gains); ``state``:
    ``layout.ESS_*``.  At ``k = 0`` the estimate is the measurement and the bias zero.  Returns a status.
    """
    if k == 0:
        return kalman_first(state, sig)
    gain, bias_gain = startup_gains(k, params[L.EST_GAIN], params[L.EST_BIAS_GAIN])
    return kalman_step(params, state, k, model, sig, gain, bias_gain / params[L.EST_TAU])
