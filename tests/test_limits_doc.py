"""The limits table of the errors guide states the limits the code enforces: each row's figure is
rendered from the constant that enforces it, so changing a limit without its documentation fails."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from etzd import _io, _validate, animation, geometry, tasks, triggers
from etzd.batch import executor, store, values
from etzd.realtime import server

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide" / "errors.md"


def _power(value: float) -> str:
    exponent = round(math.log10(value))
    assert 10.0**exponent == value, value
    return f"10^{exponent}"


def _mib(value: int) -> str:
    return f"{value // 2**20} MiB" if value < 2**30 else f"{value // 2**30} GiB"


def _rows() -> dict[str, str]:
    text = GUIDE.read_text(encoding="utf-8")
    table = text[text.index("## Limits") :].split("\n\n")[1]
    rows = {}
    for line in table.splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = cells[1]
    return rows


LIMITS = {
    "samples per run, `N = duration / tau`": _power(_validate.MAX_SAMPLES),
    "time, duration": _power(_validate.MAX_TIME) + " s",
    "`lambda`, `gamma`": _power(_validate.MAX_GAIN) + " 1/s",
    "position, length; sensor position and leg-length noise std": _power(_validate.MAX_POSITION) + " m",
    "angle; sensor orientation noise std": _power(_validate.MAX_ANGLE) + " rad",
    "rates": _power(_validate.MAX_RATE),
    "a trigger's `state_size`": _power(triggers.MAX_STATE_SIZE) + " floats",
    "`--values`, `--seeds`, `--points`": f"{values.MAX_VALUES:,}".replace(",", " ") + " each",
    "runs per Monte Carlo sweep (points x seeds)": _power(values.MAX_RUNS),
    "`--cluster local:N`": f"{executor.MAX_WORKERS_PER_CORE} workers per core",
    "a task CSV; a run's JSON": _mib(tasks.MAX_TASK_FILE_BYTES),
    "a platform TOML": _mib(geometry.MAX_PLATFORM_FILE_BYTES),
    "a stored run's record (`runs/<key>.json`)": _mib(store._RECORD_BYTES),
    "samples of an `etzd serve` session": f"{server.MAX_SAMPLES // 10**6} x 10^6",
}


@pytest.mark.parametrize("what", sorted(LIMITS))
def test_documented_limit_is_the_enforced_one(what):
    assert _rows()[what] == LIMITS[what]


def test_documented_bounds_with_prose_name_their_constants():
    rows = _rows()
    assert _validate.MAX_FILE_BYTES == tasks.MAX_TASK_FILE_BYTES  # the run JSON's bound is the default one
    assert rows["`min_interval`, `max_interval`"].startswith(f"{_power(_validate.MAX_SAMPLES)} samples")
    assert rows["whole numbers given as floats (`min_interval=5.0`)"] == "integral and at most 2^53"
    gif = rows["`etzd animate`: resolution; a GIF's frames; an MP4's frames"]
    frames = animation.MAX_GIF_BYTES // (round(6.4 * 80) * round(6.0 * 80))
    assert gif == (
        f"{animation.MAX_DPI:g} dpi; {_mib(animation.MAX_GIF_BYTES)} of frames (pillow holds them all: "
        f"{frames} frames at 80 dpi); {_power(animation.MAX_MP4_FRAMES)} frames"
    )
    assert rows["a file name made from `--name` or a task's name"].startswith(f"{_io.MAX_STEM} characters")
