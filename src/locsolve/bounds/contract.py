"""The contractor: smoothing, then every projection combination, to a fixpoint.

A q-dimensional box is projected q - 1 times (every axis at every level: C(n,2) combinations
in 2-D, C(n,2) * C(n-1,2) in 3-D), reduced on the line, and back-projected; all combinations of
one sweep run as one numpy batch and their results are intersected (each one alone is a
necessary condition, so their intersection is too).  The compiled kernel
(``locsolve.bounds.kernel``) computes the same sweep bitwise, box by box and axis by axis.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from locsolve.bounds import kernel
from locsolve.bounds.contractors import Contractor, Krawczyk, Smoothing, Step
from locsolve.bounds.line import reduce_line
from locsolve.bounds.projection import axes_of, axis_count, axis_ends, backproject, project
from locsolve.bounds.smoothing import Conflict, smooth
from locsolve.numerics import MIN_AXIS, crossed


@dataclass
class Plan:
    """The projection combinations of a problem and where its orientation signs apply."""

    n: int
    dimension: int
    mode: str = "monotone"
    #: number of leaf combinations (projection paths down to a line)
    leaves: int = 1
    #: pivot j -> (no_minus, no_plus) masks (leaves, m, m) of the signs that apply there
    signs: dict | None = None
    #: how many leaf combinations use some orientation sign
    oriented_leaves: int = 0
    #: first-level axes per sweep (None: all); successive sweeps take the next ones in a
    #: fixed seeded order, so every combination keeps being used (any subset is sound)
    axes_per_sweep: int | None = None
    order: np.ndarray | None = None
    #: pivots of Algorithm 1 per leaf (None: every point).  With pivots, each sweep chooses
    #: the pivots of its first-level axes and (3-D) their second-level axes from the box by
    #: what they can contribute (:func:`choose`)
    pivots: int | None = None
    #: overlapping point sets (sorted index arrays, ``graph.regions``) whose sub-boxes each
    #: sweep reduces, with their own plans, instead of the whole box (None: the whole box).
    #: Large sparse networks: the axes between far points reduce nothing, and a sub-box of m
    #: points costs m^3 per sweep and m/4 sweeps per cycle instead of n^3 and n/4
    regions: list[np.ndarray] | None = None
    region_plans: list[Plan] | None = None

    def parts(self) -> int:
        """Sweeps that make one full cycle over the first-level axes."""
        if self.regions is not None:
            assert self.region_plans is not None  # set with regions
            return max(p.parts() for p in self.region_plans)
        if self.axes_per_sweep is None or self.levels == 0:
            return 1
        A = axis_count(self.n)
        return -(-A // self.axes_per_sweep)

    @property
    def levels(self) -> int:
        return self.dimension - 1

    def axes(self, part: int = 0) -> np.ndarray | None:
        """The first-level axes that sweep ``part`` uses, sorted (None: all of them)."""
        if self.axes_per_sweep is None or self.levels == 0:
            return None
        k = self.axes_per_sweep
        start = (part % self.parts()) * k
        assert self.order is not None  # make_plan sets it with axes_per_sweep
        return np.sort(self.order[start:start + k])

    def sign_table(self) -> tuple[np.ndarray, np.ndarray] | tuple[None, None]:
        """The signs as the compiled kernel reads them: ``(ptr, entries)``, the entries of leaf
        ``c`` being rows ``ptr[c]:ptr[c+1]`` of ``entries`` (int32, columns pivot j, apexes i
        and k, 0 = excludes |d_ij - d_jk| / 1 = excludes d_ij + d_jk); (None, None) without
        signs."""
        if not self.signs:
            return None, None
        cached = self.__dict__.get("_sign_table")
        if cached is None:
            rows = []
            for j, masks in sorted(self.signs.items()):
                for which, mask in enumerate(masks):
                    leaf, i, k = np.nonzero(mask)
                    rows.append(np.stack([leaf, np.full_like(leaf, j), i, k,
                                          np.full_like(leaf, which)], axis=1))
            table = np.concatenate(rows)
            table = table[np.argsort(table[:, 0], kind="stable")]
            ptr = np.searchsorted(table[:, 0], np.arange(self.leaves + 1)).astype(np.int64)
            cached = (ptr, np.ascontiguousarray(table[:, 1:], dtype=np.int32))
            self.__dict__["_sign_table"] = cached
        return cached


def make_plan(n: int, dimension: int, orientations=(), *, mode: str = "monotone",
              axes_per_sweep: int | None = None, seed: int = 0,
              pivots: int | None = None) -> Plan:
    """Build the combination tree for n points in ``dimension`` and place the signs.

    ``pivots``: run Algorithm 1 at that many pivots of each leaf, chosen per sweep with the
    first-level axes (``axes_per_sweep`` of them, or all) and, in 3-D, the second-level axes
    by :func:`choose` (None: every combination and pivot, first-level axes in a seeded cycle).
    """
    if mode not in ("monotone", "interval"):
        raise ValueError(f"unknown projection mode {mode!r}")
    m, leaves = n, 1
    for _ in range(dimension - 1):
        if m < 3:
            break
        leaves *= m * (m - 1) // 2
        m -= 1
    plan = Plan(n, dimension, mode, leaves=leaves)
    A0 = axis_count(n)
    if axes_per_sweep is not None and dimension > 1 and 0 < axes_per_sweep < A0:
        plan.axes_per_sweep = int(axes_per_sweep)
        plan.order = np.random.default_rng(seed).permutation(A0)
    if m != n - (dimension - 1):  # too few points to project down to a line: no reduction
        plan.dimension = 1 + (n - m)
    if pivots is not None and plan.levels in (1, 2) and m > 2 and pivots < m:
        plan.pivots = max(int(pivots), 2)
    signs = [o for o in orientations if o.sign != 0]
    if not signs:
        return plan
    # (B, m, n): the original points behind each point of each combination (only with signs:
    # it has leaves x n x n entries)
    members = np.eye(n, dtype=bool)[None]
    m = n
    for _ in range(plan.levels):
        a, b, others = axes_of(m)
        B, A = members.shape[0], len(a)
        child = np.empty((B, A, m - 1, n), dtype=bool)
        child[:, :, 0] = members[:, a] | members[:, b]
        child[:, :, 1:] = members[:, others]
        members = child.reshape(B * A, m - 1, n)
        m -= 1
    B = members.shape[0]
    masks: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    oriented = np.zeros(B, dtype=bool)
    single = members.sum(axis=-1) == 1
    # the leaf points that merge as many original points as a face has (a face can only be
    # one of them), each by the sorted tuple of its points, so a face is found by a lookup
    # instead of a scan of every leaf per sign
    k = len(signs[0].face)  # every face has ``dimension`` points (check_problem)
    c_rows, c_cols = np.nonzero(members.sum(axis=-1) == k)
    where: dict[tuple[int, ...], list[int]] = {}
    for e, pts in enumerate(np.nonzero(members[c_rows, c_cols])[1].reshape(-1, k)):
        where.setdefault(tuple(int(v) for v in pts), []).append(e)
    # where each original point is a single point of a leaf (-1: it is not)
    single_at = np.full((B, n), -1, dtype=np.int32)
    r_s, j_s, p_s = np.nonzero(members & single[:, :, None])
    single_at[r_s, p_s] = j_s
    for o in signs:
        face = np.zeros(n, dtype=bool)
        face[list(o.face)] = True
        hits = np.array(where.get(tuple(sorted(int(v) for v in o.face)), []), dtype=np.intp)
        rows, cols = c_rows[hits], c_cols[hits]
        same = (members[rows, cols] == face).all(axis=-1)
        rows, cols = rows[same], cols[same]
        i, k = o.apexes
        ii, kk = single_at[rows, i], single_at[rows, k]
        ok = (ii >= 0) & (kk >= 0)
        for r, j, a, b in zip(rows[ok], cols[ok], ii[ok], kk[ok]):
            if int(j) not in masks:
                masks[int(j)] = (np.zeros((B, m, m), dtype=bool), np.zeros((B, m, m), dtype=bool))
            mask = masks[int(j)][0 if o.sign > 0 else 1]
            mask[r, a, b] = mask[r, b, a] = True
            oriented[r] = True
    plan.signs = masks
    plan.oriented_leaves = int(oriented.sum())
    return plan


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

    def _moved(self, r: int, w: np.ndarray) -> bool:
        """Whether region r's sub-box, of widths ``w``, shrank by more than the stall since
        its reference widths."""
        ref = self.ref[r]
        if ref is None:
            return True
        g = _shrink(ref, w, self.floors[r])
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
            g = _shrink(w, rhi - rlo, self.floors[r])
            self.quiet[r] = self.quiet[r] + 1 if g is None or g < self.stall else 0
            nlo, nhi = np.maximum(slo, rlo), np.minimum(shi, rhi)
            lo[ix], hi[ix] = nlo, nhi
            self.ref[r] = nhi - nlo
            if self.quiet[r] >= parts or (self.cycle_stall is not None and parts > 1
                                          and self.count[r] % parts == 0
                                          and _stalled(self.cycle[r], nhi - nlo,
                                                       self.floors[r], self.cycle_stall)):
                self.settled[r] = True
        self.idle = active == 0
        empty = bool(crossed(lo, hi).any())
        return Step(lo, np.maximum(hi, lo), empty)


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


def _shrink(w_old, w_new, floor) -> float | None:
    """Largest relative shrink of a range wider than ``floor`` (None: all below it)."""
    big = w_old > floor
    if not big.any():
        return None
    return float(((w_old - w_new)[big] / w_old[big]).max())


def _cycle_gain(w_old, w_new, floor) -> float | None:
    """Mean relative shrink of the ranges wider than ``floor`` (None: all below it)."""
    big = w_old > floor
    if not big.any():
        return None
    return float(((w_old - w_new)[big] / w_old[big]).mean())


def _stalled(cycle_w, widths, floor, limit: float) -> bool:
    """Whether the full cycle of sweeps since the widths ``cycle_w`` (None: the first cycle)
    shrank the ranges by less than ``limit`` on average (:func:`_cycle_gain`)."""
    if cycle_w is None:
        return False
    gain = _cycle_gain(cycle_w, widths, floor)
    return gain is None or gain < limit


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
    gain = _shrink(hi - lo, step.upper - step.lower, floor)
    done = gain is None or bool((step.upper - step.lower <= floor).all())
    return _End(step.lower, step.upper, step.steps, gain, done=done)


def contract(plan: Plan, lower, upper, *, stall: float, max_sweeps: int,
             floor: float | np.ndarray,
             stop: Callable[[], bool] | None = None, newton_slow: float | None = None,
             newton_width: float = 0.1, cycle_stall: float | None = None,
             focus: tuple[int, int] | None = None,
             extra: Sequence[Contractor] = (),
             newton_retry: float | None = None,
             settled: np.ndarray | None = None) -> Contraction:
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
    points of the regions swept only)."""
    lo, hi, cycle_w = lower.copy(), upper.copy(), None
    regional = plan.regions is not None
    smoothing, newton = Smoothing(), Krawczyk(plan.dimension)
    projection: Sweep | RegionSweep = (
        RegionSweep(plan, lo, hi, stall=stall, floor=floor, cycle_stall=cycle_stall,
                    settled=settled, bisected=focus)
        if regional else Sweep(plan))
    sweeps = quiet = newton_steps = 0
    parts = plan.parts()
    # the box's first sweep: the axes through the ends of the range just bisected
    first = (focus_axes(plan.n, focus) if focus is not None and parts > 1
             and plan.regions is None else None)
    offset = 0 if first is None else 1
    # Newton is tried on boxes no wider than this
    retry = newton_width if newton_retry is None else min(newton_width, newton_retry)

    def out(lo, hi, empty: bool, conflict: Conflict | None = None, stopped: bool = False,
            by: str | None = None) -> Contraction:
        if not isinstance(projection, RegionSweep):
            return Contraction(lo, hi, empty, sweeps, conflict, stopped=stopped,
                               newton=newton_steps, by=by, retry=retry)
        if not (empty or stopped) and sweeps > 0:
            # the far pairs: reduced by smoothing the whole box only, once the regions are
            # done (in a half of a box whose reduction ended so, only the triangles with a
            # vertex in a region swept here: the others' ranges are as that smoothing left
            # them)
            pivots = None if settled is None else np.flatnonzero(projection.touched)
            smoothed = Smoothing(pivots)(lo, hi)
            lo, hi = smoothed.lower, smoothed.upper
            empty, conflict = smoothed.empty, smoothed.conflict
        return Contraction(lo, hi, empty, sweeps, conflict, stopped=stopped,
                           newton=newton_steps, by=by, retry=retry,
                           settled=projection.settled.copy(), region_sweeps=projection.runs)

    # with a subset of the axes per sweep, smooth four times a cycle (its O(n^3) passes cost as
    # much as a sweep's projections at 100 points, and one sweep moves few ranges); with every
    # axis in each sweep, before the first sweep only: after a sweep smoothing hardly moves a
    # range (Algorithm 1 keeps the triangle inequalities of every projection; 8-point 3-D
    # frameworks: the same boxes to within 0.3 % without it, 8 % less time)
    every = max(1, parts // 4) if parts > 1 else max_sweeps + 1
    if regional:  # the whole box before the first sweep only (the regions smooth their own)
        every = max_sweeps + 1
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
            if _stalled(cycle_w, hi - lo, floor, cycle_stall):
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
        shrink = _shrink(hi - lo, nhi - nlo, floor)
        lo, hi = nlo, nhi
        if shrink is None:
            return out(lo, hi, False)
        width = float((hi - lo).max())
        if (newton_slow is not None and shrink < newton_slow and width <= retry
                and plan.levels > 0):
            end = _endgame(newton, lo, hi, floor)
            newton_steps += end.steps
            if end.done:
                return out(end.lower, end.upper, end.empty)
            lo, hi = end.lower, end.upper
            if end.gain is not None:
                shrink = max(shrink, end.gain)
            if end.gain is None or end.gain < stall:
                retry = 0.5 * width
        quiet = quiet + 1 if shrink < stall else 0
        # with a subset of the axes per sweep, stall only after a quiet full cycle
        if quiet >= parts:
            return out(lo, hi, False)
