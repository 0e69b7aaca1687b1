"""Writing an output never destroys what is at the path: etzd writes regular files only (an absent path
is created, a regular file replaced, a symlink written through), refuses anything else naming the path,
and an error while writing names the target, never the temporary file beside it."""

from __future__ import annotations

import errno
import os
import re
import stat

import pytest

from _fuzz_kinds import covered
from etzd._io import atomic_path, atomic_write_text, check_output_folder
from etzd.cli import main
from etzd.errors import OutputError


def _fifo(path):
    os.mkfifo(path)


def _device(path):
    try:
        os.mknod(path, 0o600 | stat.S_IFCHR, os.makedev(1, 7))  # the numbers of /dev/full
    except PermissionError:
        pytest.skip("creating a device node needs root")


def _folder(path):
    path.mkdir()


def _socket(path):
    import socket

    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(path))
    sock.close()


KINDS = {"a FIFO (named pipe)": _fifo, "a character device": _device, "a folder": _folder, "a socket": _socket}


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_a_target_that_is_not_a_regular_file_is_refused_and_kept(kind, tmp_path):
    target = tmp_path / "out.xml"
    KINDS[kind](target)
    before = os.lstat(target)
    with pytest.raises(OutputError, match=re.escape(f"{target}: is {kind}")):
        atomic_write_text(target, "data")
    after = os.lstat(target)
    assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode) and after.st_ino == before.st_ino
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.xml"]  # no temporary file left
    covered(f"output target: {kind}")


@pytest.mark.parametrize("kind", sorted(KINDS))
def test_a_symlink_to_something_not_regular_is_refused(kind, tmp_path):
    real = tmp_path / "real"
    KINDS[kind](real)
    link = tmp_path / "link.xml"
    link.symlink_to(real)
    with pytest.raises(OutputError, match=re.escape(f"{link}: is {kind} (through the link to {real})")):
        atomic_write_text(link, "data")
    assert link.is_symlink()
    covered(f"output target: a symlink to {kind}")


def test_a_symlink_to_a_regular_file_is_written_through(tmp_path):
    real = tmp_path / "data" / "real.txt"
    real.parent.mkdir()
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic_write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"
    dangling = tmp_path / "dangling.txt"
    dangling.symlink_to(tmp_path / "data" / "absent.txt")
    atomic_write_text(dangling, "made")
    assert dangling.is_symlink() and (tmp_path / "data" / "absent.txt").read_text() == "made"


def test_a_parent_that_is_a_file_is_named(tmp_path):
    (tmp_path / "plain").write_text("x")
    with pytest.raises(OutputError, match=r"cannot create the output folder: .*plain is not a folder"):
        atomic_write_text(tmp_path / "plain" / "sub" / "out.txt", "data")
    with pytest.raises(OutputError, match=r"plain: is a regular file, not a folder"):
        check_output_folder(tmp_path / "plain")
    covered("output folder: a file")


def test_a_failed_write_names_the_target_not_the_temporary(tmp_path, monkeypatch):
    target = tmp_path / "out.txt"
    target.write_text("kept")

    def full(src, dst):
        raise OSError(errno.ENOSPC, "No space left on device", src)

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OSError, match="No space left on device") as info:
        with atomic_path(target) as tmp:
            tmp.write_text("new")
    assert info.value.filename == str(target)
    assert target.read_text() == "kept" and sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]
    covered("output: a full disk")


def test_mujoco_model_refuses_a_device_at_out(tmp_path, capsys):
    pytest.importorskip("mujoco")
    target = tmp_path / "full"
    _device(target)
    assert main(["mujoco-model", "--out", str(target)]) != 0
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and str(target) in err and "character device" in err
    assert stat.S_ISCHR(os.lstat(target).st_mode)


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("../../escaped", "holds a path separator"),
        ("/an/absolute/stem", "holds a path separator"),
        ("sub/name", "holds a path separator"),
        ("..", "starts with a dot"),
        (".hidden", "starts with a dot"),
        ("runs", "the name of a folder etzd keeps in --out"),
        ("x" * 10_000, "is 10000 characters, more than 120"),
        ("a\nb", "holds a control character"),
        ("", "expected a file name"),
    ],
)
def test_sweep_names_stay_inside_out(name, message, tmp_path, capsys):
    out = tmp_path / "deep" / "o"
    args = ["sweep", "--task", "rhomboid", "--controller", "zd", "--param", "lambda", "--values", "10,20"]
    assert main([*args, "--duration", "0.05", "--quiet", "--out", str(out), "--name", name]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and message in err and len(err) < 300
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*")) in ([], ["deep"], ["deep", "deep/o"])
    covered(f"sweep --name {name[:20]!r}")


def test_a_task_name_with_separators_makes_a_safe_stem(tmp_path):
    from etzd import tasks
    from etzd.batch import run_sweep, sweep_configs

    tasks.TASKS.add("a,b/c", tasks.rhomboid, "a rhomboid under an awkward name", replace=True)
    try:
        specs = sweep_configs("a,b/c", ["zd"], "lambda", [10.0, 20.0], None, None, duration=0.05)
        output = run_sweep(specs, "lambda", tmp_path, progress=False, workers=1)
    finally:
        tasks.TASKS._entries.pop("a,b/c")
        tasks.TASKS._descriptions.pop("a,b/c")
    assert output.csv.parent == tmp_path and output.csv.name == "sweep_a,b_c_lambda.csv"


def test_a_file_named_like_a_builtin_task_does_not_replace_it(tmp_path, monkeypatch):
    from etzd import RunConfig

    monkeypatch.chdir(tmp_path)
    rows = "".join(f"{0.1 * k:g},{0.001 * k:g},0,0,0,0,0\n" for k in range(6))
    (tmp_path / "rhomboid").write_text("t,x,y,z,phi,theta,psi\n" + rows)
    config = RunConfig("rhomboid", "zd", lam=50.0, duration=0.05)
    assert config.resolved().task == "rhomboid" and config.resolved().duration == 0.05
    assert RunConfig("./rhomboid", "zd", lam=50.0).resolved().task == str(tmp_path / "rhomboid")
    covered("a file named like a built-in task")


@pytest.mark.parametrize(
    "command",
    [
        ["run", "--task", "rhomboid", "--controller", "zd", "--duration", "0.05"],
        [
            "sweep",
            "--task",
            "rhomboid",
            "--controller",
            "zd",
            "--param",
            "lambda",
            "--values",
            "10,20",
            "--duration",
            "0.05",
        ],
    ],
    ids=["run", "sweep"],
)
def test_an_out_that_is_a_file_is_refused_before_the_work(command, tmp_path, capsys):
    target = tmp_path / "plain"
    target.write_text("kept")
    assert main([*command, "--quiet", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and f"{target}: is a regular file, not a folder" in err
    assert target.read_text() == "kept"
    covered(f"{command[0]} --out a file")
