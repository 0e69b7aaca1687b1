"""Why a noise-free sampled ETZD fires at nearly every sample, measured on a ZD run (report, Table 2)."""

from __future__ import annotations

import numpy as np

from ..geometry import StewartPlatform
from ..results import SimulationResult

__all__ = ["lag_analysis"]


def lag_analysis(zd: SimulationResult, gamma: float, platform=None) -> dict:
    """Why a noise-free sampled ETZD fires at nearly every sample, measured on a ZD run.

    In steady state the sampled ZD loop lags by ``e ≈ tau r_d_ddot / (2 lambda)``; then
    ``e_dot ≈ lambda e`` and ``J = V_dot + gamma V ≈ (lambda + gamma / 2) |e|^2 > 0``.

    Parameters
    ----------
    zd : SimulationResult
        A ZD run.
    gamma : float
        The ETZD parameter to evaluate eq. (4) with, 1/s.
    platform : StewartPlatform, optional
        The run's platform; the default one when omitted.

    Returns
    -------
    dict
        ``lag_ratio_median``, ``lag_ratio_p05``, ``lag_ratio_p95``: ``|e_k| / (tau |r_d_ddot| / (2 lambda))``
        over the samples where ``|r_d_ddot|`` exceeds 10% of its maximum (and after ``5 / lambda`` s);
        ``J_positive_fraction``: share of samples ``k >= 1`` at which eq. (4) evaluated along the ZD
        run is positive (the ideal twist ``A^-1(r_k) u_(k-1)``).
    """
    platform = StewartPlatform.default() if platform is None else platform
    spec = zd.config
    tau, lam = spec.tau, spec.lam
    accel = np.gradient(zd.twist_desired, tau, axis=0)
    predicted = tau * np.linalg.norm(accel, axis=1) / (2.0 * lam)
    measured = np.linalg.norm(zd.error, axis=1)
    mask = (predicted > 0.1 * predicted.max()) & (zd.t > 5.0 / lam)
    ratio = measured[mask] / predicted[mask]
    kind = "exact" if spec.plant == "legs" else spec.jacobian
    A = platform.jacobian(zd.pose_actual[1:], kind)
    twist = np.linalg.solve(A, zd.u[:-1][..., None])[..., 0]
    e, e_dot = zd.error[1:], zd.twist_desired[1:] - twist
    J = np.einsum("ij,ij->i", e, e_dot) + 0.5 * gamma * np.einsum("ij,ij->i", e, e)
    return {
        "lag_ratio_median": float(np.median(ratio)) if ratio.size else None,
        "lag_ratio_p05": float(np.percentile(ratio, 5)) if ratio.size else None,
        "lag_ratio_p95": float(np.percentile(ratio, 95)) if ratio.size else None,
        "lag_samples": int(ratio.size),
        "J_positive_fraction": float(np.mean(J > 0)) if J.size else None,
        "gamma": gamma,
    }
