"""Plug-ins: modules that register a user's trigger, controller, hold, plant or task by name.

A plug-in is an importable module whose import registers its entries (``etzd.CONTROLLERS.add``,
``etzd.ACTUATORS.add``, ``etzd.PLANTS.add``, ``etzd.tasks.TASKS.add``, ...).  Three ways load one:

* ``etzd --plugin pkg.module`` (repeatable, before or after the command's name);
* the environment variable ``PLUGIN_ENV`` (``ETZD_PLUGINS=pkg.a,pkg.b``);
* an installed distribution's entry point in the group ``ENTRY_POINT_GROUP`` (``etzd.plugins``),
  whose value names a module (``mine = "pkg.module"``) or a function of no arguments that registers
  (``mine = "pkg.module:register"``).

Every batch worker (the local process pool, a Dask worker on any machine) imports the same plug-ins
before its first run (``etzd.batch.worker.run_chunk`` is handed ``loaded()``), so a plug-in
must be importable there too.  Importing a plug-in twice in one process does nothing the second time.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Iterable, Mapping

from .errors import EtzdError

__all__ = ["PLUGIN_ENV", "ENTRY_POINT_GROUP", "load_plugins", "import_plugins", "loaded", "parse_plugins"]

#: Environment variable holding a comma list of plug-in modules to import.
PLUGIN_ENV = "ETZD_PLUGINS"
#: Entry-point group of installed plug-ins.
ENTRY_POINT_GROUP = "etzd.plugins"

_loaded: dict[str, None] = {}  # plug-in targets imported in this process, in order ("pkg.mod" or "pkg.mod:fn")


def parse_plugins(text: str, where: str = PLUGIN_ENV) -> list[str]:
    """The plug-in names of a comma list (blank entries skipped); each ``pkg.module`` or ``pkg.module:function``."""
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    for name in names:
        module, _, function = name.partition(":")
        if not all(part.isidentifier() for part in module.split(".")) or (function and not function.isidentifier()):
            raise EtzdError(f"{where}: {name!r} is not a module path (pkg.module or pkg.module:function)")
    return names


def _import_one(target: str, where: str) -> None:
    if target in _loaded:
        return
    module_name, _, function = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise EtzdError(f"{where}: cannot import plug-in {module_name!r}: {exc}") from None
    except EtzdError as exc:
        raise EtzdError(f"{where}: plug-in {module_name!r} failed: {exc}") from None
    if function:
        register = getattr(module, function, None)
        if not callable(register):
            raise EtzdError(f"{where}: plug-in module {module_name!r} has no function {function!r}")
        try:
            register()
        except EtzdError as exc:
            raise EtzdError(f"{where}: plug-in {target!r} failed: {exc}") from None
    _loaded[target] = None


def import_plugins(targets: Iterable[str], where: str = "--plugin") -> None:
    """Import each plug-in target (``pkg.module`` or ``pkg.module:function``) once per process."""
    for target in targets:
        _import_one(target, where)


def _entry_points() -> list[tuple[str, str]]:
    from importlib.metadata import entry_points

    return [(ep.name, ep.value.replace(" ", "")) for ep in entry_points(group=ENTRY_POINT_GROUP)]


def load_plugins(
    names: Iterable[str] = (), environ: Mapping[str, str] | None = None, entry_points: bool = True
) -> list[str]:
    """Import the installed entry points, then ``$ETZD_PLUGINS``, then ``names``; returns :func:`loaded`.

    Raises
    ------
    EtzdError
        A plug-in that cannot be imported or whose registration fails (one line naming it and where
        it was named: the flag, the variable or the entry point).
    """
    if entry_points:
        for name, target in _entry_points():
            _import_one(target, f"entry point {name!r} of {ENTRY_POINT_GROUP}")
    environ = os.environ if environ is None else environ
    import_plugins(parse_plugins(environ.get(PLUGIN_ENV, "")), PLUGIN_ENV)
    import_plugins(parse_plugins(",".join(names), "--plugin"), "--plugin")
    return loaded()


def loaded() -> list[str]:
    """The plug-in targets imported in this process, in order (what batch workers import)."""
    return list(_loaded)
