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
