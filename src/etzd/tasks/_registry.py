"""The registry of tasks by name, and the lookup that builds a registered task."""

from __future__ import annotations

import inspect
from collections.abc import Callable

from ..errors import EtzdError, TaskError
from ..registry import Registry
from ._analytic import ellipse, rhomboid
from ._task import Task

#: The paper's tasks (§3), by name: each entry builds the task with its default parameters.  A task
#: registered here (``TASKS.add("mine", factory)``) is run, swept and reproduced by name like these.
TASKS: Registry[Callable[[], Task]] = Registry("task", TaskError)
TASKS.add("ellipse", ellipse, "two circulations of an ellipse with a rolling, pitching, yawing platform")
TASKS.add("rhomboid", rhomboid, "two circulations of a rhomboid, quintic rest-to-rest edges")


def names() -> list[str]:
    """Names of the registered tasks, sorted.

    Returns
    -------
    list of str
    """
    return sorted(TASKS)


def get(name: str, **options) -> Task:
    """The registered task ``name``, its factory called with ``options`` (its defaults without).

    Parameters
    ----------
    name : str
        A name of :data:`TASKS`.
    **options
        Keyword arguments of the task's factory (``period``, ``a``, ... for the ellipse).

    Returns
    -------
    Task

    Raises
    ------
    TaskError
        ``name`` is not registered (the message lists the known names), an option is not one of
        its factory's parameters, or its factory raised or returned something other than a
        :class:`Task` (one line naming the task).
    """
    factory = TASKS.get(name)
    if options:
        _check_task_options(name, factory, options)
    try:
        task = factory(**options)
    except EtzdError:
        raise
    except Exception as exc:  # a user's factory: its failure is named, not shown as a traceback
        reason = (str(exc).splitlines() or [""])[0][:200]
        raise TaskError(f"task {name!r}: its factory raised {type(exc).__name__}: {reason}") from exc
    if not isinstance(task, Task):
        raise TaskError(f"task {name!r}: its factory returned a {type(task).__name__}, not a Task")
    return task


def _check_task_options(name: str, factory, options: dict) -> None:
    try:
        parameters = inspect.signature(factory).parameters
    except (TypeError, ValueError):
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in parameters.values()):
        return
    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    accepted = [n for n, p in parameters.items() if p.kind in kinds]
    for option in options:
        if option not in accepted:
            takes = ", ".join(accepted) or "no options"
            raise TaskError(f"task {name!r} takes no option {option!r} (it takes: {takes})")
