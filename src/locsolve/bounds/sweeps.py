"""The projection sweep: every projection combination of a plan, reduced and intersected.

A q-dimensional box is projected q - 1 times (every axis at every level: C(n,2) combinations
in 2-D, C(n,2) * C(n-1,2) in 3-D), reduced on the line, and back-projected; all combinations of
one sweep run as one numpy batch and their results are intersected (each one alone is a
necessary condition, so their intersection is too).  The compiled kernel
(``locsolve.bounds.kernel``) computes the same sweep bitwise, box by box and axis by axis.
"""

from __future__ import annotations

import numpy as np

from locsolve.bounds import kernel
from locsolve.bounds.contractors import Smoothing, Step, shrink, stalled
from locsolve.bounds.line import reduce_line
from locsolve.bounds.plan import Plan
from locsolve.bounds.projection import axis_count, axis_ends, backproject, project
from locsolve.bounds.smoothing import smooth
from locsolve.numerics import MIN_AXIS, crossed

#: choose() ranks the points of this many axes at a time (memory: CHUNK x n doubles)
CHUNK = 4096


def choose(plan: Plan, lower: np.ndarray, upper: np.ndarray, part: int = 0,
           axes: np.ndarray | None = None):
    """The combinations of one sweep of a plan with ``pivots``: ``(axes, pivots)``.

    ``axes`` (int64, sorted): first-level axes (indices into ``axes_of(n)``); ``pivots``
    (int32, (len(axes), P - 1), each row sorted, -1 padded): for each axis, the points of its
    child (child indices, 1..n-2) that Algorithm 1 pivots on besides the merged axis point 0;
    in 3-D the second-level axes of that child are (0, c) for each c of the row, and a leaf's
    pivots are the images of the row.

    The first-level axes are those of part ``part`` of the plan's seeded cycle (all of them
    without ``axes_per_sweep``): every axis keeps being used, and the axes that pay change as
    the box shrinks (measured: choosing them by a score stalled at a worse fixpoint than the
    cycle).  The pivots are chosen by what they can contribute: a point i projects to a
    useful range only where its ranges to both ends of the axis are tight, since
    t_i = (s_ai + s_ab - s_bi) / (2 d_ab) is as wide as q_i = (w_ai + w_bi) / (2 d_ab), so each
    axis pivots on its P - 1 points of smallest q_i (the merged point 0 always: it is where
    the points' distances to the axis meet).  Any subset of combinations and pivots is a sound
    reduction; the choice depends only on the box (numpy, stable sorts), so both sweeps
    compute the same combinations.
    """
    n, P = plan.n, plan.pivots
    assert P is not None  # called for a plan with pivots only
    a_all, b_all = axis_ends(n)
    lo = np.maximum(np.asarray(lower, dtype=np.float64), 0.0)
    W = np.asarray(upper, dtype=np.float64) - lo
    W = np.where(np.isnan(W), np.inf, W)
    axis = plan.axes(part) if axes is None else np.asarray(axes, dtype=np.int64)
    if axis is None:
        axis = np.arange(len(a_all))
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        a, b = a_all[axis], b_all[axis]
        D = np.sqrt(lo[a, b])
        axis, a, b, D = axis[D > MIN_AXIS], a[D > MIN_AXIS], b[D > MIN_AXIS], D[D > MIN_AXIS]
        pts = np.empty((len(axis), P - 1), dtype=np.intp)
        qbest = np.empty((len(axis), P - 1))
        for s0 in range(0, len(axis), CHUNK):
            sa, sb = a[s0:s0 + CHUNK], b[s0:s0 + CHUNK]
            q = (W[sa] + W[sb]) / D[s0:s0 + CHUNK, None]
            rows = np.arange(len(sa))
            q[rows, sa] = np.inf
            q[rows, sb] = np.inf
            q = np.where(np.isnan(q), np.inf, q)
            o = np.argsort(q, axis=1, kind="stable")[:, :P - 1]
            pts[s0:s0 + CHUNK] = o
            qbest[s0:s0 + CHUNK] = np.take_along_axis(q, o, axis=1)
    child = 1 + pts - (pts > a[:, None]) - (pts > b[:, None])
    child = np.where(np.isinf(qbest), n, child)  # no point is tight at all: no pivot
    child = np.sort(child, axis=1)
    child = np.where(child >= n, -1, child)
    return (np.ascontiguousarray(axis, dtype=np.int64),
            np.ascontiguousarray(child, dtype=np.int32))


