"""What a simulation needs before it runs, shared by the sampled loop (:func:`etzd.simulate`) and
the continuous-time one (:func:`etzd.simulate_continuous`): the task resolved and sampled at the
control instants (kept for the pure built-in tasks), the workspace check of its path (skipped for a
path already checked), the initial pose validated and the zero noise of a noise-free run."""

from __future__ import annotations

import numpy as np

from . import tasks
from ._core import layout as L
from .errors import EtzdError, SingularityError, TaskError, UnreachablePoseError
from .geometry import StewartPlatform
from .kinematics import as_batch, check_path

__all__ = ["sample_task", "task_arrays", "no_noise", "initial_pose_of", "resolve_task"]


# The samples of the last few paths of built-in analytic tasks, read-only, by the parameters their
# functions are pure in (``samples_key``, set by etzd.tasks), the period and the count: a fresh task
# object of the same path (a user's loop, a sweep) is not sampled again.  Other tasks are sampled at
# every call (their functions may read changing state).
_samples: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
_SAMPLES_KEPT = 8
_SAMPLES_MAX_ROWS = 200_000  # rows of one kept path (19 MB for pose and twist)


def _samples_key(task, tau: float, n: int) -> tuple | None:
    if type(task) is not tasks.Task or n > _SAMPLES_MAX_ROWS or task.t_end is not None:
        return None
    pose_key = getattr(task.pose_fn, "samples_key", None)
    twist_key = getattr(task.twist_fn, "samples_key", None)
    if pose_key is None or twist_key is None:
        return None
    return (pose_key, twist_key, tau.hex(), n)


def sample_task(task, tau: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    key = _samples_key(task, tau, n)
    if key is not None and key in _samples:
        _samples[key] = _samples.pop(key)  # most recently used last
        return _samples[key]
    t = np.arange(n) * tau
    pose_d, twist_d = task.sample(t)
    pose_d = np.ascontiguousarray(pose_d, dtype=float)
    twist_d = np.ascontiguousarray(twist_d, dtype=float)
    pose_d.setflags(write=False)
    twist_d.setflags(write=False)
    if key is not None:
        # kept arrays own their data: read-only, nothing else can change them (what the
        # feedforward hold's cache of the path's leg rates relies on)
        pose_d, twist_d = (a if a.base is None else a.copy() for a in (pose_d, twist_d))
        pose_d.setflags(write=False)
        twist_d.setflags(write=False)
        if len(_samples) >= _SAMPLES_KEPT:
            _samples.pop(next(iter(_samples)))
        _samples[key] = (pose_d, twist_d)
    return pose_d, twist_d


# The workspace check of a path is a pure function of its samples and the platform: the samples of
# the last few checked paths are kept, and a path equal to one of them (a sweep, or a fresh task
# object of the same path) is not checked again.  The samples are taken anew at every call (or kept,
# for the pure built-in tasks, above), so a task whose functions read changing state is never run on
# a stale path, nor left unchecked.
_checked: list[tuple] = []


def _already_checked(platform: StewartPlatform, pose_d: np.ndarray, twist_d: np.ndarray, tau: float) -> bool:
    probe = slice(None, None, 997)
    for entry in _checked:
        model, limit, step, poses, twists = entry
        if step != tau or limit != platform.max_condition or not np.array_equal(model, platform.model):
            continue
        if poses is pose_d and twists is twist_d:  # kept samples (sample_task): the same path
            return True
        if (
            poses.shape == pose_d.shape
            and np.array_equal(poses[probe], pose_d[probe])
            and np.array_equal(poses, pose_d)
            and np.array_equal(twists, twist_d)
        ):
            return True
    return False


def task_arrays(platform: StewartPlatform, task, tau: float, n: int, check: bool):
    """Sample the task at ``t_k``; check it against the platform unless this very path was checked."""
    pose_d, twist_d = sample_task(task, tau, n)
    if check and not _already_checked(platform, pose_d, twist_d, tau):
        check_path(platform, pose_d, twist_d, np.arange(n) * tau, what=f"task {task.name!r}")
        if len(_checked) >= 8:
            _checked.pop(0)
        _checked.append((platform.model, platform.max_condition, tau, pose_d, twist_d))
    return pose_d, twist_d


def no_noise(n: int, _cache: dict = {}) -> np.ndarray:  # noqa: B006 - a deliberate per-process cache
    """A read-only (n, NOISE_SIZE) array of zeros, shared by the noise-free runs of one length."""
    zeros = _cache.get(n)
    if zeros is None:
        _cache.clear()
        zeros = _cache[n] = np.zeros((n, L.NOISE_SIZE))
        zeros.setflags(write=False)
    return zeros


def initial_pose_of(platform: StewartPlatform, initial_pose) -> np.ndarray:
    if initial_pose is None:
        return np.zeros(6)
    flat, batch = as_batch(initial_pose, 6, "initial_pose")
    if batch != ():
        raise EtzdError(f"initial_pose: expected shape (6,), got {batch + (6,)}")
    pose0 = flat[0].copy()
    try:
        platform.check_pose(pose0)
    except (UnreachablePoseError, SingularityError) as exc:
        raise type(exc)(f"initial_pose: {exc}") from None
    return pose0


def resolve_task(task):
    if isinstance(task, str):
        return tasks.get(task)
    if not hasattr(task, "sample") or not hasattr(task, "name"):
        raise TaskError(f"task: expected an etzd task or a task name, got {task!r}")
    return task
