"""Cases in worker processes that can be killed: the per-case wall limit.

A worker is ``python -m sweepopt.bench.worker``: it imports the planners once, then reads one case
(a JSON line) at a time on stdin and answers on its original stdout, which it keeps for these
messages alone (whatever a library prints goes to ``/dev/null``).  It sends the instance's size once
loaded, then the row.  :func:`run_isolated` hands one case to this thread's worker and waits for the
row; past ``case.case_limit`` it reads the worker's peak memory, kills it and returns a ``timeout``
row; a worker that dies is a ``crash`` row.  The next case gets a fresh worker.

The same function runs the local batch (one thread per worker) and the Dask batch (a task on a Dask
worker, which keeps its own worker processes), so both keep the limit the same way.
"""

from __future__ import annotations

import json
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from ..errors import BatchError
from .case_run import blank_row, memory_mb
from .cases import Case

__all__ = ["run_isolated", "Worker", "stop_all_workers", "allow_workers", "START_TIMEOUT"]

START_TIMEOUT = 120.0
"""Seconds a new worker may take to import the planners (not counted in any case's limit)."""

POLL = 0.5
"""Seconds a wait for a worker's message blocks at most before it looks whether the worker was killed."""

_LIVE: set["Worker"] = set()
_LIVE_LOCK = threading.Lock()
_STOPPING = threading.Event()
"""Set by :func:`stop_all_workers`: no worker may start until :func:`allow_workers` (a new batch)."""
_LOCAL = threading.local()


def _env() -> dict[str, str]:
    """The worker imports the same sweepopt as this process (a source checkout works too)."""
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = os.pathsep.join([src] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p])
    return env


class Worker:
    """A worker process and the messages read from it."""

    def __init__(self) -> None:
        self.stderr = tempfile.TemporaryFile()
        try:
            self.proc = subprocess.Popen([sys.executable, "-m", "sweepopt.bench.worker"], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=self.stderr, env=_env(),
                                         start_new_session=True)  # Ctrl-C reaches the batch, which stops us
        except OSError as e:
            raise BatchError(f"cannot start a bench worker process: {e}") from None
        self._buf = b""
        self.killed = False
        self._sel = selectors.DefaultSelector()
        self._sel.register(self.proc.stdout, selectors.EVENT_READ)
        with _LIVE_LOCK:
            _LIVE.add(self)
        if _STOPPING.is_set():  # the batch was interrupted while this worker started
            self.kill()
            raise BatchError("the batch is stopping")
        ready = self.receive(time.monotonic() + START_TIMEOUT)
        if not ready or "ready" not in ready:
            tail = self.stderr_tail()
            self.kill()
            raise BatchError(f"a bench worker process did not start{': ' + tail if tail else ''}")

    @property
    def pid(self) -> int:
        return self.proc.pid

    def send(self, case: Case) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write((json.dumps(case.to_dict()) + "\n").encode())
        self.proc.stdin.flush()

    def receive(self, deadline: float | None) -> dict[str, Any] | None:
        """The next message; ``None`` when the worker died (end of its output) or ``deadline`` passed
        (:attr:`expired` tells which)."""
        self.expired = False
        fd = self.proc.stdout.fileno()  # type: ignore[union-attr]
        while b"\n" not in self._buf:
            wait = None if deadline is None else deadline - time.monotonic()
            if wait is not None and wait <= 0:
                self.expired = True
                return None
            # never block for long: another thread may kill this worker (Ctrl-C) and close its pipe,
            # and a select() on a pipe closed under it may never wake (the batch then hung on exit)
            if self.killed:
                return None
            try:
                if not self._sel.select(POLL if wait is None else min(wait, POLL)):
                    continue
                chunk = os.read(fd, 1 << 16)
            except (OSError, ValueError):  # closed by kill() meanwhile
                return None
            if not chunk:
                return None
            self._buf += chunk
        line, self._buf = self._buf.split(b"\n", 1)
        return json.loads(line)

    def stderr_tail(self) -> str:
        try:
            self.stderr.seek(0)
            lines = [ln.strip() for ln in self.stderr.read().decode(errors="replace").splitlines() if ln.strip()]
        except (OSError, ValueError):
            return ""
        return lines[-1][:300] if lines else ""

    def kill(self) -> None:
        self.killed = True
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)  # the worker and anything it started
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout):
            try:
                f.close()  # type: ignore[union-attr]
            except (OSError, BrokenPipeError):
                pass
        self._sel.close()
        self.stderr.close()
        with _LIVE_LOCK:
            _LIVE.discard(self)


def stop_all_workers(interrupted: bool = False) -> None:
    """Kill every worker process this process started; after an interruption, let none start until
    :func:`allow_workers` (a thread may be starting one at this very moment)."""
    if interrupted:
        _STOPPING.set()
    with _LIVE_LOCK:
        live = list(_LIVE)
    for w in live:
        w.kill()


def allow_workers() -> None:
    """Let workers start again (a new batch in this process)."""
    _STOPPING.clear()


def _worker() -> Worker:
    w = getattr(_LOCAL, "worker", None)
    if w is None or w.proc.poll() is not None:
        try:
            w = Worker()
        except BatchError:  # once more: a start can be cut short from outside (a kill, memory pressure)
            if _STOPPING.is_set():
                raise
            w = Worker()
        _LOCAL.worker = w
    return w


def _drop_worker() -> None:
    w = getattr(_LOCAL, "worker", None)
    if w is not None:
        w.kill()
    _LOCAL.worker = None


def run_isolated(case: Case | dict[str, Any]) -> dict[str, Any]:
    """Run ``case`` in this thread's worker process, under its ``case_limit``; return its row."""
    if isinstance(case, dict):  # as a Dask task receives it
        case = Case(**case)
    worker = _worker()
    row = blank_row(case)
    start = time.monotonic()
    deadline = None if case.case_limit is None else start + case.case_limit
    try:
        worker.send(case)
    except (BrokenPipeError, OSError):
        pass  # it died meanwhile: receive() below sees the end of its output
    while True:
        msg = worker.receive(deadline)
        if msg is None:
            break
        if "sizes" in msg:
            row.update(msg["sizes"])
            continue
        return msg["row"]
    elapsed = round(time.monotonic() - start, 4)
    if worker.expired:
        row.update(status="timeout", seconds=elapsed, peak_memory_mb=memory_mb(worker.pid)[1],
                   error=f"stopped at the case limit of {case.case_limit:g} s")
    else:
        code = worker.proc.wait()
        how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        tail = worker.stderr_tail()
        row.update(status="crash", seconds=elapsed, error=f"worker process died ({how}){': ' + tail if tail else ''}")
    _drop_worker()
    return row
