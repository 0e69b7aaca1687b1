"""Start ``etzd serve`` as a child process on 127.0.0.1 and end it, for the tests and the benchmark.

:func:`drive_process` binds port 0 (a free port), reads the port from the server's first line,
and kills the process when the block ends, whatever happened; :func:`read_line` waits a bounded
time for a line of its output.
"""

from __future__ import annotations

import contextlib
import json
import selectors
import subprocess
import sys
import time

__all__ = ["drive_process", "read_line", "session_summary"]


def read_line(proc: subprocess.Popen, timeout: float, contains: str = "") -> str:
    """The next line of ``proc``'s output that contains ``contains``, waiting ``timeout`` s at most."""
    deadline = time.monotonic() + timeout
    skipped: list[str] = []  # the lines passed over, the last of which a failure names
    with selectors.DefaultSelector() as selector:
        selector.register(proc.stdout, selectors.EVENT_READ)
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not selector.select(remaining):
                raise TimeoutError(f"no line with {contains!r} from the drive process within {timeout:g} s"
                                   f"{_last(skipped)}")  # fmt: skip
            line = proc.stdout.readline()
            if not line:
                raise EOFError(f"the drive process ended (exit {proc.poll()}) before a line with {contains!r}"
                               f"{_last(skipped)}")  # fmt: skip
            if contains in line:
                return line
            skipped.append(line.strip())


def _last(lines: list[str]) -> str:
    return f"; its last lines: {' | '.join(lines[-3:])}" if lines else ""


def session_summary(proc: subprocess.Popen, timeout: float) -> dict:
    """The next session summary the drive process prints (JSON)."""
    line = read_line(proc, timeout, "session summary ")
    return json.loads(line.split("session summary ", 1)[1])


@contextlib.contextmanager
def drive_process(key_file, *args: str, startup: float = 60.0):
    """``etzd serve --bind 127.0.0.1:0 --key key_file *args`` running; yields ``(proc, port)``."""
    command = [sys.executable, "-m", "etzd", "serve", "--bind", "127.0.0.1:0", "--key", str(key_file), *args]
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
    try:
        line = read_line(proc, startup, "listening on 127.0.0.1:")
        port = int(line.split("listening on 127.0.0.1:", 1)[1].split()[0])
        yield proc, port
    finally:
        proc.kill()
        proc.wait(timeout=10)
        proc.stdout.close()
