"""Each point's uncertainty over one solution, the outer bound: how far it can be from the
estimate in any configuration of the solution's box.

Outer bound (sound): :func:`enclosure` boxes the coordinates of every configuration whose
squared distances lie in the solution box ``[lower, upper]`` (every pair) and whose fixed
points (the anchors) lie within reach of their coordinates.  It starts from the anchors: a
point at squared distance at most ``U_ic`` from anchor ``c`` lies in the cube
``c +- (sqrt(U_ic) + reach_c)``.  Then sweeps contract it:

* :func:`sweep`: HC4-revise (Benhamou et al. 1999) of every pair constraint
  ``sum_k (x_ik - x_jk)^2 in [L_ij, U_ij]``: forward, the interval of each squared difference;
  backward, each difference from the range less the others, its sign kept where the boxes
  decide it, and each point's box from the other's.  A Jacobi sweep (every pair from the
  boxes at its start, so the result does not depend on an order), vectorized over all pairs;
* :func:`cell_sweep`: HC4 sees the annulus around a point only through its bounding box, so
  a point ranged by three anchors keeps the box of their squares.  Each point's box is cut
  into cells and the cells some pair of its rules out against the other point's box are
  dropped (the measured pairs and the anchors, :func:`neighbour_table`).

Sweeps repeat until the boxes shrink by less than :data:`GAIN` (or :data:`SWEEPS`).  Every
operation is rounded outward by one ulp (``np.nextafter``: a correctly rounded result is
within half an ulp of the exact one), so no configuration is ever cut off.  :func:`radius` is
the distance from a point to the farthest corner of its box.  Local consistency is what it is:
a point is pinned once enough of its neighbours are (the trilateration order from the anchors);
a network rigid only as a whole keeps wide boxes (its radii then say "not bounded better",
which is sound, not "uncertain by that much").

Without anchors the frame is free and the boxes would be unbounded: :func:`gauge_radius` uses
the gauge-fixed coordinate box of :func:`locsolve.bounds.newton.coordinate_box` (point a at the
origin, b on the +x axis, c, d on the positive side of the last axes).

The inner bound (configurations of the box found that far away) is
:func:`locsolve.sampling.sampled_radius`.

Both sweeps run compiled where ``_enclose.c`` was built (:data:`compiled`): the numpy code of
:func:`sweep_numpy` and :func:`cell_sweep_numpy` as loops over one point, pair and axis at a
time, the same floating-point operations in the same order, so the same boxes bit for bit
(``tests/model/test_enclose_kernel.py``), without numpy's per-call overhead on the tiny arrays
of small problems.  Without it, or with ``LOCSOLVE_KERNEL=numpy`` in the environment (as for
:mod:`locsolve.bounds.kernel`), the numpy code runs.  The angles' cells (:func:`angle_cells`)
are numpy's in both.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import product

import numpy as np

from locsolve.bounds.interval import angles_possible, down, iv_angle_boxes, up
from locsolve.compiled import load
from locsolve.embed import upper_pairs as _pairs

#: sweeps of the contraction stop when the total width of the boxes shrinks by less than this
GAIN = 0.01
#: and after this many sweeps at most
SWEEPS = 100
#: elements of one block of the (rows, n, q) arrays of a sweep (memory: a few tens of MB)
BLOCK = 1 << 18
#: cells per axis of a point's box in :func:`cell_sweep`, by dimension
GRID = {1: 16, 2: 8, 3: 4}
#: each point's cells are tested against the fixed points and its this many narrowest pairs
NEIGHBOURS = 24


#: the compiled sweeps (``_enclose.c``), or None (not built, or ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve._enclose", "sweep", "cell_sweep")


def initial_boxes(lower, upper, q: int, fixed: dict) -> tuple[np.ndarray, np.ndarray]:
    """Each point's box from the fixed points alone: the intersection over fixed c of
    ``c +- (sqrt(U_ic) + reach_c)``, and for a fixed point also ``c +- reach_c``; unbounded
    without fixed points."""
    n = lower.shape[0]
    Xlo, Xhi = np.full((n, q), -np.inf), np.full((n, q), np.inf)
    if not fixed:
        return Xlo, Xhi
    idx = np.array(sorted(fixed), dtype=np.intp)
    C = np.array([np.asarray(fixed[i][0], dtype=np.float64) for i in idx]).reshape(len(idx), q)
    R = np.array([float(fixed[i][1]) for i in idx])
    reach = up(up(np.sqrt(np.maximum(upper[:, idx], 0.0))) + R)  # (n, f)
    Xlo = down(C[None, :, :] - reach[:, :, None]).max(axis=1)
    Xhi = up(C[None, :, :] + reach[:, :, None]).min(axis=1)
    Xlo[idx] = np.maximum(Xlo[idx], down(C - R[:, None]))
    Xhi[idx] = np.minimum(Xhi[idx], up(C + R[:, None]))
    return Xlo, Xhi


def _revise(alo, ahi, blo, bhi, L, U):
    """HC4-revise of ``sum_k (a_k - b_k)^2 in [L, U]`` for points a in [alo, ahi] and b in
    [blo, bhi] (arrays (..., q), L, U (...)): the new box of a, rounded outward."""
    q = alo.shape[-1]
    # forward: d = a - b, s_k = d_k^2
    dlo, dhi = down(alo - bhi), up(ahi - blo)
    lo2, hi2 = dlo * dlo, dhi * dhi
    slo = np.where(dlo > 0, lo2, np.where(dhi < 0, hi2, 0.0))
    slo = np.maximum(down(slo), 0.0)
    shi = up(np.maximum(lo2, hi2))
    new_lo, new_hi = np.empty(dlo.shape), np.empty(dlo.shape)
    for k in range(q):
        others = [m for m in range(q) if m != k]
        rest_lo, rest_hi = np.zeros_like(L), np.zeros_like(U)
        for m in others:  # summed in the order of the coordinates, rounded outward
            rest_lo = down(rest_lo + slo[..., m])
            rest_hi = up(rest_hi + shi[..., m])
        # backward: s_k in [L - sum_others hi, U - sum_others lo], and |d_k| = sqrt(s_k)
        s_lo = np.maximum(slo[..., k], down(L - rest_hi))
        s_hi = np.minimum(shi[..., k], up(U - rest_lo))
        r_lo = np.maximum(down(np.sqrt(np.maximum(s_lo, 0.0))), 0.0)
        r_hi = up(np.sqrt(np.maximum(s_hi, 0.0)))
        # d_k in [dlo, dhi] and in [r_lo, r_hi] or [-r_hi, -r_lo]: the hull of both parts
        plo, phi = np.maximum(dlo[..., k], r_lo), np.minimum(dhi[..., k], r_hi)
        mlo, mhi = np.maximum(dlo[..., k], -r_hi), np.minimum(dhi[..., k], -r_lo)
        pe, me = plo > phi, mlo > mhi
        lo = np.where(me, plo, np.where(pe, mlo, np.minimum(plo, mlo)))
        hi = np.where(me, phi, np.where(pe, mhi, np.maximum(phi, mhi)))
        empty = (pe & me) | (s_lo > s_hi)  # no configuration: the box is kept as it was
        lo = np.where(empty, dlo[..., k], lo)
        hi = np.where(empty, dhi[..., k], hi)
        # a = b + d
        new_lo[..., k] = down(blo[..., k] + lo)
        new_hi[..., k] = up(bhi[..., k] + hi)
    return new_lo, new_hi


def sweep(Xlo, Xhi, lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """One Jacobi sweep of :func:`sweep_numpy`, compiled where it was built."""
    if compiled is None:
        return sweep_numpy(Xlo, Xhi, lower, upper)
    Xlo, Xhi, lower, upper = _c(Xlo), _c(Xhi), _c(lower), _c(upper)
    out_lo, out_hi = np.empty_like(Xlo), np.empty_like(Xhi)
    compiled.sweep(Xlo, Xhi, lower, upper, out_lo, out_hi)
    return out_lo, out_hi


def _c(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64)


def sweep_numpy(Xlo, Xhi, lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """One Jacobi sweep: every pair contracts both its points' boxes from the boxes given, and
    each point keeps the intersection of what all its pairs allow (vectorized in blocks of
    rows over every pair; the diagonal skipped)."""
    n, q = Xlo.shape
    out_lo, out_hi = Xlo.copy(), Xhi.copy()
    rows = max(1, BLOCK // max(n * q, 1))
    for a in range(0, n, rows):
        I = np.arange(a, min(n, a + rows))
        lo, hi = _revise(Xlo[I, None, :], Xhi[I, None, :], Xlo[None, :, :], Xhi[None, :, :],
                         lower[I], upper[I])
        lo[np.arange(len(I)), I] = -np.inf
        hi[np.arange(len(I)), I] = np.inf
        out_lo[I] = np.maximum(out_lo[I], lo.max(axis=1))
        out_hi[I] = np.minimum(out_hi[I], hi.min(axis=1))
    return out_lo, out_hi


def neighbour_table(lower, upper, fixed, count: int = NEIGHBOURS) -> np.ndarray:
    """(n, K) the pairs :func:`cell_sweep` tests each point's cells against (-1: padding):
    the fixed points and the ``count`` narrowest ranges of the point (in distance units: the
    measured pairs, as a rule)."""
    n = lower.shape[0]
    width = np.sqrt(np.maximum(upper, 0.0)) - np.sqrt(np.maximum(lower, 0.0))
    np.fill_diagonal(width, np.inf)
    idx = np.array(sorted(fixed), dtype=np.intp)
    width[:, idx] = -np.inf  # first: the fixed points
    width[idx, idx] = np.inf
    K = min(n - 1, count + len(idx))
    table = np.argsort(width, axis=1, kind="stable")[:, :K].astype(np.intp)
    taken = np.take_along_axis(width, table, axis=1)
    return np.where(np.isinf(taken) & (taken > 0), -1, table)


def cell_sweep(Xlo, Xhi, lower, upper, table, grid: int, angles=None):
    """:func:`cell_sweep_numpy`, compiled where it was built (the angles' cells by numpy)."""
    if compiled is None:
        return cell_sweep_numpy(Xlo, Xhi, lower, upper, table, grid, angles)
    Xlo, Xhi, lower, upper = _c(Xlo), _c(Xhi), _c(lower), _c(upper)
    mask = None if angles is None else np.ascontiguousarray(angle_cells(Xlo, Xhi, angles, grid))
    out_lo, out_hi = np.empty_like(Xlo), np.empty_like(Xhi)
    compiled.cell_sweep(Xlo, Xhi, lower, upper, np.ascontiguousarray(table, dtype=np.int64),
                        int(grid), mask, out_lo, out_hi)
    return out_lo, out_hi


def cell_sweep_numpy(Xlo, Xhi, lower, upper, table, grid: int, angles=None):
    """Each point's box cut into ``grid^q`` cells, a cell dropped when a pair of the table
    rules it out against the other point's box (their least squared distance above the
    range, or their largest below it) or an angle does (:func:`angle_cells`; ``angles`` None:
    none), the box shrunk to the hull of the cells left: the intersection of annuli and arcs
    that boxes alone (HC4) do not see.  Sound: the cells cover the box exactly (shared float
    edges) and the distances are rounded outward."""
    n, q = Xlo.shape
    K = table.shape[1]
    edges, _ = _cell_edges(Xlo, Xhi, grid)
    by_angles = None if angles is None else angle_cells(Xlo, Xhi, angles, grid)
    out_lo, out_hi = Xlo.copy(), Xhi.copy()
    rows = max(1, BLOCK // max(K * grid ** q * q, 1))
    for a in range(0, n, rows):
        I = np.arange(a, min(n, a + rows))
        J = table[I]
        pad = J < 0
        Jc = np.maximum(J, 0)
        blo, bhi = Xlo[Jc], Xhi[Jc]  # (b, K, q)
        L = np.where(pad, 0.0, lower[I[:, None], Jc])
        U = np.where(pad, np.inf, upper[I[:, None], Jc])
        s_lo, s_hi = _cell_distances(edges[I], grid, blo, bhi)  # (b, K, C)
        ok = ((s_lo <= U[:, :, None]) & (s_hi >= L[:, :, None])).all(axis=1)  # (b, C)
        if by_angles is not None:
            ok &= by_angles[I]
        some = ok.any(axis=1)  # none left: no configuration; the box is kept
        lo, hi = _hull_of_cells(ok, edges[I], grid)
        out_lo[I] = np.where(some[:, None], np.maximum(out_lo[I], lo), out_lo[I])
        out_hi[I] = np.where(some[:, None], np.minimum(out_hi[I], hi), out_hi[I])
    return out_lo, out_hi


def _hull_of_cells(ok, edges, grid: int):
    """(b, q) twice: the hull of the cells ``ok`` (b, C) of each point's grid (``edges`` (b,
    q, grid + 1)), inf / -inf where none is.  Along axis k the hull runs from the lowest to
    the highest edge of the k-th indices that some cell left holds: the same edges as the
    least and largest over the cells left, the extremes of the same numbers."""
    b, q = edges.shape[0], edges.shape[1]
    grid_ok = ok.reshape((b,) + (grid,) * q)
    lo, hi = np.empty((b, q)), np.empty((b, q))
    for k in range(q):
        others = tuple(1 + m for m in range(q) if m != k)
        held = grid_ok.any(axis=others) if others else grid_ok  # (b, grid)
        lo[:, k] = np.where(held, edges[:, k, :grid], np.inf).min(axis=1)
        hi[:, k] = np.where(held, edges[:, k, 1:], -np.inf).max(axis=1)
    return lo, hi


def _cell_distances(edges, grid: int, blo, bhi):
    """(b, K, C) enclosures of the squared distances between each cell of the b points'
    grids (their ``edges`` (b, q, grid + 1)) and the boxes ``[blo, bhi]`` (b, K, q) of their K
    pairs, cells in the order of :func:`_cell_edges`, every operation rounded outward.

    A cell's difference along axis k depends only on its k-th index: the squared differences
    are made per axis on (b, K, grid) and summed over the axes by broadcasting, the terms of
    each cell in the order of the axes, so each cell's bounds are those of its own difference
    and squares, the same operations on the same numbers."""
    b, q = edges.shape[0], edges.shape[1]
    s_lo = s_hi = None
    for k in range(q):
        dlo = down(edges[:, None, k, :grid] - bhi[:, :, k, None])  # (b, K, G)
        dhi = up(edges[:, None, k, 1:] - blo[:, :, k, None])
        lo2, hi2 = dlo * dlo, dhi * dhi
        near = np.maximum(down(np.where(dlo > 0, lo2, np.where(dhi < 0, hi2, 0.0))), 0.0)
        far = up(np.maximum(lo2, hi2))
        shape = (b, blo.shape[1]) + (1,) * k + (grid,) + (1,) * (q - 1 - k)
        near, far = near.reshape(shape), far.reshape(shape)
        if s_lo is None:
            s_lo, s_hi = near, far
        else:
            s_lo, s_hi = down(s_lo + near), up(s_hi + far)
    assert s_lo is not None and s_hi is not None  # q >= 1
    cells = grid ** q
    return (np.broadcast_to(s_lo, (b, blo.shape[1]) + (grid,) * q).reshape(b, -1, cells),
            np.broadcast_to(s_hi, (b, blo.shape[1]) + (grid,) * q).reshape(b, -1, cells))


def _cell_edges(Xlo, Xhi, grid: int):
    """(n, q, grid + 1) the cells' edges of each point's box (monotone, the box's own ends
    exact: the cells cover the box) and the (C, q) cell indices."""
    q = Xlo.shape[1]
    frac = np.arange(grid + 1) / grid
    edges = Xlo[:, :, None] + (Xhi - Xlo)[:, :, None] * frac  # (n, q, G + 1)
    edges = np.minimum(np.maximum(edges, Xlo[:, :, None]), Xhi[:, :, None])  # monotone, in
    edges[:, :, 0], edges[:, :, -1] = Xlo, Xhi
    return edges, _cells(grid, q)


@lru_cache(maxsize=16)
def _cells(grid: int, q: int) -> np.ndarray:
    """(grid^q, q) the cells' indices along each axis, the first axis slowest (read-only)."""
    cells = np.array(list(product(range(grid), repeat=q)), dtype=np.intp).reshape(-1, q)
    cells.flags.writeable = False
    return cells


def angle_cells(Xlo, Xhi, angles, grid: int) -> np.ndarray:
    """(n, C) False for the cells of :func:`cell_sweep`'s grid that an angle rules out: one
    the point takes part in (at it, or to it) cannot hold with the point in the cell and the
    angle's two other points in their boxes (``bounds.interval.angles_possible`` over the
    cosine ``u . v / (|u| |v|)``, rounded outward): the arcs of the inscribed angles a point
    sees its neighbours under, which neither HC4 nor the ranges' annuli see.  ``angles``:
    ``(points (k, 3), c_lo, c_hi)`` of :func:`locsolve.angles.cos_table`."""
    pts, c_lo, c_hi = angles
    n, q = Xlo.shape
    edges, cells = _cell_edges(Xlo, Xhi, grid)
    axis = np.arange(q)
    ok = np.ones((n, len(cells)), dtype=bool)
    finite = np.isfinite(Xlo).all(axis=1) & np.isfinite(Xhi).all(axis=1)
    # a point whose box is a point already (an exact anchor) has nothing to cut: its cells
    # are not tested (most of a campaign's angles are at a robot between two landmarks)
    span = (Xhi - Xlo).max(axis=1)
    size = float(np.abs(np.where(np.isfinite(Xhi), Xhi, 0.0)).max(initial=1.0))
    cut = finite & (span > 1e-9 * max(size, 1.0))
    for role in range(3):
        i = pts[:, role]
        others = [pts[:, r] for r in range(3) if r != role]
        use = cut[i] & finite[others[0]] & finite[others[1]]
        if not use.any():
            continue
        i, o1, o2 = i[use], others[0][use], others[1][use]
        cl, ch = c_lo[use][:, None], c_hi[use][:, None]
        cell = (edges[i][:, axis, cells], edges[i][:, axis, cells + 1])  # (k, C, q)
        box1 = (Xlo[o1][:, None, :], Xhi[o1][:, None, :])
        box2 = (Xlo[o2][:, None, :], Xhi[o2][:, None, :])
        if role == 0:
            terms = iv_angle_boxes(cell, box1, box2)
        elif role == 1:
            terms = iv_angle_boxes(box1, cell, box2)
        else:
            terms = iv_angle_boxes(box1, box2, cell)
        N, M = terms
        possible = angles_possible(N, M, cl, ch)  # (k, C)
        np.logical_and.at(ok, i, possible)
    return ok


def enclosure(lower, upper, q: int, fixed: dict, *, sweeps: int = SWEEPS, gain: float = GAIN,
              grid: int | None = None, angles=None) -> tuple[np.ndarray, np.ndarray]:
    """``(Xlo, Xhi)`` (n, q): boxes that hold every configuration with squared distances in
    ``[lower, upper]`` (all pairs), each fixed point ``i`` within ``fixed[i] = (center,
    reach)`` of its center and every angle of ``angles`` (as :func:`angle_cells` takes
    them; None: none) in its range (see the module docstring); unbounded without fixed
    points."""
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    Xlo, Xhi = initial_boxes(lower, upper, q, fixed)
    if not fixed:
        return Xlo, Xhi
    width = float((Xhi - Xlo).sum())
    grid = GRID[q] if grid is None else grid
    table = neighbour_table(lower, upper, fixed) if grid else None
    for _ in range(sweeps):
        Xlo, Xhi = sweep(Xlo, Xhi, lower, upper)
        if grid:
            Xlo, Xhi = cell_sweep(Xlo, Xhi, lower, upper, table, grid, angles)
        new = float((Xhi - Xlo).sum())
        if not new < (1.0 - gain) * width:
            break
        width = new
    return Xlo, Xhi


def radius(Xlo, Xhi, X) -> np.ndarray:
    """(n,) the distance from each X[i] to the farthest corner of its box, rounded up: a
    sound bound on how far the point can be from X[i] (inf for an unbounded box)."""
    X = np.asarray(X, dtype=np.float64)
    e = np.maximum(up(X - Xlo), up(Xhi - X))
    e = np.maximum(e, 0.0)
    total = np.zeros(X.shape[0])
    for k in range(X.shape[1]):
        total = up(total + up(e[:, k] * e[:, k]))
    return up(np.sqrt(total))


def gauge_frame(X, frame) -> list[np.ndarray]:
    """X moved into the gauge frame of the points ``frame`` of
    :func:`locsolve.bounds.newton.coordinate_box`: a at the origin, b on +x; in 2-D c at
    y > 0; in 3-D c in the xy-plane at y > 0 and d at z > 0.  A frame without its last point
    (2-D (a, b), 3-D (a, b, c)) leaves the last sign open: both mirror images are returned."""
    # The frame of certify.gauge.to_gauge(X, frame), but not its arithmetic: the last axis is
    # e1 turned a quarter (2-D) or e1 x e2 (3-D), then signed by the last point, where to_gauge
    # orthogonalizes that point, and the fixed coordinates are not set to zero.  Over 4000
    # random frames the two never agree bit for bit (up to 2e-12 apart in 3-D), so using
    # to_gauge would move every reported and sampled radius; kept so that they stay the same.
    # (Either is sound: the radius bounds the distance of any Z to the whole box.)
    X = np.asarray(X, dtype=np.float64)
    q = X.shape[1]
    a, b = frame[0], frame[1]
    Y = X - X[a]
    e1 = Y[b] / np.linalg.norm(Y[b])
    if q == 2:
        axes = np.array([e1, [-e1[1], e1[0]]]).T
    else:
        v = Y[frame[2]] - (Y[frame[2]] @ e1) * e1
        e2 = v / np.linalg.norm(v)
        axes = np.array([e1, e2, np.cross(e1, e2)]).T
    Z = Y @ axes
    if len(frame) < q + 1:
        M = Z.copy()
        M[:, -1] = -M[:, -1]
        return [Z, M]
    if Z[frame[q], -1] < 0:
        Z[:, -1] = -Z[:, -1]
    return [Z]


def gauge_box(lower, upper, q: int):
    """``(Xlo, Xhi, frame)``: the coordinate box of :func:`coordinate_box` in problem units
    (rounded outward) and the points that fix its frame (a, b, c[, d]; the last left out where
    no point could take its role: that sign is open), or None where no frame can be fixed."""
    from locsolve.bounds.newton import coordinate_box

    n = lower.shape[0]
    if n < 2:
        return None
    iu, ju = _pairs(n)
    scale = float(np.max(upper[iu, ju]))
    if not scale > 0:
        return None
    # internal units, as the solver has them (the largest squared distance 1), rounded out
    box = coordinate_box(np.maximum(down(lower / scale), 0.0), up(upper / scale), q)
    if box is None:
        return None
    Xlo, Xhi, _, frame = box
    big, small = up(np.sqrt(scale)), down(np.sqrt(scale))
    Xlo = down(Xlo * np.where(Xlo < 0, big, small))
    Xhi = up(Xhi * np.where(Xhi > 0, big, small))
    return Xlo, Xhi, tuple(int(i) for i in frame if i is not None)


def gauge_radius(lower, upper, q: int, X, *, views: bool = False):
    """Without anchors: ``(radius (n,), frame)``: each point's radius (:func:`radius`) about
    X moved into the gauge frame of :func:`locsolve.bounds.newton.coordinate_box`, the points
    that fix it (:func:`gauge_box`; where the last sign is open, the worse of both mirror
    images of X); None where no frame can be fixed.  With ``views``: ``(radius, frame,
    gauge_frame(X, frame))``, the images too (the sampled radius measures from them)."""
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    box = gauge_box(lower, upper, q)
    if box is None:
        return None
    Xlo, Xhi, frame = box
    images = gauge_frame(X, frame)
    r = np.max([radius(Xlo, Xhi, Z) for Z in images], axis=0)
    return (r, frame, images) if views else (r, frame)