def focus_axes(n: int, points) -> np.ndarray:
    """The first-level axes (sorted indices into ``axes_of(n)``) with an end in ``points``."""
    a, b = axis_ends(n)
    pts = np.zeros(n, dtype=bool)
    pts[list(points)] = True
    return np.nonzero(pts[a] | pts[b])[0].astype(np.int64)


def sweep(plan: Plan, lower: np.ndarray, upper: np.ndarray, part: int = 0,
          axes: np.ndarray | None = None, ordered: bool = False):
    """One pass of every projection combination (or of part ``part`` of them when the plan
    takes ``axes_per_sweep`` first-level axes per sweep, or of the combinations
    :func:`choose` picks when it has ``pivots``); returns ``(lower, upper, empty)``.
    ``axes`` (sorted first-level axes) overrides the part's.

    All combinations of the pass reduce the same box and their back-projected results are
    intersected (Jacobi order); ``ordered`` (plans without ``pivots``): the first-level axes
    one after the other instead, each reducing the box the previous ones left (Gauss-Seidel
    order: every axis's reduction is a necessary condition on the box it is given, so the
    pass is sound as well, and it converges in fewer passes).  Runs the compiled kernel
    where it is built, else :func:`sweep_numpy`; both give bitwise the same result.  A plan
    with regions sweeps each region's sub-box instead (:func:`_region_sweep`; ``sweep_numpy``
    itself sweeps the whole box).
    """
    if plan.regions is not None and axes is None:
        return _region_sweep(plan, lower, upper, part)
    if kernel.compiled is not None:
        if plan.pivots is not None:
            axes, piv = choose(plan, lower, upper, part, axes)
            if len(axes) == 0:
                return _unreduced(lower, upper)
            return kernel.sweep(plan, lower, upper, axes, piv)
        axes = plan.axes(part) if axes is None else axes
        if ordered:
            return kernel.sweep(plan, lower, upper, axes, None, True)
        return kernel.sweep(plan, lower, upper, axes)
    return sweep_numpy(plan, lower, upper, part, axes, ordered=ordered)


def _region_sweep(plan: Plan, lower: np.ndarray, upper: np.ndarray, part: int):
    """One sweep of each region's sub-box (its part ``part``), intersected into the box: each
    is the reduction of a sub-configuration, so a necessary condition (any subset of points
    and combinations is a sound reduction)."""
    out_lo, out_hi = lower.copy(), upper.copy()
    assert plan.regions is not None and plan.region_plans is not None  # sweep() checked
    for points, sub in zip(plan.regions, plan.region_plans):
        ix = np.ix_(points, points)
        lo, hi, empty = sweep(sub, lower[ix], upper[ix], part % sub.parts())
        if empty:
            return out_lo, out_hi, True
        out_lo[ix] = np.maximum(out_lo[ix], lo)
        out_hi[ix] = np.minimum(out_hi[ix], hi)
    empty = bool(crossed(out_lo, out_hi).any())
    return out_lo, np.maximum(out_hi, out_lo), empty


def _unreduced(lower, upper):
    """What a sweep without a usable combination returns (the kernel's reduce_box)."""
    return lower.copy(), np.maximum(upper, lower), bool(crossed(lower, upper).any())


