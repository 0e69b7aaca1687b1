"""What a worker does: run configurations in, run records (and arrays, if asked) out.

The functions here run in whatever process the executor chose (this one, a local worker process,
a Dask worker on another machine); they read no store and write no file.
"""

from __future__ import annotations

import time

from ..config import RunConfig
from ..errors import EtzdError
from ..plugins import import_plugins
from ..registry import replay_registrations
from ..results import ARRAY_FIELDS, SimulationResult

__all__ = ["simulate_one", "run_record", "run_chunk"]


def simulate_one(config: RunConfig) -> SimulationResult:
    """Simulate one run; the only place a batch simulates."""
    return config.run()


def run_record(config: RunConfig, keep_trace: bool) -> tuple[dict, dict | None]:
    """``({"metrics", "error", "params"}, arrays or None)`` of one run; failures are recorded, not raised."""
    try:
        result = simulate_one(config)
    except EtzdError as exc:
        return {"metrics": None, "error": str(exc).splitlines()[0], "params": None}, None
    arrays = {name: getattr(result, name) for name in ARRAY_FIELDS} if keep_trace else None
    return {"metrics": result.metrics, "error": None, "params": result.params}, arrays


def run_chunk(
    items: list[tuple[dict, bool]],
    attempt: int | str = 0,
    plugins: tuple[str, ...] = (),
    registrations: tuple[tuple[str, str, str], ...] = (),
) -> list[tuple[dict, dict | None, float]]:
    """Worker entry point: ``(configuration dict, keep arrays)`` pairs in, ``(record, arrays, seconds)`` out.

    ``attempt`` is unused by the work; it makes every submission a new task for executors that name
    tasks by their arguments (Dask's ``pure=True``): ``etzd.batch.chunks.run_chunks`` passes its
    batch's own random token and the attempt, so that a batch never reuses the key of another's chunk
    (after Ctrl-C, a resumed batch would otherwise resubmit a key Dask is still releasing).
    ``plugins`` (:func:`etzd.plugins.loaded` of the client) are imported first, once per worker
    process, then the client's registrations by import path (:func:`etzd.registry.path_registrations`)
    are replayed, so that their names resolve here.
    """
    import_plugins(plugins, "a batch worker")
    replay_registrations(registrations)
    out = []
    for config, keep in items:
        start = time.perf_counter()
        record, arrays = run_record(RunConfig.from_dict(config), keep)
        out.append((record, arrays, time.perf_counter() - start))
    return out
