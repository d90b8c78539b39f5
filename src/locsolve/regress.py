"""Corpus regression: solve every problem that has an ``expect:`` block and check what it states.

:func:`run_regress` takes problem files and folders (a folder stands for its ``*.yaml`` and
``*.yml`` files, not recursively) and :class:`Problem` objects, loads them all first (a bad file raises its
:class:`~locsolve.errors.LocsolveError` before anything runs) and returns one :class:`Row`
per (problem, check):

* ``status``, ``solutions`` (the number of isolated solutions), ``max_empty_boxes`` and
  ``max_boxes`` (upper bounds on ``boxes_empty`` and ``boxes_total``) from one branch-and-
  prune solve with the file's ``solver:`` options;
* ``truth_in_solution``: whether the truth's squared distances lie in some solution box, within
  :data:`TRUTH_SLACK` times the problem's scale (pairs among points with truth only);
* ``certified``: ``all`` (every solution ``unique`` or ``feasible``), ``unique`` or ``feasible``
  (every solution that), from the certificates of the same solve (:mod:`locsolve.certify.certificate`);
* ``rmse``: ``{method: bound}``, the method's RMSE against the truth (:mod:`locsolve.evaluate`)
  must be strictly below the bound;
* ``methods``: each listed method not already in ``rmse`` must run (status ``ok``).

A file without ``expect:`` gives one ``skip`` row.  The solver is only run when the block names
something it checks.  Method runs are seeded with the file's ``solver.seed`` (default 0).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from locsolve.batch import problem_files as batch_problem_files
from locsolve.bnp.prepare import problem_scale
from locsolve.errors import RegressInputError
from locsolve.io.problem_file import load_problem
from locsolve.problem import Problem

PASS, FAIL, SKIP = "pass", "fail", "skip"

#: checks answered by one branch-and-prune solve, in the order of the table
SOLVER_CHECKS = ("status", "solutions", "max_empty_boxes", "max_boxes", "truth_in_solution",
                 "certified")
#: slack of the truth-in-box test, relative to the largest measured squared distance
TRUTH_SLACK = 1e-9


@dataclass
class Row:
    """One check of one problem: what the file states and what the run gave."""

    file: str
    problem: str
    check: str
    expected: Any
    got: Any
    result: str  # pass / fail / skip
    detail: str = ""
    seconds: float | None = None  # of the solve or method run behind the check

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


# --- input ---------------------------------------------------------------------------------


def problem_files(paths: Iterable[str | os.PathLike]) -> list[str]:
    """The problem files that ``paths`` stand for: files as given, folders expanded (sorted),
    as ``locsolve solve`` takes them (:func:`locsolve.batch.problem_files`); a missing path or
    one that is not a regular file is refused here, before anything runs."""
    return batch_problem_files(paths, error=RegressInputError, check=True)


def check_expectations(problem: Problem, path: str) -> None:
    """Raise :class:`RegressInputError` for an ``expect:`` block regress cannot evaluate:
    a method it does not know, or a truth-based check in a file without truth."""
    from locsolve.methods import METHODS

    expect = problem.expect or {}
    for key in ("rmse", "methods"):
        names = list(expect.get(key) or ())
        for name in names:
            if name not in METHODS:
                raise RegressInputError(
                    f"unknown method {name!r} (methods: {', '.join(METHODS)})",
                    path=path, field=f"expect.{key}")
    if problem.truth is None or not np.isfinite(problem.truth).all(axis=1).any():
        for key in ("truth_in_solution", "rmse"):
            if key in expect:
                raise RegressInputError(f"expect.{key} needs a truth: section", path=path,
                                        field=f"expect.{key}")


def load_all(files: Sequence[str]) -> list[Problem]:
    problems = []
    for path in files:
        problem = load_problem(path)
        check_expectations(problem, path)
        problems.append(problem)
    return problems


# --- checks --------------------------------------------------------------------------------


def truth_squared(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """Squared distances of the truth and the mask of pairs between points that have one."""
    x = np.asarray(problem.truth, dtype=np.float64)
    known: np.ndarray = np.isfinite(x).all(axis=1)  # type: ignore[assignment]  # stubs: may be a scalar
    x0 = np.where(known[:, None], x, 0.0)
    diff = x0[:, None, :] - x0[None, :, :]
    s = np.einsum("ijk,ijk->ij", diff, diff)
    mask = known[:, None] & known[None, :]
    np.fill_diagonal(mask, False)
    return s, mask


def truth_location(problem: Problem, solutions) -> tuple[int | None, str]:
    """(1-based index of a solution box holding the truth or None, a short account)."""
    s, mask = truth_squared(problem)
    slack = TRUTH_SLACK * problem_scale(problem)
    best = None
    for j, sol in enumerate(solutions, 1):
        over = np.where(mask, np.maximum(sol.lower - s, s - sol.upper), -np.inf)
        worst = float(over.max())
        if worst <= slack:
            return j, f"inside solution {j}"
        if best is None or worst < best[0]:
            i0, k0 = np.unravel_index(int(np.argmax(over)), over.shape)
            best = (worst, j, int(i0), int(k0))
    if best is None:
        return None, "no solution box"
    worst, j, i, k = best
    lab = problem.labels
    return None, (f"outside every box (closest: solution {j}, s({lab[i]},{lab[k]}) "
                  f"off by {worst:.3g})")


def _certified(solutions, want: str) -> tuple[str, bool, str]:
    """(what the certificates are, whether they are what ``want`` asks, the first failure)."""
    kinds = [s.certified for s in solutions]
    counts = ", ".join(f"{kinds.count(k)} {k}" for k in ("unique", "feasible", "no")
                       if kinds.count(k))
    accept = ("unique", "feasible") if want == "all" else (want,)
    bad = [j for j, k in enumerate(kinds, 1) if k not in accept]
    ok = bool(solutions) and not bad
    note = ""
    if bad:
        s = solutions[bad[0] - 1]
        note = f"solution {bad[0]}: {s.certified}" + (
            f" ({s.certified_reason})" if s.certified_reason else "")
    elif not solutions:
        note = "no solution to certify"
    return counts or "no solutions", ok, note


def _solver_rows(problem: Problem, base: dict[str, str]) -> list[Row]:
    from locsolve.bnp import solve

    expect = problem.expect
    start = time.perf_counter()
    try:
        result = solve(problem)
    except Exception as err:
        seconds = time.perf_counter() - start
        what = str(err).replace("\n", " ") or type(err).__name__
        return [Row(**base, check=key, expected=_shown(expect[key]), got="solver error",
                    result=FAIL, detail=f"{type(err).__name__}: {what}", seconds=seconds)
                for key in SOLVER_CHECKS if key in expect]
    seconds = time.perf_counter() - start
    st = result.stats
    detail = f"{st.boxes_total} box{'es' if st.boxes_total != 1 else ''}, {st.seconds:.2f} s"
    rows: list[Row] = []
    got: Any  # the value each check reads (Row.got)
    for key in SOLVER_CHECKS:
        if key not in expect:
            continue
        want = expect[key]
        if key == "status":
            got, ok, note = str(result.status), result.status == want, result.stop_reason or ""
        elif key == "solutions":
            got = len(result.solutions)
            ok, note = got == want, ""
        elif key == "max_empty_boxes":
            got, ok, note = st.boxes_empty, st.boxes_empty <= want, ""
        elif key == "max_boxes":
            got, ok, note = st.boxes_total, st.boxes_total <= want, ""
        elif key == "certified":
            got, ok, note = _certified(result.solutions, want)
        else:  # truth_in_solution
            where, note = truth_location(problem, result.solutions)
            got = where is not None
            ok = got == want
        rows.append(Row(**base, check=key, expected=_shown(want, key), got=got,
                        result=PASS if ok else FAIL,
                        detail="; ".join(x for x in (note, "" if rows else detail) if x),
                        seconds=seconds))
    return rows


def _method_rows(problem: Problem, base: dict[str, str]) -> list[Row]:
    from locsolve.evaluate import evaluate
    from locsolve.methods import run

    expect = problem.expect
    bounds: dict[str, float] = dict(expect.get("rmse") or {})
    listed = [m for m in (expect.get("methods") or ()) if m not in bounds]
    seed = int((problem.solver or {}).get("seed", 0))
    rows = []
    for name in [*bounds, *listed]:
        start = time.perf_counter()
        try:
            est = run(name, problem, rng=np.random.default_rng(seed))
        except Exception as err:
            est, error = None, f"{type(err).__name__}: {err}"
        else:
            assert est is not None  # run() returned it
            error = "" if est.ok else f"{est.status}: {est.reason}"
        seconds = time.perf_counter() - start
        if name in bounds:
            check, want = f"rmse {name}", bounds[name]
            if error:
                rows.append(Row(**base, check=check, expected=f"< {want:g}", got="no estimate",
                                result=FAIL, detail=error, seconds=seconds))
                continue
            value = evaluate(problem, est)["rmse"]
            ok = value is not None and value < want
            rows.append(Row(**base, check=check, expected=f"< {want:g}",
                            got=None if value is None else float(value),
                            result=PASS if ok else FAIL, seconds=seconds))
        else:
            rows.append(Row(**base, check=f"runs {name}", expected="ok",
                            got=est.status if est is not None else "error",
                            result=FAIL if error else PASS, detail=error, seconds=seconds))
    return rows


def _shown(value: Any, key: str | None = None) -> Any:
    if key in ("max_empty_boxes", "max_boxes"):
        return f"<= {value}"
    return value


def check_problem(problem: Problem | str | os.PathLike, path: str | None = None) -> list[Row]:
    """Every check the problem's ``expect:`` block states (one ``skip`` row without one);
    ``problem``: a problem or the path of its file (its ``expect:`` block checked first)."""
    if not isinstance(problem, Problem):
        path = path or os.fspath(problem)
        problem = load_problem(problem)
        check_expectations(problem, path)
    base: dict[str, Any] = {"file": path or problem.path or "<problem>", "problem": problem.name}
    expect = problem.expect or {}
    if not expect:
        return [Row(**base, check="-", expected="-", got="no expect block", result=SKIP)]
    rows: list[Row] = []
    if any(key in expect for key in SOLVER_CHECKS):
        rows.extend(_solver_rows(problem, base))
    if expect.get("rmse") or expect.get("methods"):
        rows.extend(_method_rows(problem, base))
    if not rows:
        rows.append(Row(**base, check="-", expected="-", got="nothing to check",
                        result=SKIP))
    return rows


def run_regress(paths: Iterable[str | os.PathLike | Problem] | str | os.PathLike | Problem, *,
                progress: Callable[[int, int, Problem], None] | None = None) -> list[Row]:
    """Rows for every problem that ``paths`` stand for (see the module docstring): files,
    folders and :class:`Problem` objects, or a single one of them.

    ``progress(index, total, problem)`` is called before each problem is run.
    """
    if isinstance(paths, (str, os.PathLike, Problem)):
        paths = [paths]
    files: list[str] = []
    problems: list[Problem] = []
    for item in paths:
        if isinstance(item, Problem):
            label = item.path or item.name or "<problem>"
            check_expectations(item, label)
            files.append(label)
            problems.append(item)
        else:
            found = problem_files([item])
            files.extend(found)
            problems.extend(load_all(found))
    if not files:
        raise RegressInputError("no problem files given", field="file")
    rows: list[Row] = []
    for index, (path, problem) in enumerate(zip(files, problems)):
        if progress is not None:
            progress(index, len(files), problem)
        rows.extend(check_problem(problem, path))
    return rows


def all_passed(rows: Sequence[Row]) -> bool:
    return not any(r.result == FAIL for r in rows)


def tally(rows: Sequence[Row]) -> dict[str, int]:
    """Counts of files, skipped files, checks, passed and failed checks."""
    files = {r.file for r in rows}
    skipped = {r.file for r in rows if r.result == SKIP}
    checks = [r for r in rows if r.result != SKIP]
    return {
        "files": len(files),
        "skipped": len(skipped),
        "checks": len(checks),
        "passed": sum(r.result == PASS for r in checks),
        "failed": sum(r.result == FAIL for r in checks),
    }


__all__ = [
    "FAIL",
    "PASS",
    "SKIP",
    "RegressInputError",
    "Row",
    "all_passed",
    "check_problem",
    "load_all",
    "problem_files",
    "run_regress",
    "tally",
    "truth_location",
]
