"""Solving files, as ``locsolve solve`` does, without the command line: one file in this
process or split over workers (:func:`solve_file`), or a batch of files (:func:`solve_batch`);
signals become a clean stop.

The CLI only parses flags and prints; everything it decides (where results go, which executor,
what a signal does) is here, so scripts get the same behaviour.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from locsolve.batch import load_checked, problem_files, result_path
from locsolve.bnp import solve as serial_solve
from locsolve.errors import OutputError
from locsolve.io.atomic import check_distinct, check_folder, check_writable
from locsolve.io.hdf5 import write_result
from locsolve.options import Options
from locsolve.result import Result, Status

#: exit status after SIGINT / SIGTERM (128 + signal number), after the partial result is written
EXIT_SIGNAL: dict[int, int] = {signal.SIGINT: 130, signal.SIGTERM: 143}


class Interrupts:
    """Turns SIGINT/SIGTERM into a stop that lets what was found be written.

    One solve: called, it returns None, or the stop reason ("interrupted by SIGINT") the
    search polls before every reduction sweep.

    A batch (``batch``, a :class:`locsolve.batch.BatchStop`): the first SIGINT drains it (the
    running solves go on to their end and are written; no more start); a second SIGINT halts
    it (the running solves stop within one sweep and write what they found, incomplete); a
    third raises :class:`KeyboardInterrupt` (the running solves are abandoned, unwritten).  A
    SIGTERM halts at once: what sends it (``kill``, ``timeout``, a service manager, a batch
    scheduler) sends SIGKILL soon after, which would lose solves left to run to their end.
    ``notify(text)`` hears what each signal did, from the signal handler.
    """

    def __init__(self, batch=None, *, notify: Callable[[str], None] | None = None):
        self.signum: int | None = None
        #: of a batch: 0 running, 1 drained, 2 halted, 3 abandoned
        self.stage = 0
        self.batch = batch
        self.notify = notify
        self._old: dict = {}

    def __enter__(self) -> Interrupts:
        for sig in EXIT_SIGNAL:
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread (e.g. some test runners)
                pass
        return self

    def _handle(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum
        if self.batch is None:
            return
        stage = self.stage
        # SIGINT: one step further; SIGTERM: at least halted, and abandoned once halted
        self.stage = min(stage + 1 if signum == signal.SIGINT else max(stage + 1, 2), 3)
        name = signal.Signals(signum).name
        if self.stage == stage:
            return  # abandoned already
        if self.stage == 1:
            self.batch.drain("interrupted by " + name)
            self._say(f"{name}: the running solves go on to their end, no more start "
                      "(Ctrl-C again: stop them now and write what they found)")
        elif self.stage == 2:
            self.batch.halt("interrupted by " + name)
            self._say(f"{name}: the running solves stop and write what they found "
                      "(Ctrl-C again: abandon them)")
        else:
            self._say(f"{name}: the running solves are abandoned, unwritten")
            raise KeyboardInterrupt

    def _say(self, text: str) -> None:
        if self.notify is not None:
            self.notify(text)

    def __call__(self) -> str | None:
        if self.signum is None:
            return None
        return "interrupted by " + signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int | None:
        return None if self.signum is None else EXIT_SIGNAL[self.signum]

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)


def problem_paths(paths) -> tuple[list[str], bool]:
    """The problem files ``locsolve solve`` runs for ``paths`` (each folder its ``*.yaml`` and
    ``*.yml`` files, sorted: :func:`locsolve.batch.problem_files`) and whether they are a
    batch: several files, or any folder (even of one file).  A folder without problem files
    raises :class:`~locsolve.errors.FileAccessError` (one line, exit 2, nothing written);
    other files are left to the loader."""
    paths = [str(p) for p in paths]
    files = problem_files(paths)
    return files, len(files) > 1 or any(Path(p).is_dir() for p in paths)


def default_output(problem_path: str | Path, output: str | Path | None) -> Path:
    """Where one problem's result goes: ``output``, else PROBLEM-STEM.h5 in this folder
    (:func:`locsolve.batch.result_path`, the rule a batch follows in its folder)."""
    return Path(output) if output else result_path(problem_path, Path.cwd())


def flex_warning(problem, options: Options | None = None) -> str | None:
    """What to tell a user whose measured pairs (with the problem's angles and those its
    bearings give, as the search counts them) are not rigid, or None: also None when the
    solve with ``options`` goes by rigid components (:func:`locsolve.bnp.components.wanted`),
    which ends, its summary saying which points they determine."""
    from locsolve.angles import all_angles, triples
    from locsolve.bnp import components
    from locsolve.graph import rigidity

    angles = all_angles(problem)
    r = rigidity(problem.measured, problem.dimension, angles=triples(angles))
    if r.rank >= r.required:
        return None
    if options is not None and components.wanted(problem, options, r):
        return None
    what = "the measured pairs and angles" if angles else "the measured pairs"
    return (f"{problem.path or problem.name}: {what} are not rigid in "
            f"{problem.dimension}-D (rigidity rank {r.rank} of {r.required}): expect a "
            "continuum of solutions and a search that runs to its budget "
            "(--max-boxes, --time-limit)")


def solve_file(path: str, output: str | Path | None = None, options: dict[str, Any] | None = None,
               *, force: bool = False, jobs: int | None = None, scheduler: str | None = None,
               should_stop: Callable | None = None, progress: Callable | None = None,
               warn: Callable[[str], None] | None = None) -> tuple[Result, Path]:
    """Solve one problem file and write its result atomically; returns the result and where
    it went.  ``jobs > 1`` or a ``scheduler``: one problem over several workers
    (:func:`locsolve.bnp.split.split_solve`).  ``warn(text)`` hears of a measurement graph
    that is not rigid."""
    options = {k: v for k, v in (options or {}).items() if v is not None}
    out = default_output(path, output)
    check_writable(out, "-o", hint=None if output else
                   "the default is PROBLEM-STEM.h5 in the current folder: give -o FILE")
    check_distinct({"-o": out}, inputs=[path])
    problem, resolved = load_checked(path, options, force=force)
    if warn is not None and (text := flex_warning(problem, resolved)):
        warn(text)
    if (jobs and jobs > 1) or scheduler:
        from locsolve.bnp.split import split_solve
        from locsolve.executors import executor

        with executor(jobs, scheduler) as ex:
            result = split_solve(problem, ex, should_stop=should_stop, progress=progress,
                                 **options)
    else:
        result = serial_solve(problem, should_stop=should_stop, progress=progress, **options)
    write_result(result, out, option="-o")
    return result, out


@dataclass
class BatchRun:
    """What :func:`solve_batch` did: a row per file (:func:`locsolve.batch.solve_files`), the
    summary file, where the work ran, and the exit status a signal asks for (or None)."""

    rows: list[dict[str, Any]]
    summary: Path
    executor: str
    workers: int
    exit_status: int | None

    @property
    def title(self) -> str:
        """``"3 problems (processes, 2 workers)"``."""
        from locsolve.report import plural

        return (f"{plural(len(self.rows), 'problem')} ({self.executor}, "
                f"{plural(self.workers, 'worker')})")

    @property
    def errors(self) -> list[str]:
        """The one-line errors of the files that could not be solved."""
        return [row["error"] for row in self.rows if row["status"] == Status.ERROR]


def solve_batch(paths, output: str | Path | None = None, options: dict[str, Any] | None = None,
                *, jobs: int | None = None, scheduler: str | None = None,
                progress: Callable | None = None,
                notify: Callable[[str], None] | None = None) -> BatchRun:
    """Solve several problem files, one result each in the folder ``output`` (made when
    missing) plus its ``summary.json``, on ``jobs`` processes or a dask ``scheduler``.
    ``paths``: files and folders (each its problem files, :func:`problem_paths`; a folder
    without any is refused before the output folder is made).

    SIGINT and SIGTERM stop the batch as :class:`Interrupts` says (once: the running solves
    finish; twice, or SIGTERM: they stop and write what they found; three times: abandoned):
    every solve that was running is written unless abandoned, and only the files not started
    are rows with status ``interrupted``.  ``progress(row)`` hears of each row as it comes,
    ``notify(text)`` of each signal.
    """
    from locsolve.batch import BatchStop, solve_files, write_summary
    from locsolve.executors import executor

    paths, _ = problem_paths(paths)
    out_dir = batch_folder(output)
    with BatchStop() as stop, Interrupts(stop, notify=notify) as signals, \
            executor(jobs, scheduler) as ex:
        rows = solve_files(paths, out_dir, dict(options or {}), ex, progress=progress, stop=stop)
    return BatchRun(rows, write_summary(rows, out_dir), ex.name, ex.workers, signals.exit_status)


def batch_folder(output: str | Path | None) -> Path:
    """The folder of a batch's results (made when missing); a file there, a folder that
    cannot be written or made, or a summary.json that cannot be replaced is refused."""
    out_dir = Path(output) if output else Path.cwd()
    check_folder(out_dir, "-o", hint=None if output else
                 "the default is the current folder: give -o FOLDER")
    if out_dir.is_dir():
        check_writable(out_dir / "summary.json", "-o")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"cannot make the folder: {err.strerror or err}", path=str(out_dir),
                          field="-o") from err
    return out_dir
