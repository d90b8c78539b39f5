"""Where work runs: in this process, on a process pool, or on a dask.distributed cluster.

Every executor offers ``imap(fn, items)``, yielding ``(index, result)`` as items finish, so a
caller can show progress and still put results back in order.  ``fn`` must be a picklable
module-level function; results depend only on the item (seeds travel inside the items), so the
same inputs give the same numbers on every executor.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from contextlib import contextmanager
from typing import Any, Callable, Iterable, Iterator

from locsolve.errors import ExecutorError


class Serial:
    name = "serial"
    workers = 1

    def imap(self, fn: Callable, items: Iterable) -> Iterator[tuple[int, Any]]:
        for i, item in enumerate(items):
            yield i, fn(item)

    def close(self) -> None:
        pass


def _ignore_sigint() -> None:
    # Ctrl-C goes to the whole process group: the parent decides what to keep
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class Pool:
    """A process pool (spawned workers: safe with threads, same on every platform)."""

    name = "processes"

    def __init__(self, jobs: int):
        self.workers = jobs
        self._pool = ProcessPoolExecutor(max_workers=jobs, initializer=_ignore_sigint,
                                         mp_context=multiprocessing.get_context("spawn"))

    def imap(self, fn, items):
        futures = {self._pool.submit(fn, item): i for i, item in enumerate(items)}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for f in done:
                    yield futures[f], f.result()
        finally:
            for f in pending:
                f.cancel()
            self._abandoned = bool(pending)

    def close(self) -> None:
        if getattr(self, "_abandoned", False):
            # interrupted: do not wait for solves nobody will read
            for proc in list(getattr(self._pool, "_processes", {}).values()):
                proc.terminate()
            self._pool.shutdown(wait=False, cancel_futures=True)
        else:
            self._pool.shutdown(wait=True, cancel_futures=True)


class Dask:
    """A dask.distributed cluster: an address ``tcp://HOST:PORT`` or ``local``."""

    name = "dask"

    def __init__(self, address: str, local_workers: int = 2):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ExecutorError("needs dask.distributed: pip install 'locsolve[dask]'",
                                option="--scheduler") from None
        self._cluster = None
        try:
            if address == "local":
                # ":0": a free port for the scheduler's HTTP server, which would otherwise try
                # 8787 and, when another cluster holds it, warn and leak a socket
                self._cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1,
                                             processes=True, dashboard_address=":0")
                self._client = Client(self._cluster)
            else:
                self._client = Client(address, timeout="10s")
        except OSError as err:
            if self._cluster is not None:
                self._cluster.close()
            raise ExecutorError(f"cannot reach the dask scheduler at {address}: {err}",
                                option="--scheduler") from None
        self.workers = max(1, len(self._client.scheduler_info().get("workers", {})))

    def imap(self, fn, items):
        from distributed import as_completed

        futures = self._client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures):
                yield index[f.key], f.result()
        finally:
            for f in futures:
                f.cancel()

    def close(self) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def default_jobs() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


@contextmanager
def executor(jobs: int | None = None, scheduler: str | None = None):
    """``--jobs 1``: in-process; ``--jobs N``: N processes; ``--scheduler``: dask."""
    if scheduler:
        ex = Dask(scheduler, local_workers=jobs or 2)
    elif jobs is not None and jobs < 1:
        raise ExecutorError(f"must be at least 1, got {jobs}", option="--jobs")
    elif (jobs or default_jobs()) == 1:
        ex = Serial()
    else:
        ex = Pool(jobs or default_jobs())
    try:
        yield ex
    finally:
        ex.close()
