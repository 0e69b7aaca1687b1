"""Compiled kernels loaded in this process before a local pool forks, so that its workers inherit them.

A worker forked from a process that has compiled (or loaded from numba's disk cache) the kernels of
a run starts computing at once; a worker forked before compiles or loads every kernel itself, once
per pool and per worker (about 0.9 s CPU a worker warm, the whole compile cold).  :func:`warm_up`
simulates, in this process, a few samples of one run of each kind a batch holds that this process
has not run yet: the kinds are the fields that choose compiled code (:func:`kernel_kind`), so a
batch of a thousand runs of three kinds costs three runs of four samples.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from ..config import RunConfig

__all__ = ["WARM_SAMPLES", "kernel_kind", "warm_up"]

#: Samples of a warm-up run after the channel's delay: enough for every stage of the loop to run once
#: after the first sample.
WARM_SAMPLES = 4


def kernel_kind(spec: RunConfig) -> tuple:
    """The fields of ``spec`` that choose which compiled kernels a run uses.

    The controller (its trigger), the hold and its channel, the plant, the estimator, the
    discretisation and whether the measurement is noisy; two runs of one kind differ only in numbers
    the kernels take as arguments.

    Parameters
    ----------
    spec : RunConfig
        A run.

    Returns
    -------
    tuple
        Hashable; equal for runs of one kind.
    """
    sensor = spec.sensor
    return (
        spec.controller,
        spec.actuator,
        spec.delay > 0,
        spec.loss > 0.0,
        spec.plant,
        spec.estimator,
        spec.discretisation,
        spec.trigger_input,
        spec.integral_gain > 0.0,
        None if sensor is None else (sensor.twist, sensor.leg_noise),
    )


def warm_up(specs: Sequence[RunConfig], warm: set) -> int:
    """Simulate :data:`WARM_SAMPLES` samples (after the delay) of one run of each kind in ``specs`` not yet in ``warm``.

    A warm-up run that fails (a path that leaves the workspace, ...) is ignored: the run itself
    reports it.

    Parameters
    ----------
    specs : sequence of RunConfig
        The batch about to be computed.
    warm : set
        The kinds already run in this process; updated in place.

    Returns
    -------
    int
        How many kinds were added to ``warm``.
    """
    added = 0
    for spec in specs:
        kind = kernel_kind(spec)
        if kind in warm:
            continue
        warm.add(kind)
        added += 1
        try:
            replace(spec, duration=(WARM_SAMPLES + spec.delay) * spec.tau).run()
        except Exception:  # an optimisation only: the run itself reports its own failure
            pass
    return added
