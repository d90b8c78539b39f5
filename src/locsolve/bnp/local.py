"""The local solution test (docs/method.md, "Solution criterion").

A box of the search whose ranges are wider than their solution widths is still one solution
box when it holds a configuration X that meets every range of the box and the box lies within
``local_factor`` times the first-order width of the solution region at X, pair by pair.

Why: the reduction's fixpoint around one isolated solution of a sparse network (3-D above all)
is several times wider than the tolerance on near pairs, so bisection cut one solution into
hundreds of boxes.  The first-order width is the spread of each squared distance over the
linear image of the measured ranges: with R the rigidity matrix at X, pair p moves by
``c_p . dm`` for measurement changes dm, c_p = r_p R^+, so it spans sum_k |c_pk| w_k.  Two
distinct configurations (a flip) are both inside such a box only when they differ by less
than ``local_factor`` times that spread on every pair.  Accepting a box as a solution cuts
nothing away: it only stops bisecting it.
"""

from __future__ import annotations

import functools
from itertools import combinations

import numpy as np

from locsolve.bnp.box import Box, split
from locsolve.bnp.large_network import large, pair_widths, pull, refine
from locsolve.embed import (
    cholesky_embed,
    kabsch,
    orientation_determinants,
    reflect,
    residual,
    squared_distances,
)
from locsolve.flips import Flip, find_flips, flip_simplices
from locsolve.graph import edges, required_rank, rigidity_matrix
from locsolve.numerics import DAMPING, RANK_RTOL, TINY

#: pairs of a box probed for a second configuration (:func:`one_solution`)
PROBES = 2
#: pull iterations of a probe (most probes find nothing: the region does not reach that end)
PROBE_ITERATIONS = 20
#: rounds of placing the points of missed ranges again when a pull stalls (:func:`feasible_point`)
REPAIRS = 3
#: steps of the continuation between two configurations (:func:`joined`)
PATH_STEPS = 40
#: halvings of a path segment that leaves the box (:func:`joined`)
SPLITS = 4
#: configurations of a box's parent that a large network's local test pulls into the box
#: before it fits one anew (:func:`feasible_point`'s ``keep``)
STARTS = 2


def first_order_widths(X: np.ndarray, measured: np.ndarray, widths: np.ndarray,
                       pairs: np.ndarray | None = None) -> np.ndarray | None:
    """(n, n) first-order width of each squared distance at the configuration X (n, q) for
    measured ranges of (n, n) ``widths``: sum_k |c_pk| widths_k with c_p = r_p R^+ (R the
    rigidity matrix of the measured pairs at X, r_p the row pair p would have).  None when X is
    not infinitesimally rigid (a flex has no finite width).

    ``pairs`` ((K, 2), i < k): those pairs' widths only (the others 0), by
    :func:`_pair_widths` for a large network: the local test needs them only where a range
    is wider than its solution width (500 points: 51 of 124 750 pairs)."""
    n, q = X.shape
    pairs_m = edges(measured)
    m = len(pairs_m)
    need = required_rank(n, q)
    if m < need:
        return None
    if pairs is not None and large(n):
        pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
        W = np.zeros((n, n))
        if len(pairs) == 0:
            return W
        got = pair_widths(X, pairs, pairs_m, widths[pairs_m[:, 0], pairs_m[:, 1]])
        if got is None:
            return None
        W[pairs[:, 0], pairs[:, 1]] = W[pairs[:, 1], pairs[:, 0]] = got
        return W
    pairs = pairs_m
    R = rigidity_matrix(X, pairs)  # half the gradients: the factor 2 cancels in r_p R^+
    U, s, Vt = np.linalg.svd(R, full_matrices=False)
    if s[need - 1] <= RANK_RTOL * s[0]:
        return None
    # R^+ on the rank-``need`` part (the trivial motions drop out), as (n, q, m)
    Rp = ((Vt[:need].T / s[:need]) @ U[:, :need].T).reshape(n, q, m)
    w = widths[pairs[:, 0], pairs[:, 1]]
    W = np.empty((n, n))
    for i in range(n):  # a row of pairs at a time: (n, q, m) in memory, not (n, n, q, m)
        C = np.einsum("jd,jdm->jm", X[i] - X, Rp[i][None] - Rp)
        W[i] = np.abs(C) @ w
    np.fill_diagonal(W, 0.0)
    return W


