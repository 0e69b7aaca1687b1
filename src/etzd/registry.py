"""One small registry class behind tasks, controllers (the rules), actuators, plants and estimators.

The CLI's ``choices``, ``etzd tasks`` and the report's lists come from these registries, never
from a hand-typed list; a user's own entry registered here is swept and reproduced like the
built-ins.  An entry may be an import path, ``"pkg.module:object"``, imported when first looked up:
such a registration is replayed in every batch worker (a spawned process, a Dask worker on another
machine; :func:`path_registrations`), where an object registered at run time would be unknown.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Callable, Iterable, Iterator
from typing import Generic, TypeVar

from .errors import EtzdError

__all__ = ["Registry", "path_registrations", "replay_registrations"]

T = TypeVar("T")

_PATH = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*:[A-Za-z_][\w]*(\.[A-Za-z_][\w]*)*$")
_REGISTRIES: dict[str, Registry] = {}  # every registry by its kind, for the workers' replay


class _Path:
    """An entry given as ``"pkg.module:object"``: imported at the first lookup."""

    def __init__(self, path: str) -> None:
        self.path = path

    def resolve(self, kind: str, name: str, error: type[EtzdError]):
        module, _, attribute = self.path.partition(":")
        try:
            value = importlib.import_module(module)
        except ImportError as exc:
            raise error(f"{kind} {name!r}: cannot import {module!r} ({exc})") from None
        for part in attribute.split("."):
            try:
                value = getattr(value, part)
            except AttributeError:
                raise error(f"{kind} {name!r}: {module!r} has no {attribute!r}") from None
        return value


class Registry(Generic[T]):
    """Named entries of one kind, in registration order.

    Parameters
    ----------
    kind : str
        What the entries are ("task", "plant", ...), for error messages.
    error : type of EtzdError
        Raised (one line, listing the known names) for an unknown name.
    """

    def __init__(self, kind: str, error: type[EtzdError] = EtzdError) -> None:
        self.kind = kind
        self.error = error
        self._entries: dict[str, T] = {}
        self._descriptions: dict[str, str] = {}
        self._paths: dict[str, str] = {}  # names registered by import path, with the path
        _REGISTRIES.setdefault(kind, self)

    def add(self, name: str, entry: T, description: str | None = None, replace: bool = False) -> T:
        """Register ``entry`` under ``name``.

        Parameters
        ----------
        name : str
            Non-empty, without surrounding spaces.
        entry : object or str
            What the name stands for (a factory, a class, a plant, ...), or its import path
            ``"pkg.module:object"``, imported at the first lookup (and in every batch worker).
        description : str, optional
            One line; ``entry.description`` when omitted (for an import path: the path).
        replace : bool
            Replace an entry of the same name instead of refusing.

        Returns
        -------
        object
            ``entry``.

        Raises
        ------
        EtzdError
            For a bad name, or a name already registered without ``replace``.
        """
        if not isinstance(name, str) or not name.strip() or name != name.strip():
            raise EtzdError(f"{self.kind} name: expected a non-empty name without surrounding spaces, got {name!r}")
        if name in self._entries and not replace:
            raise EtzdError(f"{self.kind} {name!r} is already registered (pass replace=True to replace it)")
        self._paths.pop(name, None)
        if isinstance(entry, str):
            if not _PATH.match(entry):
                raise EtzdError(f"{self.kind} {name!r}: {entry!r} is not an import path (pkg.module:object)")
            self._paths[name] = entry
            self._entries[name] = _Path(entry)  # type: ignore[assignment]
            self._descriptions[name] = description if description is not None else entry
            return entry  # type: ignore[return-value]
        self._entries[name] = entry
        self._descriptions[name] = description if description is not None else getattr(entry, "description", "")
        return entry

    def remove(self, name: str) -> None:
        """Unregister ``name``.

        Parameters
        ----------
        name : str
            A registered name.

        Raises
        ------
        EtzdError
            (the registry's error class) For an unknown name.
        """
        if name not in self._entries:
            self.get(name)  # raises, listing the known names
        del self._entries[name]
        del self._descriptions[name]
        self._paths.pop(name, None)

    def paths(self) -> dict[str, str]:
        """The names registered by import path, with their paths.

        Returns
        -------
        dict of str to str
        """
        return dict(self._paths)

    def register(self, name: str, description: str | None = None, replace: bool = False) -> Callable[[T], T]:
        """Decorator form of :meth:`add`.

        Parameters
        ----------
        name : str
            The name to register the decorated object under.
        description : str, optional
            One line.
        replace : bool
            Replace an entry of the same name.

        Returns
        -------
        callable
            The decorator; it returns the object it registers.
        """

        def wrap(entry: T) -> T:
            return self.add(name, entry, description, replace)

        return wrap

    def get(self, name: str) -> T:
        try:
            entry = self._entries[name]
        except (KeyError, TypeError):
            raise self.error(f"unknown {self.kind} {name!r} (known: {', '.join(self._entries)})") from None
        if isinstance(entry, _Path):
            entry = entry.resolve(self.kind, name, self.error)
            self._entries[name] = entry  # imported once; paths() still names it for the workers
            if self._descriptions[name] == self._paths[name]:
                self._descriptions[name] = getattr(entry, "description", "") or self._paths[name]
        return entry

    __getitem__ = get

    def description(self, name: str) -> str:
        self.get(name)
        return self._descriptions[name]

    def canonical(self, name: str) -> str:
        """The registered spelling of ``name``, matched case-insensitively when not exact.

        Parameters
        ----------
        name : str
            A name, in any case.

        Returns
        -------
        str

        Raises
        ------
        EtzdError
            (the registry's error class) For an unknown name.
        """
        if name in self._entries:
            return name
        folded = [n for n in self._entries if isinstance(name, str) and n.lower() == name.lower()]
        if len(folded) == 1:
            return folded[0]
        self.get(name)  # raises
        return name

    def names(self) -> list[str]:
        """The registered names, in registration order.

        Returns
        -------
        list of str
        """
        return list(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self._entries)})"


def path_registrations() -> tuple[tuple[str, str, str], ...]:
    """Every entry registered by import path in this process: ``(kind, name, path)`` triples.

    Returns
    -------
    tuple
        What a batch worker replays (:func:`replay_registrations`) before its first run.
    """
    return tuple((kind, name, path) for kind, reg in _REGISTRIES.items() for name, path in reg.paths().items())


def replay_registrations(registrations: Iterable[tuple[str, str, str]]) -> None:
    """Register ``(kind, name, path)`` triples (:func:`path_registrations` of another process) here.

    Parameters
    ----------
    registrations : iterable of (str, str, str)

    Raises
    ------
    EtzdError
        A kind no registry of this process has.
    """
    for kind, name, path in registrations:
        registry = _REGISTRIES.get(kind)
        if registry is None:
            raise EtzdError(f"registration of {kind} {name!r}: no {kind} registry in this process")
        if registry.paths().get(name) != path:
            registry.add(name, path, replace=True)
