"""Fuzz of the public boundary: bad input ends in a typed one-line EtzdError, never a traceback
from deep inside numpy or scipy, never a silent wrong result; each case within a bounded time.

Three parts: a corpus of bad files (``tests/fuzz_corpus/``, plus files too large or too odd to keep in the
repository, made here) read through the API and through the CLI; property-based tests (hypothesis) over
the numeric arguments and shapes of the kinematics, the platform model and the tasks; and explicit tables
of bad values for every field.  Each case registers the kind of bad input it covers (``_fuzz_kinds``);
the count is printed at the end of the run.
"""

from __future__ import annotations

import contextlib
import datetime
import os
import re
import signal
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from _fuzz_kinds import covered
from etzd import StewartPlatform, kinematics, tasks
from etzd.cli import main
from etzd.errors import ConfigError, EtzdError, GeometryError, TaskError

CORPUS = Path(__file__).parent / "fuzz_corpus"
#: Every case must end within this, s (generous: the slowest, 10^6 CSV rows, takes about one).
DEADLINE_S = 60
#: Derandomised, so that every run covers the same cases and prints the same count.
FUZZ = settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


@contextlib.contextmanager
def deadline(seconds: float = DEADLINE_S):
    def expire(signum, frame):
        raise TimeoutError(f"fuzz case still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def assert_one_line(exc: BaseException, pattern: str = "") -> str:
    message = str(exc)
    assert isinstance(exc, EtzdError), f"{type(exc).__name__}: {message}"
    assert message and "\n" not in message and "\r" not in message and message == message.strip(), repr(message)
    assert "Traceback" not in message
    assert re.search(pattern, message), message
    return message


def expect_error(error: type[EtzdError], pattern: str, func, *args, **kwargs) -> str:
    with deadline(), pytest.raises(error) as info:
        func(*args, **kwargs)
    return assert_one_line(info.value, pattern)


def expect_cli_error(argv: list[str], capsys, pattern: str) -> str:
    with deadline():
        code = main(argv)
    out, err = capsys.readouterr()
    lines = err.splitlines()
    # a file the system cannot open or read exits 1, any other bad input 2
    assert len(lines) == 1 and code == (1 if ": cannot read" in lines[0] else 2), (code, err)
    assert re.match(r"etzd [a-z-]+: error: ", lines[0]) and "Traceback" not in err
    assert re.search(pattern, lines[0]), lines[0]
    return lines[0]


# ======================================================================================= corpus: platform files

PLATFORM_FILES = {
    "array_field": r"platform_radius: expected a positive finite number, got \[0\.3\]$",
    "array_of_tables": r"expected a table of platform fields, got \[",
    "binary": r"binary data \(NUL byte at offset 8\), expected a platform TOML file$",
    "bool_fk_max_iterations": r"fk_max_iterations: expected a positive integer, got the boolean True$",
    "bool_home_height": r"home_height: expected a positive finite number, got the boolean True$",
    "bool_max_leg_speed": r"max_leg_speed: expected a positive finite number, got the boolean True$",
    "bool_stroke": r"stroke: expected a positive finite number, got the boolean False$",
    "both_layouts": r"give either base_joints/platform_joints or the symmetric parameters",
    "date_home_height": r"home_height: expected a positive finite number, got datetime\.date",
    "duplicate_key": r"not valid TOML: .*\(at line 3, column \d+\)$",
    "empty": r"no platform fields",
    "empty_table": r"no platform fields",
    "fk_tolerance_too_loose": r"fk_tolerance: 1\.0 is above the limit 0\.001$",
    "float_fk_max_iterations": r"fk_max_iterations: expected a positive integer, got 5\.0$",
    "half_angle_out_of_range": r"base_half_angle_deg: expected a number in \(0, 60\) deg .*, got 75$",
    "huge_base_radius": r"base_radius: 1e\+300 m is above the limit 1000 m$",
    "huge_fk_max_iterations": r"fk_max_iterations: 100000000000000 is above the limit 10000$",
    "huge_int_base_radius": r"base_radius: expected a positive finite number, got 9+\.\.\. \(too large for a double\)$",
    "inf_stroke": r"stroke: expected a positive finite number, got inf$",
    "inline_table_field": r"stroke: expected a positive finite number, got a table \(keys value\)$",
    "invalid_syntax": r"not valid TOML: .*\(at line 1, column \d+\)$",
    "joints_bool": r"base_joints: expected numbers of shape \(6, 3\), got booleans among the numbers$",
    "joints_flat": r"base_joints: expected shape \(6, 3\), got \(18,\)$",
    "joints_huge": r"base_joints: 1e\+300 at index \(0, 0\) is beyond the limit \|value\| <= 1000 m$",
    "joints_missing_home_height": r"missing field 'home_height'$",
    "joints_nan": r"base_joints: non-finite value nan at index \(0, 0\)$",
    "joints_ragged": r"platform_joints: expected numbers of shape \(6, 3\), got .* \(ragged or not numeric\)$",
    "joints_strings": r"platform_joints: expected numbers of shape \(6, 3\), got strings$",
    "joints_table": r"base_joints: expected numbers of shape \(6, 3\), got a table \(keys a\)$",
    "joints_too_few_rows": r"base_joints: expected shape \(6, 3\), got \(2, 3\)$",
    "keys_outside_platform": r"top-level key 'home_height' outside the \[platform\] table",
    "leg_length_bool": r"min_leg_length: expected a number or 6 numbers \(m\), got the boolean True$",
    "leg_lengths_wrong_count": r"min_leg_length: expected a number or 6 numbers \(m\), got 5 values$",
    "name_multiline": r"name: expected a non-empty one-line string .* \(line breaks or control characters\)$",
    "name_not_string": r"name: expected a non-empty one-line string of at most 200 characters, got 3$",
    "name_too_long": r"name: expected .*, got a string of 300 characters$",
    "nan_home_height": r"home_height: expected a positive finite number, got nan$",
    "negative_min_leg_clearance": r"min_leg_clearance: expected a finite number >= 0 m, got -0\.001$",
    "negative_stroke": r"stroke: expected a positive finite number, got -0\.1$",
    "nested_table_field": r"base_radius: expected a positive finite number, got a table \(keys value\)$",
    "non_utf8": r"not UTF-8 text \(byte 0xe9 at offset 22\), expected a platform TOML file$",
    "overflow_float": r"base_radius: expected a positive finite number, got inf$",
    "platform_not_table": r"expected a table of platform fields, got 3$",
    "string_base_radius": r"base_radius: expected a positive finite number, got '0\.5'$",
    "string_max_condition": r"max_condition: expected a positive finite number, got 'high'$",
    "unknown_field": r"unknown field 'colour' \(known: ",
    "utf16": r"binary data \(NUL byte at offset \d+\), expected a platform TOML file$",
    "zero_home_height": r"home_height: expected a positive finite number, got 0$",
    "zero_max_leg_speed": r"max_leg_speed: expected a positive finite number, got 0\.0$",
}


def _made_platform_files(tmp: Path) -> dict[str, tuple[Path, str]]:
    """Bad platform files too large or too odd to keep in the repository: path and expected message."""
    made = {}
    huge = tmp / "huge.toml"
    with open(huge, "wb") as handle:  # sparse: 2 MiB on paper, nothing on disk
        handle.write(b"[platform]\n")
        handle.truncate(2 * 2**20)
    made["huge_file"] = huge, r"2 MiB is larger than the 1 MiB limit for a platform TOML file \(set ETZD_MAX_FILE_MIB"
    deep = tmp / "deep.toml"
    deep.write_text("[platform]\nhome_height = " + "[" * 100_000 + "\n")
    made["deep_nesting"] = deep, r"not valid TOML: "
    made["missing_file"] = tmp / "nowhere.toml", r"cannot read file: FileNotFoundError: No such file or directory$"
    made["directory"] = tmp, r"cannot read file: IsADirectoryError: Is a directory$"
    fifo = tmp / "pipe.toml"
    os.mkfifo(fifo)
    made["fifo"] = fifo, r"not a regular file \(a pipe, device or socket\), expected a platform TOML file$"
    loop = tmp / "loop.toml"
    loop.symlink_to(loop)
    made["symlink_loop"] = loop, r"cannot read file: OSError: Too many levels of symbolic links$"
    return made


MADE_PLATFORM_FILES = ["huge_file", "deep_nesting", "missing_file", "directory", "fifo", "symlink_loop"]


def test_the_corpus_and_its_expectations_agree():
    assert sorted(p.stem for p in (CORPUS / "platform").glob("*.toml")) == sorted(PLATFORM_FILES)
    assert sorted(p.stem for p in (CORPUS / "task").glob("*.csv")) == sorted(TASK_FILES)


@pytest.mark.parametrize("stem", sorted(PLATFORM_FILES))
def test_bad_platform_file(stem):
    path = CORPUS / "platform" / f"{stem}.toml"
    message = expect_error(ConfigError, PLATFORM_FILES[stem], StewartPlatform.from_toml, path)
    assert message.startswith(f"{path}: ")
    covered(f"platform file: {stem}")


@pytest.mark.parametrize("stem", sorted(PLATFORM_FILES))
def test_bad_platform_file_through_the_cli(stem, capsys):
    path = CORPUS / "platform" / f"{stem}.toml"
    expect_cli_error(["describe", "--platform", str(path)], capsys, PLATFORM_FILES[stem])


@pytest.mark.parametrize("kind", MADE_PLATFORM_FILES)
def test_made_bad_platform_file(kind, tmp_path, capsys):
    path, pattern = _made_platform_files(tmp_path)[kind]
    message = expect_error(ConfigError, pattern, StewartPlatform.from_toml, path)
    assert message.startswith(f"{path}: ")
    if kind not in ("fifo", "symlink_loop"):  # the CLI hashes the file first (config.py), which would block or fail
        cli_pattern = r"cannot read" if kind in ("missing_file", "directory") else pattern  # config.py's words
        expect_cli_error(["describe", "--platform", str(path)], capsys, cli_pattern)
    covered(f"platform file: {kind}")


def test_the_file_limit_can_be_raised(tmp_path, monkeypatch):
    path, _ = _made_platform_files(tmp_path)["huge_file"]
    monkeypatch.setenv("ETZD_MAX_FILE_MIB", "4")
    expect_error(ConfigError, r"binary data \(NUL byte at offset 11\)", StewartPlatform.from_toml, path)
    monkeypatch.setenv("ETZD_MAX_FILE_MIB", "lots")
    expect_error(EtzdError, r"^ETZD_MAX_FILE_MIB: expected a positive number of MiB, got 'lots'$", tasks.from_csv, path)
    covered("environment: file limit not a number")


def test_a_utf8_bom_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf[platform]\nstroke = 0.15\n")
    assert StewartPlatform.from_toml(path) == StewartPlatform.symmetric(stroke=0.15, name="custom")


# =========================================================================================== corpus: task files

TASK_FILES = {
    "angle_beyond_limit": r":4: column 'phi': '2000' is beyond the limit \|value\| <= 1000 rad$",
    "binary": r": binary data \(NUL byte at offset 7\), expected a task CSV file$",
    "blank_lines_only": r": empty file \(expected a header row 't,x,y,z,phi,theta,psi'\)$",
    "comma_decimal": r":4: column 'x': '0,5' is not a number$",
    "digit_separator": r":3: column 'x': '1_0' is not a plain decimal number$",
    "duplicate_column": r":1: duplicate column 'x'$",
    "empty": r": empty file",
    "empty_cell": r":4: column 'z': '' is not a number$",
    "extra_column": r":1: unexpected column 'w' \(header must name exactly t,x,y,z,phi,theta,psi\)$",
    "fullwidth_digits": r":3: column 'y': '\uff11' is not a plain decimal number$",
    "header_case": r":1: unexpected column 'T'",
    "header_only": r": need at least 4 data rows, got 0$",
    "header_typo": r":1: unexpected column 'psy'",
    "hex_number": r":3: column 'x': '0x1' is not a number$",
    "inf": r":4: column 'y': '-inf' is not finite$",
    "missing_column": r":1: missing column 'psi'",
    "nan": r":3: column 'theta': 'nan' is not finite$",
    "negative_t": r":2: column 't': the first time must be 0, got '-1'$",
    "no_header": r":1: unexpected column '0'",
    "non_monotone_t": r": t must be strictly increasing \(line 4: 0\.1 after 0\.2\)$",
    "non_utf8": r": not UTF-8 text \(byte 0xff at offset \d+\), expected a task CSV file$",
    "not_a_number": r":4: column 'z': 'abc' is not a number$",
    "nul_byte": r": binary data \(NUL byte at offset \d+\), expected a task CSV file$",
    "one_row": r": need at least 4 data rows, got 1$",
    "position_beyond_limit": r":4: column 'x': '1e4' is beyond the limit \|value\| <= 1000 m$",
    "repeated_t": r": t must be strictly increasing \(line 4: 0\.1 after 0\.1\)$",
    "t_not_starting_at_zero": r":2: column 't': the first time must be 0, got '0\.5'$",
    "three_rows": r": need at least 4 data rows, got 3$",
    "time_beyond_limit": r":6: column 't': '10000000\.0' is beyond the limit \|value\| <= 1e\+06 s$",
    "tiny_time_step": r":3: column 't': step 1e-12 s from the previous row is below the limit 1e-09 s$",
    "too_few_fields": r":5: expected 7 fields, got 6$",
    "trailing_comma": r":4: expected 7 fields, got 8$",
    "unicode_digits": r":3: column 'y': '\u0661' is not a plain decimal number$",
    "unterminated_quote": r":6: expected 7 fields, got 2$",
    "utf16": r": binary data \(NUL byte at offset \d+\), expected a task CSV file$",
    "value_1e308": r":4: column 'psi': '1e308' is beyond the limit \|value\| <= 1000 rad$",
    "value_1e400": r":5: column 'x': '1e400' is not finite$",
}

HEADER = "t,x,y,z,phi,theta,psi\n"


def _made_task_files(tmp: Path, kind: str) -> tuple[Path, str]:
    path = tmp / f"{kind}.csv"
    if kind == "huge_file":
        with open(path, "wb") as handle:
            handle.write(HEADER.encode())
            handle.truncate(65 * 2**20)
        return path, r": 65 MiB is larger than the 64 MiB limit for a task CSV file \(set ETZD_MAX_FILE_MIB"
    if kind == "too_many_rows":
        path.write_text(HEADER + "0,0,0,0,0,0,0\n" * (10**6 + 1))
        return path, r": more than 1000000 data rows, the limit for a task CSV \(set ETZD_MAX_TASK_ROWS to raise it\)$"
    if kind == "huge_field":
        path.write_text(HEADER + "0,0,0,0,0,0,0\n0.1," + "1" * 200_000 + ",0,0,0,0,0\n")
        return path, r":3: not CSV: Error: field larger than field limit"
    if kind == "missing_file":
        return tmp / "nowhere.csv", r"cannot read file: FileNotFoundError"
    if kind == "fifo":
        os.mkfifo(path)
        return path, r"not a regular file \(a pipe, device or socket\), expected a task CSV file$"
    raise AssertionError(kind)


MADE_TASK_FILES = ["huge_file", "too_many_rows", "huge_field", "missing_file", "fifo"]


@pytest.mark.parametrize("stem", sorted(TASK_FILES))
def test_bad_task_file(stem):
    path = CORPUS / "task" / f"{stem}.csv"
    message = expect_error(TaskError, TASK_FILES[stem], tasks.from_csv, path)
    assert message.startswith(f"{path}")
    covered(f"task file: {stem}")


@pytest.mark.parametrize("stem", sorted(TASK_FILES))
def test_bad_task_file_through_the_cli(stem, capsys):
    path = CORPUS / "task" / f"{stem}.csv"
    argv = ["run", "--task", str(path), "--controller", "zd", "--duration", "0.01"]
    expect_cli_error(argv, capsys, TASK_FILES[stem])


@pytest.mark.parametrize("kind", MADE_TASK_FILES)
def test_made_bad_task_file(kind, tmp_path, capsys):
    path, pattern = _made_task_files(tmp_path, kind)
    expect_error(TaskError, pattern, tasks.from_csv, path)
    if kind not in ("fifo", "too_many_rows"):
        expect_cli_error(["run", "--task", str(path), "--controller", "zd", "--duration", "0.01"], capsys, pattern)
    covered(f"task file: {kind}")


def test_the_row_limit_can_be_raised_or_is_checked(tmp_path, monkeypatch):
    path = tmp_path / "rows.csv"
    path.write_text(HEADER + "".join(f"{t},0,0,0,0,0,0\n" for t in range(10)))
    monkeypatch.setenv("ETZD_MAX_TASK_ROWS", "5")
    expect_error(TaskError, r"more than 5 data rows", tasks.from_csv, path)
    monkeypatch.setenv("ETZD_MAX_TASK_ROWS", "-3")
    expect_error(TaskError, r"^ETZD_MAX_TASK_ROWS: expected a positive number of rows, got '-3'$", tasks.from_csv, path)
    monkeypatch.setenv("ETZD_MAX_TASK_ROWS", "20")
    assert tasks.from_csv(path).t_end == 9.0
    covered("environment: row limit not positive")


def test_a_csv_with_bom_and_spaces_is_accepted(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(
        b"\xef\xbb\xbf t ,x,y,z,phi,theta,psi\r\n" + b"".join(b"%d, 0.01 ,0,0,0,0,0\r\n" % t for t in range(5))
    )
    np.testing.assert_allclose(tasks.from_csv(path).pose(2.5), [0.01, 0, 0, 0, 0, 0], atol=1e-15)


# ============================================================================= property-based: kinematics arrays

PLATFORM = StewartPlatform.default()
#: Kinds of array argument: name -> whether it must be refused.
ARRAY_KINDS = {
    "valid float64": False,
    "valid int": False,
    "valid float32": False,
    "valid list": False,
    "valid empty batch": False,
    "complex dtype": True,
    "complex element in list": True,
    "object with None": True,
    "bool dtype": True,
    "bool among numbers in a list": True,
    "strings": True,
    "a string": True,
    "bytes": True,
    "ragged lists": True,
    "wrong width": True,
    "0-d scalar": True,
    "nan": True,
    "+inf": True,
    "-inf": True,
    "huge": True,
    "beyond the magnitude limit": True,
    "int beyond the double range": True,
    "longdouble beyond the double range": True,
    "dict": True,
    "None": True,
    "dates": True,
    "structured records": True,
}


@st.composite
def arrays_of_a_kind(draw, width: int, centre: np.ndarray, scale: float, limit: float, batch=None):
    """(kind, value, shape): an argument of shape (..., width) near ``centre``, spoiled in the way ``kind`` says."""
    kind = draw(st.sampled_from(sorted(ARRAY_KINDS)))
    batch = tuple(draw(st.lists(st.integers(1, 3), max_size=2))) if batch is None else batch
    shape = batch + (width,)
    noise = draw(hnp.arrays(np.float64, shape, elements=st.floats(-scale, scale)))
    good = centre + noise
    flat_index = draw(st.integers(0, good.size - 1))
    index = np.unravel_index(flat_index, shape)

    def spoiled(value):
        out = good.astype(type(value) if isinstance(value, complex) else object if value is None else float)
        out[index] = value
        return out

    values = {
        "valid float64": lambda: good,
        "valid int": lambda: np.rint(good).astype(np.int64) if scale < 0.5 else good.astype(np.int64),
        "valid float32": lambda: good.astype(np.float32),
        "valid list": lambda: good.tolist(),
        "valid empty batch": lambda: np.zeros((0, width)),
        "complex dtype": lambda: good + 0j,
        "complex element in list": lambda: _set(good.tolist(), index, complex(1, 1)),
        "object with None": lambda: spoiled(None),
        "bool dtype": lambda: np.ones(shape, dtype=bool),
        "bool among numbers in a list": lambda: _set(good.tolist(), index, True),
        "strings": lambda: good.astype(str),
        "a string": lambda: "0" * width,
        "bytes": lambda: b"\x00" * width,
        "ragged lists": lambda: [good.ravel().tolist(), [0.0]],
        "wrong width": lambda: np.zeros(batch + (draw(st.sampled_from([0, 1, width - 1, width + 1])),)),
        "0-d scalar": lambda: np.float64(0.5),
        "nan": lambda: spoiled(np.nan),
        "+inf": lambda: spoiled(np.inf),
        "-inf": lambda: spoiled(-np.inf),
        "huge": lambda: spoiled(draw(st.sampled_from([1e300, -1e308, 1e200, 1.7e308]))),
        "beyond the magnitude limit": lambda: spoiled(
            draw(st.floats(limit * 1.0001, 1e30)) * draw(st.sampled_from([1, -1]))
        ),
        "int beyond the double range": lambda: _set(good.tolist(), index, 10**400),
        "longdouble beyond the double range": lambda: _longdouble_overflow(good, index),
        "dict": lambda: {"x": 0.0},
        "None": lambda: None,
        "dates": lambda: np.full(shape, np.datetime64("2024-01-01")),
        "structured records": lambda: np.zeros(batch, dtype=[("a", float)] * 1 + [("b", float)]),
    }
    return kind, values[kind](), shape


def _set(nested: list, index: tuple, value) -> list:
    target = nested
    for i in index[:-1]:
        target = target[i]
    target[index[-1]] = value
    return nested


def _longdouble_overflow(good: np.ndarray, index: tuple) -> np.ndarray:
    out = good.astype(np.longdouble)
    big = np.longdouble(10) ** 400
    if not np.isfinite(big) or big < 1e308:  # longdouble is double on this platform: plain inf does the same
        big = np.longdouble(np.inf)
    out[index] = big
    return out


POSE_CALLS = {
    "leg_lengths": lambda pose: kinematics.leg_lengths(PLATFORM, pose),
    "leg_vectors": lambda pose: kinematics.leg_vectors(PLATFORM, pose),
    "jacobian exact": lambda pose: kinematics.jacobian(PLATFORM, pose, "exact"),
    "jacobian paper": lambda pose: kinematics.jacobian(PLATFORM, pose, "paper"),
    "condition_number": lambda pose: kinematics.condition_number(PLATFORM, pose),
    "leg_clearance": lambda pose: kinematics.leg_clearance(PLATFORM, pose),
    "check_pose": lambda pose: kinematics.check_pose(PLATFORM, pose),
    "forward_kinematics guess": lambda pose: kinematics.forward_kinematics(PLATFORM, PLATFORM.home_leg_lengths, pose),
}


def _typed_or_result(kind: str, must_fail: bool, call, value):
    """Run ``call(value)``: a refused kind must raise a typed one-line error; an accepted one may only
    fail with a typed one-line error (a pose outside the workspace) and must give finite numbers."""
    with deadline():
        try:
            result = call(value)
        except EtzdError as exc:
            assert_one_line(exc)
            return exc
        except Exception as exc:  # pragma: no cover - what the fuzz exists to find
            raise AssertionError(f"{kind}: untyped {type(exc).__name__}: {exc}") from exc
    assert not must_fail, f"{kind}: accepted {value!r}, gave {result!r}"
    if result is not None:
        assert np.all(np.isfinite(np.asarray(result, dtype=float))) or kind.startswith("valid"), result
    return result


@FUZZ
@given(case=arrays_of_a_kind(6, np.zeros(6), 0.05, 1e3), call=st.sampled_from(sorted(POSE_CALLS)))
def test_pose_arguments(case, call):
    kind, value, shape = case
    if kind == "None" and call == "forward_kinematics guess":  # valid: no guess, Newton starts from home
        np.testing.assert_allclose(POSE_CALLS[call](value), np.zeros(6), atol=1e-9)
        return
    out = _typed_or_result(kind, ARRAY_KINDS[kind], POSE_CALLS[call], value)
    if kind.startswith("valid") and call in ("leg_lengths", "jacobian exact"):
        assert not isinstance(out, Exception), out
    if ARRAY_KINDS[kind]:
        covered(f"pose: {kind}")


@FUZZ
@given(case=arrays_of_a_kind(6, PLATFORM.home_leg_lengths, 0.01, 1e3))
def test_leg_length_arguments(case):
    kind, value, shape = case
    assume(kind != "valid int")  # integer leg lengths of a 0.57 m platform are unreachable; not what this tests
    out = _typed_or_result(kind, ARRAY_KINDS[kind], lambda v: kinematics.forward_kinematics(PLATFORM, v), value)
    if kind.startswith("valid"):
        assert not isinstance(out, Exception), out
        np.testing.assert_allclose(PLATFORM.leg_lengths(out), np.asarray(value, dtype=float), atol=1e-9)
    if ARRAY_KINDS[kind]:
        covered(f"leg lengths: {kind}")


@FUZZ
@given(case=arrays_of_a_kind(3, np.zeros(3), 1.0, 1e3), matrix=st.sampled_from(["rotation", "euler rate"]))
def test_angle_arguments(case, matrix):
    kind, value, shape = case
    call = kinematics.rotation_matrix if matrix == "rotation" else kinematics.euler_rate_matrix
    out = _typed_or_result(kind, ARRAY_KINDS[kind], call, value)
    if kind.startswith("valid"):
        assert not isinstance(out, Exception), out
    if ARRAY_KINDS[kind]:
        covered(f"euler angles: {kind}")


@FUZZ
@given(case=arrays_of_a_kind(6, np.zeros(6), 0.01, 1e12))
def test_twist_arguments(case):
    kind, value, shape = case
    if kind == "None":  # valid: a path checked without twists
        assert kinematics.check_path(PLATFORM, np.zeros((1, 6)), value) is None
        return
    poses = np.zeros((0, 6) if kind == "valid empty batch" else shape)
    _typed_or_result(kind, ARRAY_KINDS[kind], lambda v: kinematics.check_path(PLATFORM, poses, v), value)
    if ARRAY_KINDS[kind]:
        covered(f"twists: {kind}")


def test_huge_pose_leg_lengths_is_refused_not_inf():
    """The issue's example: ``leg_lengths`` of a huge pose returned inf."""
    expect_error(
        EtzdError, r"^pose: x = 1e\+200 at index \(0,\) is beyond the limit", PLATFORM.leg_lengths, [1e200] * 6
    )
    expect_error(
        EtzdError,
        r"^pose: phi = 1e\+17 at index \(3,\) is beyond the limit \|value\| <= 1000 rad$",
        PLATFORM.leg_lengths,
        [0, 0, 0, 1e17, 0, 0],
    )
    expect_error(
        EtzdError,
        r"^pose: expected numbers of shape \(\.\.\., 6\), got complex numbers$",
        PLATFORM.leg_lengths,
        np.zeros(6) + 1j,
    )


# ================================================================================ platform fields, one by one

BAD_FIELD_VALUES = {
    "boolean": True,
    "numpy boolean": np.bool_(True),
    "string": "0.5",
    "complex": 0.5 + 0j,
    "None": None,
    "nan": float("nan"),
    "inf": float("inf"),
    "negative": -0.5,
    "huge": 1e300,
    "int beyond the double range": 10**400,
    "list": [0.5],
    "dict": {"value": 0.5},
    "date": datetime.date(2024, 1, 1),
}
SCALAR_FIELDS = [
    "home_height",
    "max_leg_speed",
    "max_condition",
    "fk_tolerance",
    "fk_max_iterations",
    "min_leg_clearance",
]


def _fields(**override):
    ref = StewartPlatform.default()
    fields = dict(
        base_joints=ref.base_joints,
        platform_joints=ref.platform_joints,
        home_height=0.5,
        min_leg_length=ref.min_leg_length,
        max_leg_length=ref.max_leg_length,
    )
    return {**fields, **override}


#: Field values that are valid, so not bad input: a string name, and a condition limit that turns the check off.
_VALID_FIELD_VALUES = {("name", "string"), ("max_condition", "huge")}


@pytest.mark.parametrize(
    ("field", "kind"),
    [(f, k) for f in SCALAR_FIELDS + ["name"] for k in sorted(BAD_FIELD_VALUES) if (f, k) not in _VALID_FIELD_VALUES],
)
def test_bad_scalar_field(field, kind):
    value = BAD_FIELD_VALUES[kind]
    expect_error(GeometryError, rf"^{field}: ", StewartPlatform, **_fields(**{field: value}))
    covered(f"platform field: {kind}")


@pytest.mark.parametrize("kind", sorted(BAD_FIELD_VALUES))
@pytest.mark.parametrize("param", ["base_radius", "platform_radius", "stroke", "home_height", "base_half_angle_deg"])
def test_bad_symmetric_parameter(param, kind):
    expect_error(GeometryError, rf"^{param}: ", StewartPlatform.symmetric, **{param: BAD_FIELD_VALUES[kind]})
    covered(f"platform parameter: {kind}")


PLATFORM_ARRAYS = {
    "base_joints": (3, PLATFORM.base_joints, (6,)),
    "platform_joints": (3, PLATFORM.platform_joints, (6,)),
    "min_leg_length": (6, PLATFORM.min_leg_length, ()),
    "max_leg_length": (6, PLATFORM.max_leg_length, ()),
}


@FUZZ
@given(data=st.data(), field=st.sampled_from(sorted(PLATFORM_ARRAYS)))
def test_joint_and_stroke_arrays(data, field):
    width, centre, batch = PLATFORM_ARRAYS[field]
    kind, value, _ = data.draw(arrays_of_a_kind(width, centre, 1e-4, 1e3, batch=batch))
    # integer joints, or one length for all six legs: valid, but (here) degenerate or out of stroke
    assume(not (kind == "valid int" or (kind == "0-d scalar" and width == 6)))
    try:
        with deadline():
            platform = StewartPlatform(**_fields(**{field: value}))
    except EtzdError as exc:
        assert_one_line(exc)
        if ARRAY_KINDS[kind]:
            covered(f"platform array: {kind}")
        return
    assert not ARRAY_KINDS[kind], (kind, field, value)
    assert np.all(np.isfinite(platform.model))


@FUZZ
@given(
    base_radius=st.floats(allow_nan=True, allow_infinity=True),
    platform_radius=st.floats(1e-300, 1e4),
    half_angle=st.floats(-90, 90),
    home_height=st.one_of(st.floats(), st.integers(-(10**20), 10**20)),
    stroke=st.floats(1e-300, 1e300),
)
def test_symmetric_platforms(base_radius, platform_radius, half_angle, home_height, stroke):
    """Any numbers: a platform whose home leg lengths are finite and within its stroke, or a typed error."""
    try:
        with deadline():
            platform = StewartPlatform.symmetric(
                base_radius, platform_radius, half_angle, half_angle, home_height=home_height, stroke=stroke
            )
    except EtzdError as exc:
        assert_one_line(exc)
        return
    home = platform.home_leg_lengths
    assert (
        np.all(np.isfinite(home))
        and np.all(platform.min_leg_length <= home)
        and np.all(home <= platform.max_leg_length)
    )
    assert platform.condition_number(np.zeros(6)) <= platform.max_condition


# ================================================================================================ task arguments

BAD_TASK_PARAMETERS = {
    "boolean": True,
    "string": "0.1",
    "complex": 0.1j,
    "None": None,
    "nan": float("nan"),
    "inf": float("inf"),
    "huge": 1e308,
    "list": [0.1],
}


_TASK_PARAMETERS = [
    (tasks.ellipse, "a"),
    (tasks.ellipse, "psi_amp"),
    (tasks.rhomboid, "d1"),
    (tasks.rhomboid, "period"),
    (tasks.ellipse, "duration"),
]


@pytest.mark.parametrize(
    ("factory", "param", "kind"),
    [
        (factory, param, kind)
        for factory, param in _TASK_PARAMETERS
        for kind in sorted(BAD_TASK_PARAMETERS)
        if (param, kind) != ("duration", "None")  # valid: the default duration
    ],
)
def test_bad_task_parameter(factory, param, kind):
    expect_error(TaskError, rf"^task '{factory.__name__}': {param}: ", factory, **{param: BAD_TASK_PARAMETERS[kind]})
    covered(f"task parameter: {kind}")


@pytest.mark.parametrize(
    ("kind", "kwargs", "pattern"),
    [
        ("period below the limit", dict(period=1e-9), r"period 1e-09 s is below the limit 1e-06 s$"),
        ("period beyond the limit", dict(period=1e7), r"period: 10000000\.0 s is above the limit 1e\+06 s$"),
        ("duration beyond the limit", dict(duration=1e300), r"duration: 1e\+300 s is above the limit 1e\+06 s$"),
        ("amplitude beyond the limit", dict(a=2e3), r"a: 2000\.0 m is beyond the limit \|value\| <= 1000 m$"),
        ("angle amplitude beyond the limit", dict(phi_amp=-2e3), r"phi_amp: -2000\.0 rad is beyond the limit"),
    ],
)
def test_task_parameter_limits(kind, kwargs, pattern):
    expect_error(TaskError, rf"^task 'ellipse': {pattern}", tasks.ellipse, **kwargs)
    covered(f"task parameter: {kind}")


TIMES = {
    "complex": (np.array([0.0, 1j]), r"times: expected numbers, got complex numbers$"),
    "boolean": (np.array([True, False]), r"times: expected numbers, got booleans$"),
    "string": ("3", r"times: expected numbers, got '3'$"),
    "object with None": (np.array([0.0, None]), r"times: expected numbers, got objects"),
    "beyond the limit": (np.array([0.0, 1e300]), r"time 1e\+300 s \(index 1\) is beyond the limit 1e\+06 s$"),
    "nan": (np.array([np.nan]), r"time nan \(index 0\) is not finite$"),
    "negative": (np.array([-1.0]), r"time -1\.0 s \(index 0\) is negative; tasks start at t = 0$"),
    "ragged": ([[0.0], [1.0, 2.0]], r"times: expected numbers, got .* \(ragged or not numeric\)$"),
}


@pytest.mark.parametrize("kind", sorted(TIMES))
def test_bad_sample_times(kind):
    value, pattern = TIMES[kind]
    expect_error(TaskError, rf"^task 'ellipse': {pattern}", tasks.ellipse().sample, value)
    covered(f"task times: {kind}")


def _vector(value):
    return lambda t: np.broadcast_to(np.asarray(value), (np.size(t), 6)) if np.ndim(t) else np.asarray(value)


USER_FUNCTIONS = {
    "raises ZeroDivisionError": (lambda t: 1 / 0, r"pose function failed at t = 0\.0 s: ZeroDivisionError"),
    "raises KeyError": (lambda t: {}["x"], r"pose function failed at t = 0\.0 s: KeyError: 'x'"),
    "raises RecursionError": (lambda t: _recurse(), r"pose function failed at t = 0\.0 s: RecursionError"),
    "raises a multi-line error": (lambda t: _raise(ValueError("a\nb\r\nc")), r"ValueError: a b c$"),
    "raises an EtzdError": (lambda t: _raise(TaskError("inner")), r"pose function failed .*TaskError: inner$"),
    "returns complex": (_vector(np.zeros(6) + 1j), r"got complex numbers$"),
    "returns None": (lambda t: None, r"pose function at t = 0\.0 s: expected numbers of shape \(6,\), got objects"),
    "returns strings": (lambda t: ["0"] * 6, r"got strings$"),
    "returns booleans": (lambda t: [False] * 6, r"got booleans$"),
    "returns the wrong shape": (lambda t: np.zeros(5), r"returned shape \(5,\) at t = 0\.0 s"),
    "returns nan": (_vector(np.full(6, np.nan)), r"pose is not finite at t = 0\.0 s \(x = nan\)$"),
    "returns huge": (_vector(np.full(6, 1e300)), r"pose x = 1e\+300 at t = 0\.0 s is beyond the limit"),
    "returns a generator": (lambda t: (x for x in range(6)), r"got objects"),
}


def _recurse():
    return _recurse()


def _raise(exc):
    raise exc


@pytest.mark.parametrize("kind", sorted(USER_FUNCTIONS))
def test_bad_user_function(kind):
    fn, pattern = USER_FUNCTIONS[kind]
    task = tasks.from_function(fn, _vector(np.zeros(6)), name="user")
    expect_error(TaskError, rf"^task 'user': .*{pattern}", task.sample, np.linspace(0.0, 1.0, 5))
    covered(f"task function: {kind}")


def test_user_function_twists_are_bounded():
    task = tasks.from_function(_vector(np.zeros(6)), _vector(np.full(6, 1e13)), name="fast")
    expect_error(
        TaskError,
        r"^task 'fast': twist x = 1e\+13 at t = 0\.0 s is beyond the limit \|value\| <= 1e\+12 m/s$",
        task.sample,
        np.zeros(2),
    )
    covered("task function: twist beyond the limit")
