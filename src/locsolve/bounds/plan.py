"""The plan of a contraction: the tree of projection combinations of n points in q-D
(Porta et al. 2016, Sec. 4.2), its orientation-sign masks, its subset of axes per sweep, its
chosen pivots and its regions (large networks)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from locsolve.bounds.projection import axes_of, axis_count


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
