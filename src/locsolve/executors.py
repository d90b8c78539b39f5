"""Where work runs: in this process, on a process pool, or on a dask.distributed cluster.

Every executor offers ``imap(fn, items)``, yielding ``(index, result)`` as items finish, so a
caller can show progress and still put results back in order.  ``fn`` must be a picklable
module-level function; results depend only on the item (seeds travel inside the items), so the
same inputs give the same numbers on every executor.

Items are taken from ``items`` only when a worker is free for them, and the next one only after
the caller has had a result: an iterator of items that stops yielding starts nothing more (a
batch told to stop lets its running solves end and starts no other).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, wait
from contextlib import contextmanager
from typing import Any

from locsolve.errors import ExecutorError


class Serial:
    name = "serial"
    workers = 1

    def imap(self, fn: Callable, items: Iterable) -> Iterator[tuple[int, Any]]:
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self) -> None:
        pass


#: Ctrl-C (and a SIGTERM to the process group) reach the workers too; the parent decides what
#: happens to their work (locsolve.run.Interrupts) and tells them (should_stop)
_WORKER_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextmanager
def _signals_blocked():
    """Workers started in here are born with SIGINT and SIGTERM blocked (a mask is inherited),
    so a Ctrl-C while they start up, before :func:`_ignore_signals`, does not kill them.  In
    this process a signal waits, not lost, until the block ends."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, _WORKER_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _ignore_signals() -> None:
    for sig in _WORKER_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)  # a blocked one that came meanwhile is dropped
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, _WORKER_SIGNALS)


class Pool:
    """A process pool (spawned workers: safe with threads, same on every platform)."""

    name = "processes"

    def __init__(self, jobs: int):
        # imported here: an in-process batch (--jobs 1) need not load multiprocessing
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = jobs
        self._pool = ProcessPoolExecutor(max_workers=jobs, initializer=_ignore_signals,
                                         mp_context=multiprocessing.get_context("spawn"))

    def imap(self, fn, items):
        todo = enumerate(items)
        running: dict = {}  # future -> index

        def hand_out() -> None:
            while len(running) < self.workers:
                nxt = next(todo, None)
                if nxt is None:
                    return
                with _signals_blocked():  # a submit may start a worker process
                    running[self._pool.submit(fn, nxt[1])] = nxt[0]

        try:
            hand_out()
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for f in done:
                    i = running.pop(f)
                    yield i, f.result()
                    hand_out()
        finally:
            for f in running:
                f.cancel()
            self._abandoned = bool(running)

    def close(self) -> None:
        if getattr(self, "_abandoned", False):
            # interrupted: do not wait for solves nobody will read
            for proc in list(getattr(self._pool, "_processes", {}).values()):
                proc.terminate()
            self._pool.shutdown(wait=False, cancel_futures=True)
        else:
            self._pool.shutdown(wait=True, cancel_futures=True)


def _probe(address: str) -> None:
    """Refuse at once a ``tcp://HOST:PORT`` where nothing listens: the client would retry for
    its whole timeout (10 s) before saying so.  Other addresses are left to the client."""
    from urllib.parse import urlsplit

    parts = urlsplit(address)
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        return
    if parts.scheme != "tcp" or not host or not port:
        return
    with socket.create_connection((host, port), timeout=10):  # as long as the client waits
        pass


