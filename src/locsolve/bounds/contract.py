"""The contractor: smoothing, then every projection combination, to a fixpoint.

A q-dimensional box is projected q - 1 times (every axis at every level: C(n,2) combinations
in 2-D, C(n,2) * C(n-1,2) in 3-D), reduced on the line, and back-projected; all combinations of
one sweep run as one numpy batch and their results are intersected (each one alone is a
necessary condition, so their intersection is too).  The compiled kernel
(``locsolve.bounds.kernel``) computes the same sweep bitwise, box by box and axis by axis.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from locsolve.bounds import kernel
from locsolve.bounds.line import reduce_line
from locsolve.bounds.newton import krawczyk
from locsolve.bounds.projection import axes_of, backproject, project
from locsolve.bounds.smoothing import Conflict, smooth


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

    def parts(self) -> int:
        """Sweeps that make one full cycle over the first-level axes."""
        if self.axes_per_sweep is None or self.levels == 0:
            return 1
        A = len(axes_of(self.n)[0])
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
            rows = np.concatenate(rows)
            rows = rows[np.argsort(rows[:, 0], kind="stable")]
            ptr = np.searchsorted(rows[:, 0], np.arange(self.leaves + 1)).astype(np.int64)
            cached = (ptr, np.ascontiguousarray(rows[:, 1:], dtype=np.int32))
            self.__dict__["_sign_table"] = cached
        return cached


def make_plan(n: int, dimension: int, orientations=(), *, mode: str = "monotone",
              axes_per_sweep: int | None = None, seed: int = 0) -> Plan:
    """Build the combination tree for n points in ``dimension`` and place the signs."""
    if mode not in ("monotone", "interval"):
        raise ValueError(f"unknown projection mode {mode!r}")
    members = np.eye(n, dtype=bool)[None]  # (B, m, n): original points behind each point
    m = n
    for _ in range(dimension - 1):
        if m < 3:
            break
        a, b, others = axes_of(m)
        B, A = members.shape[0], len(a)
        child = np.empty((B, A, m - 1, n), dtype=bool)
        child[:, :, 0] = members[:, a] | members[:, b]
        child[:, :, 1:] = members[:, others]
        members = child.reshape(B * A, m - 1, n)
        m -= 1
    plan = Plan(n, dimension, mode, leaves=members.shape[0])
    A0 = len(axes_of(n)[0]) if n >= 2 else 0
    if axes_per_sweep is not None and dimension > 1 and 0 < axes_per_sweep < A0:
        plan.axes_per_sweep = int(axes_per_sweep)
        plan.order = np.random.default_rng(seed).permutation(A0)
    if m != n - (dimension - 1):  # too few points to project down to a line: no reduction
        plan.dimension = 1 + (n - m)
    signs = [o for o in orientations if o.sign != 0]
    if not signs:
        return plan
    B = members.shape[0]
    masks: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    oriented = np.zeros(B, dtype=bool)
    single = members.sum(axis=-1) == 1
    for o in signs:
        face = np.zeros(n, dtype=bool)
        face[list(o.face)] = True
        hit = (members == face).all(axis=-1)  # (B, m)
        rows, cols = np.nonzero(hit)
        i, k = o.apexes
        for r, j in zip(rows, cols):
            ii = np.nonzero(members[r, :, i] & single[r])[0]
            kk = np.nonzero(members[r, :, k] & single[r])[0]
            if len(ii) != 1 or len(kk) != 1:
                continue
            if int(j) not in masks:
                masks[int(j)] = (np.zeros((B, m, m), dtype=bool), np.zeros((B, m, m), dtype=bool))
            mask = masks[int(j)][0 if o.sign > 0 else 1]
            mask[r, ii[0], kk[0]] = mask[r, kk[0], ii[0]] = True
            oriented[r] = True
    plan.signs = masks
    plan.oriented_leaves = int(oriented.sum())
    return plan


def sweep(plan: Plan, lower: np.ndarray, upper: np.ndarray, part: int = 0):
    """One pass of every projection combination (or of part ``part`` of them when the plan
    takes ``axes_per_sweep`` first-level axes per sweep); returns ``(lower, upper, empty)``.

    All combinations of the pass reduce the same box and their back-projected results are
    intersected (Jacobi order).  Runs the compiled kernel where it is built, else
    :func:`sweep_numpy`; both give bitwise the same result.
    """
    if kernel.compiled is not None:
        return kernel.sweep(plan, lower, upper, plan.axes(part))
    return sweep_numpy(plan, lower, upper, part)


def sweep_numpy(plan: Plan, lower: np.ndarray, upper: np.ndarray, part: int = 0):
    """:func:`sweep` as one numpy batch of all the pass's combinations."""
    lo, hi = lower[None], upper[None]
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        if plan.levels == 0:
            lo, hi, empty = reduce_line(lo, hi, plan.signs)
            return lo[0], hi[0], bool(empty[0])
        A = len(axes_of(plan.n)[0])
        per = plan.leaves // A
        axes = plan.axes(part)
        if axes is None:
            axes = np.arange(A)
        clo, chi, info = project(lo, hi, mode=plan.mode, sel=axes)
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


