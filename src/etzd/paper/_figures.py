"""A reproduction's figures saved by forked processes while this one goes on with the next experiment.

Saving a figure (PNG and SVG, :func:`etzd.plotting.save_figure`) costs this process about half a
second, while the pool's workers wait for the next batch.  Inside ``with DeferredFigures() as
figures:``, :func:`~etzd.plotting.save_figure` in this thread calls :meth:`DeferredFigures.save`,
which checks the targets here (a folder or a FIFO in the way is
refused at once, with the usual error), forks a process that saves the figure by the same calls
(the same bytes), and returns; at most ``limit`` such processes run at once.  The forked process
only saves and leaves by :func:`os._exit`: it ignores Ctrl-C (the parent's), drops the fonts it
inherited (see :func:`_forget_fonts`), and sends its warnings, anything printed and its error
through a pipe that this process reads.  Its error (the same exception, naming the file) is raised
here when the next figure is saved or when the block ends; leaving the block by an interrupt ends
the processes (each removes its temporary file).  Where no process can fork, figures are saved here.
"""

from __future__ import annotations

import collections
import contextlib
import gc
import io
import os
import pickle
import signal
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from .._io import check_output_path
from ..batch.executor import _die_with_parent
from ..errors import OutputError
from ..plotting._save import DEFERRED, _check_formats, _save_here

__all__ = ["DeferredFigures"]

#: Processes saving figures at once (each is about one core for half a second a figure).
LIMIT = 2
#: Seconds an interrupted process has to remove its temporary file before it is killed.
GRACE = 5.0
_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _forget_fonts() -> None:
    """Drop the fonts inherited from the parent: a FreeType face reads its file through a descriptor
    whose offset parent and child share, so both reading glyphs at once corrupts them.  matplotlib
    empties its font cache at a fork; the laid-out mathtext it keeps still holds the parent's faces."""
    from matplotlib import font_manager, mathtext

    font_manager._get_font.cache_clear()
    parsed = getattr(mathtext.MathTextParser, "_parse_cached", None)
    if parsed is not None and hasattr(parsed, "cache_clear"):
        parsed.cache_clear()


def _terminated(signum, frame) -> None:
    raise SystemExit(128 + signum)  # unwinds the save, which removes its temporary file


