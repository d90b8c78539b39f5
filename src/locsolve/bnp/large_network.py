"""The local solution test's forms for large networks (above :data:`LARGE_POINTS` points).

The small network's test (:mod:`locsolve.bnp.local`) fits, pulls and measures first-order
widths with dense work per pair: (pairs x n q) rigidity matrices, ``np.add.at`` assembly, an
SVD.  At 500 points that is 124 750 pairs and 1000 coordinates a step.  These are the same
quantities computed without it: normal equations assembled by assignment and ``np.bincount``,
pulls that move only the points of the ranges missed, first-order widths of the pairs asked
only.  They round differently, so small networks keep the original forms bit for bit.
"""

from __future__ import annotations

import numpy as np

from locsolve import embed
from locsolve.embed import damped_step, range_targets, upper_pairs
from locsolve.numerics import RANK_RTOL

#: above this many points the local test takes its large-network forms (:func:`pull`,
#: :func:`refine`, :func:`first_order_widths` with ``pairs``, :func:`feasible_point`'s
#: ``keep``): the same quantities as for small networks, computed without the dense (pairs x
#: n q) and (n q x n q) work per pair (500 points: 124 750 pairs, 1000 coordinates), and so
#: rounded differently; up to it, bitwise what they always were
LARGE_POINTS = 100
#: a large pull (:func:`pull`) ends, as stalled on a fold, when its largest violation of the
#: ranges fell by less than this fraction over :data:`STALL_STEPS` steps (the repairs of
#: :func:`feasible_point` then place the points of the fold again)
STALL_FRACTION = 0.05
STALL_STEPS = 5
#: ... over this many steps of the whole (each a dense solve of all n q coordinates)
GLOBAL_STALL_STEPS = 2
#: a large refine (:func:`refine`) ends after a step below this fraction of the coordinates
#: (the small one's ``REFINE_STEP_RTOL``, 1e-15, is never met by a fit of inconsistent
#: midpoints: it takes every one of its iterations)
REFINE_RTOL = 1e-10
#: power iterations that estimate the largest eigenvalue of a large rigidity system, and
#: random vectors whose inverse iterations bound its smallest (:func:`pair_widths`: the
#: rank test of the SVD it replaces)
POWER_STEPS = 30
PROBE_VECTORS = 4


def large(n: int) -> bool:
    """Whether a network of n points takes the large-network forms (:data:`LARGE_POINTS`)."""
    return n > LARGE_POINTS


def normal_equations(n: int, q: int, iu, ju, g, r) -> tuple[np.ndarray, np.ndarray]:
    """``embed.normal_equations`` for rows of distinct pairs (iu, ju), assembled by
    assignment and ``np.bincount`` instead of ``np.add.at`` (500 points, every pair: 30 ms
    instead of 2 s a step): each off-diagonal block is one pair's, each diagonal block the
    sum over the point's pairs.  The same matrix, summed in another order."""
    outer = g[:, :, None] * g[:, None, :]  # (P, q, q)
    H = np.zeros((n, n, q, q))
    H[iu, ju] = -outer
    H[ju, iu] = -outer
    diag = np.zeros((n, q, q))
    for a in range(q):
        for c in range(a, q):
            v = np.bincount(iu, outer[:, a, c], n) + np.bincount(ju, outer[:, a, c], n)
            diag[:, a, c] = diag[:, c, a] = v
    H[np.arange(n), np.arange(n)] = diag
    gr = g * r[:, None]
    b = np.stack([np.bincount(iu, gr[:, c], n) - np.bincount(ju, gr[:, c], n)
                  for c in range(q)], axis=1)
    return H.transpose(0, 2, 1, 3).reshape(n * q, n * q), b.reshape(n * q)