def _shrink(w_old, w_new, floor) -> float | None:
    """Largest relative shrink of a range wider than ``floor`` (None: all below it)."""
    big = w_old > floor
    if not big.any():
        return None
    return float(((w_old - w_new)[big] / w_old[big]).max())


def contract(plan: Plan, lower, upper, *, stall: float, max_sweeps: int, floor: float,
             stop: Callable[[], bool] | None = None, newton_slow: float | None = None,
             newton_width: float = 0.1) -> Contraction:
    """Smooth and sweep until no range shrinks by more than ``stall`` of its width.

    ``floor``: widths below it count as converged (so exact data does not sweep forever at the
    rounding floor).  ``stop()`` is polled before every sweep, so that a time limit or a signal
    takes effect within one sweep even when a box needs hundreds of them.  ``newton_slow``:
    when a sweep shrinks no range by more than this fraction (projection converging linearly)
    and no range is wider than ``newton_width``, a Krawczyk step follows (None: never); after a
    step that gains nothing, the next waits until the box is half as wide.
    """
    lo, hi = lower.copy(), upper.copy()
    sweeps = quiet = newton_steps = 0
    retry = newton_width  # Newton is tried on boxes no wider than this
    while True:
        lo, hi, conflict = smooth(lo, hi)
        if conflict is not None:
            return Contraction(lo, hi, True, sweeps, conflict, newton=newton_steps)
        if sweeps >= max_sweeps:
            return Contraction(lo, hi, False, sweeps, newton=newton_steps)
        if stop is not None and stop():
            return Contraction(lo, hi, False, sweeps, stopped=True, newton=newton_steps)
        nlo, nhi, empty = sweep(plan, lo, hi, part=sweeps)
        sweeps += 1
        if empty:  # the box the sweep emptied (what it made of it means nothing)
            return Contraction(lo, hi, True, sweeps, newton=newton_steps)
        shrink = _shrink(hi - lo, nhi - nlo, floor)
        lo, hi = nlo, nhi
        if shrink is None:
            return Contraction(lo, hi, False, sweeps, newton=newton_steps)
        width = float((hi - lo).max())
        if (newton_slow is not None and shrink < newton_slow and width <= retry
                and plan.levels > 0):
            step = krawczyk(lo, hi, plan.dimension)
            gain = None
            if step is not None:
                newton_steps += step.steps
                if step.empty:
                    return Contraction(lo, hi, True, sweeps, newton=newton_steps)
                gain = _shrink(hi - lo, step.upper - step.lower, floor)
                lo, hi = step.lower, step.upper
                if gain is None:
                    return Contraction(lo, hi, False, sweeps, newton=newton_steps)
                shrink = max(shrink, gain)
            if gain is None or gain < stall:
                retry = 0.5 * width
        quiet = quiet + 1 if shrink < stall else 0
        # with a subset of the axes per sweep, stall only after a quiet full cycle
        if quiet >= plan.parts():
            return Contraction(lo, hi, False, sweeps, newton=newton_steps)
