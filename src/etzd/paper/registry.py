"""The experiment registry: each of the paper's figures and tables is one small function registered
under its name (``fig3`` ... ``fig12``, ``table2``, ``table-ellipse``, ``models``), with the section
it reproduces, the runs whose arrays it plots, and how it renders its own section of ``report.md``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import EtzdError

if TYPE_CHECKING:  # annotations only
    from ..config import RunConfig
    from .context import Context

__all__ = ["Experiment", "EXPERIMENTS", "experiment", "names", "get"]


@dataclass(frozen=True)
class Experiment:
    """A registered experiment.

    ``func(ctx) -> summary`` computes and writes it; ``traces(ctx)`` names the runs whose per-sample
    arrays it plots (computed first, so that no sweep simulates them twice); ``kinds(ctx)``, if any,
    gives runs of the kinds of compiled code it computes, so that a reproduction compiles the slow ones
    while earlier experiments run (:meth:`etzd.batch.Runner.compile_ahead`); ``render(summary) -> str``
    is its section of ``report.md``; ``preamble(summaries) -> str``, if any, goes before all sections.

    Parameters
    ----------
    name : str
        The experiment's name (``fig5``, ``table2``, ...).
    section : str
        The paper's section it reproduces (``§3.1``), or ``Beyond the paper``.
    description : str
        One line.
    func : callable
        ``func(ctx) -> summary``.
    render : callable
        ``render(summary) -> str``.
    traces : callable, optional
        ``traces(ctx) -> list of RunConfig``.
    preamble : callable, optional
        ``preamble(summaries) -> str``.
    kinds : callable, optional
        ``kinds(ctx) -> list of RunConfig``: one run (or more) of each kind of compiled code it computes.
    """

    name: str
    section: str
    description: str
    func: Callable[[Context], dict]
    render: Callable[[dict], str]
    traces: Callable[[Context], list[RunConfig]] | None = None
    preamble: Callable[[dict[str, dict]], str] | None = None
    kinds: Callable[[Context], list[RunConfig]] | None = None


EXPERIMENTS: dict[str, Experiment] = {}


def experiment(name: str, section: str, description: str, render: Callable[[dict], str], **extra: Any) -> Callable:
    """Register ``func`` as the experiment ``name`` reproducing paper ``section`` (``extra``: ``traces``,
    ``preamble``, ``kinds``; see :class:`Experiment`)."""

    def register(func: Callable[[Context], dict]) -> Callable[[Context], dict]:
        EXPERIMENTS[name] = Experiment(name, section, description, func, render, **extra)
        return func

    return register


def names() -> list[str]:
    """Registered experiment names, in the paper's order.

    Returns
    -------
    list of str
    """
    return list(EXPERIMENTS)


def get(name: str) -> Experiment:
    """The registered experiment ``name``.

    Parameters
    ----------
    name : str
        A name of :data:`EXPERIMENTS`.

    Returns
    -------
    Experiment

    Raises
    ------
    EtzdError
        For an unknown name (listing the known ones).
    """
    try:
        return EXPERIMENTS[name]
    except KeyError:
        raise EtzdError(f"unknown experiment {name!r} (known: {', '.join(EXPERIMENTS)})") from None