def _leaf_pivots(rows: np.ndarray, m: int, c: np.ndarray | None = None) -> np.ndarray:
    """(B, m) mask of the leaf pivots: point 0 and the pivot rows' points (child indices of the
    first level), mapped through the second-level axes (0, c) when ``c`` is given."""
    B = rows.shape[0]
    mask = np.zeros((B, m), dtype=bool)
    mask[:, 0] = True
    x = rows.astype(np.intp)
    ok = x >= 0
    if c is not None:
        x = np.where(x == c[:, None], 0, x - (x > c[:, None]))
    r = np.broadcast_to(np.arange(B)[:, None], x.shape)
    mask[r[ok], x[ok]] = True
    return mask


def sweep_numpy(plan: Plan, lower: np.ndarray, upper: np.ndarray, part: int = 0,
                axes: np.ndarray | None = None, ordered: bool = False):
    """:func:`sweep` as one numpy batch of all the pass's combinations (``ordered``: one
    batch per first-level axis, each on the box the previous one left; the first that
    empties the box ends the pass)."""
    if ordered and plan.levels > 0 and plan.pivots is None:
        if axes is None:
            axes = plan.axes(part)
        if axes is None:
            axes = np.arange(axis_count(plan.n))
        if len(axes):
            lo, hi, empty = lower, upper, False
            for ax in axes:
                lo, hi, empty = sweep_numpy(plan, lo, hi, axes=np.array([ax], dtype=np.int64))
                if empty:
                    break
            return lo, hi, empty
    lo, hi = lower[None], upper[None]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if plan.levels == 0:
            lo, hi, empty = reduce_line(lo, hi, plan.signs)
            return lo[0], hi[0], bool(empty[0])
        A = axis_count(plan.n)
        per = plan.leaves // A
        piv = None
        if plan.pivots is not None:
            axes, piv = choose(plan, lower, upper, part, axes)
            if len(axes) == 0:
                return _unreduced(lower, upper)
        else:
            if axes is None:
                axes = plan.axes(part)
            if axes is None:
                axes = np.arange(A)
        clo, chi, info = project(lo, hi, mode=plan.mode, sel=axes)
        if piv is not None:
            clo, chi, cempty = _chosen_levels(plan, axes, piv, clo, chi)
        else:
            signs = None
            if plan.signs:
                leaves = (axes[:, None] * per + np.arange(per)[None, :]).ravel()
                signs = {j: (mm[leaves], mp[leaves]) for j, (mm, mp) in plan.signs.items()}
            clo, chi, cempty = _level(plan, 1, clo, chi, signs)
        lo, hi, empty = backproject(lo, hi, info, clo, chi, cempty)
    return lo[0], hi[0], bool(empty[0])


def _level(plan, k, lo, hi, signs):
    if k == plan.levels:
        return reduce_line(lo, hi, signs)
    clo, chi, info = project(lo, hi, mode=plan.mode)
    clo, chi, cempty = _level(plan, k + 1, clo, chi, signs)
    return backproject(lo, hi, info, clo, chi, cempty)


def _signs_of(plan, leaves):
    if not plan.signs:
        return None
    return {j: (mm[leaves], mp[leaves]) for j, (mm, mp) in plan.signs.items()}


