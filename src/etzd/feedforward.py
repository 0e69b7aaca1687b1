"""The period-mean feed-forward holds: the path's leg motion over each period, plus the correction.

``"feedforward-mean"`` (:class:`MeanFeedForwardHold`, registered in :data:`etzd.ACTUATORS`) is the
feed-forward hold (:class:`etzd.FeedForwardHold`: the path uploaded once, 48 B per update, the same
channel and limits) with the exact discretisation of the path: over ``[t_k, t_k + tau)`` the legs
play ``m(t_k) = (l_d(t_(k+1)) - l_d(t_k)) / tau``, so that legs which integrate their rates meet the
path's leg lengths ``l_d`` at every sample.  ``l_dot_d(t_k)`` held over the period (the feed-forward
hold) falls behind by ``tau / 2`` of the rate's change: up to ``tau |l_dot_d|`` (25 µm at 0.1 m/s)
and a jump at each corner of a path, which the feedback then has to correct with updates.
``"feedforward-decay"`` (:class:`DecayingFeedForwardHold`) also lets the correction's part that the
error makes decay as ZD's error does (96 B per update).

Both are of the controller's (nominal) geometry: on a plant whose geometry or dynamics differ, the
held correction and the law's integral still carry what differs.  With an update at every sample the
hold applies the law's command plus ``m - l_dot_d``: ZD through it is ZD with the period-mean
feed-forward.  The hold reports to the estimator what the sender believes it applies (the mean plus
the correction it sent ``delay`` samples ago or before: it knows the channel's nominal delay, not its
losses; kernel :mod:`etzd._core.feedforward`), which the ``kalman`` estimator predicts with.
"""

from __future__ import annotations

import numpy as np

from ._core import feedforward as kernels
from ._core import layout as L
from .actuators import FLOAT_BYTES, FeedForwardHold, Hold, _path_leg_rates
from .errors import EtzdError
from .kinematics import leg_lengths

__all__ = ["MeanFeedForwardHold", "DecayingFeedForwardHold"]


class MeanFeedForwardHold(FeedForwardHold):
    """The path's period-mean leg rates, preloaded, plus a held correction (``"feedforward-mean"``).

    Over ``[t_k, t_k + tau)`` the legs apply ``m(t_k) + c``, with ``m(t_k) = (l_d(t_(k+1)) -
    l_d(t_k)) / tau`` (the last period: ``l_dot_d``) and ``c = u - l_dot_d(t_k)`` the correction of
    the last update, held.  The assumptions on the actuator are :class:`etzd.FeedForwardHold`'s.

    Parameters
    ----------
    limits : bool
        Enforce the platform's leg speed and stroke limits (:class:`etzd.Hold`).
    delay : int
        Control periods between the controller and the legs.
    loss : float
        Probability, in [0, 1), that an update is lost.
    seed : int
        Seed of the loss draws.
    """

    name = "feedforward-mean"
    description = "the path's period-mean leg rates, preloaded, plus a held correction"
    kernel = kernels.mean_feedforward
    #: The hold writes the sender's belief of what it applies into ``sig[SIG_BELIEVED]`` (the estimator reads it).
    reports_rate = True
    #: Whether the correction's error-proportional part decays (:class:`DecayingFeedForwardHold`).
    decays = False

    @property
    def state_size(self) -> int:  # type: ignore[override]
        return L.AST_LINE + L.MST_TX_LINE + 2 * self.delay * L.AST_SLOT

    def params(self, platform, tau: float, pose_desired=None, twist_desired=None) -> np.ndarray:
        """``ACT_*``, the decay flag, the controller's model, then per sample ``[l_dot_d, m, l_d]`` (layout ``MFF_*``).

        Parameters
        ----------
        platform : StewartPlatform
            The controller's platform (the path's leg lengths and rates are of its geometry).
        tau : float
            Control period, s.
        pose_desired, twist_desired : ndarray, shape (N, 6)
            The desired path's samples.

        Returns
        -------
        ndarray, shape (MFF_ROWS + 18 N,)
        """
        if pose_desired is None or twist_desired is None:
            raise EtzdError(f"the {self.name} hold needs the desired path (pose_desired, twist_desired)")
        tangent = _path_leg_rates(platform, pose_desired, twist_desired).reshape(-1, 6)
        lengths = leg_lengths(platform, pose_desired)
        mean = tangent.copy()
        mean[:-1] = np.diff(lengths, axis=0) / tau
        head = np.concatenate([[float(self.decays)], platform.model])
        rows = np.hstack([tangent, mean, lengths]).ravel()
        return np.concatenate([Hold.params(self, platform, tau), head, rows])


class DecayingFeedForwardHold(MeanFeedForwardHold):
    """The period-mean feed-forward, a held correction and a decaying one (``"feedforward-decay"``).

    An update sends the correction ``u - l_dot_d(t_k)`` in two parts: its proportional part
    ``p = lambda (l_d(t_k) - l(r_hat))`` (``lambda`` the law's, ``l(r_hat)`` the nominal leg
    lengths of the controller's estimate) and the rest ``c``.  Over ``[t_j, t_j + tau)`` the legs
    apply ``m(t_j) + c + (1 - tau lambda)^n p``, ``n`` the samples since the update arrived: the
    proportional part decays as the zeroing dynamics (eq. 1) make the error decay in the sampled
    loop, so it removes the error it was sent for and stops (held, ``lambda e`` drives the error
    on through zero, to an update every ``2 / (tau lambda)`` samples).  ``c`` holds the integral's
    part.  12 float64 (96 B) per update.

    Parameters
    ----------
    limits : bool
        Enforce the platform's leg speed and stroke limits (:class:`etzd.Hold`).
    delay : int
        Control periods between the controller and the legs.
    loss : float
        Probability, in [0, 1), that an update is lost.
    seed : int
        Seed of the loss draws.
    """

    name = "feedforward-decay"
    description = "period-mean feed-forward plus a held correction and a proportional one decaying as ZD's error"
    decays = True
    bytes_per_update = 12 * FLOAT_BYTES
