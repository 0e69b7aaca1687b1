"""Tests of etzd.tasks: the equations of docs/design.md, analytic twists, CSV and user tasks, validation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from etzd import tasks
from etzd.errors import TaskError

TASK_NAMES = tasks.names()
PERIOD = 4.0  # P = T / 2 for the registered tasks
# Edge/vertex boundaries of the rhomboid (every P/4 = 1 s), the circulation wrap at P, and half-steps.
BOUNDARIES = np.arange(0.0, 8.01, 0.5)


@pytest.fixture(params=TASK_NAMES)
def task(request) -> tasks.Task:
    return tasks.get(request.param)


def _ellipse_pose(t):
    s = 2 * np.pi * t / PERIOD
    return np.stack(
        [
            0.12 * (np.cos(s) - 1),
            0.08 * np.sin(s),
            0.02 * np.sin(s),
            0.05 * np.sin(s),
            0.03 * (1 - np.cos(s)),
            0.08 * np.sin(s),
        ],
        axis=-1,
    )


def _ellipse_twist(t):
    w = 2 * np.pi / PERIOD
    s = w * t
    return w * np.stack(
        [-0.12 * np.sin(s), 0.08 * np.cos(s), 0.02 * np.cos(s), 0.05 * np.cos(s), 0.03 * np.sin(s), 0.08 * np.cos(s)],
        axis=-1,
    )


# --- shared properties of every registered task --------------------------------------------------------------------


def test_registry_names_and_get():
    assert TASK_NAMES == ["ellipse", "rhomboid"] == sorted(tasks.TASKS)
    for name in TASK_NAMES:
        task = tasks.get(name)
        assert isinstance(task, tasks.Task)
        assert task.name == name
        assert task.duration == 8.0 and task.t_end is None
        assert "\n" not in task.description


def test_get_unknown_lists_known_names():
    with pytest.raises(TaskError, match=r"^unknown task 'nope' \(known: ellipse, rhomboid\)$"):
        tasks.get("nope")


def test_starts_at_pose_zero(task):
    pose, twist = task.sample(np.array([0.0]))
    assert np.array_equal(pose, np.zeros((1, 6)))
    w = 2 * np.pi / PERIOD
    expected = {
        "ellipse": [0, 0.08 * w, 0.02 * w, 0.05 * w, 0, 0.08 * w],
        "rhomboid": [0, 0, 0, 0.04 * w, 0.04 * 2 * w, 0.06 * w],
    }[task.name]
    np.testing.assert_allclose(twist[0], expected, rtol=1e-14, atol=1e-15)


def test_shapes(task):
    assert task.pose(1.3).shape == (6,)
    assert task.twist(1.3).shape == (6,)
    t = np.linspace(0, 8, 12).reshape(3, 4)
    assert task.pose(t).shape == (3, 4, 6)
    assert task.twist(t).shape == (3, 4, 6)
    pose, twist = task.sample(t.ravel())
    assert pose.shape == twist.shape == (12, 6)
    np.testing.assert_array_equal(pose, task.pose(t).reshape(12, 6))
    np.testing.assert_array_equal(twist, task.twist(t).reshape(12, 6))
    empty_pose, empty_twist = task.sample(np.array([]))
    assert empty_pose.shape == empty_twist.shape == (0, 6)


def test_twist_matches_central_differences(task):
    rng = np.random.default_rng(1)
    h = 1e-6
    t = np.concatenate([rng.uniform(h, 8.0, 400), BOUNDARIES[1:] - 2 * h, BOUNDARIES[1:] + 2 * h])
    numeric = (task.pose(t + h) - task.pose(t - h)) / (2 * h)
    # truncation h^2 |r'''| / 6 ~ 1e-12, rounding ~ 1e-16 * 0.2 / 1e-6 ~ 1e-11
    np.testing.assert_allclose(task.twist(t), numeric, rtol=0, atol=1e-8)


def test_pose_and_twist_continuous(task):
    eps = 1e-9
    before_pose, before_twist = task.sample(BOUNDARIES[1:] - eps)
    after_pose, after_twist = task.sample(BOUNDARIES[1:] + eps)
    # |r_dot| < 0.2 and |r_ddot| < 1 for both tasks, so a 2 eps step moves less than 1e-8.
    assert np.abs(after_pose - before_pose).max() < 1e-8
    assert np.abs(after_twist - before_twist).max() < 1e-8
    # Dense grid: the pose moves at most max|twist| dt per step, the twist at most max|accel| dt (< 1 dt).
    dt = 1e-4
    pose, twist = task.sample(np.arange(0.0, 8.0 + dt / 2, dt))
    speed = np.abs(twist).max(axis=0)
    assert np.all(np.abs(np.diff(pose, axis=0)) <= speed * dt * (1 + 1e-6) + 1e-15)
    assert np.abs(np.diff(twist, axis=0)).max() < 1.0 * dt


def test_two_circulations_periodic(task):
    assert task.duration == 2 * PERIOD
    t = np.random.default_rng(2).uniform(0.0, PERIOD, 300)
    pose0, twist0 = task.sample(t)
    pose1, twist1 = task.sample(t + PERIOD)
    np.testing.assert_allclose(pose1, pose0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(twist1, twist0, rtol=0, atol=1e-13)
    np.testing.assert_allclose(task.pose(np.array([PERIOD, 2 * PERIOD])), 0.0, atol=1e-15)


def test_sample_rejects_bad_times(task):
    for bad, words in [(-1e-3, "negative"), (np.nan, "not finite"), (np.inf, "not finite")]:
        with pytest.raises(TaskError, match=rf"^task '{task.name}': time .* {words}"):
            task.sample(np.array([0.0, 0.5, bad]))
    with pytest.raises(TaskError, match=f"task '{task.name}': times: expected numbers, got strings$"):
        task.sample(["a"])
    with pytest.raises(TaskError, match="negative"):
        task.pose(-1.0)


def test_task_is_frozen(task):
    with pytest.raises(dataclasses.FrozenInstanceError):
        task.duration = 3.0


# --- the equations of each task ------------------------------------------------------------------------------------


def test_ellipse_equations():
    t = np.random.default_rng(3).uniform(0, 8, 200)
    pose, twist = tasks.ellipse().sample(t)
    np.testing.assert_allclose(pose, _ellipse_pose(t), rtol=0, atol=1e-14)
    np.testing.assert_allclose(twist, _ellipse_twist(t), rtol=0, atol=1e-13)


def test_ellipse_extents():
    a, b = 0.12, 0.08
    task = tasks.ellipse()
    x, y = task.sample(np.linspace(0, 8, 16001))[0][:, :2].T
    assert x.max() == 0.0 and x.min() >= -2 * a and np.abs(y).max() <= b
    quarter = task.pose(np.array([PERIOD / 4, PERIOD / 2, 3 * PERIOD / 4]))
    np.testing.assert_allclose(quarter[:, :2], [[-a, b], [-2 * a, 0], [-a, -b]], rtol=0, atol=1e-15)


def test_ellipse_parameters():
    task = tasks.ellipse(period=2.0, a=0.2, b=0.1, c=0.0, phi_amp=0.0, theta_amp=0.1, psi_amp=0.0)
    assert task.duration == 4.0
    np.testing.assert_allclose(task.pose(1.0), [-0.4, 0, 0, 0, 0.2, 0], atol=1e-15)
    assert tasks.ellipse(duration=5.0).duration == 5.0


def test_rhomboid_vertices_at_rest():
    d1, d2 = 0.16, 0.10
    task = tasks.rhomboid()
    vertices = np.array([[0, 0], [d1 / 2, d2 / 2], [d1, 0], [d1 / 2, -d2 / 2]])
    for lap in (0, 1):
        t = lap * PERIOD + np.arange(4) * PERIOD / 4
        pose, twist = task.sample(t)
        np.testing.assert_allclose(pose[:, :2], vertices, rtol=0, atol=1e-16)
        np.testing.assert_array_equal(twist[:, :2], 0.0)


def test_rhomboid_edges_straight_and_quintic():
    d1, d2 = 0.16, 0.10
    task = tasks.rhomboid()
    u = np.random.default_rng(4).uniform(0, 1, 100)
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    ds = 30 * u**2 - 60 * u**3 + 30 * u**4
    start = np.array([[0, 0], [d1 / 2, d2 / 2], [d1, 0], [d1 / 2, -d2 / 2]])
    step = np.roll(start, -1, axis=0) - start
    for k in range(4):
        pose, twist = task.sample((k + u) * PERIOD / 4)
        np.testing.assert_allclose(pose[:, :2], start[k] + s[:, None] * step[k], rtol=0, atol=1e-15)
        np.testing.assert_allclose(twist[:, :2], (4 / PERIOD) * ds[:, None] * step[k], rtol=0, atol=1e-14)


def test_rhomboid_other_axes():
    t = np.random.default_rng(5).uniform(0, 8, 200)
    w = 2 * np.pi / PERIOD
    pose, twist = tasks.rhomboid().sample(t)
    expected_pose = [0.01 * (1 - np.cos(w * t)), 0.04 * np.sin(w * t), 0.04 * np.sin(2 * w * t), 0.06 * np.sin(w * t)]
    expected_twist = [
        0.01 * w * np.sin(w * t),
        0.04 * w * np.cos(w * t),
        0.08 * w * np.cos(2 * w * t),
        0.06 * w * np.cos(w * t),
    ]
    np.testing.assert_allclose(pose[:, 2:], np.array(expected_pose).T, rtol=0, atol=1e-15)
    np.testing.assert_allclose(twist[:, 2:], np.array(expected_twist).T, rtol=0, atol=1e-14)


def test_rhomboid_parameters():
    task = tasks.rhomboid(period=8.0, d1=0.2, d2=0.3, z_amp=0.0, phi_amp=0.0, theta_amp=0.0, psi_amp=0.0)
    assert task.duration == 16.0
    np.testing.assert_allclose(task.pose(np.array([2.0, 4.0, 6.0]))[:, :2], [[0.1, 0.15], [0.2, 0], [0.1, -0.15]])


@pytest.mark.parametrize("factory", [tasks.ellipse, tasks.rhomboid])
@pytest.mark.parametrize("kwargs", [{"period": 0.0}, {"period": -1.0}, {"period": np.nan}, {"phi_amp": np.inf}])
def test_bad_parameters(factory, kwargs):
    with pytest.raises(TaskError, match=f"task '{factory.__name__}'"):
        factory(**kwargs)


# --- from_csv -------------------------------------------------------------------------------------------------------


def _write_ellipse_csv(path, columns=("t", "x", "y", "z", "phi", "theta", "psi"), rate=1000.0):
    t = np.arange(0, round(8 * rate) + 1) / rate
    table = np.column_stack([t, _ellipse_pose(t)])
    order = ["t", *tasks.POSE_COLUMNS]
    table = table[:, [order.index(c) for c in columns]]
    np.savetxt(path, table, delimiter=",", header=",".join(columns), comments="", fmt="%.17g")
    return path


def test_from_csv_reproduces_ellipse(tmp_path):
    path = _write_ellipse_csv(tmp_path / "ell.csv")
    task = tasks.from_csv(path)
    assert task.name == "ell" and task.t_end == 8.0 and task.duration == 8.0
    t = np.random.default_rng(6).uniform(0.05, 7.95, 500)
    pose, twist = task.sample(t)
    np.testing.assert_allclose(pose, _ellipse_pose(t), rtol=0, atol=1e-9)
    np.testing.assert_allclose(twist, _ellipse_twist(t), rtol=0, atol=1e-5)
    # the simulator's sample times, including the last one, are inside [0, t_end]
    assert task.sample(np.arange(16000) * 5e-4)[0].shape == (16000, 6)
    assert task.sample(np.array([8.0 + 1e-12]))[0].shape == (1, 6)


def test_from_csv_any_column_order(tmp_path):
    reference = tasks.from_csv(_write_ellipse_csv(tmp_path / "a.csv"), name="a")
    shuffled = tasks.from_csv(
        _write_ellipse_csv(tmp_path / "b.csv", columns=("psi", "x", "t", "theta", "z", "y", "phi")), name="b"
    )
    t = np.linspace(0, 8, 77)
    for got, want in zip(shuffled.sample(t), reference.sample(t), strict=True):
        np.testing.assert_array_equal(got, want)


def test_from_csv_rejects_times_beyond_end(tmp_path):
    task = tasks.from_csv(_write_ellipse_csv(tmp_path / "ell.csv"), name="short")
    with pytest.raises(TaskError, match=r"^task 'short': time 8.001 s \(index 1\) is beyond the task's end t_end = 8"):
        task.sample(np.array([1.0, 8.001]))


HEADER = "t,x,y,z,phi,theta,psi\n"


def _rows(*times) -> str:
    return "".join(f"{t},0,0,0,0,0,0\n" for t in times)


GOOD_ROWS = _rows(0, 0.1, 0.2, 0.3)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (HEADER + _rows(0) + "0.1,0,abc,0,0,0,0\n" + _rows(0.2, 0.3), r"bad.csv:3: column 'y': 'abc' is not a number$"),
        (HEADER + GOOD_ROWS + "0.4,0,0,0,0,nan,0\n", r"bad.csv:6: column 'theta': 'nan' is not finite$"),
        (HEADER + GOOD_ROWS + "0.4,0,0,0,0,0,-inf\n", r"bad.csv:6: column 'psi': '-inf' is not finite$"),
        (HEADER + GOOD_ROWS + _rows(0.3), r"bad.csv: t must be strictly increasing \(line 6: 0.3 after 0.3\)$"),
        (HEADER + GOOD_ROWS + _rows(0.25), r"bad.csv: t must be strictly increasing \(line 6: 0.25 after 0.3\)"),
        ("t,x,y,z,phi,theta\n" + GOOD_ROWS, r"bad.csv:1: missing column 'psi'"),
        ("t,x,y,z,phi,theta,psi,w\n" + GOOD_ROWS, r"bad.csv:1: unexpected column 'w'"),
        ("t,x,y,z,phi,theta,psi,x\n" + GOOD_ROWS, r"bad.csv:1: duplicate column 'x'"),
        ("", r"bad.csv: empty file"),
        ("\n  \n", r"bad.csv: empty file"),
        (HEADER, r"bad.csv: need at least 4 data rows, got 0$"),
        (HEADER + _rows(0, 0.1, 0.2), r"bad.csv: need at least 4 data rows, got 3$"),
        (HEADER + GOOD_ROWS + "0.4,0,0,0,0,0\n", r"bad.csv:6: expected 7 fields, got 6$"),
        (HEADER + _rows(0.5, 1, 2, 3), r"bad.csv:2: column 't': the first time must be 0, got '0.5'"),
        (HEADER + _rows(-1) + GOOD_ROWS, r"bad.csv:2: column 't': the first time must be 0"),
    ],
)
def test_from_csv_errors(tmp_path, content, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(TaskError, match=message) as info:
        tasks.from_csv(path)
    text = str(info.value)
    assert "\n" not in text and text.startswith(str(path))


def test_from_csv_line_numbers_count_blank_lines(tmp_path):
    path = tmp_path / "gaps.csv"
    path.write_text(HEADER + "\n" + GOOD_ROWS + "\n0.4,0,0,zz,0,0,0\n")
    with pytest.raises(TaskError, match=r"gaps.csv:8: column 'z': 'zz' is not a number"):
        tasks.from_csv(path)


def test_from_csv_unreadable(tmp_path):
    with pytest.raises(TaskError, match=r"missing.csv: cannot read file: FileNotFoundError"):
        tasks.from_csv(tmp_path / "missing.csv")
    with pytest.raises(TaskError, match=r"cannot read file"):
        tasks.from_csv(tmp_path)  # a directory
    binary = tmp_path / "binary.csv"
    binary.write_bytes(b"t,x\xff\xfe\n")
    with pytest.raises(
        TaskError, match=r"binary.csv: not UTF-8 text \(byte 0xff at offset 3\), expected a task CSV file$"
    ):
        tasks.from_csv(binary)


def test_from_csv_spaces_and_name(tmp_path):
    path = tmp_path / "spaced.csv"
    path.write_text(" t , x ,y,z,phi,theta,psi\n" + "".join(f" {t} , {t * t},0,0,0,0,0\n" for t in range(5)))
    task = tasks.from_csv(path, name="mine", duration=3.0)
    assert task.name == "mine" and task.t_end == 4.0 and task.duration == 3.0
    np.testing.assert_allclose(task.pose(2.5)[0], 6.25, rtol=1e-12)  # not-a-knot is exact for t^2
    np.testing.assert_allclose(task.twist(2.5)[0], 5.0, rtol=1e-12)


# --- from_function --------------------------------------------------------------------------------------------------


def _scalar_pose(t: float) -> np.ndarray:
    return np.array([math.sin(t), t, 0.0, 0.0, 0.0, math.cos(t)])


def _scalar_twist(t: float) -> np.ndarray:
    return np.array([math.cos(t), 1.0, 0.0, 0.0, 0.0, -math.sin(t)])


def _broadcasting_pose(t):
    # scalar-style but numpy-friendly: from an array of n times it builds shape (6, n), not (n, 6)
    return np.array([np.sin(t), t, 0 * t, 0 * t, 0 * t, np.cos(t)])


def _vector_pose(t: np.ndarray) -> np.ndarray:
    return _broadcasting_pose(t).T


def _vector_twist(t: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(t), np.ones_like(t), 0 * t, 0 * t, 0 * t, -np.sin(t)])


@pytest.mark.parametrize("n", [1, 6, 7, 50])
def test_from_function_vectorised_and_scalar_agree(n):
    t = np.linspace(0, 8, n)
    vector = tasks.from_function(_vector_pose, _vector_twist, name="vec").sample(t)
    scalar = tasks.from_function(_scalar_pose, _scalar_twist, name="sca").sample(t)
    broadcasting = tasks.from_function(_broadcasting_pose, _scalar_twist).sample(t)
    for result in (scalar, broadcasting):
        for got, want in zip(result, vector, strict=True):
            assert got.shape == (n, 6)
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)


def test_from_function_metadata_and_t_end():
    task = tasks.from_function(_vector_pose, _vector_twist, name="f", description="a sine", duration=2.0, t_end=3.0)
    assert (task.name, task.description, task.duration, task.t_end) == ("f", "a sine", 2.0, 3.0)
    task.sample(np.array([0.0, 3.0]))
    with pytest.raises(TaskError, match=r"^task 'f': time 3.5 s \(index 1\) is beyond the task's end t_end = 3.0"):
        task.sample(np.array([0.0, 3.5]))


@pytest.mark.parametrize("vectorised", [True, False])
def test_from_function_nan_names_first_bad_time(vectorised):
    if vectorised:

        def pose(t):
            return np.where((t > 0.3)[:, None], np.nan, _vector_pose(t))
    else:

        def pose(t):
            return _scalar_pose(t) * (np.nan if t > 0.3 else 1.0)

    task = tasks.from_function(pose, _vector_twist, name="nan")
    with pytest.raises(TaskError, match=r"^task 'nan': pose is not finite at t = 0.4 s \(x = nan\)$"):
        task.sample(np.array([0.0, 0.2, 0.4, 0.5]))


def test_from_function_wrong_shape_names_time():
    task = tasks.from_function(lambda t: np.zeros(5), _scalar_twist, name="short")
    with pytest.raises(TaskError, match=r"^task 'short': pose function returned shape \(5,\) at t = 0.25 s"):
        task.sample(np.array([0.25, 0.5]))
    task = tasks.from_function(_scalar_pose, lambda t: np.zeros((np.size(t), 5)), name="cols")
    with pytest.raises(TaskError, match=r"^task 'cols': twist function returned shape \(1, 5\) at t = 0.0 s"):
        task.sample(np.array([0.0, 0.5]))


def test_from_function_exception_wrapped_with_time():
    def pose(t: float) -> np.ndarray:
        if t > 1.0:
            raise ZeroDivisionError("boom\nsecond line")
        return _scalar_pose(t)

    task = tasks.from_function(pose, _scalar_twist, name="raiser")
    message = r"^task 'raiser': pose function failed at t = 1.5 s: ZeroDivisionError: boom second line$"
    with pytest.raises(TaskError, match=message) as info:
        task.sample(np.array([0.5, 1.5, 2.0]))
    assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_from_function_rejects_non_callables():
    with pytest.raises(TaskError, match="must be callable"):
        tasks.from_function(np.zeros(6), _scalar_twist)


# --- Task validation ------------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": ""}, "task name"),
        ({"description": "two\nlines"}, "one-line"),
        ({"duration": 0.0}, "duration"),
        ({"duration": np.nan}, "duration"),
        ({"t_end": -1.0}, "t_end"),
        ({"duration": 8.0, "t_end": 4.0}, "exceeds t_end"),
        ({"pose_fn": None}, "callable"),
    ],
)
def test_task_validation(kwargs, message):
    fields = {"name": "x", "description": "d", "pose_fn": _vector_pose, "twist_fn": _vector_twist, **kwargs}
    with pytest.raises(TaskError, match=message):
        tasks.Task(**fields)


def test_task_checks_outputs_of_raw_functions():
    task = tasks.Task("raw", "wrong width", pose_fn=lambda t: np.zeros((t.size, 5)), twist_fn=_vector_twist)
    with pytest.raises(TaskError, match=r"^task 'raw': pose has shape \(3, 5\) for 3 times \(first t = 0.0 s\)"):
        task.sample(np.array([0.0, 1.0, 2.0]))
    task = tasks.Task("raw", "raises", pose_fn=_vector_pose, twist_fn=lambda t: 1 / 0)
    with pytest.raises(TaskError, match=r"^task 'raw': twist failed for t in \[0.0, 2.0\] s: ZeroDivisionError"):
        task.sample(np.array([0.0, 1.0, 2.0]))