def _child(fig, stem: Path, formats: tuple[str, ...], fd: int, parent: int) -> None:
    """The forked process: save, send ``(error, warnings, printed)`` to the parent, leave by ``os._exit``.

    It ignores Ctrl-C (the parent's to handle) and ends on SIGTERM, which it is sent when the parent
    ends however it ends (as a pool's worker), removing its temporary file."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, _terminated)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)
        _die_with_parent(parent)
        gc.disable()  # a short life; a collection would copy every page it visits
        printed = io.StringIO()
        sys.stdout = sys.stderr = printed
        error, caught = None, []
        try:
            _forget_fonts()
            with warnings.catch_warnings(record=True) as caught:
                _save_here(fig, stem, formats)
            code = 0
        except BaseException as exc:  # every failure goes back to the parent
            error = exc
        shown = [(str(w.message), w.category) for w in caught]
        try:
            data = pickle.dumps((error, shown, printed.getvalue()))
        except Exception:  # an error that does not pickle: its text
            message = f"{stem}: {type(error).__name__}: {error}"
            data = pickle.dumps((OutputError(message), shown, printed.getvalue()))
        with open(fd, "wb") as pipe:
            pipe.write(data)
    finally:
        os._exit(code)


class _Saving:
    """A forked process saving one figure: its id, the pipe it reports on, its targets, its state."""

    __slots__ = ("pid", "fd", "targets", "reaped")

    def __init__(self, pid: int, fd: int, targets: list[Path]) -> None:
        self.pid, self.fd, self.targets, self.reaped = pid, fd, targets, False

    def exited(self) -> bool:
        """Whether the process has ended (reaped if so); does not wait."""
        if not self.reaped and os.waitpid(self.pid, os.WNOHANG)[0] != 0:
            self.reaped = True
        return self.reaped

    def collect(self) -> bytes:
        """Its report: read to the end of the pipe (the process's end), then reap it."""
        with open(self.fd, "rb", closefd=False) as pipe:
            data = pipe.read()
        if not self.reaped:
            os.waitpid(self.pid, 0)
            self.reaped = True
        os.close(self.fd)
        self.fd = -1
        return data

    def end(self, grace: float | None) -> None:
        """Wait for it; with ``grace`` (it was sent SIGTERM), at most that long, then kill it; once it
        has ended, remove what temporary files it left.

        A process that ends on SIGTERM removes its own as it unwinds, but not one the signal caught
        between creating it and the ``try`` that removes it, so the parent always looks."""
        if grace is None:
            if self.fd >= 0:
                self.collect()
            return
        deadline = time.monotonic() + grace
        while not self.exited():
            if time.monotonic() > deadline:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
                self.reaped = True
            else:
                time.sleep(0.01)
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
        _remove_temporaries(self.targets)


class DeferredFigures:
    """Saves figures in forked processes while this one goes on (see the module's docstring).

    A context manager: leaving the block normally waits for every figure and raises the first error;
    leaving it by an error waits for the figures being saved (their errors ignored), by an
    interrupt ends their processes.

    Parameters
    ----------
    limit : int
        Processes saving at once.
    """

    def __init__(self, limit: int = LIMIT) -> None:
        self._limit = limit
        self._queue: collections.deque = collections.deque()  # _Saving or a callable, in order
        self._token = None

    @staticmethod
    def available() -> bool:
        """Whether figures can be saved by a forked process here."""
        return hasattr(os, "fork") and hasattr(signal, "pthread_sigmask")

    @staticmethod
    def active() -> DeferredFigures | None:
        """The one in effect in this thread (the innermost block), or None."""
        return DEFERRED.get()

    def __enter__(self) -> DeferredFigures:
        self._token = DEFERRED.set(self)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        DEFERRED.reset(self._token)
        if exc_type is None:
            try:
                self.join()
            except BaseException as exc:  # a figure failed, or an interrupt while waiting
                self._abandon(kill=not isinstance(exc, Exception))
                raise
        else:
            self._abandon(kill=not issubclass(exc_type, Exception))

    def save(self, fig, stem: str | os.PathLike, formats: Sequence[str]) -> list[Path]:
        """Save ``fig`` once per format, as :func:`etzd.plotting.save_figure` does, in a forked process.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure (this process may drop or change it afterwards; the copy saved is the fork's).
        stem : path-like
            The files' path without a suffix.
        formats : sequence of str
            The formats.

        Returns
        -------
        list of Path
            The files being written, in the formats' order.
        """
        chosen = _check_formats(formats)
        stem = Path(stem)
        paths = [stem.with_name(f"{stem.name}.{fmt}") for fmt in chosen]
        targets = [check_output_path(path) for path in paths]
        self._reap(block=False)
        while sum(isinstance(item, _Saving) for item in self._queue) >= self._limit:
            self._reap(block=True, first=True)
        if not self.available():
            self.join()
            return _save_here(fig, stem, chosen)
        self._fork(fig, stem, chosen, targets)
        return paths

    def then(self, action: Callable[[], object]) -> None:
        """Call ``action`` here once every figure given so far is saved (at once if none is pending).

        Parameters
        ----------
        action : callable
            Called without arguments; not called if a figure before it fails.
        """
        self._queue.append(action)
        self._reap(block=False)

    def join(self) -> None:
        """Wait for every figure; run the actions waiting on them; raise the first error.

        Raises
        ------
        Exception
            What saving a figure raised (an :class:`~etzd.errors.OutputError` naming the file if
            its process ended without saying).
        """
        self._reap(block=True)

    def _fork(self, fig, stem: Path, formats: tuple[str, ...], targets: list[Path]) -> None:
        read_fd, write_fd = os.pipe()
        parent = os.getpid()
        signal.pthread_sigmask(signal.SIG_BLOCK, _SIGNALS)  # none lands between the fork and the record
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)  # fork() of a process with threads
                pid = os.fork()
            if pid == 0:
                try:
                    os.close(read_fd)
                    _child(fig, stem, formats, write_fd, parent)
                finally:
                    os._exit(1)
            os.close(write_fd)
            self._queue.append(_Saving(pid, read_fd, targets))
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, _SIGNALS)

    def _reap(self, block: bool, first: bool = False) -> None:
        """Take finished work off the front of the queue (waiting for it if ``block``)."""
        while self._queue:
            item = self._queue[0]
            if not isinstance(item, _Saving):
                self._queue.popleft()
                item()
                continue
            if not block and not item.exited():
                return
            data = item.collect()
            self._queue.popleft()
            self._deliver(item, data)
            if first:
                first = block = False  # the one wanted is done; take what else is ready

    def _deliver(self, item: _Saving, data: bytes) -> None:
        """Pass on a finished process's warnings and printed text; raise its error (the rest of the
        queue is then dropped)."""
        try:
            error, shown, printed = pickle.loads(data) if data else (None, [], "")
        except Exception as exc:
            error, shown, printed = OutputError(f"{item.targets[0]}: cannot read the figure's report: {exc}"), [], ""
        if not data:
            _remove_temporaries(item.targets)
            error = OutputError(f"{item.targets[0]}: the process saving this figure ended without finishing")
        for message, category in shown:
            warnings.warn(message, category, stacklevel=4)
        if printed:
            sys.stderr.write(printed)
        if error is not None:
            self._abandon(kill=False)
            raise error

    def _abandon(self, kill: bool) -> None:
        """Drop the queue: wait for the processes (``kill``: end them first); no action runs."""
        saving = [item for item in self._queue if isinstance(item, _Saving)]
        self._queue.clear()
        if kill:
            for item in saving:
                if not item.exited():
                    os.kill(item.pid, signal.SIGTERM)
        for item in saving:
            item.end(GRACE if kill else None)


def _remove_temporaries(targets: Sequence[Path]) -> None:
    """Remove what a killed saving process left beside its targets (:func:`etzd._io.atomic_path`'s names)."""
    for target in targets:
        for tmp in target.parent.glob(f".{target.name}.*.tmp"):
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