def pull(X: np.ndarray, lower: np.ndarray, upper: np.ndarray, *, margin: float = 0.01,
         iterations: int = 50, stop=None) -> np.ndarray:
    """``embed.pull`` (Gauss-Newton on the violations of every pair's range shrunk by
    ``margin`` of its width, until every squared distance is strictly inside its range).

    For a large network (:func:`large`) the steps move only the points of the ranges missed
    and their neighbours (:func:`_ties`: ranges among the narrowest), the others held where
    they are, on the rows of the pairs with an end among them (whose squared distances alone
    change), while that is fewer than half the points and the largest violation keeps
    falling (a twin pulled into a box moves its cluster, not 1000 coordinates); then the
    whole, as ``embed.pull`` with :func:`normal_equations`.  Either ends, as stalled on a
    fold, when the largest violation fell by less than :data:`STALL_FRACTION` over
    :data:`STALL_STEPS` steps (:data:`GLOBAL_STALL_STEPS` of the whole; 500 points: 50 steps
    took one from 0.61 to 0.57)."""
    n, q = X.shape
    if not large(n):
        return embed.pull(X, lower, upper, margin=margin, iterations=iterations, stop=stop)
    iu, ju = upper_pairs(n)
    L, H = lower[iu, ju], upper[iu, ju]
    tlo, thi, sw = range_targets(L, H, margin)
    ties = _ties(lower, upper, q)
    worst: list[float] = []
    local = True
    X = np.array(X, dtype=np.float64)
    rows: slice | np.ndarray = slice(None)  # the pairs whose squared distances last moved
    s, miss = np.empty(len(iu)), np.empty(len(iu))
    for _ in range(iterations):
        d = X[iu[rows]] - X[ju[rows]]
        s[rows] = sr = np.einsum("pk,pk->p", d, d)
        miss[rows] = np.maximum(L[rows] - sr, sr - H[rows])  # >= 0: not strictly inside
        top = float(miss.max())
        if top < 0.0 or (stop is not None and stop()):
            break
        out = np.flatnonzero(miss >= 0.0)
        worst.append(max(top, 0.0))
        steps = STALL_STEPS if local else GLOBAL_STALL_STEPS
        if (len(worst) > steps
                and worst[-1] > (1.0 - STALL_FRACTION) * worst[-1 - steps]):
            if not local:
                break
            local, worst = False, worst[-1:]
        moving = None
        if local:
            moving = np.zeros(n, dtype=bool)
            moving[iu[out]] = moving[ju[out]] = True
            moving |= ties[moving].any(axis=0)
            if 2 * int(moving.sum()) > n:
                local, moving, worst = False, None, worst[-1:]
        rows = slice(None) if moving is None else _rows_of(n, moving)
        a, b = iu[rows], ju[rows]
        d = X[a] - X[b]
        sr = s[rows]
        r = sw[rows] * (sr - np.clip(sr, tlo[rows], thi[rows]))
        g = 2.0 * d * sw[rows][:, None]
        if moving is None:
            step = damped_step(*normal_equations(n, q, a, b, g, r))
            if step is None:
                break
            X = X + step.reshape(n, q)
        else:
            step = _moving_step(n, q, a, b, g, r, moving)
            if step is None:
                break
            X[moving] += step
        if not np.isfinite(X).all():
            break
    return X


def _rows_of(n: int, points: np.ndarray) -> np.ndarray:
    """The indices (into ``upper_pairs(n)``, each once) of the pairs with an end in
    ``points`` (an (n,) mask): each of them with each other point, and the pairs among them;
    pair (i, k), i < k, is number i (2 n - i - 1) / 2 + k - i - 1."""
    a = np.flatnonzero(points)
    f = np.flatnonzero(~points)
    i, k = np.repeat(a, len(f)), np.tile(f, len(a))
    x, y = np.triu_indices(len(a), 1)
    i, k = np.concatenate([i, a[x]]), np.concatenate([k, a[y]])
    lo, hi = np.minimum(i, k), np.maximum(i, k)
    return lo * (2 * n - lo - 1) // 2 + hi - lo - 1


def _ties(lower: np.ndarray, upper: np.ndarray, q: int) -> np.ndarray:
    """(n, n) bool: the pairs whose ranges tie a point to its neighbours in a large pull
    (:func:`pull`): at most 4 times the (q n)-th narrowest range wide (a rigid network has
    at least q n - q (q + 1) / 2 measured, narrow ranges; 500 points: the measured pairs and
    a few near ones)."""
    n = len(lower)
    iu, ju = upper_pairs(n)
    w = (upper - lower)[iu, ju]
    k = min(q * n, len(w) - 1)
    ref = float(np.partition(w, k)[k]) if len(w) else 0.0
    ties = np.zeros((n, n), dtype=bool)
    sel = w <= 4.0 * ref
    ties[iu[sel], ju[sel]] = ties[ju[sel], iu[sel]] = True
    return ties


def _moving_step(n: int, q: int, iu, ju, g, r, moving: np.ndarray) -> np.ndarray | None:
    """The damped Gauss-Newton step ((k, q)) of the ``moving`` points alone (k of them), the
    others held, from the rows (iu, ju) of the pairs with an end among them: their normal
    equations in the unknowns of those points (:func:`normal_equations` on the moving points
    and one point that stands for every held one, whose rows and columns are then
    dropped)."""
    idx = np.full(n, -1, dtype=np.intp)
    k = int(moving.sum())
    idx[moving] = np.arange(k)
    a, b = idx[iu], idx[ju]
    a, b = np.where(a < 0, k, a), np.where(b < 0, k, b)
    # (a held end is point k; a pair of two moving points is one of distinct pairs, so the
    # blocks among the moving points are assigned once; those with point k are dropped)
    N, rhs = normal_equations(k + 1, q, a, b, g, r)
    step = damped_step(N[:k * q, :k * q], rhs[:k * q])
    return None if step is None else step.reshape(k, q)


