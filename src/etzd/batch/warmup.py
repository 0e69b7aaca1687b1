"""Compiled kernels loaded in this process before a local pool forks, so that its workers inherit them.

A worker forked from a process that has compiled (or loaded from numba's disk cache) the kernels of
a run starts computing at once; a worker forked before compiles or loads every kernel itself, once
per pool and per worker (about 0.9 s CPU a worker warm, the whole compile cold).  :func:`warm_up`
simulates, in this process, a few samples of one run of each kind a batch holds that this process
has not run yet: the kinds are the fields that choose compiled code (:func:`kernel_kind`), so a
batch of a thousand runs of three kinds costs three runs of four samples.

The continuous-time kinds (:func:`compiles_apart`) compile for about twenty CPU seconds, far longer
than any other: in a batch that also holds runs of other kinds, :class:`CompileAside` compiles them
in a forked process into numba's disk cache while the pool computes the other runs, and this
process then loads them from the cache before the pool forks again for them.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Sequence
from dataclasses import replace

from .._core.jit import HAVE_NUMBA
from ..config import RunConfig
from .executor import _init_worker

__all__ = ["WARM_SAMPLES", "kernel_kind", "warm_up", "compiles_apart", "CompileAside"]

#: Plants integrated by the compiled Dormand-Prince of the continuous-time family within each period.
CONTINUOUS_FAMILY_PLANTS = ("pose-rk45",)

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


def compiles_apart(spec: RunConfig) -> bool:
    """Whether the kernels of ``spec``'s kind are the continuous-time family's.

    That is a run of :func:`etzd.simulate_continuous` (a ``discretisation`` other than
    ``"sampled"``) or on the per-period Dormand-Prince plant (``"pose-rk45"``): the step, the
    dense output, Brent's root finder and the segment loop compile for about twenty CPU seconds.
    """
    return spec.discretisation != "sampled" or spec.plant in CONTINUOUS_FAMILY_PLANTS


def _compile_into_cache(configs: list[dict]) -> None:
    warm_up([RunConfig.from_dict(c) for c in configs], set())


def _compile_aside(parent: int, configs: list[dict]) -> None:
    _init_worker(parent)  # as a pool's worker: Ctrl-C is the parent's to handle, and it ends with the parent
    _compile_into_cache(configs)


class CompileAside:
    """Warm runs of some kinds in a forked process, so that their kernels reach numba's disk cache.

    A context manager: the process starts on entry; :meth:`wait` waits for it (the body has then
    overlapped with the compilation); leaving the block early (an error, an interrupt) ends it.  The
    process ignores Ctrl-C and ends with this one, as a pool's worker does.
    Nothing starts when numba is missing or its JIT disabled (no disk cache to fill) or when the
    platform cannot fork (a spawned process would import and compile everything anew): the runs'
    kinds are then warmed in this process as any other, before the pool forks for them.

    Parameters
    ----------
    specs : sequence of RunConfig
        Runs of the kinds to compile (:func:`warm_up` runs a few samples of one run of each).
    """

    def __init__(self, specs: Sequence[RunConfig]) -> None:
        self._configs = [s.to_dict() for s in specs]
        self._process = None
        self._started = False

    @staticmethod
    def available() -> bool:
        """Whether a forked process can fill numba's disk cache here."""
        if not HAVE_NUMBA or "fork" not in multiprocessing.get_all_start_methods():
            return False
        import numba

        return not numba.config.DISABLE_JIT

    def __enter__(self) -> CompileAside:
        """Start the process (once: entering again, as a runner does with one started ahead, starts none)."""
        if self._configs and not self._started and self.available():
            self._started = True
            self._process = multiprocessing.get_context("fork").Process(
                target=_compile_aside, args=(os.getpid(), self._configs), name="etzd-compile", daemon=True
            )
            self._process.start()
        return self

    def wait(self) -> None:
        """Wait until the forked process has finished compiling (at once if none was started)."""
        if self._process is not None:
            self._process.join()
            self._process = None

    def __exit__(self, *exc) -> None:
        if self._process is not None:  # left before wait(): the compilation is no longer wanted
            self._process.terminate()
            self._process.join()
            self._process = None
