"""Many problem files, one result each, on any executor (``locsolve solve FILES... -o DIR``;
a folder stands for its problem files, :func:`problem_files`, as for ``locsolve regress``).

A batch stops in two steps (:class:`BatchStop`): *drained*, it starts no more files and lets
the running solves go on to their end; *halted*, the running solves also stop, within one
reduction sweep, and write what they found, marked incomplete.  Either way every solve that
was running is written; only the files not started are rows with status ``interrupted``.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from locsolve.bnp.limits import check_size
from locsolve.errors import FileAccessError, LocsolveError, MissingFileError, NotAFileError
from locsolve.executors import StopFlag
from locsolve.io import load_problem
from locsolve.options import Options
from locsolve.result import Status

#: suffixes of the problem files a folder stands for
SUFFIXES = (".yaml", ".yml")


def problem_files(paths, *, error: type[LocsolveError] = FileAccessError,
                  check: bool = False) -> list[str]:
    """The problem files that ``paths`` stand for: files as given, each folder its problem
    files (``*.yaml``, ``*.yml``; sorted, not recursively), in the order of ``paths``.

    A folder that holds none, or no paths at all, raises ``error`` (one line, before anything
    runs or is written).  ``check``: a path that does not exist or is not a regular file
    raises too (:class:`MissingFileError`, :class:`NotAFileError`); else it is left as given,
    for the loader to report (in a batch: that file's row).
    """
    out: list[str] = []
    for raw in paths:
        path = os.fspath(raw)
        if os.path.isdir(path):
            found = sorted(str(p) for p in Path(path).iterdir()
                           if p.suffix in SUFFIXES and p.is_file())
            if not found:
                raise error("folder holds no problem files (*.yaml, *.yml)", path=path,
                            field="file")
            out.extend(found)
        elif check and not os.path.exists(path):
            raise MissingFileError("no such file or folder", path=path, line=1, column=1,
                                   field="file")
        elif check and not os.path.isfile(path):
            raise NotAFileError("not a regular file", path=path, line=1, column=1,
                                field="file")
        else:
            out.append(path)
    if not out:
        raise error("no problem files given", field="file")
    return out


def load_checked(path: str, options: dict[str, Any], *, force: bool = False):
    """The problem of ``path`` and its resolved :class:`Options`; refuses (one line, exit 2)
    bad options and, unless ``force``, problems above the size limit."""
    problem = load_problem(path)
    resolved = Options.from_problem(problem, **options)
    if not force:
        check_size(problem, resolved)
    return problem, resolved

def result_path(problem_path: str | os.PathLike, out_dir: str | os.PathLike) -> Path:
    """The one rule for where a problem's result goes: PROBLEM-STEM.h5 in ``out_dir``."""
    return Path(out_dir) / (Path(problem_path).stem + ".h5")


class BatchStop:
    """How a batch is stopped: :meth:`drain`, then maybe :meth:`halt` (from a signal handler
    or another thread alike).  A context manager: it holds the temporary folder of its
    :attr:`flag`.  Called, it returns None, or why the batch was drained."""

    def __init__(self) -> None:
        #: why the batch was drained (no more files start), or None
        self.reason: str | None = None
        #: whether the running solves were told to stop
        self.halted = False
        #: the stop the solves poll (it also fires in a worker whose parent is gone)
        self.flag = StopFlag()

    def __call__(self) -> str | None:
        return self.reason

    def drain(self, reason: str = "interrupted") -> None:
        """Start no more files; the running solves go on to their end and are written."""
        if self.reason is None:
            self.reason = reason

    def halt(self, reason: str = "interrupted") -> None:
        """Drain, and have the running solves stop within one reduction sweep and write what
        they found: status incomplete, their unfinished boxes pending, ``reason`` their stop
        reason."""
        self.drain(reason)
        if self.halted:
            return
        self.halted = True
        try:
            self.flag.set(reason)
        except OSError:
            pass  # closed: nothing runs any more

    def close(self) -> None:
        self.flag.close()

    def __enter__(self) -> BatchStop:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _row(path: str, **values) -> dict[str, Any]:
    row: dict[str, Any] = {"file": path, "problem": Path(path).stem, "status": None,
                           "solutions": None, "solutions_proven": None, "twins_per_solution": None,
                           "components": None,
                           "boxes": None, "seconds": None, "result": None, "error": None}
    row.update(values)
    return row


def solve_one(task: tuple) -> dict[str, Any]:
    """Load, solve and write one problem; never raises for the user's mistakes.

    ``task`` is ``(path, out, options)`` or ``(path, out, options, should_stop)`` (e.g. a
    :class:`locsolve.executors.StopFlag`, polled before every reduction sweep: when it turns
    true the search ends and what it found is written, incomplete).  Runs in worker
    processes: module-level and picklable; signals are left to the parent.
    """
    path, out, options, *stop = task
    options = dict(options)
    force = options.pop("force", False)
    from locsolve.bnp import solve
    from locsolve.io.hdf5 import write_result

    t0 = time.perf_counter()
    try:
        problem, _ = load_checked(path, options, force=force)
        r = solve(problem, should_stop=stop[0] if stop else None, **options)
        write_result(r, out, option="-o")
    except LocsolveError as err:
        return _row(path, status=str(Status.ERROR), error=str(err))
    return _row(path, status=str(r.status), solutions=len(r.solutions),
                solutions_proven=sum(s.single for s in r.solutions),
                # with pinned flips: how many configurations each solution stands for
                twins_per_solution=r.twins,
                # solved by rigid components: the count of each solved one (None otherwise)
                components=(None if r.components is None else
                            [len(c.solutions) for c in r.components if c.solved]),
                boxes=r.stats.boxes_total, seconds=time.perf_counter() - t0, result=str(out))


def solve_files(paths, out_dir, options: dict, ex, *, progress: Callable | None = None,
                should_stop: Callable | None = None,
                stop: BatchStop | None = None) -> list[dict[str, Any]]:
    """Solve every file on executor ``ex``; rows in the order of ``paths``.

    A row: ``file`` (as given), ``problem`` (the file's stem, the row's name whether it was
    solved or not), ``status``, ``solutions``, ``boxes``, ``seconds``, ``result`` (the file
    written), ``error``.  ``progress(row)`` hears of each row as it comes.

    ``stop.drain()``, or a true ``should_stop()`` (polled as each file finishes; text names
    the reason), starts no more files: the running solves go on to their end.  ``stop.halt()``
    also has them stop within one sweep and write what they found (``incomplete``).  The
    files not started are rows with status ``interrupted``.  A :class:`KeyboardInterrupt`
    abandons the running solves: their rows are ``interrupted`` too, nothing written.
    """
    own = stop is None
    stop = BatchStop() if stop is None else stop
    out_dir = Path(out_dir)
    tasks, used = [], set()
    for p in paths:
        out = result_path(p, out_dir)
        k = 2
        while out in used:  # two files with one stem: problem.h5, problem-2.h5, ...
            out = out.with_name(f"{Path(p).stem}-{k}.h5")
            k += 1
        used.add(out)
        tasks.append((str(p), str(out), options, stop.flag))
    rows: list[dict[str, Any] | None] = [None] * len(tasks)
    started = 0

    def hand_out():
        nonlocal started
        for task in tasks:
            if stop.reason is not None:
                return
            started += 1
            yield task

    try:
        for i, row in ex.imap(solve_one, hand_out()):
            rows[i] = row
            if progress is not None:
                progress(row)
            if should_stop is not None and (why := should_stop()):
                stop.drain(why if isinstance(why, str) else "interrupted")
    except KeyboardInterrupt:
        stop.drain()
    finally:
        if own:
            stop.close()
    for i, (path, *_) in enumerate(tasks):
        if rows[i] is None:
            rows[i] = _row(path, status=str(Status.INTERRUPTED), error=(
                "abandoned while running: no result written" if i < started else
                f"not started: the batch was {stop.reason or 'interrupted'}"))
    return rows  # type: ignore[return-value]


def write_summary(rows, out_dir) -> Path:
    """``summary.json`` in ``out_dir``, written atomically."""
    from locsolve.io.atomic import write_text

    return write_text(Path(out_dir) / "summary.json", json.dumps({"rows": rows}, indent=2) + "\n",
                      option="-o")
