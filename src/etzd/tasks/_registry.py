"""The registry of tasks by name, and the lookup that builds a registered task."""

from __future__ import annotations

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


def get(name: str) -> Task:
    """The registered task ``name`` with its default parameters.

    Parameters
    ----------
    name : str
        A name of :data:`TASKS`.

    Returns
    -------
    Task

    Raises
    ------
    TaskError
        ``name`` is not registered (the message lists the known names), or its factory raised or
        returned something other than a :class:`Task` (one line naming the task).
    """
    factory = TASKS.get(name)
    try:
        task = factory()
    except EtzdError:
        raise
    except Exception as exc:  # a user's factory: its failure is named, not shown as a traceback
        reason = (str(exc).splitlines() or [""])[0][:200]
        raise TaskError(f"task {name!r}: its factory raised {type(exc).__name__}: {reason}") from exc
    if not isinstance(task, Task):
        raise TaskError(f"task {name!r}: its factory returned a {type(task).__name__}, not a Task")
    return task
