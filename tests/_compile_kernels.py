"""Compile one share of etzd's numba kernels into numba's disk cache: ``python _compile_kernels.py SHARE``.

With ``pytest -n N`` every worker would otherwise compile, into an empty cache, each kernel its tests
need, the same kernels once per worker. ``conftest.py`` runs the :data:`SHARES` at once, one process
each, before pytest-xdist starts its workers, and the workers then load the kernels from the cache.
A kernel left out here is compiled by the first test that needs it, as without this script.

The kernels with a declared signature are compiled for that signature (what every run calls); the
kernels numba types from their arguments, by a few samples of one run of each plant. The two shares
hold disjoint kernels: the continuous-time integration's (about half the compile) and the rest.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys

#: modules of ``etzd._core`` whose kernels make up the first share; every other module, the second
CONTINUOUS_MODULES = ("events", "ivp")
#: a few samples of a run on each of these plants (the rk45 plant's kernel is declared, in the first share)
SAMPLED_PLANTS = ("legs", "pose", "mujoco")


def declared_kernels(continuous: bool) -> list:
    """The kernels of ``etzd._core`` compiled on first use for a declared signature, of one share."""
    from numba.core.registry import CPUDispatcher

    import etzd._core

    kernels = []
    for module_info in pkgutil.iter_modules(etzd._core.__path__):
        if (module_info.name in CONTINUOUS_MODULES) != continuous:
            continue
        module = importlib.import_module(f"etzd._core.{module_info.name}")
        for value in vars(module).values():
            if isinstance(value, CPUDispatcher) and getattr(value, "etzd_signature", None) is not None:
                kernels.append(value)
    return kernels


def compile_share(share: int) -> int:
    """Compile (or load from the cache) the kernels of ``share`` (0: continuous-time, 1: the rest); return how many."""
    from etzd import RunConfig
    from etzd._core.jit import ensure_compiled

    kernels = declared_kernels(continuous=share == 0)
    for kernel in kernels:
        ensure_compiled(kernel)
    if share == 1:
        for plant in SAMPLED_PLANTS:
            if plant == "mujoco" and importlib.util.find_spec("mujoco") is None:
                continue
            RunConfig("rhomboid", "etzd", 50.0, 15.0, plant=plant, duration=0.01).run()
    return len(kernels)


SHARES = (0, 1)

if __name__ == "__main__":
    print(compile_share(int(sys.argv[1])))