def _chosen_levels(plan, axes, piv, clo, chi):
    """The first-level children of a sweep with chosen combinations, reduced (2-D: on their
    line at the chosen pivots; 3-D: along their chosen second-level axes)."""
    if plan.levels == 1:
        return reduce_line(clo, chi, _signs_of(plan, axes), _leaf_pivots(piv, clo.shape[1]))
    if plan.levels != 2:
        raise ValueError("chosen combinations are for 2-D and 3-D plans")
    m1 = clo.shape[1]
    A2 = m1 * (m1 - 1) // 2
    out_lo, out_hi = np.empty_like(clo), np.empty_like(chi)
    out_e = np.zeros(len(axes), dtype=bool)
    for r in range(len(axes)):
        row = piv[r][piv[r] >= 0].astype(np.intp)
        sel = row - 1  # axis (0, c) of axes_of(m1) is number c - 1
        lo1, hi1 = clo[r:r + 1], chi[r:r + 1]
        if len(sel) == 0:  # no second-level axis: the child as it is
            out_lo[r], out_hi[r] = lo1[0], np.maximum(hi1[0], lo1[0])
            out_e[r] = bool(crossed(lo1[0], hi1[0]).any())
            continue
        glo, ghi, info = project(lo1, hi1, mode=plan.mode, sel=sel)
        rows = np.broadcast_to(piv[r], (len(sel), piv.shape[1]))
        mask = _leaf_pivots(rows, m1 - 1, row)
        glo, ghi, gempty = reduce_line(glo, ghi, _signs_of(plan, axes[r] * A2 + sel), mask)
        l, h, e = backproject(lo1, hi1, info, glo, ghi, gempty)
        out_lo[r], out_hi[r], out_e[r] = l[0], h[0], e[0]
    return out_lo, out_hi, out_e


class Sweep:
    """One sweep of the projection combinations of ``plan`` (Sec. 4.2): all of them, part
    ``part`` of them when the plan takes a subset of the axes per sweep, or the first-level
    ``axes`` given.  Without chosen pivots, in Gauss-Seidel order (:func:`sweep`'s
    ``ordered``): the same fixpoint in about a third fewer sweeps (the 8-point 3-D framework
    of 64 embeddings, stall 0.01: 5825 sweeps instead of 8352, 751 boxes instead of 759)."""

    name = "projection"

    def __init__(self, plan: Plan):
        self.plan = plan
        self.ordered = plan.pivots is None and plan.levels > 0

    def __call__(self, lower: np.ndarray, upper: np.ndarray, *, part: int = 0,
                 axes: np.ndarray | None = None) -> Step:
        lo, hi, empty = sweep(self.plan, lower, upper, part=part, axes=axes,
                              ordered=self.ordered)
        return Step(lo, hi, bool(empty))



