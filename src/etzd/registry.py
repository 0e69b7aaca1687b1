"""One small registry class behind tasks, triggers, controllers, actuators and plants.

The CLI's ``choices``, ``etzd tasks`` and the report's lists come from these registries, never
from a hand-typed list; a user's own entry registered here is swept and reproduced like the
built-ins.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

from .errors import EtzdError

__all__ = ["Registry"]

T = TypeVar("T")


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

    def add(self, name: str, entry: T, description: str | None = None, replace: bool = False) -> T:
        """Register ``entry`` under ``name``.

        Parameters
        ----------
        name : str
            Non-empty, without surrounding spaces.
        entry : object
            What the name stands for (a factory, a class, a plant, ...).
        description : str, optional
            One line; ``entry.description`` when omitted.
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
        self._entries[name] = entry
        self._descriptions[name] = description if description is not None else getattr(entry, "description", "")
        return entry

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
            return self._entries[name]
        except (KeyError, TypeError):
            raise self.error(f"unknown {self.kind} {name!r} (known: {', '.join(self._entries)})") from None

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
