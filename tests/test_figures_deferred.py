"""A reproduction's figures saved by forked processes (etzd.paper._figures): the same bytes as saved in
place, the same error, every process joined before the reproduction returns, none left after an error."""

import errno
import os
import time

import pytest

from etzd import paper
from etzd.errors import OutputError
from etzd.paper import _figures, registry
from etzd.paper._figures import DeferredFigures
from etzd.plotting import save_figure
from etzd.plotting._save import _finish
from etzd.plotting._style import _new_figure, _style

pytestmark = pytest.mark.skipif(not DeferredFigures.available(), reason="no fork here")


@pytest.fixture(autouse=True)
def _deterministic_svg(monkeypatch):
    """SVGs carry a date and random ids unless these are fixed."""
    import matplotlib as mpl

    monkeypatch.setenv("SOURCE_DATE_EPOCH", "0")
    monkeypatch.setitem(mpl.rcParams, "svg.hashsalt", "etzd-test")


def _figure(title: str):
    with _style():
        fig = _new_figure((4.0, 3.0))
        ax = fig.add_subplot()
        ax.plot([0, 1, 2, 3], [0, 1, 4, 9], label=r"$\lambda^2$ (1/s)")
        ax.set_xlabel(r"$\gamma$ in 1/s")
        ax.set_title(title)
        ax.legend()
        _finish(fig)  # as etzd's plotting functions end: inside a reproduction, the saving process lays it out
    return fig


def _pids(figures: DeferredFigures) -> list[int]:
    return [item.pid for item in figures._queue if isinstance(item, _figures._Saving)]


def _gone(pid: int) -> bool:
    """Whether ``pid`` is no child of this process any more (reaped)."""
    try:
        os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return True
    return False


@pytest.fixture
def forked(monkeypatch):
    """The ids of the processes forked during the test."""
    pids, fork = [], os.fork

    def recording():
        pid = fork()
        pids.append(pid)
        return pid

    monkeypatch.setattr(os, "fork", recording)
    return pids