def refine(X: np.ndarray, target: np.ndarray, weight: np.ndarray, *, iterations: int = 20
           ) -> np.ndarray:
    """``embed.refine(..., damped=True)``; for a large network with its normal equations by
    :func:`normal_equations`, ended at a step below :data:`REFINE_RTOL`."""
    if not large(len(X)):  # (bitwise what small networks always had)
        return embed.refine(X, target, weight, iterations=iterations, damped=True)
    return embed.refine(X, target, weight, iterations=iterations, damped=True, rtol=REFINE_RTOL,
                        assemble=normal_equations)


def trivial_motions(X: np.ndarray) -> np.ndarray:
    """(n q, k) an orthonormal basis of the infinitesimal rigid motions of X (translations
    and rotations: k = q (q + 1) / 2 for points in general position, fewer where X is
    degenerate)."""
    n, q = X.shape
    cols = []
    for c in range(q):
        t = np.zeros((n, q))
        t[:, c] = 1.0
        cols.append(t.ravel())
    Y = X - X.mean(axis=0)
    for a in range(q):
        for c in range(a + 1, q):
            t = np.zeros((n, q))
            t[:, a], t[:, c] = -Y[:, c], Y[:, a]
            cols.append(t.ravel())
    U, sv, _ = np.linalg.svd(np.array(cols).T, full_matrices=False)
    return U[:, sv > 1e-12 * sv.max()]


def pair_widths(X: np.ndarray, pairs: np.ndarray, mpairs: np.ndarray, w: np.ndarray
                 ) -> np.ndarray | None:
    """First-order widths of the squared distances of ``pairs`` (K, 2) at X for the measured
    pairs ``mpairs`` (m, 2) of widths ``w``: c_p = r_p R^+ = (R (R^T R)^+ r_p^T)^T, with
    (R^T R)^+ r_p the solution of (R^T R + mu T T^T) y = r_p (T the rigid motions, to which
    r_p is orthogonal, mu the mean eigenvalue of R^T R: on the other directions the matrix is
    R^T R, so y is exactly (R^T R)^+ r_p when X is infinitesimally rigid).  None when it is
    not, to the rank test of the SVD (the smallest eigenvalue of the system below
    RANK_RTOL^2 of the largest: the largest by power iteration, the smallest bounded by
    inverse iterations, :data:`PROBE_VECTORS`)."""
    n, q = X.shape
    i, k = mpairs[:, 0], mpairs[:, 1]
    dm = X[i] - X[k]  # R's rows: +dm at i, -dm at k (half the gradients, as rigidity_matrix)
    M = normal_equations(n, q, i, k, dm, np.zeros(len(dm)))[0]  # R^T R
    T = trivial_motions(X)
    if T.shape[1] != q * (q + 1) // 2:
        return None  # X is degenerate (on a line, in 3-D): no rigid configuration
    mu = float(np.trace(M)) / len(M)
    if not mu > 0:
        return None
    M += mu * (T @ T.T)
    rng = np.random.default_rng(0)
    top = rng.standard_normal(len(M))
    for _ in range(POWER_STEPS):
        top = M @ top
        top /= np.linalg.norm(top)
    lam_max = float(top @ (M @ top))
    K = len(pairs)
    d = X[pairs[:, 0]] - X[pairs[:, 1]]  # r_p: +d at i, -d at k (half the gradient, as R)
    B = np.zeros((n, q, K))
    B[pairs[:, 0], :, np.arange(K)] = d
    B[pairs[:, 1], :, np.arange(K)] = -d
    V = rng.standard_normal((len(M), PROBE_VECTORS))
    try:  # one factorization for the pairs' rows and the probes of the smallest eigenvalue
        Z = np.linalg.solve(M, np.concatenate([B.reshape(n * q, K), V], axis=1))
    except np.linalg.LinAlgError:
        return None
    # one inverse iteration: |v| / |M^-1 v| is at least the smallest eigenvalue, and for a
    # random v at most about sqrt(n q) times it (so the test is the SVD's or stricter)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        lam_min = float((np.linalg.norm(V, axis=0) / np.linalg.norm(Z[:, K:], axis=0)).min())
    if not (np.isfinite(lam_min) and lam_min > RANK_RTOL ** 2 * lam_max):
        return None
    Y = Z[:, :K].reshape(n, q, K)
    C = np.einsum("mq,mqk->km", dm, Y[i] - Y[k])  # (K, m): the rows c_p = (R y_p)^T
    return np.abs(C) @ w