def feasible_point(lower: np.ndarray, upper: np.ndarray, q: int, fit: np.ndarray, *,
                   start=None, iterations: int = 50, repairs: int | None = None, stop=None,
                   keep: bool = False, anew: bool = True) -> np.ndarray | None:
    """A configuration whose squared distances are all inside the box ``[lower, upper]``, or
    None when none was found: ``start`` (default: the Cholesky embedding of the box's
    midpoint) fitted to the midpoints of the pairs ``fit`` (the measured ones; damped
    Gauss-Newton, the other pairs' ranges are wide enough that this usually meets them too:
    1 s at 200 points, where fitting every pair to its midpoint missed thousands of ranges),
    then pulled into the box where it still misses; where the pull stalls, up to ``repairs``
    rounds (default :data:`REPAIRS`) place the points of the missed ranges again
    (:func:`replace_points`) and pull again.  ``stop()`` is polled in every pull step and
    for every point placed.  ``keep``: ``start`` is a list of configurations (those the
    local test found in the box's parent): the first already inside the box is the answer
    (the reduction keeps a configuration of a half inside it), else the :data:`STARTS`
    nearest to the box are pulled into it, before it is fitted anew (not with ``anew``
    False: None then).  A large network whose fit from the embedding fails is fitted again
    from the embedding fitted to every pair's midpoint first."""
    repairs = REPAIRS if repairs is None else repairs
    if keep:
        starts = sorted(((residual(Y, lower, upper), j) for j, Y in enumerate(start or ())))
        for miss, j in starts[:STARTS]:
            if miss == 0.0:
                return start[j]
            X = pull(start[j], lower, upper, margin=0.1, iterations=iterations, stop=stop)
            if residual(X, lower, upper) == 0.0:
                return X
        if not anew:
            return None
        start = None
    mid = 0.5 * (lower + upper)
    X0 = cholesky_embed(mid, q)[0] if start is None else start
    got = _fitted(X0, lower, upper, mid, fit, iterations, repairs, stop)
    if got is None and start is None and large(len(lower)) and not (stop is not None and stop()):
        # 1000 points: the measured pairs alone fitted a fold of 244 points that no repair
        # undid; every pair fitted first (each to its midpoint, alike) gives the shape
        every = np.ones_like(mid)
        np.fill_diagonal(every, 0.0)
        got = _fitted(refine(X0, mid, every), lower, upper, mid, fit, iterations, repairs,
                      stop)
    return got


def _fitted(X, lower, upper, mid, fit, iterations: int, repairs: int, stop
            ) -> np.ndarray | None:
    """:func:`feasible_point` from X: fitted, pulled and repaired."""
    X = refine(X, mid, fit.astype(np.float64))
    if residual(X, lower, upper) == 0.0:
        return X
    X = pull(X, lower, upper, margin=0.1, iterations=iterations, stop=stop)
    for _ in range(repairs):
        bad = _missed(X, lower, upper)
        if not bad.any() or (stop is not None and stop()):
            break
        # a fold (bench 2-D 200 at 10 neighbours: 4 points on the wrong side of their
        # neighbours) is a local minimum of the pull; its points are placed again
        X = pull(replace_points(X, bad, lower, upper, fit, stop=stop), lower, upper,
                 margin=0.1, iterations=iterations, stop=stop)
    return X if residual(X, lower, upper) == 0.0 else None


