"""A stated limit on problem size: the work of one sweep grows as C(n,2) * C(n-1,2) * ... ."""

from __future__ import annotations

import math

from locsolve.errors import ProblemSizeError
from locsolve.options import Options

#: entries of the projected boxes in one sweep (leaf combinations x leaf pairs)
MAX_SWEEP_ENTRIES = 2_500_000
MAX_POINTS = 200


def sweep_entries(n: int, q: int, axes_per_sweep: int | None = None) -> int:
    """Projected ranges handled by one sweep (``axes_per_sweep`` first-level axes, or all)."""
    leaves, m = 1, n
    for level in range(q - 1):
        axes = math.comb(m, 2)
        if level == 0 and axes_per_sweep is not None:
            axes = min(axes, axes_per_sweep)
        leaves *= axes
        m -= 1
    return leaves * m * m


def check_size(problem, options: Options | None = None) -> None:
    """Raise :class:`ProblemSizeError` naming the limit when the problem exceeds it."""
    n, q = problem.n, problem.dimension
    options = options or Options.from_problem(problem)
    entries = sweep_entries(n, q, options.axes(n))
    if n > MAX_POINTS or entries > MAX_SWEEP_ENTRIES:
        raise ProblemSizeError(
            f"{n} points in {q}-D: one reduction sweep handles {entries:,} projected ranges "
            f"(limit {MAX_SWEEP_ENTRIES:,}, at most {MAX_POINTS} points); "
            "pass --force to solve anyway", path=problem.path, field="points")


def combinations_count(n: int, q: int) -> int:
    """Leaf projection combinations of n points in q dimensions: C(n,2) x C(n-1,2) x ..."""
    out, m = 1, n
    for _ in range(q - 1):
        out *= math.comb(m, 2)
        m -= 1
    return out