class RegionSweep:
    """The projection sweep of a plan with regions, as a contraction runs it: each region's
    sub-box in turn, smoothed (where it changed since its last sweep), swept with its own
    plan and intersected into the box before the next region reads it (Gauss-Seidel: each
    step is a necessary condition on the box it is given), and only the regions that still
    have work.  Leaving a region out of a sweep is sound (any subset of points and
    combinations is).

    A region *settles* by the rules that end a reduction, applied to it alone: after
    :meth:`Plan.parts` sweeps of its own (a full cycle of its axes) none of which shrank one
    of its ranges by more than ``stall`` of its width (above ``floor``), with no such shrink
    by the others in between, or after a full cycle that shrank its ranges by less than
    ``cycle_stall`` on average.  A settled region is swept again once its sub-box has shrunk
    by more than ``stall`` on some range since (by the other regions, smoothing, an
    ``extra`` contractor).  ``settled``: the regions settled at the end of the parent box's
    reduction, compared with the box as given; those that hold the pair ``bisected`` (both
    its ends) start unsettled.  :attr:`idle` says that no region had work: the reduction
    ends, as after a quiet cycle.  Each region takes the parts of its cycle in turn, counted
    by its own sweeps.
    """

    name = "projection"

    def __init__(self, plan: Plan, lower: np.ndarray, upper: np.ndarray, *, stall: float,
                 floor, cycle_stall: float | None = None, settled: np.ndarray | None = None,
                 bisected: tuple[int, int] | None = None):
        assert plan.regions is not None and plan.region_plans is not None
        self.plan, self.stall, self.cycle_stall = plan, stall, cycle_stall
        self.regions: list[np.ndarray] = plan.regions
        self.subs = [np.ix_(r, r) for r in plan.regions]
        R = len(self.subs)
        floor = np.asarray(floor, dtype=np.float64)
        self.floors = [floor[ix] if floor.ndim else floor for ix in self.subs]
        self.settled = (np.zeros(R, dtype=bool) if settled is None
                        else np.array(settled, dtype=bool))
        assert self.settled.shape == (R,)
        if bisected is not None:  # the regions that hold the pair just bisected have work
            i, k = bisected
            self.settled &= ~np.array([bool(np.isin([i, k], reg).all()) for reg in plan.regions])
        # the widths each region's sub-box is compared with: where it settled (or the box as
        # given), after its last sweep
        self.ref: list[np.ndarray | None] = [
            (upper[ix] - lower[ix]) if self.settled[r] else None for r, ix in enumerate(self.subs)]
        self.quiet = np.zeros(R, dtype=np.int64)
        self.count = np.zeros(R, dtype=np.int64)
        # each region's widths when its current cycle of parts began
        self.cycle: list[np.ndarray | None] = [None] * R
        self.idle = False
        #: region sweeps run (each one region's sub-box)
        self.runs = 0
        #: (n,) the points of the regions swept so far (and of the pair ``bisected``)
        self.touched = np.zeros(plan.n, dtype=bool)
        if bisected is not None:
            self.touched[list(bisected)] = True

    def far_pairs(self, lower: np.ndarray, upper: np.ndarray, *, half: bool) -> Step:
        """The smoothing that ends a reduction: the far pairs, in no region, are reduced by
        it alone, once the regions are done; in a ``half`` of a box whose reduction ended so,
        only the triangles with a vertex in a region swept here (the others' ranges are as
        that smoothing left them)."""
        pivots = np.flatnonzero(self.touched) if half else None
        return Smoothing(pivots)(lower, upper)

    def _moved(self, r: int, w: np.ndarray) -> bool:
        """Whether region r's sub-box, of widths ``w``, shrank by more than the stall since
        its reference widths."""
        ref = self.ref[r]
        if ref is None:
            return True
        g = shrink(ref, w, self.floors[r])
        return g is not None and g >= self.stall

    def __call__(self, lower: np.ndarray, upper: np.ndarray, *, part: int = 0,
                 axes: np.ndarray | None = None) -> Step:
        lo, hi = lower.copy(), upper.copy()
        active = 0
        for r, (ix, sub) in enumerate(zip(self.subs, self.plan.region_plans or ())):
            slo, shi = lo[ix], hi[ix]
            w = shi - slo
            moved = self._moved(r, w)
            if self.settled[r]:
                if not moved:
                    continue
                self.settled[r] = False
            if moved:
                self.quiet[r] = 0
            active += 1
            self.runs += 1
            self.touched[self.regions[r]] = True
            parts = sub.parts()
            if self.count[r] % parts == 0:
                self.cycle[r] = w
            if moved:  # (a sweep keeps the triangle inequalities of its own projections)
                slo, shi, conflict = smooth(slo, shi)
                if conflict is not None:
                    return Step(lo, hi, True)
            rlo, rhi, empty = sweep(sub, slo, shi, int(self.count[r] % parts))
            self.count[r] += 1
            if empty:
                return Step(lo, hi, True)
            g = shrink(w, rhi - rlo, self.floors[r])
            self.quiet[r] = self.quiet[r] + 1 if g is None or g < self.stall else 0
            nlo, nhi = np.maximum(slo, rlo), np.minimum(shi, rhi)
            lo[ix], hi[ix] = nlo, nhi
            self.ref[r] = nhi - nlo
            if self.quiet[r] >= parts or (self.cycle_stall is not None and parts > 1
                                          and self.count[r] % parts == 0
                                          and stalled(self.cycle[r], nhi - nlo,
                                                       self.floors[r], self.cycle_stall)):
                self.settled[r] = True
        self.idle = active == 0
        empty = bool(crossed(lo, hi).any())
        return Step(lo, np.maximum(hi, lo), empty)
