"""A rule's options and its factory's parameters: what :class:`etzd.RunConfig` checks them against.

Part of :mod:`etzd.config` (which re-exports :func:`factory_parameters` and :func:`takes_gamma`).
"""

from __future__ import annotations

import inspect
import weakref
from typing import Any

from ._validate import real_number
from .controllers import CONTROLLERS
from .errors import EtzdError
from .sensors import Sensor

__all__ = ["factory_parameters", "takes_gamma"]


# A factory's signature, read once per factory object: every configuration checks its options
# against it, thousands of times in a study.  A factory that is not weakly referable is read every time.
_signatures: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _signature(factory) -> inspect.Signature | None:
    """``inspect.signature(factory)``, or None when it cannot be read."""
    try:
        return _signatures[factory]
    except (KeyError, TypeError):
        pass
    try:
        signature = inspect.signature(factory)
    except (TypeError, ValueError):
        signature = None
    try:
        _signatures[factory] = signature
    except TypeError:  # not weakly referable or not hashable
        pass
    return signature


def _accepts(factory, parameter: str) -> bool:
    signature = _signature(factory)
    return True if signature is None else parameter in signature.parameters


def _options(value: Any, what: str = "options", reserved: tuple = ("lam", "gamma")) -> tuple:
    """A rule's (or a task's) options as sorted ``(name, float)`` pairs, from a mapping or pairs."""
    if isinstance(value, dict):
        pairs = list(value.items())
    elif isinstance(value, (tuple, list)) and all(isinstance(p, (tuple, list)) and len(p) == 2 for p in value):
        pairs = [tuple(p) for p in value]
    else:
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
        raise EtzdError(f"{what}: expected a mapping or (name, value) pairs, such as {{'epsilon': 1e-6}}, got {shown}")
    names = [str(name) for name, _ in pairs]
    if len(set(names)) != len(names):
        raise EtzdError(f"{what}: {next(n for n in names if names.count(n) > 1)!r} is given twice")
    for name in names:
        if name in reserved:
            raise EtzdError(f"{what}: {name!r} is a field of its own, not an option")
    return tuple(sorted((name, real_number(name, v)) for name, (_, v) in zip(names, pairs, strict=True)))


def takes_gamma(controller: str) -> bool:
    """Whether a registered controller's factory takes ``gamma`` (ETZD's trigger parameter).

    Parameters
    ----------
    controller : str
        A registered name, in any case.

    Returns
    -------
    bool
    """
    return _accepts(CONTROLLERS.get(CONTROLLERS.canonical(str(controller))), "gamma")


def factory_parameters(factory) -> dict[str, Any] | None:
    """The keyword parameters of a controller factory after ``lam``, with their defaults.

    Required parameters map to :data:`inspect.Parameter.empty`; None when the signature cannot be
    read or takes ``**kwargs`` (then any option is passed on unchecked).
    """
    signature = _signature(factory)
    if signature is None:
        return None
    parameters = list(signature.parameters.values())[1:]
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters):
        return None
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return {p.name: p.default for p in parameters if p.kind in kinds}


def _check_options(controller: str, factory, options: dict) -> None:
    """Every option a parameter of the controller's factory; every required parameter given."""
    accepted = factory_parameters(factory)
    if accepted is None:
        return
    for name in options:
        if name not in accepted or name == "gamma":
            takes = ", ".join(n for n in accepted if n != "gamma") or "no parameters"
            raise EtzdError(f"{name}: the {controller} controller takes no {name} (it takes: {takes})")
    for name, default in accepted.items():
        if default is inspect.Parameter.empty and name != "gamma" and name not in options:
            raise EtzdError(f"{name} is required for the {controller} controller")


def _sensor(value: Any) -> Sensor | None:
    if value is None or isinstance(value, Sensor):
        return value
    if isinstance(value, dict):
        return Sensor(**value)
    if isinstance(value, (tuple, list)) and 4 <= len(value) <= 6:
        return Sensor(*value)
    raise EtzdError(f"sensor: expected a Sensor, a dict of its fields or None, got {value!r}")