def _temporaries(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_deferred_bytes_are_those_saved_in_place(tmp_path, forked):
    here, there = tmp_path / "here", tmp_path / "there"
    here.mkdir()
    titles = ["one", "two"]
    for title in titles:
        save_figure(_figure(title), here / title, ("png", "svg"))
    assert forked == []
    with DeferredFigures():
        for title in titles:
            fig = _figure(title)
            assert fig._etzd_layout_pending  # laid out by the process that saves it, not by this one
            assert save_figure(fig, there / title, ("png", "svg")) == [there / f"{title}.png", there / f"{title}.svg"]
            _figure("drawn meanwhile").savefig(os.devnull, format="png")  # this process's fonts in use meanwhile
    assert len(forked) == 2 and DeferredFigures.active() is None
    for title in titles:
        for fmt in ("png", "svg"):
            assert (there / f"{title}.{fmt}").read_bytes() == (here / f"{title}.{fmt}").read_bytes(), (title, fmt)
    assert _temporaries(there) == []


def _failing(fig):
    """A figure whose save fails half-way through writing, as a full disk would."""

    def savefig(handle, **kwargs):
        handle.write(b"half a figure")
        raise OSError(errno.ENOSPC, "No space left on device")

    fig.savefig = savefig
    return fig


def test_a_failed_save_raises_the_in_place_error_and_leaves_nothing(tmp_path):
    with pytest.raises(OSError) as in_place:
        save_figure(_failing(_figure("x")), tmp_path / "a" / "fig", ("png",))
    start = time.perf_counter()
    with pytest.raises(OSError) as deferred, DeferredFigures() as figures:
        figures.save(_failing(_figure("x")), tmp_path / "b" / "fig", ("png",))
        pids = _pids(figures)
        time.sleep(0.2)
    assert time.perf_counter() - start < 5
    assert type(deferred.value) is type(in_place.value)
    assert str(deferred.value) == str(in_place.value).replace(f"{os.sep}a{os.sep}", f"{os.sep}b{os.sep}")
    assert deferred.value.filename == str(tmp_path / "b" / "fig.png")
    assert list((tmp_path / "b").iterdir()) == []
    assert all(_gone(pid) for pid in pids)


def test_without_fork_figures_are_saved_in_place(tmp_path, monkeypatch, forked):
    monkeypatch.setattr(DeferredFigures, "available", staticmethod(lambda: False))
    with DeferredFigures():
        save_figure(_figure("x"), tmp_path / "fig", ("png",))
        assert (tmp_path / "fig.png").exists()
    assert forked == []


def test_a_target_in_the_way_is_refused_before_any_fork(tmp_path):
    (tmp_path / "fig.png").mkdir()
    with pytest.raises(OutputError) as in_place:
        save_figure(_figure("x"), tmp_path / "fig", ("png",))
    with DeferredFigures() as figures, pytest.raises(OutputError) as deferred:
        figures.save(_figure("x"), tmp_path / "fig", ("png",))
    assert str(deferred.value) == str(in_place.value)
    assert _pids(figures) == []


def test_actions_wait_for_the_figures_before_them_and_not_after_a_failure(tmp_path):
    done = []
    with pytest.raises(OSError), DeferredFigures() as figures:
        figures.then(lambda: done.append("before"))
        figures.save(_figure("ok"), tmp_path / "ok", ("png",))
        figures.then(lambda: done.append((tmp_path / "ok.png").exists()))
        figures.save(_failing(_figure("x")), tmp_path / "bad", ("png",))
        figures.then(lambda: done.append("after the failure"))
    assert done == ["before", True]


def _slow_save(monkeypatch, seconds: float):
    """The forked process takes ``seconds`` inside the atomic write (its temporary file exists)."""
    saved = _figures._save_here

    def slow(fig, stem, formats):
        def savefig(handle, **kwargs):
            handle.write(b"part")
            time.sleep(seconds)
            raise AssertionError("not reached")

        if seconds > 1:
            fig.savefig = savefig
        else:
            time.sleep(seconds)
        return saved(fig, stem, formats)

    monkeypatch.setattr(_figures, "_save_here", slow)


def _interrupt_while_writing(folder) -> list[int]:
    """Ctrl-C while a forked process is writing a figure into ``folder``; the processes' ids."""
    with pytest.raises(KeyboardInterrupt), DeferredFigures() as figures:
        figures.save(_figure("x"), folder / "fig", ("png",))
        pids = _pids(figures)
        deadline = time.monotonic() + 10
        while not _temporaries(folder) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert _temporaries(folder)  # the child is writing
        raise KeyboardInterrupt
    return pids


def test_an_interrupt_ends_the_saving_processes_and_their_temporary_files(tmp_path, monkeypatch):
    _slow_save(monkeypatch, 60.0)
    start = time.perf_counter()
    pids = _interrupt_while_writing(tmp_path)
    assert time.perf_counter() - start < _figures.GRACE
    assert all(_gone(pid) for pid in pids)
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_removes_a_temporary_file_its_process_did_not(tmp_path, monkeypatch):
    # the temporary file of an atomic write exists a moment before the ``try`` that removes it: a
    # SIGTERM landing there leaves it, so the parent removes what an ended process left
    def stray(fig, stem, formats):
        (stem.parent / f".{stem.name}.png.stray.tmp").write_bytes(b"part")
        time.sleep(60)

    monkeypatch.setattr(_figures, "_save_here", stray)
    pids = _interrupt_while_writing(tmp_path)
    assert all(_gone(pid) for pid in pids)
    assert list(tmp_path.iterdir()) == []


def _experiment(monkeypatch, func):
    monkeypatch.setitem(
        registry.EXPERIMENTS, "t-figure", registry.Experiment("t-figure", "test", "a figure", func, lambda s: "")
    )


def test_reproduce_returns_after_every_figure_and_summary(tmp_path, monkeypatch, forked):
    _slow_save(monkeypatch, 0.5)

    def func(ctx):
        ctx.figure(_figure("a"), "t-a")
        ctx.figure(_figure("b"), "t-b")
        return {}

    _experiment(monkeypatch, func)
    result = paper.reproduce(tmp_path, only=["t-figure"], report=False, workers=1, progress=False, formats=("png",))
    assert result.summaries["t-figure"]["files"] == ["t-a.png", "t-b.png"]
    assert sorted(p.name for p in tmp_path.glob("t-*")) == ["t-a.png", "t-b.png", "t-figure.json"]
    assert _temporaries(tmp_path) == []
    assert len(forked) == 2 and all(_gone(pid) for pid in forked)


def test_a_failed_experiment_leaves_no_process_and_no_summary(tmp_path, monkeypatch, forked):
    _slow_save(monkeypatch, 0.3)

    def func(ctx):
        ctx.figure(_figure("a"), "t-a")
        raise RuntimeError("the experiment failed")

    _experiment(monkeypatch, func)
    with pytest.raises(RuntimeError, match="the experiment failed"):
        paper.run("t-figure", tmp_path, workers=1, progress=False, formats=("png",))
    assert (tmp_path / "t-a.png").exists()  # what was on its way is finished, not lost
    assert not (tmp_path / "t-figure.json").exists()
    assert _temporaries(tmp_path) == []
    assert len(forked) == 1 and all(_gone(pid) for pid in forked)


def test_an_interrupt_while_waiting_at_the_end_ends_the_saving_processes(tmp_path, monkeypatch):
    import signal

    _slow_save(monkeypatch, 60.0)

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    start = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt), DeferredFigures() as figures:
            figures.save(_figure("x"), tmp_path / "fig", ("png",))
            pids = _pids(figures)
            signal.setitimer(signal.ITIMER_REAL, 0.5)  # Ctrl-C while the block's end waits for the figure
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert time.perf_counter() - start < _figures.GRACE
    assert all(_gone(pid) for pid in pids)
    assert list(tmp_path.iterdir()) == []
