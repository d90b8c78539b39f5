"""The contractor: smoothing, then the projection sweep, to a fixpoint (the fixpoint and
trigger policy only: the steps are the contractors of :mod:`locsolve.bounds.contractors`, the
sweeps of :mod:`locsolve.bounds.sweeps`, the plan of :mod:`locsolve.bounds.plan`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from locsolve.bounds.contractors import Contractor, Krawczyk, Smoothing, shrink, stalled
from locsolve.bounds.plan import Plan, make_plan
from locsolve.bounds.smoothing import Conflict
from locsolve.bounds.sweeps import RegionSweep, Sweep, choose, focus_axes, sweep, sweep_numpy

#: the plan and sweeps, re-exported where callers have always found them
__all__ = ["Contraction", "Plan", "RegionSweep", "Sweep", "choose", "contract", "focus_axes",
           "make_plan", "sweep", "sweep_numpy"]

#: with a subset of the axes per sweep (and no regions), a bisected box's reduction ends
#: after this fraction of a cycle of quiet sweeps (at least one), the root's after a whole
#: one: a half starts at its parent's fixpoint but for the bisected range, whose effect the
#: first sweep (the axes through its ends) and the next few carry; a whole cycle more cost 25
#: sweeps a box at 100 points for nothing (bench_flips, 2-D 100 points, two flips: the same
#: 15 boxes, 395 sweeps and 26.4 s CPU with whole cycles, 154 and 12.6 s with a tenth)
CHILD_QUIET = 0.1


@dataclass
class Contraction:
    lower: np.ndarray
    upper: np.ndarray
    empty: bool
    sweeps: int
    #: the triangle that emptied the box, when smoothing did
    conflict: Conflict | None = None
    #: ``stop()`` ended the reduction before its fixpoint: the box is sound but not reduced
    stopped: bool = False
    #: a bisected box's reduction ended after a part of a quiet cycle (:data:`CHILD_QUIET`),
    #: not a whole one: a box the search would take as a solution is reduced on (``whole``)
    early: bool = False
    #: Krawczyk steps taken (:mod:`locsolve.bounds.newton`)
    newton: int = 0
    #: the ``extra`` contractor that emptied the box (its ``name``), when one did
    by: str | None = None
    #: the width up to which Newton is tried next (``contract``'s ``newton_retry``): halved
    #: below the width of a box where a step gained nothing, so a box's halves, hardly
    #: narrower, do not try again in vain
    retry: float | None = None
    #: plans with regions: which regions were settled at the end (:class:`RegionSweep`),
    #: for the box's halves (``contract``'s ``settled``); None without regions
    settled: np.ndarray | None = None
    #: plans with regions: region sweeps run (one region's sub-box each)
    region_sweeps: int = 0


def _then(extra: Sequence[Contractor], lo, hi) -> tuple[np.ndarray, np.ndarray, str | None]:
    """The ``extra`` contractors in turn on a swept box: ``(lower, upper, emptied)``, emptied
    the name of the one that found the box empty (None: none did)."""
    for contractor in extra:
        more = contractor(lo, hi)
        if more.empty:
            return lo, hi, contractor.name
        lo, hi = more.lower, more.upper
    return lo, hi, None


@dataclass
class _End:
    """What one Krawczyk step made of a box (:func:`_endgame`)."""

    lower: np.ndarray
    upper: np.ndarray
    steps: int
    #: the largest relative shrink it gained (None: it did not apply, or nothing is left
    #: above the floor)
    gain: float | None
    #: the reduction ends here: the box is empty, or every range is below the floor
    done: bool = False
    empty: bool = False


def _endgame(newton: Krawczyk, lo, hi, floor) -> _End:
    """One Krawczyk step on the box (the endgame of :func:`contract` when the projection
    converges linearly): the box unchanged where it does not apply."""
    step = newton(lo, hi)
    if not step.applied:
        return _End(lo, hi, 0, None)
    if step.empty:
        return _End(lo, hi, step.steps, None, done=True, empty=True)
    gain = shrink(hi - lo, step.upper - step.lower, floor)
    done = gain is None or bool((step.upper - step.lower <= floor).all())
    return _End(step.lower, step.upper, step.steps, gain, done=done)


def _smooth_every(parts: int, max_sweeps: int, regional: bool) -> int:
    """Sweeps between two smoothings of the whole box in a reduction.

    With a subset of the axes per sweep, four times a cycle (its O(n^3) passes cost as much
    as a sweep's projections at 100 points, and one sweep moves few ranges); with every axis
    in each sweep, before the first sweep only: after a sweep smoothing hardly moves a range
    (Algorithm 1 keeps the triangle inequalities of every projection; 8-point 3-D frameworks:
    the same boxes to within 0.3 % without it, 8 % less time); with regions, before the
    first sweep only (the regions smooth their own)."""
    if regional or parts <= 1:
        return max_sweeps + 1
    return max(1, parts // 4)


def contract(plan: Plan, lower, upper, *, stall: float, max_sweeps: int,
             floor: float | np.ndarray,
             stop: Callable[[], bool] | None = None, newton_slow: float | None = None,
             newton_width: float = 0.1, cycle_stall: float | None = None,
             focus: tuple[int, int] | None = None,
             extra: Sequence[Contractor] = (),
             newton_retry: float | None = None,
             settled: np.ndarray | None = None, whole: bool = False) -> Contraction:
    """Smooth and sweep until no range shrinks by more than ``stall`` of its width (with a
    subset of the axes per sweep, smoothing runs four times a cycle of sweeps; with all of
    them, before the first sweep only).

    ``floor``: widths below it count as converged (so exact data does not sweep forever at the
    rounding floor); one value or an (n, n) array of them.  ``stop()`` is polled before every
    sweep, so that a time limit or a signal takes effect within one sweep even when a box needs
    hundreds of them.  ``newton_slow``: when a sweep shrinks no range by more than this
    fraction (projection converging linearly) and no range is wider than ``newton_width``, a
    Krawczyk step follows (:func:`_endgame`; None: never); after a step that gains nothing,
    the next waits until the box is half as wide.  ``newton_retry``: that width from the box's
    parent (``Contraction.retry``; None: ``newton_width``).

    ``cycle_stall`` (plans that take a subset of the first-level axes per sweep): the reduction
    also ends after a full cycle of the axes (``plan.parts()`` sweeps) that shrank the box's
    ranges by less than this fraction of their widths on average; bisection then pays more
    than further cycles (None: only the per-range rule).  Ending early is always sound.

    The reductions are the contractors of :mod:`locsolve.bounds.contractors` (smoothing, the
    sweep, Krawczyk); ``extra`` ones run after every sweep, in order, and count towards its
    shrink (:func:`_then`: a new sound reduction plugs in there).

    A plan with regions sweeps them with :class:`RegionSweep` (each region smoothed before its
    sweep, only the regions with work); the whole box is smoothed before the first sweep
    (unless ``settled`` is given: the box is a half of a box whose reduction ended with that
    smoothing, and the regions in ``settled`` are settled in it) and once more before the
    reduction ends (the far pairs, in no region, are reduced by it alone; in a half, over the
    points of the regions swept only).

    A bisected box (``focus``) ends after :data:`CHILD_QUIET` of a quiet cycle, the root (or
    with ``whole``, or with regions) after a whole one."""
    lo, hi, cycle_w = lower.copy(), upper.copy(), None
    regional = plan.regions is not None
    smoothing, newton = Smoothing(), Krawczyk(plan.dimension)
    projection: Sweep | RegionSweep = (
        RegionSweep(plan, lo, hi, stall=stall, floor=floor, cycle_stall=cycle_stall,
                    settled=settled, bisected=focus)
        if regional else Sweep(plan))
    sweeps = quiet = newton_steps = 0
    parts = plan.parts()
    # (regions settle one by one, RegionSweep: a half re-sweeps only those with work)
    quiet_sweeps = (parts if focus is None or whole or regional
                    else max(1, int(parts * CHILD_QUIET)))
    # the box's first sweep: the axes through the ends of the range just bisected
    first = (focus_axes(plan.n, focus) if focus is not None and parts > 1
             and plan.regions is None else None)
    offset = 0 if first is None else 1
    # Newton is tried on boxes no wider than this
    retry = newton_width if newton_retry is None else min(newton_width, newton_retry)

    def out(lo, hi, empty: bool, conflict: Conflict | None = None, stopped: bool = False,
            by: str | None = None, early: bool = False) -> Contraction:
        if not isinstance(projection, RegionSweep):
            return Contraction(lo, hi, empty, sweeps, conflict, stopped=stopped,
                               newton=newton_steps, by=by, retry=retry, early=early)
        if not (empty or stopped) and sweeps > 0:
            smoothed = projection.far_pairs(lo, hi, half=settled is not None)
            lo, hi = smoothed.lower, smoothed.upper
            empty, conflict = smoothed.empty, smoothed.conflict
        return Contraction(lo, hi, empty, sweeps, conflict, stopped=stopped,
                           newton=newton_steps, by=by, retry=retry, early=early,
                           settled=projection.settled.copy(), region_sweeps=projection.runs)

    every = _smooth_every(parts, max_sweeps, regional)
    while True:
        if sweeps % every == 0 and not (regional and settled is not None):
            smoothed = smoothing(lo, hi)
            lo, hi = smoothed.lower, smoothed.upper
            if smoothed.empty:
                return out(lo, hi, True, smoothed.conflict)
        if sweeps >= max_sweeps:
            return out(lo, hi, False)
        if stop is not None and stop():
            return out(lo, hi, False, stopped=True)
        if (cycle_stall is not None and parts > 1 and sweeps >= offset
                and (sweeps - offset) % parts == 0):
            if stalled(cycle_w, hi - lo, floor, cycle_stall):
                return out(lo, hi, False)
            cycle_w = hi - lo
        swept = (projection(lo, hi, axes=first) if sweeps < offset
                 else projection(lo, hi, part=sweeps - offset))
        sweeps += 1
        if swept.empty:  # the box the sweep emptied (what it made of it means nothing)
            return out(lo, hi, True)
        if isinstance(projection, RegionSweep) and projection.idle:
            return out(lo, hi, False)  # no region has work left: as after a quiet cycle
        nlo, nhi, emptied = _then(extra, swept.lower, swept.upper)
        if emptied is not None:
            return out(lo, hi, True, by=emptied)
        gain = shrink(hi - lo, nhi - nlo, floor)
        lo, hi = nlo, nhi
        if gain is None:
            return out(lo, hi, False)
        width = float((hi - lo).max())
        if (newton_slow is not None and gain < newton_slow and width <= retry
                and plan.levels > 0):
            end = _endgame(newton, lo, hi, floor)
            newton_steps += end.steps
            if end.done:
                return out(end.lower, end.upper, end.empty)
            lo, hi = end.lower, end.upper
            if end.gain is not None:
                gain = max(gain, end.gain)
            if end.gain is None or end.gain < stall:
                retry = 0.5 * width
        quiet = quiet + 1 if gain < stall else 0
        # with a subset of the axes per sweep, stall only after a quiet full cycle (a
        # bisected box: a part of one, CHILD_QUIET)
        if quiet >= quiet_sweeps:
            return out(lo, hi, False, early=quiet < parts)
