"""Metrics shared by ``locsolve compare`` and the regression run.

* :func:`align`: the alignment to the truth that a method's information allows: a rigid
  transform with reflection (Kabsch / orthogonal Procrustes) for ``relative`` and
  ``solutions`` estimates, a translation for ``common`` ones.
* :func:`rmse`: root of the mean squared point error after alignment; for several coordinate
  sets (bnp's solutions) the best-matching one.
* :func:`in_range`: fraction of measured ranges satisfied, in squared distance.
* :func:`orientation_ok`: fraction of (nonzero) orientation signs satisfied.
* :func:`evaluate`: all of them for one estimate, as a dict.

Undefined figures (no truth, no measured range, no sign, no coordinates) are None, so that
rows serialize to plain JSON.  The time of a method call is measured by
:func:`locsolve.methods.run`, not here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from locsolve.embed import kabsch, realized_signs, squared_distances
from locsolve.io import as_problem
from locsolve.problem import Problem

#: relative tolerance of the range test, on the squared bounds
RANGE_TOLERANCE = 1e-9


def _truth_rows(truth: np.ndarray) -> np.ndarray:
    return np.isfinite(truth).all(axis=1)


def align(coordinates: np.ndarray, truth: np.ndarray, frame: str) -> np.ndarray:
    """``coordinates`` moved onto ``truth``: rigid with reflection, or translation only.

    The transform is fitted on the rows where the truth is known (finite) and applied to all.
    """
    x = np.asarray(coordinates, dtype=np.float64)
    y = np.asarray(truth, dtype=np.float64)
    rows = _truth_rows(y)
    cx, cy = x[rows].mean(axis=0), y[rows].mean(axis=0)
    if frame == "common":
        return x - cx + cy
    if frame not in ("relative", "solutions"):
        raise ValueError(f"unknown frame {frame!r}")
    rotation, _ = kabsch(x[rows], y[rows])
    return (x - cx) @ rotation + cy


def point_rmse(coordinates: np.ndarray, truth: np.ndarray, frame: str) -> float:
    """RMSE of one coordinate set: sqrt(mean_i ||x_i - truth_i||^2) after :func:`align`."""
    rows = _truth_rows(np.asarray(truth))
    aligned = align(coordinates, truth, frame)
    return float(np.sqrt(np.mean(np.sum((aligned[rows] - truth[rows]) ** 2, axis=1))))


def rmse(coordinates: np.ndarray | Sequence[np.ndarray], truth: np.ndarray, frame: str) -> float:
    """Best RMSE over one or several coordinate sets."""
    sets = [coordinates] if isinstance(coordinates, np.ndarray) else list(coordinates)
    if not sets:
        raise ValueError("no coordinate set")
    return min(point_rmse(x, truth, frame) for x in sets)


def in_range(coordinates: np.ndarray, problem: Problem | str) -> float | None:
    """Fraction of measured pairs whose squared distance lies in ``[lower, upper]``.

    Tolerance ``1e-9 * max(upper, 1)`` on each side.  ``problem``: a problem or its file.
    """
    problem = as_problem(problem)
    i, k = np.nonzero(np.triu(problem.measured, 1))
    if len(i) == 0:
        return None
    s = squared_distances(np.asarray(coordinates, dtype=np.float64))[i, k]
    lower, upper = problem.lower[i, k], problem.upper[i, k]
    slack = RANGE_TOLERANCE * np.maximum(upper, 1.0)
    return float(np.mean((s >= lower - slack) & (s <= upper + slack)))


def orientation_ok(coordinates: np.ndarray, problem: Problem | str) -> float | None:
    """Fraction of nonzero signs satisfied: -1 same side (equal determinant signs), +1 opposite.

    An apex on the face's hyperplane satisfies neither; "on" is the solver's own rule
    (:func:`locsolve.embed.realized_signs`), so a sign counts here as bnp reads it.
    ``problem``: a problem or its file.
    """
    problem = as_problem(problem)
    signed = [o for o in problem.orientations if o.sign != 0]
    if not signed:
        return None
    face = np.array([o.face for o in signed], dtype=np.intp)
    apexes = np.array([o.apexes for o in signed], dtype=np.intp)
    sign = np.array([o.sign for o in signed])
    return float(np.mean(realized_signs(coordinates, face, apexes) == sign))


def evaluate(problem: Problem | str, estimate: Any) -> dict[str, Any]:
    """rmse (best-matching set, None without truth), in_range and orientation_ok (the worst set:
    every reported configuration must satisfy the data), solutions (number of sets), status.
    ``problem``: a problem or the path of its file.
    """
    problem = as_problem(problem)
    sets = list(estimate.coordinates) if estimate.status == "ok" else []
    row: dict[str, Any] = {
        "rmse": None,
        "in_range": None,
        "orientation_ok": None,
        "solutions": len(sets),
        "status": estimate.status,
    }
    if not sets and estimate.status == "ok" and estimate.info.get("components"):
        return _by_components(problem, estimate, row)
    if not sets:
        return row
    if problem.truth is not None and _truth_rows(np.asarray(problem.truth)).any():
        row["rmse"] = rmse(sets, np.asarray(problem.truth, dtype=np.float64), estimate.frame)
    ranges = [in_range(x, problem) for x in sets]
    signs = [orientation_ok(x, problem) for x in sets]
    # None for every set or for none (it depends on the problem alone)
    row["in_range"] = None if ranges[0] is None else min(cast("list[float]", ranges))
    row["orientation_ok"] = None if signs[0] is None else min(cast("list[float]", signs))
    return row


def _by_components(problem: Problem, estimate: Any, row: dict[str, Any]) -> dict[str, Any]:
    """The figures of a solve by rigid components (``estimate.info["components"]``: each
    solved one's points and coordinate sets, in its own frame): rmse pooled over the
    components' points (each component aligned on its own, its best-matching set), in_range
    and orientation_ok the worst set's over the pairs and signs inside a component;
    ``solutions`` the sum of the components' counts, ``components`` how many."""
    from locsolve.bnp.components import subproblem

    parts = estimate.info["components"]
    row.update(solutions=sum(len(c["coordinates"]) for c in parts), components=len(parts))
    truth = None if problem.truth is None else np.asarray(problem.truth, dtype=np.float64)
    squares, count, ranges, signs = 0.0, 0, [], []
    for k, c in enumerate(parts):
        sub = subproblem(problem, c["points"], k)
        sets = c["coordinates"]
        if truth is not None:
            t = truth[c["points"]]
            rows = _truth_rows(t)
            if rows.sum() > sub.dimension:
                squares += rmse(sets, t, estimate.frame) ** 2 * int(rows.sum())
                count += int(rows.sum())
        ranges += [r for r in (in_range(x, sub) for x in sets) if r is not None]
        signs += [g for g in (orientation_ok(x, sub) for x in sets) if g is not None]
    row["rmse"] = float(np.sqrt(squares / count)) if count else None
    row["in_range"] = min(ranges) if ranges else None
    row["orientation_ok"] = min(signs) if signs else None
    return row
