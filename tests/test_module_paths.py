"""The packages made of one-job modules keep their import paths, and pickles keep naming the same modules."""

from __future__ import annotations

import functools
import importlib
import io
import pickle

import numpy as np
import pytest

from etzd import StewartPlatform, tasks
from etzd.studies import pareto as study

#: Every name each module offered before it became a package of one-job modules (its ``__all__`` and the
#: other names imported from it), by module.
PATHS = {
    "etzd.tasks": [
        *("Task", "ellipse", "rhomboid", "from_function", "from_csv", "TASKS", "names", "get", "POSE_COLUMNS"),
        *("MIN_PERIOD", "MAX_TASK_FILE_BYTES", "MAX_TASK_ROWS", "TASK_ROWS_ENV", "MIN_TIME_STEP"),
    ],
    "etzd.plotting": ["plot_run", "plot_sweep", "plot_pareto", "plot_mechanism", "save_figure"],
    "etzd.geometry": ["StewartPlatform", "MAX_PLATFORM_FILE_BYTES", "MAX_FK_TOLERANCE", "MAX_FK_ITERATIONS"],
    "etzd.kinematics": [
        *("JACOBIAN_KINDS", "rotation_matrix", "euler_rate_matrix", "leg_vectors", "leg_lengths", "jacobian"),
        *("forward_kinematics", "condition_number", "leg_clearance", "closest_legs", "check_path", "check_pose"),
        "as_batch",
    ],
    "etzd._validate": [
        *("MAX_POSITION", "MAX_ANGLE", "MAX_RATE", "MAX_TIME", "POSE_COLUMNS", "POSE_MAX_ABS", "POSE_UNITS"),
        *("MAX_FILE_BYTES", "FILE_LIMIT_ENV", "MAX_SAMPLES", "SAMPLES_LIMIT_ENV", "MAX_GAIN", "sample_limit"),
        *("sample_count", "describe", "real_number", "positive_number", "non_negative_number", "number_in_range"),
        *("integer", "one_line_text", "real_array", "as_float_array", "env_limit", "file_limit", "read_bounded"),
        *("read_bounded_bytes", "whole_number", "SAMPLE_BYTES"),
    ],
    "etzd.paper.pareto": [
        *("LAM", "HOLDS", "TRIGGER_GRID", "TARGETS", "PARAMETERS", "PARETO_COLUMNS", "PARETO_MODEL"),
        *("FULL_POINTS", "REPRODUCE_POINTS", "CHANNEL", "ParetoOutput", "pareto_front", "trigger_settings"),
        *("pareto_configs", "pareto_study", "best_configuration", "describe", "pareto"),
    ],
}


@pytest.mark.parametrize(("module", "name"), [(m, n) for m, names in PATHS.items() for n in names])
def test_every_name_imports_from_its_module(module, name):
    namespace: dict = {}
    exec(f"from {module} import {name}", namespace)  # the statement a user's code runs
    assert namespace[name] is getattr(importlib.import_module(module), name)


def test_each_module_lists_the_same_public_names():
    for module in ("etzd.tasks", "etzd.plotting", "etzd.geometry", "etzd.kinematics"):
        listed = set(importlib.import_module(module).__all__)
        assert listed <= set(PATHS[module]), module
    assert set(study.__all__) | {"REPRODUCE_POINTS", "CHANNEL", "pareto"} == set(PATHS["etzd.paper.pareto"])


def test_the_paper_and_the_command_line_share_one_pareto_study():
    from etzd.paper import pareto as paper_pareto

    for name in study.__all__:
        assert getattr(paper_pareto, name) is getattr(study, name), name
    with pytest.raises(AttributeError, match="no attribute 'nowhere'"):
        paper_pareto.nowhere  # noqa: B018


@pytest.mark.parametrize(
    ("module", "name", "obj"),
    [
        ("etzd.geometry", "StewartPlatform", StewartPlatform),
        ("etzd.tasks", "Task", tasks.Task),
        ("etzd.tasks", "_UserFunction", type(tasks.from_function(np.zeros, np.zeros).pose_fn)),
    ],
)
def test_pickles_name_the_classes_where_they_are_imported_from(module, name, obj):
    assert (obj.__module__, obj.__qualname__) == (module, name)
    assert pickle.Unpickler(io.BytesIO()).find_class(module, name) is obj  # what loading a saved pickle does


def test_a_pickled_platform_and_task_come_back_equal():
    platform = StewartPlatform.symmetric(stroke=0.12, name="picked")
    assert pickle.loads(pickle.dumps(platform)) == platform
    fn = functools.partial(np.full, 6)
    task = pickle.loads(pickle.dumps(tasks.from_function(fn, fn, name="flat", duration=1.0)))
    assert task.name == "flat"
    np.testing.assert_array_equal(task.pose([0.25, 0.5]), [[0.25] * 6, [0.5] * 6])
