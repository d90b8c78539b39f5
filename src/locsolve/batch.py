"""Many problem files, one result each, on any executor (``locsolve solve FILES... -o DIR``)."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any, Callable

from locsolve.bnp.result import Status
from locsolve.errors import LocsolveError


def result_path(problem_path: str | os.PathLike, out_dir: str | os.PathLike) -> Path:
    return Path(out_dir) / (Path(problem_path).stem + ".h5")


def solve_one(task: tuple[str, str, dict]) -> dict[str, Any]:
    """Load, solve and write one problem; never raises for the user's mistakes.

    Runs in worker processes: module-level and picklable; SIGINT is left to the parent.
    """
    path, out, options = task
    options = dict(options)
    force = options.pop("force", False)
    from locsolve.bnp import solve
    from locsolve.io.hdf5 import write_result
    from locsolve.run import load_checked

    row: dict[str, Any] = {"file": path, "problem": Path(path).stem, "status": None,
                           "solutions": None, "boxes": None, "seconds": None,
                           "result": None, "error": None}
    t0 = time.perf_counter()
    try:
        problem, _ = load_checked(path, options, force=force)
        r = solve(problem, **options)
        write_result(r, out)
    except LocsolveError as err:
        row["status"], row["error"] = str(Status.ERROR), str(err)
        return row
    row.update(status=str(r.status), solutions=len(r.solutions), boxes=r.stats.boxes_total,
               seconds=time.perf_counter() - t0, result=str(out))
    return row


def solve_files(paths, out_dir, options: dict, ex, *, progress: Callable | None = None,
                should_stop: Callable[[], bool] | None = None) -> list[dict[str, Any]]:
    """Solve every file on executor ``ex``; rows in the order of ``paths``.

    When ``should_stop()`` turns True, finished rows are kept and the others are marked
    ``status = interrupted``.
    """
    out_dir = Path(out_dir)
    tasks, used = [], set()
    for p in paths:
        out = result_path(p, out_dir)
        k = 2
        while out in used:  # two files with one stem: problem.h5, problem-2.h5, ...
            out = out.with_name(f"{Path(p).stem}-{k}.h5")
            k += 1
        used.add(out)
        tasks.append((str(p), str(out), options))
    rows: list[dict[str, Any] | None] = [None] * len(tasks)
    try:
        for i, row in ex.imap(solve_one, tasks):
            rows[i] = row
            if progress is not None:
                progress(row)
            if should_stop is not None and should_stop():
                break
    except KeyboardInterrupt:
        pass
    for i, (path, _, _) in enumerate(tasks):
        if rows[i] is None:
            rows[i] = {"file": path, "problem": Path(path).stem, "status": str(Status.INTERRUPTED),
                       "solutions": None, "boxes": None, "seconds": None, "result": None,
                       "error": "not finished: the batch was interrupted"}
    return rows  # type: ignore[return-value]


def write_summary(rows, out_dir) -> Path:
    """``summary.json`` in ``out_dir``, written atomically."""
    from locsolve.io.atomic import write_text

    return write_text(Path(out_dir) / "summary.json", json.dumps({"rows": rows}, indent=2) + "\n")