class Dask:
    """A dask.distributed cluster: an address ``tcp://HOST:PORT`` or ``local``."""

    name = "dask"

    def __init__(self, address: str, local_workers: int = 2):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError("needs dask.distributed: pip install 'locsolve[dask]'",
                                option="scheduler") from None
        self._cluster = None
        try:
            if address == "local":
                # its workers run dask_setup below: a Ctrl-C at the terminal is the batch's;
                # ":0": a free port for the scheduler's HTTP server, which would otherwise try
                # 8787 and, when another cluster holds it, warn and leak a socket
                self._cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1,
                                             processes=True, dashboard_address=":0",
                                             preload=["locsolve.executors"])
                self._client = Client(self._cluster)
            else:
                _probe(address)
                self._client = Client(address, timeout="10s")
        except OSError as err:
            if self._cluster is not None:
                self._cluster.close()
            raise ExecutorError(f"cannot reach the dask scheduler at {address}: {err}",
                                option="scheduler") from None
        self.workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    def _slots(self) -> int:
        """Worker threads of the cluster now (workers may join after the client)."""
        workers = self._client.scheduler_info().get("workers", {})
        return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()), self.workers)

    def imap(self, fn, items):
        from distributed import as_completed

        todo = enumerate(items)
        running: dict = {}  # key -> (index, future)
        finished = as_completed()

        def hand_out() -> None:
            slots = self._slots()
            while len(running) < slots:
                nxt = next(todo, None)
                if nxt is None:
                    return
                f = self._client.submit(fn, nxt[1], pure=False)
                running[f.key] = (nxt[0], f)
                finished.add(f)

        try:
            hand_out()
            for f in finished:
                i, _ = running.pop(f.key)
                yield i, f.result()
                hand_out()
        finally:
            for _, f in running.values():
                f.cancel()

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def dask_setup(worker) -> None:
    """The preload of a local cluster's workers (``Dask("local")``): they leave SIGINT and
    SIGTERM to the batch, as a Pool's workers do (dask would shut them down and the batch
    would wait for solves that no longer run)."""
    try:
        _ignore_signals()
    except ValueError:  # not the worker process's main thread: leave dask's handling
        pass


class StopFlag:
    """A stop that crosses processes on one machine: :meth:`set` in the process that decides
    (a signal handler's thread, a watcher), polled as ``should_stop()`` by searches running in
    workers before every reduction sweep (at most every :attr:`EVERY` seconds: a ``stat``).

    It travels to the workers pickled (a file's path, the setter's process id and host); a
    worker on the same host also stops when that process is gone (killed without a chance to
    tell it), so no solve runs on for nobody.  On another host (a remote dask worker) the file
    is not there and the flag never fires: the time limit and the box budget still hold.
    """

    #: seconds between two looks at the file
    EVERY = 0.02

    def __init__(self) -> None:
        self.folder = tempfile.mkdtemp(prefix="locsolve-stop-")
        self.path = os.path.join(self.folder, "stop")
        self.owner = os.getpid()
        self.host = socket.gethostname()
        self._seen: str | None = None
        self._next = 0.0

    def set(self, reason: str) -> None:
        """Tell every search polling this flag to stop, naming ``reason``."""
        tmp = self.path + ".tmp"
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(reason)
        os.replace(tmp, self.path)  # a reader sees the whole reason or no file
        self._seen = reason

    def __call__(self) -> str | None:
        if self._seen is not None:
            return self._seen
        now = time.monotonic()
        if now < self._next:
            return None
        self._next = now + self.EVERY
        try:
            with open(self.path, encoding="utf-8") as fh:
                self._seen = fh.read() or "interrupted"
        except FileNotFoundError:
            if self.host == socket.gethostname() and not _alive(self.owner):
                self._seen = "interrupted: the solving process is gone"
        except OSError:
            pass
        return self._seen

    def __getstate__(self) -> dict:
        return {"folder": self.folder, "path": self.path, "owner": self.owner,
                "host": self.host, "_seen": None, "_next": 0.0}

    def close(self) -> None:
        if os.getpid() == self.owner:
            shutil.rmtree(self.folder, ignore_errors=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, not ours to signal
        return True
    return True


def default_jobs() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextmanager
def executor(jobs: int | None = None, scheduler: str | None = None):
    """``--jobs 1``: in-process; ``--jobs N``: N processes; ``--scheduler``: dask."""
    ex: Serial | Pool | Dask
    if scheduler:
        ex = Dask(scheduler, local_workers=jobs or 2)
    elif jobs is not None and jobs < 1:
        raise ExecutorError(f"must be at least 1, got {jobs}", option="jobs")
    elif (jobs or default_jobs()) == 1:
        ex = Serial()
    else:
        ex = Pool(jobs or default_jobs())
    try:
        yield ex
    finally:
        ex.close()
