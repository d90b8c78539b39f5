"""Stated limits on problem size: the work of one sweep and the memory of a solve.

A sweep projects ``leaves`` combinations down to a line of m points (m^2 projected ranges
each) and runs Algorithm 1 there at ``pivots`` pivots (every one of the m points without
chosen combinations), each pivot updating the m^2 ranges: about leaves x m^2 x (pivots + 2)
range updates, projection and back-projection included.  Without chosen combinations the
leaves are C(n,2) * C(n-1,2) * ... (or ``axes_per_sweep`` first-level axes times the rest);
with them (``pivots``), 2-D has one leaf per first-level axis and 3-D ``pivots - 1``.

A large network reduced region by region (``prepare.use_regions``: interval data, the default
tolerance, no orientation signs) sweeps its regions' sub-boxes instead, each with its own
plan: its sweep is the sum of theirs, and it is limited by :data:`MAX_REGION_POINTS` and by
the memory of the solve (:func:`memory_estimate`, against :data:`MAX_MEMORY`) rather than by
:data:`MAX_POINTS`.  The memory is estimated for every problem from what a solve holds: its
n x n arrays (the problem, the setup, a reduction's and the local test's working arrays, the
boxes of a search), the local test's dense normal equations, a plan's orientation-sign masks
and the numpy sweep's batch where the compiled kernel is not built.
"""

from __future__ import annotations

import math

from locsolve.errors import ProblemSizeError
from locsolve.options import Options

#: range updates of one sweep (leaf combinations x leaf pairs x (pivots + 2)): about two
#: seconds of the compiled kernel on one core
MAX_SWEEP_ENTRIES = 400_000_000
#: the most points of a problem in any dimension whose box is reduced as a whole (the sweep
#: limit binds first in 2-D and up)
MAX_POINTS = 200
#: the most points of a problem reduced region by region (its memory binds first, from
#: about 1600 points in 2-D: :data:`MAX_MEMORY`)
MAX_REGION_POINTS = 2000
#: bytes a solve may take by :func:`memory_estimate`
MAX_MEMORY = 4 * 2 ** 30

#: the memory model of :func:`memory_estimate` (bytes; "entries" are the n^2 entries of one
#: n x n float64 array).  A process's own (the interpreter, numpy, h5py): about 60 MB
BASE_BYTES = 64 * 2 ** 20
#: n x n float64 arrays held besides the boxes: the problem's ranges, the setup's smoothed
#: root, widths and floors, a reduction's copies, the local test's per-pair vectors and the
#: finish's (measured peaks of generated 2-D networks of one box: 1000 points 431 MB, about
#: 48 arrays over the base)
PAIR_ARRAYS = 48
#: boxes (two n x n arrays each) a search is assumed to hold at once, and each twice (the
#: search's pending or solution box and the finish's copy): 500 points, 8 solutions in 12
#: solution boxes and a depth of 6
BOXES = 32
#: dense (n q) x (n q) float64 matrices of the local test of a large network (its normal
#: equations, their LU and the rigidity system of the first-order widths)
DENSE_MATRICES = 4
#: float64 arrays of a numpy sweep's batch (leaves x m^2 each), where the kernel is not built
NUMPY_SWEEP_ARRAYS = 24


def _leaves(n: int, q: int, axes_per_sweep: int | None = None,
            pivots: int | None = None) -> tuple[int, int]:
    """``(leaves, m)``: the leaf combinations of one sweep and the points of each leaf."""
    if q - 1 not in (1, 2):  # chosen combinations are for 2-D and 3-D (plan.make_plan)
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
    return leaves, m


def sweep_entries(n: int, q: int, axes_per_sweep: int | None = None,
                  pivots: int | None = None) -> int:
    """Range updates of one sweep (``axes_per_sweep`` first-level axes, or all; ``pivots``
    per leaf, or all), see the module docstring."""
    if q - 1 not in (1, 2):
        pivots = None
    leaves, m = _leaves(n, q, axes_per_sweep, pivots)
    per = m if pivots is None or pivots >= m else max(pivots, 2)
    return leaves * m * m * (per + 2)


def max_points(q: int, options: Options | None = None) -> int:
    """The most points of a ``q``-D problem within both limits for these options when its
    box is reduced as a whole: every n up to it keeps a sweep within
    :data:`MAX_SWEEP_ENTRIES`, and it is at most :data:`MAX_POINTS`."""
    options = options or Options()
    best = 1
    for n in range(2, MAX_POINTS + 1):
        if sweep_entries(n, q, options.axes(n), options.pivot_count(n)) > MAX_SWEEP_ENTRIES:
            break
        best = n
    return best


def memory_estimate(n: int, q: int, options: Options | None = None, *,
                    regions: list | None = None, signed: bool = False,
                    compiled: bool = True) -> int:
    """Bytes a solve of n points in q-D is estimated to take: :data:`BASE_BYTES`, the n x n
    arrays (:data:`PAIR_ARRAYS` and :data:`BOXES`), a large network's dense local test
    (:data:`DENSE_MATRICES`, ``local.large``), a plan's orientation-sign masks (``signed``:
    the points behind each leaf point and two masks of the leaf pairs, bools, per leaf of
    every combination: ``plan.make_plan``) and, where the compiled kernel is not built
    (``compiled`` False), the numpy batch of one sweep of the whole box or of a region
    (``regions``: the cover of a region-by-region reduction)."""
    from locsolve.bnp.large_network import large

    options = options or Options()
    entries = n * n
    total = BASE_BYTES + 8 * entries * (PAIR_ARRAYS + 4 * BOXES)
    if large(n):
        total += 8 * DENSE_MATRICES * (n * q) ** 2
    if signed:  # every combination: the points behind each leaf point (and where each
        # original point is one, with its indices) and the two masks of the leaf pairs
        leaves, m = _leaves(n, q)
        total += leaves * (m * n + 2 * m * m + 4 * n + 24 * m)
    if not compiled:  # one batch: the combinations of a sweep (with chosen pivots, the
        # first level's: ``sweeps._chosen_levels`` goes on axis by axis)
        size = n if not regions else max(len(r) for r in regions)
        pivots = options.pivot_count(size)
        leaves, m = _leaves(size, q if pivots is None else min(q, 2), options.axes(size),
                            pivots)
        total += 8 * NUMPY_SWEEP_ARRAYS * leaves * m * m
    return total


