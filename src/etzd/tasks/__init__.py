"""Desired trajectories ("tasks"): pose ``r_d(t)`` and its analytic rate ``r_d_dot(t)``.

A :class:`Task` maps times ``t`` (s, shape ``(...)``) to poses
``[x, y, z, phi, theta, psi]`` (m, rad) of shape ``(..., 6)`` relative to the
home pose, and to their time derivatives (m/s, rad/s).  The simulator calls
:meth:`Task.sample` once with every sample time ``t_k = k tau``.

The paper (§3) shows an ellipse and a rhomboid but gives no equations; the
equations here are the project's, fixed in docs/design.md ("The two tasks").  Both
tasks make two circulations of period ``P = T / 2 = 4 s`` in the paper's
``T = 8 s`` and start at pose 0 at ``t = 0``.

Tasks are built by :func:`ellipse`, :func:`rhomboid`, :func:`from_function`
and :func:`from_csv`, or by name from the registry :data:`TASKS` via
:func:`get`.

The modules behind this package: ``_task`` (the :class:`Task` object and its checks), ``_analytic``
(the ellipse and the rhomboid), ``_function`` (a user's callables), ``_csv`` (the CSV file's parser
and spline) and ``_registry`` (:data:`TASKS`, :func:`names`, :func:`get`).
"""

from __future__ import annotations

from .._validate import POSE_COLUMNS
from ._analytic import MIN_PERIOD as MIN_PERIOD
from ._analytic import ellipse, rhomboid
from ._csv import MAX_TASK_FILE_BYTES as MAX_TASK_FILE_BYTES
from ._csv import MAX_TASK_ROWS as MAX_TASK_ROWS
from ._csv import MIN_TIME_STEP as MIN_TIME_STEP
from ._csv import TASK_ROWS_ENV as TASK_ROWS_ENV
from ._csv import from_csv
from ._function import _UserFunction, from_function
from ._registry import TASKS, get, names
from ._task import Task

__all__ = [
    "POSE_COLUMNS",
    "TASKS",
    "Task",
    "ellipse",
    "rhomboid",
    "from_function",
    "from_csv",
    "names",
    "get",
]

# POSE_COLUMNS, the names of the six pose components in order (also the CSV columns after ``t``), is defined
# with their limits in the validation layer and re-exported here.

# Pickles name a class by its module: these classes are named here, where they are imported from.
Task.__module__ = _UserFunction.__module__ = __name__