def _missed(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(n,) the points of a pair whose squared distance misses its range."""
    s = squared_distances(X)
    miss = (s < lower) | (s > upper)
    return miss.any(axis=1)  # type: ignore[return-value]  # numpy stubs: any(axis=) may be a scalar


def replace_points(X: np.ndarray, bad: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                   fit: np.ndarray, *, subsets: int = 12, steps: int = 10, stop=None
                   ) -> np.ndarray:
    """X with the ``bad`` points placed again, one at a time, the one with most placed measured
    neighbours first: from its current position and its mirror images through the lines (2-D)
    or planes (3-D) of ``subsets`` q-subsets of its placed measured neighbours (all of them, or
    a sample seeded by the point), each fitted (Gauss-Newton on the point alone) to the
    midpoints of its measured ranges to placed points; the one whose squared distances to
    every placed point miss their ranges least is kept.  A heuristic: it only proposes a start
    for :func:`pull` (``stop()``, polled for every point, ends it early)."""
    q = X.shape[1]
    X = X.copy()
    placed = ~bad
    mid = 0.5 * (lower + upper)
    todo = list(np.flatnonzero(bad))
    while todo:
        if stop is not None and stop():
            break
        counts = [int((fit[i] & placed).sum()) for i in todo]
        i = todo.pop(int(np.argmax(counts)))
        nb = np.flatnonzero(fit[i] & placed)
        others = np.flatnonzero(placed)
        faces = list(combinations(nb, q))
        if len(faces) > subsets:  # a sample, not the lexicographic first (all with nb[0])
            pick = np.random.default_rng(int(i)).choice(len(faces), subsets, replace=False)
            faces = [faces[k] for k in np.sort(pick)]
        cands = np.array([X[i]] + [reflect(X, list(face), [i])[i] for face in faces])
        x = _fit_points(cands, X[nb], mid[i, nb], steps)  # every candidate at once
        s = ((x[:, None, :] - X[others][None]) ** 2).sum(axis=2)
        width = np.maximum(upper[i, others] - lower[i, others], np.finfo(float).tiny)
        miss = np.maximum(np.maximum(lower[i, others] - s, s - upper[i, others]), 0.0)
        total = ((miss / width) ** 2).sum(axis=1)
        total = np.where(np.isfinite(x).all(axis=1), total, np.inf)
        k = int(np.argmin(total))
        X[i] = x[k] if np.isfinite(total[k]) else X[i]
        placed[i] = True
    return X


def _fit_points(x: np.ndarray, anchors: np.ndarray, target: np.ndarray, steps: int
                ) -> np.ndarray:
    """Each row of x (c, q) moved by Gauss-Newton to squared distances ``target`` from
    ``anchors`` (k, q), all rows at once (a c x q x q batch of normal equations, damped by
    1e-9 of their trace as ``embed.damped_step``: a point with fewer than q anchors moves
    nearly as the minimum-norm step would; one numpy call per step instead of c lstsq)."""
    if len(anchors) == 0:
        return x
    q = x.shape[1]
    for _ in range(steps):
        d = x[:, None, :] - anchors[None]  # (c, k, q)
        r = (d * d).sum(axis=2) - target
        N = 4.0 * np.einsum("ckp,ckr->cpr", d, d)
        b = 2.0 * np.einsum("ckp,ck->cp", d, r)
        lam = DAMPING * np.trace(N, axis1=1, axis2=2) / q + TINY
        N = N + lam[:, None, None] * np.eye(q)
        with np.errstate(invalid="ignore", over="ignore"):
            try:
                step = -np.linalg.solve(N, b[..., None])[..., 0]
            except np.linalg.LinAlgError:
                break
        step = np.where(np.isfinite(step), step, 0.0)
        x = x + step
        if np.abs(step).max() < 1e-12:
            break
    return x


def mirrors(X: np.ndarray, measured: np.ndarray, flips: list[Flip] | None = None):
    """X with the points of each flip reflected through its hinge's hyperplane (default: the
    flips of the measured graph, :func:`locsolve.flips.find_flips`): every measured distance
    is kept."""
    for f in (find_flips(measured, X.shape[1]) if flips is None else flips):
        yield reflect(X, list(f.hinge), list(f.points))


def _twins_in_box(X, lower, upper, measured, flips, stop):
    """``(flip, Y)`` for each flip whose twin of X, pulled into the box, is inside it."""
    for f, Y in zip(flips, mirrors(X, measured, flips)):
        Y = pull(Y, lower, upper, margin=0.1, iterations=PROBE_ITERATIONS, stop=stop)
        if residual(Y, lower, upper) == 0.0:
            yield f, Y


#: boxes a flatness test may bisect (:func:`flat_free`; a flattenable simplex uses them all)
FLAT_BOXES = 24


def flat_free(lower: np.ndarray, upper: np.ndarray, simplex: np.ndarray) -> np.ndarray:
    """(k,) bool: True where no configuration of the box ``[lower, upper]`` flattens the
    simplex (a row of q + 1 points): its q + 1 points with their ranges have no realization
    in q - 1 dimensions.  2-D (triangles): exact, as :func:`unflattenable`; 3-D
    (tetrahedra): the 4-point sub-box is reduced in the plane by the solver's own sound
    contraction (projection, Algorithm 1, smoothing) and bisected up to :data:`FLAT_BOXES`
    boxes: True only when every box is emptied.  Along any path of configurations in the
    box such a simplex keeps its orientation, so two configurations whose orientations of it
    differ (against another such simplex) are in different regions."""
    S = np.asarray(simplex, dtype=np.intp)
    out = np.zeros(len(S), dtype=bool)
    if len(S) == 0:
        return out
    q = S.shape[1] - 1
    if q == 1:
        return lower[S[:, 0], S[:, 1]] > 0.0
    if q == 2:
        return _triangle_flat_free(lower, upper, S)
    for r, pts in enumerate(S):
        sub = np.ix_(pts, pts)
        out[r] = _no_realization(lower[sub], upper[sub], q - 1)
    return out


@functools.lru_cache(maxsize=4)
def _plan(n: int, q: int):
    from locsolve.bounds.contract import make_plan
    return make_plan(n, q)


def _no_realization(lower: np.ndarray, upper: np.ndarray, q: int, plan=None) -> bool:
    """Whether the small box ``[lower, upper]`` is proven to hold no configuration in q
    dimensions (of ``plan``'s orientation signs, when given): every box of a branch and
    prune of at most :data:`FLAT_BOXES` is emptied."""
    from locsolve.bounds.contract import contract
    plan = _plan(len(lower), q) if plan is None else plan
    floor = 1e-12 * (1.0 + float(upper.max()))
    queue, boxes = [Box(lower.copy(), upper.copy())], 0
    while queue:
        box = queue.pop()
        c = contract(plan, box.lower, box.upper, stall=0.01, max_sweeps=50, floor=floor)
        if c.empty:
            continue
        boxes += 1
        if boxes >= FLAT_BOXES:
            return False
        queue.extend(split(Box(c.lower, c.upper, box.path)))
    return True


def apart(X: np.ndarray, Y: np.ndarray, measured: np.ndarray, data_lower: np.ndarray,
          data_upper: np.ndarray) -> bool:
    """Whether two configurations meeting the measured ranges are in different components of
    the solution set, as far as their midpoint tells: Y aligned to X (rotations and
    reflections), the midpoint misses some measured range by more than its width.  A flip
    passes its point through its neighbours' line or plane, which shortens their ranges by a
    second-order amount (22 widths for the flip of bench network 2-D 30, seed 202); within one
    region the midpoint stays within about a width.  Where a curved region fails this, the box
    is only bisected further."""
    R, t = kabsch(Y, X)
    s = squared_distances(0.5 * (X + Y @ R + t))
    width = np.maximum(data_upper - data_lower, np.finfo(float).tiny)
    miss = np.maximum(np.maximum(data_lower - s, s - data_upper), 0.0) / width
    return bool(miss[measured].max(initial=0.0) > 1.0)


def _close(SX: np.ndarray, Y: np.ndarray, iu, w) -> bool:
    """Whether Y differs from X (squared distances ``SX``) by at most the solution width on
    every pair: at the tolerance they are one solution (a box of the widths could hold both),
    so Y refuses nothing (bench flexible 2-D 200, its 49-point component: a point of two
    neighbours and its mirror image 0.8 widths apart refused box after box, each then
    bisected below the widths)."""
    d = np.abs(SX - squared_distances(Y))[iu]
    return bool((d <= w).all())


def _second(X, SX, Y, iu, w, lower, upper, measured, data_lower, data_upper, stop) -> bool:
    """Whether Y (inside the box) is a second solution beside X, as far as the test tells:
    not within the widths of X (:func:`_close`), :func:`apart` from it, and not
    :func:`joined` to it inside the box (the cheap tests first)."""
    return (not _close(SX, Y, iu, w) and apart(X, Y, measured, data_lower, data_upper)
            and not joined(X, Y, lower, upper, measured, stop=stop))


def joined(X: np.ndarray, Y: np.ndarray, lower: np.ndarray, upper: np.ndarray,
           measured: np.ndarray, *, steps: int = PATH_STEPS, stop=None) -> bool:
    """Whether a path inside the box ``[lower, upper]`` was found from X to Y (both inside
    it): a polygon of configurations, every straight segment of it shown inside the box
    (:func:`_segment_inside`), so X and Y are in one connected region of the box.

    The vertices: Y aligned to X; the unmeasured pair on which they differ most is moved from
    X's value to Y's in ``steps`` windows, and in each the last vertex, moved its share of
    the way left to Y, is pulled into the box with that pair inside the window; the last
    vertex is Y itself.  A segment that leaves the box is halved (up to :data:`SPLITS` times)
    at its midpoint pulled into the box.  Not found (False) when a vertex cannot be pulled in, a segment stays
    outside, or ``stop()`` says so: the box is then refused, which is always allowed.

    Why: :func:`apart` reads a curved region as two (its midpoint leaves the ranges).  An
    earlier version ended its path where the sweep ended and asked ``apart`` of that end and
    Y: the review showed it joined two regions of generated 2-D 30, seed 202, that no path
    joins (points 20 and 22 each side of each other around point 16; triangle 16-20-22 cannot
    flatten in the box, so its orientation cannot change)."""
    R, t = kabsch(Y, X)
    Y = Y @ R + t
    sX, sY = squared_distances(X), squared_distances(Y)
    diff = np.abs(sX - sY)
    diff[measured] = 0.0
    np.fill_diagonal(diff, 0.0)
    i, k = np.unravel_index(int(np.argmax(diff)), diff.shape)
    Z = X
    for step in range(1, steps + 1):
        if step == steps:
            nxt = Y
        else:
            ends = [sX[i, k] + (sY[i, k] - sX[i, k]) * f
                    for f in ((step - 0.5) / steps, (step + 0.5) / steps)]
            lo, hi = lower.copy(), upper.copy()
            lo[i, k] = lo[k, i] = max(lower[i, k], min(ends))
            hi[i, k] = hi[k, i] = min(upper[i, k], max(ends))
            nxt = pull(Z + (Y - Z) / (steps - step + 1), lo, hi, margin=0.1, iterations=100,
                       stop=stop)
            if residual(nxt, lower, upper) > 0.0:
                return False
        if stop is not None and stop():
            return False
        if not _reach(Z, nxt, lower, upper, SPLITS, stop):
            return False
        Z = nxt
    return True


def _reach(A, B, lower, upper, depth: int, stop) -> bool:
    """Whether a polygon inside the box joins A and B: their segment, or, up to ``depth``
    halvings, the segments through its midpoint pulled into the box."""
    if _segment_inside(A, B, lower, upper):
        return True
    if depth == 0 or (stop is not None and stop()):
        return False
    mid = pull(0.5 * (A + B), lower, upper, margin=0.1, iterations=100, stop=stop)
    return (residual(mid, lower, upper) == 0.0 and _reach(A, mid, lower, upper, depth - 1, stop)
            and _reach(mid, B, lower, upper, depth - 1, stop))


def _segment_inside(A: np.ndarray, B: np.ndarray, lower: np.ndarray, upper: np.ndarray
                    ) -> bool:
    """Whether every configuration on the straight segment from A to B (both inside the
    box) is inside the box: along it each squared distance |d + t e|^2 is a convex quadratic
    in t, so its largest value is at an end and its smallest is |d|^2 - (d.e)^2 / |e|^2 where
    t* = -(d.e) / |e|^2 lies in (0, 1); with a margin of 8 ulps of the terms for rounding."""
    n = len(A)
    iu, ju = np.triu_indices(n, 1)
    d = A[iu] - A[ju]
    e = (B[iu] - B[ju]) - d
    dd, de, ee = (d * d).sum(axis=1), (d * e).sum(axis=1), (e * e).sum(axis=1)
    far = ((d + e) ** 2).sum(axis=1)  # the squared distances at B
    ends = np.maximum(dd, far)
    with np.errstate(invalid="ignore", divide="ignore"):
        tstar = np.where(ee > 0.0, -de / ee, 0.0)
        low = np.where((tstar > 0.0) & (tstar < 1.0), dd - de * de / ee, np.minimum(dd, far))
    slack = 8.0 * np.finfo(float).eps * (dd + ee + 1.0)
    L, H = lower[iu, ju], upper[iu, ju]
    return bool(np.all(low - slack >= L) and np.all(ends + slack <= H))


def unflattenable(lower: np.ndarray, upper: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """(T, 3) triangles ``(i, j, k)`` of a point i and two of its measured neighbours whose
    three distance ranges admit no flat triangle (:func:`_triangle_flat_free`).  Along any
    path of configurations in the box each keeps its orientation."""
    parts = []
    for i in range(len(lower)):
        nb = np.flatnonzero(measured[i])
        if len(nb) >= 2:
            j, k = np.array(list(combinations(nb, 2))).T
            parts.append(np.stack([np.full_like(j, i), j, k], axis=1))
    if not parts:
        return np.zeros((0, 3), dtype=np.intp)
    tri = np.concatenate(parts)
    return tri[_triangle_flat_free(lower, upper, tri)]


def _triangle_flat_free(lower: np.ndarray, upper: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(T,) bool: the triangles (T, 3) whose three distance ranges (the square roots of
    ``[lower, upper]``) admit no flat triangle: no distance can be the sum of the other two
    (a side that may be 0 is flat too, since the other two ranges then overlap)."""
    i, j, k = np.asarray(tri, dtype=np.intp).T
    dl, dh = np.sqrt(np.maximum(lower, 0.0)), np.sqrt(np.maximum(upper, 0.0))
    pad = 1e-12 * (1.0 + dh.max())  # rounding: a near-touch counts as flat

    def may_equal_sum(c, a, b):  # d_c = d_a + d_b for some distances in the ranges
        return (dl[c] <= dh[a] + dh[b] + pad) & (dl[a] + dl[b] <= dh[c] + pad)

    ij, ik, jk = (i, j), (i, k), (j, k)
    flat = may_equal_sum(jk, ij, ik) | may_equal_sum(ij, ik, jk) | may_equal_sum(ik, ij, jk)
    return ~flat


def twin_keys(f: Flip, lower: np.ndarray, upper: np.ndarray, measured: np.ndarray
              ) -> np.ndarray | None:
    """(2, q + 1) a simplex of the hinge and a moving point and one of the hinge and a point
    of the rest that both cannot flatten in the box (:func:`flat_free`), or None: the flip
    reverses the first's orientation and keeps the second's, so configurations whose
    :func:`region_key` of the two differ are in different regions of the box."""
    moving, rest = flip_simplices(f, measured)
    a = _first_flat_free(lower, upper, moving)
    if a is None:
        return None
    b = _first_flat_free(lower, upper, rest)
    return None if b is None else np.stack([a, b])


def _first_flat_free(lower, upper, rows: np.ndarray) -> np.ndarray | None:
    """The first of ``rows`` that cannot flatten in the box (each 3-D test is a small branch
    and prune: the rest are not tried), or None."""
    for row in rows:
        if flat_free(lower, upper, row[None])[0]:
            return row
    return None


def twins_apart(f: Flip, lower: np.ndarray, upper: np.ndarray, measured: np.ndarray) -> bool:
    """Whether the flip's twins are proven to be in different regions of the box
    (:func:`twin_keys`)."""
    return twin_keys(f, lower, upper, measured) is not None


def _other_side(keys: np.ndarray | None, X: np.ndarray, Y: np.ndarray) -> bool:
    """Whether Y is proven in another region than X by ``keys`` (:func:`twin_keys`); a twin
    pulled into a box may have crossed back to X's side on the way."""
    return keys is not None and region_key(X, keys) != region_key(Y, keys)


def twin_in_box(lower: np.ndarray, upper: np.ndarray, *, q: int, measured: np.ndarray,
                flips: list[Flip], widths, stop=None, start: list | None = None,
                seen: list | None = None) -> tuple[np.ndarray | None, tuple | None]:
    """``(X, pair)``: a configuration X of the box (:func:`feasible_point`, None when none
    was found) and, when the twin of X by one of ``flips`` (each proven in another region:
    :func:`twins_apart`) is also in the box once pulled into it, the pair on which the two
    differ most against its width (the bisection that parts them), else None.  ``start``
    and ``seen``: as :func:`one_solution`'s, for a large network."""
    # no repairs: a box this narrow is near one configuration (an embedding fits it; not
    # always a large network's: 1000 points, a fold of 244 points)
    big = large(len(lower))
    X = feasible_point(lower, upper, q, measured, repairs=None if big else 0, stop=stop,
                       start=start if big else None, keep=big)
    if X is None:
        return None, None
    if seen is not None:
        seen.append(X)
    n = len(lower)
    iu = np.triu_indices(n, 1)
    w = widths[iu] if isinstance(widths, np.ndarray) else widths
    SX = squared_distances(X)
    for f, Y in _twins_in_box(X, lower, upper, measured, flips, stop):
        if _other_side(twin_keys(f, lower, upper, measured), X, Y):
            if seen is not None:
                seen.append(Y)
            return X, _differ_most(SX, Y, iu, w)
    return X, None


def region_key(X: np.ndarray, triangles: np.ndarray) -> bytes | None:
    """The orientations of ``triangles`` (simplices of q + 1 points that cannot flatten in the
    box: :func:`unflattenable` in 2-D, :func:`flat_free`) in the configuration X, up to a
    reflection of the whole (the first one made positive), as a key: two configurations with
    different keys are in different regions of the box (some simplex pair agrees in one and
    not in the other), equal keys prove nothing.  None without such simplices."""
    q = X.shape[1]
    if len(triangles) == 0 or triangles.shape[1] != q + 1:
        return None
    sign = np.sign(orientation_determinants(X, triangles[:, :q], triangles[:, q])
                   ).astype(np.int8)
    if sign[0] < 0:
        sign = -sign
    return sign.tobytes()


def separated(X: np.ndarray, Y: np.ndarray, lower: np.ndarray, upper: np.ndarray,
              measured: np.ndarray) -> bool:
    """Whether X and Y are proven to lie in different regions of the box (2-D): their
    :func:`region_key` differ.  Generated 2-D 30, seed 202: four regions this way, which
    touching boxes had merged into two solutions."""
    tri = unflattenable(lower, upper, measured)
    kx, ky = region_key(X, tri), region_key(Y, tri)
    return kx is not None and ky is not None and kx != ky


def _differ_most(SX: np.ndarray, Y: np.ndarray, iu, w) -> tuple[int, int]:
    """The pair on which X (squared distances ``SX``) and Y differ most against its
    solution width."""
    d = np.abs(SX - squared_distances(Y))[iu] / w
    k = int(np.argmax(d))
    return int(iu[0][k]), int(iu[1][k])


def one_solution(lower: np.ndarray, upper: np.ndarray, *, q: int, measured: np.ndarray,
                 data_lower: np.ndarray, data_upper: np.ndarray, widths, factor: float,
                 probes: int = PROBES, mirror: bool = True, flips: list[Flip] | None = None,
                 stop=None, start: list | None = None, seen: list | None = None
                 ) -> tuple[np.ndarray | None, bool, tuple | None]:
    """``(X, passed, pair)``: whether the box ``[lower, upper]`` passes the local solution test
    (module docstring), the configuration X inside it that the test found (None when it found
    none; the search visits first the half that holds it), and for a box refused with a reason
    the pair whose bisection answers it: the pair furthest beyond its allowance (the larger of
    its solution width and ``factor`` times its first-order width), the probed pair whose far
    quarter held a configuration apart from X, or the pair on which a mirror image apart from
    X differs most (bench 2-D 200 at 10 neighbours: one pair at 1.02 times its allowance,
    never bisected by the widest-range rule, kept every box of the one solution refused);
    None otherwise (a box beyond 2 ``factor`` of its widths, no X, no first-order widths, a
    stop).  A second configuration within the solution widths of X on every pair refuses
    nothing (:func:`_close`).  ``data_lower, data_upper``
    are the measured ranges, ``widths`` the solution widths (one, or (n, n)), all in the same
    units; ``stop()`` (a budget: the box is then refused, which is always allowed) is polled
    in every pull.

    Tried only on boxes within 2 ``factor`` of their widths (wider ones would rarely pass, and
    each try costs a fit and an SVD).  A box that passes the factor is probed for a second
    configuration: each point of exactly q measured neighbours mirrored through their
    hyperplane (:func:`mirrors`: generated 3-D 20, seed 403, a flip 0.37 apart within 1.2
    first-order widths on every pair), then for each of the ``probes`` pairs widest against
    their first-order width, X (or else the quarter's embedding) fitted into the quarter of the
    box at the end of that pair's range away from X (with the measured pairs).  One
    configuration :func:`apart` from X refuses the box (two flips of one point can lie within
    8 first-order widths: bench network 2-D 30 seed 202 at 7.4).

    A large network (:func:`large`) starts from ``start`` (the configurations the test found
    in the box's parent, one kept where the box holds it: :func:`feasible_point`'s ``keep``),
    takes the first-order widths of the pairs wider than their solution widths only (no
    other pair's enters the test) and probes a quarter with X pulled into it only.
    ``seen``: a list the configurations found in the box are appended to (X, and last the
    second one that refused it, if one did)."""
    n = len(lower)
    iu = np.triu_indices(n, 1)
    ext = (upper - lower)[iu]
    w = widths[iu] if isinstance(widths, np.ndarray) else widths
    if not (ext <= 2.0 * factor * w).all():
        return None, False, None
    big = large(n)
    X = feasible_point(lower, upper, q, measured, stop=stop,
                       start=start if big else None, keep=big)
    if X is None or (stop is not None and stop()):
        return X, False, None
    if seen is not None:
        seen.append(X)
    wide = None
    if big:
        at = np.flatnonzero(ext > w)
        wide = np.stack([iu[0][at], iu[1][at]], axis=1)
    W = first_order_widths(X, measured, data_upper - data_lower, pairs=wide)
    if W is None:
        return X, False, None
    over = ext / np.maximum(np.maximum(w, factor * W[iu]), np.finfo(float).tiny)
    over = np.where(np.isnan(over), np.inf, over)
    if over.max() > 1.0:
        k = int(np.argmax(over))
        return X, False, (int(iu[0][k]), int(iu[1][k]))
    SX = squared_distances(X)
    second = functools.partial(_second, X, SX, iu=iu, w=w, lower=lower, upper=upper,
                               measured=measured, data_lower=data_lower,
                               data_upper=data_upper, stop=stop)
    # a flip's twin (a point of q measured neighbours, or a cluster beyond a hinge of q
    # points, reflected through it) meets every measured range exactly: in the box, a twin
    # proven in another region (:func:`twin_keys`) refuses it even within the widths (no two
    # configurations a proof separates are one solution); an unproven one as before
    # (:func:`_second`: not within the widths, apart, and not joined by a path)
    flips = find_flips(measured, q) if flips is None else flips
    for f, Y in (_twins_in_box(X, lower, upper, measured, flips, stop) if mirror else ()):
        if _other_side(twin_keys(f, lower, upper, measured), X, Y) or second(Y):
            if seen is not None:
                seen.append(Y)
            return X, False, _differ_most(SX, Y, iu, w)
    with np.errstate(over="ignore"):  # (W is 0 where a large network's is not needed)
        ratio = np.where(ext > w, ext / np.maximum(W[iu], np.finfo(float).tiny), 0.0)
    stopped, pair = _probe_quarters(X, SX[iu], ratio, ext, iu, lower, upper, q=q,
                                    measured=measured, probes=probes, second=second, stop=stop,
                                    seen=seen)
    return X, not stopped and pair is None, pair


def _probe_quarters(X, s, ratio, ext, iu, lower, upper, *, q, measured, probes, second,
                    stop, seen: list | None = None) -> tuple[bool, tuple | None]:
    """``(stopped, pair)``: for each of the ``probes`` pairs widest against their first-order
    width (``ratio``), X (or else the quarter's embedding) fitted into the quarter of the box
    at the end of that pair's range away from X (``s``: X's squared distances), with the
    measured pairs; the first such configuration that ``second`` calls apart from X gives the
    pair to bisect.  ``stopped``: ``stop()`` ended the probes (the box is then refused)."""
    for k in np.argsort(-ratio, kind="stable")[:probes]:
        if ratio[k] == 0.0:
            break
        # the quarter of the pair's range at the end away from X, X fitted into it
        i, j = iu[0][k], iu[1][k]
        fit = measured.copy()
        fit[i, j] = fit[j, i] = True
        lo, hi = lower.copy(), upper.copy()
        if s[k] < 0.5 * (lower[i, j] + upper[i, j]):
            lo[i, j] = lo[j, i] = upper[i, j] - 0.25 * ext[k]
        else:
            hi[i, j] = hi[j, i] = lower[i, j] + 0.25 * ext[k]
        # no repairs: most probes find nothing (the region does not reach that end)
        if large(len(X)):  # X pulled into the quarter only (its own embedding: a global
            # fit of n q coordinates for a probe that mostly finds nothing)
            Y = feasible_point(lo, hi, q, fit, start=[X], keep=True, anew=False,
                               iterations=PROBE_ITERATIONS, repairs=0, stop=stop)
        else:
            Y = feasible_point(lo, hi, q, fit, start=X, iterations=PROBE_ITERATIONS,
                               repairs=0, stop=stop)
            if Y is None:  # from the quarter's own embedding, which may land on another side
                Y = feasible_point(lo, hi, q, fit, iterations=PROBE_ITERATIONS, repairs=0,
                                   stop=stop)
        if stop is not None and stop():
            return True, None
        if Y is not None and second(Y):
            if seen is not None:
                seen.append(Y)
            return False, (int(i), int(j))
    return False, None
