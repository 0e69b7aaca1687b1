"""Executors that compute runs: the local process pool (the default) and Dask distributed.

Any :class:`concurrent.futures.Executor` computes runs (a thread pool, a process pool, Dask's
``client.get_executor()``); this module builds the two the command line offers and says how many
runs one of them computes at once.  Dask is an optional extra (``pip install 'etzd[dask]'``),
imported only when asked for.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Iterator, Mapping

from ..errors import EtzdError

__all__ = ["LocalPool", "executor_workers", "dask_executor", "batch_executor", "SCHEDULER_ENV"]

#: Environment variable naming a Dask scheduler (``tcp://host:port``) when ``--scheduler`` is not given.
SCHEDULER_ENV = "ETZD_SCHEDULER"


#: Seconds between two looks of a worker at its parent (the portable orphan check).
PARENT_POLL_SECONDS = 0.5
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent: int) -> None:
    """End this worker when the process ``parent`` ends, even by ``kill -9``.

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGTERM)``; everywhere (and as a second line): a daemon thread
    that sends this process SIGTERM once its parent id is no longer ``parent``.
    """
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_SECONDS)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="etzd-parent-watch", daemon=True).start()
    if os.getppid() != parent:  # the parent died before prctl took effect
        os.kill(os.getpid(), signal.SIGTERM)


def _init_worker(parent: int) -> None:
    # Ctrl-C reaches the whole process group; the parent decides what to keep and stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A forked worker inherits the command line's SIGTERM handler; a worker just ends on SIGTERM.
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent(parent)


class LocalPool:
    """A local process pool (fork where available) that can be replaced when a worker dies.

    Its workers ignore SIGINT (the parent decides what to keep), end on SIGTERM and end with the
    parent, however it ends (``PR_SET_PDEATHSIG`` on Linux, and a thread watching the parent).

    A killed worker breaks a :class:`~concurrent.futures.ProcessPoolExecutor` for good; ``renew()``
    shuts the broken one down and starts a fresh one.  Use as a context manager.

    Parameters
    ----------
    workers : int
        Worker processes.
    """

    def __init__(self, workers: int) -> None:
        self.workers = workers
        method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
        self._context = multiprocessing.get_context(method)
        self.executor = self._start()

    def _start(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(
            self.workers, mp_context=self._context, initializer=_init_worker, initargs=(os.getpid(),)
        )

    def renew(self) -> cf.Executor:
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.executor = self._start()
        return self.executor

    def __enter__(self) -> LocalPool:
        return self

    def __exit__(self, *exc) -> None:
        self.executor.shutdown(wait=True, cancel_futures=True)


def executor_workers(executor: cf.Executor) -> int:
    """How many runs ``executor`` computes at once.

    Parameters
    ----------
    executor : concurrent.futures.Executor
        A Dask client's executor, a pool, or any executor.

    Returns
    -------
    int
        A Dask client's threads, a pool's workers, else the cores.
    """
    client = getattr(executor, "_client", None)
    if client is not None:
        with contextlib.suppress(Exception):
            return max(1, sum(client.nthreads().values()))
    workers = getattr(executor, "_max_workers", None)
    if isinstance(workers, int) and workers > 0:
        return workers
    return os.cpu_count() or 1


#: Most worker processes of a ``--cluster local:N`` per core of this machine (each runs one run at a time).
MAX_WORKERS_PER_CORE = 4


def _parse_cluster(text: str) -> int:
    kind, _, count = text.partition(":")
    shown = repr(text) if len(text) <= 60 else repr(text[:57] + "...")
    if kind != "local" or not count.isdigit() or len(count) > 6 or int(count) < 1:
        raise EtzdError(f"--cluster: expected local:N (N local Dask worker processes), got {shown}")
    limit = MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
    if int(count) > limit:
        raise EtzdError(
            f"--cluster: {int(count)} workers is more than {limit} ({MAX_WORKERS_PER_CORE} per core of this "
            f"machine's {os.cpu_count() or 1}); a worker runs one run at a time, so more only compete for the cores"
        )
    return int(count)


def check_scheduler_address(address: str) -> str:
    """``address`` if it is ``[tcp://]host:port`` with a port in 1..65535 (or another scheme Dask knows),
    else one line naming it, at once rather than after a connection time-out."""
    shown = repr(address) if len(address) <= 60 else repr(address[:57] + "...")
    scheme, sep, rest = address.rpartition("://")
    if sep and scheme not in ("tcp", "tls", "inproc", "ucx", "ws", "wss"):
        raise EtzdError(f"--scheduler: unknown protocol {scheme!r} in {shown} (expected tcp://host:port)")
    host, colon, port = (rest if sep else address).rpartition(":")
    if (scheme or "tcp") in ("tcp", "tls", "ws", "wss") and colon:
        if not port.isdigit() or not 1 <= int(port) <= 65535:
            raise EtzdError(f"--scheduler: port {port!r} of {shown} is not a port number (1 to 65535)")
        if not host:
            raise EtzdError(f"--scheduler: {shown} names no host (expected tcp://host:port)")
    return address


#: Dask configuration of a ``--cluster local:N`` cluster; the nanny hands it to its worker processes.
#: * Dask's nanny starts workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which returns freed memory to
#:   the system at once and (setting it turns off glibc's adaptive mmap threshold) maps and faults in
#:   afresh every array of 128 KiB or more: about 260 page faults per 1 s run, 5-10% more CPU per run
#:   than in a pool worker.  Runs keep little memory: glibc's default is kept (a value the user set in
#:   the environment still reaches the workers).
#: * The statistical profiler samples every worker 100 times a second, for a dashboard this cluster
#:   does not advertise: about 2% of a 2-core machine.
LOCAL_CLUSTER_CONFIG = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
}


def _dask():
    try:
        import dask
        from dask import distributed
    except ImportError:
        raise EtzdError("a Dask scheduler or cluster needs Dask: pip install 'etzd[dask]'") from None
    return dask, distributed


@contextlib.contextmanager
def dask_executor(scheduler: str | None = None, cluster: str | None = None) -> Iterator[cf.Executor]:
    """A Dask executor on the scheduler at ``scheduler`` (``tcp://host:port``), or on a local cluster
    ``cluster = "local:N"`` (N worker processes of one thread each, on 127.0.0.1), closed on exit.

    The workers must be able to import etzd; runs travel to them as configurations and come back as
    records, so no file system is shared.

    Parameters
    ----------
    scheduler : str, optional
        A scheduler's address, ``tcp://host:port``.
    cluster : str, optional
        ``"local:N"``: a local cluster of N worker processes.

    Yields
    ------
    concurrent.futures.Executor
        The client's executor, valid inside the ``with`` block.

    Raises
    ------
    EtzdError
        For both or neither of ``scheduler`` and ``cluster``, a bad ``cluster``, a scheduler that
        cannot be reached, or Dask not installed.
    """
    if (scheduler is None) == (cluster is None):
        raise EtzdError("give a Dask scheduler address or a local cluster, not both")
    if cluster is not None:
        _parse_cluster(cluster)  # before Dask is imported or anything started
    else:
        check_scheduler_address(scheduler)
    dask, distributed = _dask()
    with contextlib.ExitStack() as stack:  # closes the client, then the cluster, then the config
        local = None
        if cluster is not None:
            # Held while the cluster lives: a nanny reads it again when it restarts a lost worker.
            stack.enter_context(dask.config.set(LOCAL_CLUSTER_CONFIG))
            local = distributed.LocalCluster(
                n_workers=_parse_cluster(cluster),
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",
            )
            stack.callback(local.close)
        if local is None:
            check_scheduler_address(scheduler)
        try:
            client = distributed.Client(local if local is not None else scheduler, timeout=30)
        except (OSError, TimeoutError, ValueError) as exc:
            raise EtzdError(f"--scheduler {scheduler}: cannot connect: {exc}") from None
        stack.callback(client.close)
        yield client.get_executor(pure=False)


@contextlib.contextmanager
def batch_executor(
    scheduler: str | None = None, cluster: str | None = None, environ: Mapping[str, str] | None = None
) -> Iterator[cf.Executor | None]:
    """The executor the command line asked for: ``--cluster local:N``, ``--scheduler ADDRESS`` or ``$ETZD_SCHEDULER``.

    Parameters
    ----------
    scheduler : str, optional
        ``--scheduler``.
    cluster : str, optional
        ``--cluster``.
    environ : mapping, optional
        Where ``ETZD_SCHEDULER`` is looked up; ``os.environ`` when omitted.

    Yields
    ------
    concurrent.futures.Executor or None
        A Dask executor (:func:`dask_executor`), or None (the local process pool) when none is given.

    Raises
    ------
    EtzdError
        When both ``scheduler`` and ``cluster`` are given.
    """
    environ = os.environ if environ is None else environ
    if scheduler is not None and cluster is not None:
        raise EtzdError("--scheduler and --cluster: give one of them")
    if scheduler is None and cluster is None:
        scheduler = environ.get(SCHEDULER_ENV) or None
    if scheduler is None and cluster is None:
        yield None
        return
    with dask_executor(scheduler, cluster) as executor:
        yield executor
