"""A stated limit on problem size: the work of one sweep.

A sweep projects ``leaves`` combinations down to a line of m points (m^2 projected ranges
each) and runs Algorithm 1 there at ``pivots`` pivots (every one of the m points without
chosen combinations), each pivot updating the m^2 ranges: about leaves x m^2 x (pivots + 2)
range updates, projection and back-projection included.  Without chosen combinations the
leaves are C(n,2) * C(n-1,2) * ... (or ``axes_per_sweep`` first-level axes times the rest);
with them (``pivots``), 2-D has one leaf per first-level axis and 3-D ``pivots - 1``.
"""

from __future__ import annotations

import math

from locsolve.errors import ProblemSizeError
from locsolve.options import Options

#: range updates of one sweep (leaf combinations x leaf pairs x (pivots + 2)): about two
#: seconds of the compiled kernel on one core
MAX_SWEEP_ENTRIES = 400_000_000
#: the most points of a problem in any dimension (the sweep limit binds first in 2-D and up)
MAX_POINTS = 200


def sweep_entries(n: int, q: int, axes_per_sweep: int | None = None,
                  pivots: int | None = None) -> int:
    """Range updates of one sweep (``axes_per_sweep`` first-level axes, or all; ``pivots``
    per leaf, or all), see the module docstring."""
    if q - 1 not in (1, 2):  # chosen combinations are for 2-D and 3-D (contract.make_plan)
        pivots = None
    leaves, m = 1, n
    for level in range(q - 1):
        if m < 3:
            break
        axes = math.comb(m, 2)
        if level == 0 and axes_per_sweep is not None:
            axes = min(axes, axes_per_sweep)
        if level > 0 and pivots is not None and pivots < n - q + 1:
            axes = min(axes, pivots - 1)
        leaves *= axes
        m -= 1
    per = m if pivots is None or pivots >= m else max(pivots, 2)
    return leaves * m * m * (per + 2)


def max_points(q: int, options: Options | None = None) -> int:
    """The most points of a ``q``-D problem within both limits for these options: every n up
    to it keeps a sweep within :data:`MAX_SWEEP_ENTRIES`, and it is at most :data:`MAX_POINTS`."""
    options = options or Options()
    best = 1
    for n in range(2, MAX_POINTS + 1):
        if sweep_entries(n, q, options.axes(n), options.pivot_count(n)) > MAX_SWEEP_ENTRIES:
            break
        best = n
    return best


def check_size(problem, options: Options | None = None) -> None:
    """Raise :class:`ProblemSizeError` naming the limits that apply to the problem's dimension
    (and its ``axes_per_sweep``) when the problem exceeds them."""
    n, q = problem.n, problem.dimension
    options = options or Options.from_problem(problem)
    entries = sweep_entries(n, q, options.axes(n), options.pivot_count(n))
    if n <= MAX_POINTS and entries <= MAX_SWEEP_ENTRIES:
        return
    most = max_points(q, options)
    axes = f"axes_per_sweep {options.axes_per_sweep}, pivots {options.pivots}"
    if entries > MAX_SWEEP_ENTRIES:
        what = (f"one reduction sweep makes {entries:,} range updates (limit "
                f"{MAX_SWEEP_ENTRIES:,}): at most {most} points in {q}-D with {axes}")
    elif most == MAX_POINTS:
        what = f"at most {MAX_POINTS} points in any dimension"
    else:  # (a dimension where the sweep limit binds first is refused above)
        what = f"at most {MAX_POINTS} points in any dimension, {most} in {q}-D with {axes}"
    raise ProblemSizeError(f"{n} points in {q}-D: {what}; pass --force to solve anyway",
                           path=problem.path, field="points")


def combinations_count(n: int, q: int) -> int:
    """Leaf projection combinations of n points in q dimensions: C(n,2) x C(n-1,2) x ..."""
    out, m = 1, n
    for _ in range(q - 1):
        out *= math.comb(m, 2)
        m -= 1
    return out
