"""Solving files, as ``locsolve solve`` does, without the command line: one file in this
process or split over workers, or a batch of files; signals become a clean stop.

The CLI only parses flags and prints; everything it decides (where results go, which executor,
what a signal does) is here, so scripts get the same behaviour.
"""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Any, Callable

from locsolve.bnp import solve as serial_solve
from locsolve.bnp.limits import check_size
from locsolve.bnp.result import Result
from locsolve.errors import OutputError
from locsolve.io import load_problem
from locsolve.io.atomic import check_folder, check_writable
from locsolve.io.hdf5 import write_result
from locsolve.options import Options

#: exit status after SIGINT / SIGTERM (128 + signal number), after the partial result is written
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


class Interrupts:
    """Turns SIGINT/SIGTERM into a stop the search polls, so it can write what it found.

    Called, it returns None, or the stop reason ("interrupted by SIGINT").  With ``escalate``
    a second signal raises :class:`KeyboardInterrupt` (a batch then abandons its running work).
    """

    def __init__(self, escalate: bool = False):
        self.signum: int | None = None
        self.escalate = escalate
        self._old: dict = {}

    def __enter__(self) -> "Interrupts":
        for sig in EXIT_SIGNAL:
            try:
                self._old[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread (e.g. some test runners)
                pass
        return self

    def _handle(self, signum, frame) -> None:
        if self.escalate and self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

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


def default_output(problem_path: str | Path, output: str | Path | None) -> Path:
    """Where one problem's result goes: ``output``, else PROBLEM-STEM.h5 in this folder."""
    return Path(output) if output else Path.cwd() / (Path(problem_path).stem + ".h5")


def flex_warning(problem) -> str | None:
    """What to tell a user whose measured pairs are not rigid, or None."""
    from locsolve.graph import rigidity

    r = rigidity(problem.measured, problem.dimension)
    if r.rank >= r.required:
        return None
    return (f"{problem.path or problem.name}: the measured pairs are not rigid in "
            f"{problem.dimension}-D (rigidity rank {r.rank} of {r.required}): expect a "
            "continuum of solutions and a search that runs to its budget "
            "(--max-boxes, --time-limit)")


def load_checked(path: str, options: dict[str, Any], *, force: bool = False):
    """The problem of ``path`` and its resolved :class:`Options`; refuses (one line, exit 2)
    bad options and, unless ``force``, problems above the size limit."""
    problem = load_problem(path)
    resolved = Options.from_problem(problem, **options)
    if not force:
        check_size(problem, resolved)
    return problem, resolved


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
    problem, _ = load_checked(path, options, force=force)
    if warn is not None and (text := flex_warning(problem)):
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