def _signed(problem, options: Options) -> bool:
    """Whether the solve's plan places orientation signs (``prepare``'s orientations)."""
    if not options.orientation:
        return False
    from locsolve import angles as angle_data

    orientations = (tuple(problem.orientations)
                    + angle_data.orientations(problem, angle_data.all_angles(problem)))
    return any(o.sign != 0 for o in orientations)


def region_plan(problem, options: Options) -> list | None:
    """The regions a solve of ``problem`` reduces region by region (``prepare.use_regions``),
    None where it reduces the whole box: interval data (every measured range of non-zero
    width), the default tolerance, a pair that is not near (whose path width then exceeds
    the tolerance: with the default factors wherever the measured widths differ by less than
    a factor of 3.8, as prepare's ``path_tolerances`` decides after smoothing), no
    orientation signs, and the cover of :func:`locsolve.bnp.prepare.region_cover`."""
    from locsolve.bnp.prepare import region_cover
    from locsolve.embed import upper_pairs
    from locsolve.graph import near_pairs

    n = problem.n
    if options.tolerance is not None or n <= options.regions_above:
        return None
    iu = upper_pairs(n)
    spans = (problem.upper - problem.lower)[iu][problem.measured[iu]]
    if not (spans.size and (spans > 0).all()) or near_pairs(problem.measured)[iu].all():
        return None
    if _signed(problem, options):
        return None
    return region_cover(problem, options, False)


def _gb(x: float) -> str:
    return f"{x / 2 ** 30:.1f} GB"


def check_size(problem, options: Options | None = None) -> None:
    """Raise :class:`ProblemSizeError` naming the limits that apply to the problem's dimension
    (and its ``axes_per_sweep``) when the problem exceeds them: for a problem reduced region
    by region (:func:`region_plan`) the regions' sweep, :data:`MAX_REGION_POINTS` and the
    memory; for any other the whole box's sweep, :data:`MAX_POINTS` and the memory."""
    from locsolve.bounds import kernel

    n, q = problem.n, problem.dimension
    options = options or Options.from_problem(problem)
    cover = region_plan(problem, options) if n > MAX_POINTS else None
    compiled = kernel.compiled is not None
    if cover is not None:
        entries = sum(sweep_entries(len(r), q, options.axes(len(r)),
                                    options.pivot_count(len(r))) for r in cover)
        memory = memory_estimate(n, q, options, regions=cover, compiled=compiled)
        what = None
        if n > MAX_REGION_POINTS:
            what = f"at most {MAX_REGION_POINTS} points reduced region by region"
        elif entries > MAX_SWEEP_ENTRIES:
            what = (f"one reduction sweep of its {len(cover)} regions makes {entries:,} range "
                    f"updates (limit {MAX_SWEEP_ENTRIES:,})")
        elif memory > MAX_MEMORY:
            what = (f"reduced region by region it needs about {_gb(memory)} of memory "
                    f"(limit {_gb(MAX_MEMORY)})")
        if what is None:
            return
        raise ProblemSizeError(f"{n} points in {q}-D: {what}; pass --force to solve anyway",
                               path=problem.path, field="points")
    entries = sweep_entries(n, q, options.axes(n), options.pivot_count(n))
    signed = _signed(problem, options)
    memory = memory_estimate(n, q, options, signed=signed, compiled=compiled)
    if n <= MAX_POINTS and entries <= MAX_SWEEP_ENTRIES and memory <= MAX_MEMORY:
        return
    most = max_points(q, options)
    axes = f"axes_per_sweep {options.axes_per_sweep}, pivots {options.pivots}"
    if entries > MAX_SWEEP_ENTRIES:
        what = (f"one reduction sweep makes {entries:,} range updates (limit "
                f"{MAX_SWEEP_ENTRIES:,}): at most {most} points in {q}-D with {axes}")
    elif n > MAX_POINTS and most == MAX_POINTS:
        what = f"at most {MAX_POINTS} points in any dimension"
    elif n > MAX_POINTS:  # (a dimension where the sweep limit binds first is refused above)
        what = f"at most {MAX_POINTS} points in any dimension, {most} in {q}-D with {axes}"
    else:
        what = (f"its solve needs about {_gb(memory)} of memory (limit {_gb(MAX_MEMORY)})"
                + (": its orientation signs are placed in every projection combination"
                   if signed else ""))
    raise ProblemSizeError(f"{n} points in {q}-D: {what}; pass --force to solve anyway",
                           path=problem.path, field="points")


def combinations_count(n: int, q: int) -> int:
    """Leaf projection combinations of n points in q dimensions: C(n,2) x C(n-1,2) x ..."""
    out, m = 1, n
    for _ in range(q - 1):
        out *= math.comb(m, 2)
        m -= 1
    return out
