"""The conditions, targets and grids of the realistic-conditions study (:mod:`etzd.studies.realistic`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "CONDITIONS",
    "STUDY_CONDITIONS",
    "TARGETS",
    "LAMBDAS",
    "Grid",
    "FULL_GRIDS",
    "REPRODUCE_GRIDS",
    "CONDITION_TEXT",
    "NOISE_SENSOR",
]

#: lambda of each task, as in the paper's sections (1/s; ``etzd.paper.RHOMBOID``, ``etzd.paper.ELLIPSE``).
LAMBDAS = {"rhomboid": 50.0, "ellipse": 100.0}
#: The noisy pose sensor (position std m, orientation std rad, twist, seed), ``etzd.paper.NOISE_SENSOR``'s.
NOISE_SENSOR = (1e-6, 1e-6, "difference", 0)
_CALIBRATION = {"calibration_error": 5e-4, "calibration_seed": 123}
_CHANNEL = {"delay": 2, "loss": 0.1}
#: The RunConfig fields of each condition (model: Jacobian ``exact``; sensor :data:`NOISE_SENSOR`).
CONDITIONS: dict[str, dict[str, Any]] = {
    "noisy": {"plant": "legs", "sensor": NOISE_SENSOR},
    "mujoco": {"plant": "mujoco"},
    "calibration": {"plant": "legs", **_CALIBRATION},
    "channel": {"plant": "legs", **_CHANNEL},
    "all": {"plant": "mujoco", "sensor": NOISE_SENSOR, **_CALIBRATION, **_CHANNEL},
    "noisy-mujoco": {"plant": "mujoco", "sensor": NOISE_SENSOR},
    "channel-mujoco": {"plant": "mujoco", **_CHANNEL},
}
CONDITION_TEXT = {
    "noisy": "plant `legs`, pose noise σ = 1e-6 m / 1e-6 rad (twist differenced)",
    "mujoco": "plant `mujoco` (servo lag, gravity sag), exact sensor",
    "calibration": "plant `legs` on joints perturbed by N(0, (0.5 mm)²), seed 123",
    "channel": "plant `legs`, channel delay 2 periods, loss 0.1",
    "all": "plant `mujoco` + pose noise 1e-6 + calibration error 0.5 mm + delay 2 + loss 0.1",
    "noisy-mujoco": "plant `mujoco`, pose noise σ = 1e-6 m / 1e-6 rad (twist differenced)",
    "channel-mujoco": "plant `mujoco`, channel delay 2 periods, loss 0.1",
}
#: condition -> (max share of ZD's updates, max MAPE / the reference's); the bounds of the channel and of the
#: two MuJoCo variants (noisy: MuJoCo's; channel: the channel's) are ours.
TARGETS = {
    "noisy": (0.03, 1.5),
    "mujoco": (0.05, 1.5),
    "calibration": (0.10, 2.0),
    "channel": (0.10, 1.5),
    "all": (0.10, 1.5),
    "noisy-mujoco": (0.05, 1.5),
    "channel-mujoco": (0.10, 1.5),
}
#: The five conditions of the targets (``etzd reproduce`` runs these); the MuJoCo variants of ``noisy`` and
#: ``channel`` run on request (``etzd pareto --condition noisy-mujoco,channel-mujoco``).
STUDY_CONDITIONS = ("noisy", "mujoco", "calibration", "channel", "all")

_NONE: dict[str, Any] = {}
_KALMAN = {"estimator": "kalman", "estimator_gain": 0.02}
_KALMAN_BIAS = {**_KALMAN, "estimator_bias_gain": 5e-4}
_STARTUP = {**_KALMAN_BIAS, "estimator": "kalman-startup"}
_STARTUP_FAST = {"estimator": "kalman-startup", "estimator_gain": 0.05, "estimator_bias_gain": 2e-3}


@dataclass(frozen=True)
class Grid:
    """The grid of one condition: the threshold trigger's runs and ZD's (the reference's candidates).

    With an update at every sample the feed-forward holds apply ZD's command (the period-mean ones
    plus ``m - l_dot_d``), and they play the path on time under a delay.

    Parameters
    ----------
    epsilons : tuple of float
        The threshold trigger's epsilons, m / rad.
    holds : tuple of str
        Its holds (registered actuators).
    estimators : tuple of dict
        Its estimators, as RunConfig fields (``{}``: none).
    integral_gains : tuple of float
        Its ``lambda_I``, 1/s^2.
    zd_estimators : tuple of dict
        ZD's estimators.
    zd_integral_gains : tuple of float
        ZD's ``lambda_I``, 1/s^2.
    duration : float, optional
        Horizon, s (None: the task's).
    zd_holds : tuple of str, optional
        ZD's holds (None: ``holds``).
    min_intervals : tuple of int
        The trigger's firing-rule guard, samples: at least that many between updates (1: none).
    """

    epsilons: tuple[float, ...]
    holds: tuple[str, ...]
    estimators: tuple[dict, ...]
    integral_gains: tuple[float, ...]
    zd_estimators: tuple[dict, ...]
    zd_integral_gains: tuple[float, ...]
    duration: float | None = None
    zd_holds: tuple[str, ...] | None = None
    min_intervals: tuple[int, ...] = (1,)

    @property
    def reference_holds(self) -> tuple[str, ...]:
        return self.holds if self.zd_holds is None else self.zd_holds

    @property
    def runs(self) -> int:
        triggered = len(self.epsilons) * len(self.min_intervals) * len(self.holds) * len(self.estimators)
        triggered *= len(self.integral_gains)
        return triggered + len(self.reference_holds) * len(self.zd_estimators) * len(self.zd_integral_gains)

    def describe(self) -> str:
        def est(fields: dict) -> str:
            if not fields:
                return "none"
            gains = f"g={fields['estimator_gain']:g}, g_d={fields.get('estimator_bias_gain', 0.0):g}"
            return f"{fields['estimator']} {gains}"

        def gains(values) -> str:
            return ", ".join(f"{g:g}" for g in values)

        time = "" if self.duration is None else f", {self.duration:g} s"
        spacing = "" if self.min_intervals == (1,) else f" x min_interval ∈ {{{gains(self.min_intervals)}}}"
        return (
            f"ε ∈ {{{', '.join(f'{e:g}' for e in self.epsilons)}}}{spacing} x {{{', '.join(self.holds)}}} x estimator "
            f"{{{'; '.join(map(est, self.estimators))}}} x λ_I ∈ {{{gains(self.integral_gains)}}}; "
            f"ZD: {{{', '.join(self.reference_holds)}}} x estimator {{{'; '.join(map(est, self.zd_estimators))}}} "
            f"x λ_I ∈ {{{gains(self.zd_integral_gains)}}}{time} ({self.runs} runs per task)"
        )


_GAINS = (0.0, 500.0, 2000.0, 5000.0)
_HOLDS = ("feedforward", "feedforward-mean", "feedforward-decay")
_MEAN_HOLDS = ("feedforward-mean", "feedforward-decay")
_ZD_HOLDS = ("feedforward", "feedforward-mean")
_EPSILONS = (2e-7, 3e-7, 5e-7, 7e-7, 1e-6, 1.5e-6, 2.5e-6, 5e-6)
_FEW_EPSILONS = (3e-7, 5e-7, 7e-7, 1e-6, 2.5e-6, 5e-6)
_ESTIMATORS = (_NONE, _KALMAN, _KALMAN_BIAS)
#: The grid of ``etzd pareto --condition`` (both tasks; the five conditions of
#: :data:`STUDY_CONDITIONS`: 1112 runs; with the two MuJoCo variants 1144).
FULL_GRIDS = {
    "noisy": Grid(_FEW_EPSILONS, _MEAN_HOLDS, _ESTIMATORS, _GAINS, _ESTIMATORS, _GAINS, zd_holds=_ZD_HOLDS),
    "mujoco": Grid(
        (3e-6, 6e-6),
        _MEAN_HOLDS,
        (_NONE, _STARTUP_FAST),
        (500.0, 2000.0),
        (_NONE,),
        _GAINS,
        zd_holds=_ZD_HOLDS,
        min_intervals=(1, 4),
    ),
    "calibration": Grid(
        _EPSILONS, _HOLDS, (_NONE,), _GAINS, (_NONE,), _GAINS, zd_holds=_ZD_HOLDS, min_intervals=(1, 8)
    ),
    "channel": Grid(
        _FEW_EPSILONS, _MEAN_HOLDS, (_NONE, _KALMAN_BIAS), _GAINS, (_NONE, _KALMAN_BIAS), _GAINS, zd_holds=_ZD_HOLDS
    ),
    "all": Grid(
        (3e-6, 1e-5),
        _MEAN_HOLDS,
        (_STARTUP_FAST,),
        (500.0, 2000.0, 5000.0),
        (_NONE, _STARTUP_FAST),
        (0.0, 2000.0, 5000.0),
        zd_holds=_ZD_HOLDS,
        min_intervals=(2, 4),
    ),
    "noisy-mujoco": Grid(
        (3e-6, 6e-6),
        ("feedforward-mean",),
        (_STARTUP,),
        (2000.0, 5000.0),
        (_NONE, _STARTUP),
        (2000.0, 5000.0),
        zd_holds=("feedforward-mean",),
        min_intervals=(4,),
    ),
    "channel-mujoco": Grid(
        (2e-6, 3e-6, 6e-6),
        ("feedforward-mean",),
        (_STARTUP_FAST,),
        (2000.0, 5000.0),
        (_NONE,),
        (2000.0, 5000.0),
        zd_holds=("feedforward-mean",),
        min_intervals=(4,),
    ),
}
#: The reduced grid of the registered experiment (``etzd reproduce``): 56 runs, 3.4 s of CPU time.
REPRODUCE_GRIDS = {
    "noisy": Grid(
        (7e-7, 1e-6),
        ("feedforward-decay",),
        (_KALMAN_BIAS,),
        (0.0,),
        (_KALMAN_BIAS,),
        (0.0, 2000.0),
        zd_holds=("feedforward-mean",),
    ),
    "mujoco": Grid(
        (3e-6, 6e-6),
        ("feedforward-mean",),
        (_STARTUP_FAST,),
        (500.0, 2000.0),
        (_NONE,),
        (5000.0,),
        duration=2.0,
        zd_holds=_ZD_HOLDS,
        min_intervals=(4,),
    ),
    "calibration": Grid(
        (7e-7, 1.5e-6),
        ("feedforward-decay",),
        (_NONE,),
        (2000.0, 5000.0),
        (_NONE,),
        (2000.0, 5000.0),
        zd_holds=_ZD_HOLDS,
    ),
    "channel": Grid(
        (2e-7, 1e-6),
        ("feedforward-decay",),
        (_KALMAN_BIAS,),
        (0.0,),
        (_NONE,),
        (0.0, 2000.0),
        zd_holds=("feedforward-mean",),
    ),
    "all": Grid(
        (3e-6, 1e-5),
        ("feedforward-mean",),
        (_STARTUP_FAST,),
        (500.0, 2000.0),
        (_NONE, _STARTUP_FAST),
        (5000.0,),
        duration=2.0,
        zd_holds=("feedforward-mean",),
        min_intervals=(4,),
    ),
}
