"""The measurement graph: which pairs were measured, its connectivity and generic rigidity.

Pure numpy.  The graph is given by the symmetric boolean (n, n) ``measured`` matrix of a
:class:`~locsolve.problem.Problem`.

Generic rigidity (Asimow and Roth; Laman in the plane) is decided by the rank of the rigidity
matrix at a random realization: a graph on n points is generically (infinitesimally) rigid in
R^q iff that rank equals ``q n - q (q + 1) / 2`` (``n (n - 1) / 2`` when ``n <= q + 1``, where
only the complete graph is rigid).  A random realization is generic with probability one; the
draw is seeded so that the answer is reproducible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def edges(measured: np.ndarray) -> np.ndarray:
    """(m, 2) int array of the measured pairs (i < k), in row-major order."""
    measured = np.asarray(measured, dtype=bool)
    i, k = np.nonzero(np.triu(measured, 1))
    return np.stack([i, k], axis=1)


def connected_components(measured: np.ndarray) -> list[list[int]]:
    """Point indices of each connected component, components ordered by their first point."""
    measured = np.asarray(measured, dtype=bool)
    n = measured.shape[0]
    seen = np.zeros(n, dtype=bool)
    components = []
    for start in range(n):
        if seen[start]:
            continue
        component = np.zeros(n, dtype=bool)
        frontier = np.zeros(n, dtype=bool)
        frontier[start] = True
        while frontier.any():
            component |= frontier
            frontier = measured[frontier].any(axis=0) & ~component
        seen |= component
        components.append(np.flatnonzero(component).tolist())
    return components


def is_connected(measured: np.ndarray) -> bool:
    return len(connected_components(measured)) <= 1


def near_pairs(measured: np.ndarray) -> np.ndarray:
    """(n, n) bool: the pairs that are measured or whose ends are both measured to a common
    point (diagonal False): the pairs a flip of one point changes, which keep the tolerance
    (bnp.prepare.path_tolerances) and which the regions of region sweeps must hold."""
    measured = np.asarray(measured, dtype=bool)
    m = measured.astype(np.float32)  # exact: sums of at most n < 2^24 ones, and BLAS
    near = measured | ((m @ m) > 0)
    np.fill_diagonal(near, False)
    return near


def hops(measured: np.ndarray) -> np.ndarray:
    """(n, n) number of measured pairs on a shortest path between two points (n where none:
    more than any path has), by breadth-first search from every point at once."""
    measured = np.asarray(measured, dtype=bool)
    n = measured.shape[0]
    out = np.full((n, n), n, dtype=np.int64)
    np.fill_diagonal(out, 0)
    reached = np.eye(n, dtype=bool)
    frontier = reached.copy()
    step = 0
    # float32 products of 0/1 matrices are exact (sums of at most n < 2^24 ones) and use BLAS
    m = measured.astype(np.float32)
    while frontier.any():
        step += 1
        frontier = ((frontier.astype(np.float32) @ m) > 0) & ~reached
        out[frontier] = step
        reached |= frontier
    return out


def regions(measured: np.ndarray, size: int, *, limit: int | None = None
            ) -> list[np.ndarray] | None:
    """Overlapping sets of ``size`` points (sorted index arrays) such that every near pair
    (measured, or both measured to a common point) lies inside one of them; None when that
    takes more than ``limit`` sets (or ``size`` < 2: no set holds a pair).

    Greedy: the first point not within 2 hops of a seed is the next seed, its region the
    ``size`` points nearest to it in hops (ties by index); then each near pair still outside
    every region gets the ``size`` points nearest to either end.
    """
    if size < 2:
        return None
    measured = np.asarray(measured, dtype=bool)
    n = measured.shape[0]
    if size >= n:
        return [np.arange(n)]
    h = hops(measured)
    index = np.arange(n)
    out: list[np.ndarray] = []
    covered = np.zeros((n, n), dtype=bool)

    def add(distance) -> bool:
        region = np.sort(np.lexsort((index, distance))[:size])
        out.append(region)
        covered[np.ix_(region, region)] = True
        return limit is None or len(out) <= limit

    free = np.ones(n, dtype=bool)
    while free.any():
        seed = int(np.flatnonzero(free)[0])
        if not add(h[seed]):
            return None
        free &= h[seed] > 2
    near = near_pairs(measured)
    while (near & ~covered).any():
        i, k = np.argwhere(near & ~covered)[0]
        # the pair's own ends come first (hops 0), so each patch covers the pair
        if not add(np.minimum(h[i], h[k])):
            return None
    return out


def rigidity_matrix(points: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """(m, n q) rigidity matrix: row e = (i, k) holds x_i - x_k in the columns of point i and
    x_k - x_i in those of point k (half the gradient of |x_i - x_k|^2)."""
    points = np.asarray(points, dtype=np.float64)
    pairs = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    n, q = points.shape
    m = len(pairs)
    matrix = np.zeros((m, n, q))
    diff = points[pairs[:, 0]] - points[pairs[:, 1]]
    rows = np.arange(m)
    matrix[rows, pairs[:, 0]] = diff
    matrix[rows, pairs[:, 1]] = -diff
    return matrix.reshape(m, n * q)


def required_rank(n: int, dimension: int) -> int:
    """Rank of the rigidity matrix of a rigid framework of n points in general position."""
    q = dimension
    if n <= q + 1:
        return n * (n - 1) // 2
    return q * n - q * (q + 1) // 2


@dataclass(frozen=True)
class Rigidity:
    """Outcome of the generic rigidity test."""

    rank: int
    required: int
    edges: int

    @property
    def rigid(self) -> bool:
        return self.rank == self.required

    @property
    def flexes(self) -> int:
        """Independent infinitesimal motions beyond rigid motions (0 when rigid)."""
        return self.required - self.rank

    @property
    def redundant(self) -> int:
        """Measured pairs beyond what rigidity needs (m - rank)."""
        return self.edges - self.rank


def angle_rows(points: np.ndarray, triples: np.ndarray) -> np.ndarray:
    """(k, n q) the gradients of cos theta of each angle (at, a, b) of ``triples`` at
    ``points``: the rows an angle adds to the rigidity matrix (an angle is a function of the
    configuration invariant under rigid motions and scaling, like a distance ratio)."""
    points = np.asarray(points, dtype=np.float64)
    triples = np.asarray(triples, dtype=np.intp).reshape(-1, 3)
    n, q = points.shape
    out = np.zeros((len(triples), n, q))
    p, a, b = triples.T
    u, v = points[a] - points[p], points[b] - points[p]
    nu, nv = np.linalg.norm(u, axis=1)[:, None], np.linalg.norm(v, axis=1)[:, None]
    c = np.einsum("kq,kq->k", u, v)[:, None] / (nu * nv)
    du = v / (nu * nv) - c * u / (nu * nu)
    dv = u / (nu * nv) - c * v / (nv * nv)
    rows = np.arange(len(triples))
    np.add.at(out, (rows, a), du)
    np.add.at(out, (rows, b), dv)
    np.add.at(out, (rows, p), -(du + dv))
    return out.reshape(len(triples), n * q)


#: a rigidity matrix with more than this many times as many rows as columns is ranked through
#: a random sketch (a campaign of 102 points and 5178 angles: 6000 x 204, two SVDs 3.7 s)
SKETCH_RATIO = 4


def _rank(matrix: np.ndarray, seed: int) -> int:
    """The rank of ``matrix``; a tall one's as that of ``G @ matrix`` with G a seeded Gaussian
    of (columns + 8) rows, which has the same rank with probability 1 (the row space of a
    generic sketch of a tall matrix is its row space)."""
    m, c = matrix.shape
    if m > SKETCH_RATIO * c:
        G = np.random.default_rng(seed + 1).standard_normal((c + 8, m))
        matrix = G @ matrix
    return int(np.linalg.matrix_rank(matrix))


def rigidity(measured: np.ndarray, dimension: int, *, seed: int = 0,
             angles: np.ndarray | None = None) -> Rigidity:
    """Generic rigidity of the measurement graph in R^dimension, at a realization drawn with
    ``numpy.random.default_rng(seed)`` (standard normal coordinates); ``angles`` ((k, 3):
    at, between[0], between[1]) add their rows (:func:`angle_rows`) and count as edges."""
    measured = np.asarray(measured, dtype=bool)
    n = measured.shape[0]
    pairs = edges(measured)
    points = np.random.default_rng(seed).standard_normal((n, dimension))
    matrix = rigidity_matrix(points, pairs)
    k = 0
    if angles is not None and len(angles):
        k = len(angles)
        matrix = np.vstack([matrix, angle_rows(points, angles)])
    rank = _rank(matrix, seed) if len(pairs) + k else 0
    return Rigidity(rank=rank, required=required_rank(n, dimension), edges=len(pairs) + k)


def is_generically_rigid(measured: np.ndarray, dimension: int, *, seed: int = 0) -> bool:
    return rigidity(measured, dimension, seed=seed).rigid


def implied_pairs(measured: np.ndarray, dimension: int, *, seed: int = 0) -> np.ndarray:
    """(n, n) bool: the pairs whose distance the measured pairs fix to first order at a generic
    realization (``default_rng(seed)``, as :func:`rigidity`): (i, k) is implied iff every
    infinitesimal motion v (the null space of the rigidity matrix) keeps
    (x_i - x_k) . (v_i - v_k) = 0, i.e. iff adding the pair would not raise the rank.  At a
    generic realization that is the generic answer (the rank test on clusters), in 2-D the
    same as the pebble game's."""
    measured = np.asarray(measured, dtype=bool)
    n, q = measured.shape[0], dimension
    X = np.random.default_rng(seed).standard_normal((n, q))
    pairs = edges(measured)
    out = np.eye(n, dtype=bool)
    if n == 0:
        return out
    if len(pairs):
        R = rigidity_matrix(X, pairs)
        _, sv, vt = np.linalg.svd(R, full_matrices=True)
        tol = sv.max() * max(R.shape) * np.finfo(float).eps if sv.size else 0.0
        rank = int((sv > tol).sum())
    else:
        vt, rank = np.eye(n * q), 0
    N = vt[rank:].T.reshape(n, q, -1)  # motions, orthonormal columns
    bad = np.zeros((n, n), dtype=bool)
    for s0 in range(0, N.shape[2], 16):
        Nc = N[:, :, s0:s0 + 16]
        M = np.einsum("id,jdf->ijf", X, Nc)  # x_i . v_j
        diag = np.einsum("iif->if", M)
        g = diag[:, None, :] - M - M.transpose(1, 0, 2) + diag[None, :, :]
        bad |= (np.abs(g) > 1e-8).any(axis=-1)
    out |= ~bad
    return out


def rigid_components(measured: np.ndarray, dimension: int, *, seed: int = 0
                     ) -> list[list[int]]:
    """The rigid components of the measurement graph in R^dimension: maximal sets of at least
    two points whose every pairwise distance is implied (:func:`implied_pairs`), in order of
    their smallest pair.  Components may share points (two triangles sharing a point: two
    components; in 3-D they may share two).  A point in none was measured to nothing."""
    implied = implied_pairs(measured, dimension, seed=seed)
    n = implied.shape[0]
    covered = np.eye(n, dtype=bool)
    comps: list[list[int]] = []
    for i in range(n):
        for k in range(i + 1, n):
            if not implied[i, k] or covered[i, k]:
                continue
            members = [i, k]
            common = implied[i] & implied[k]
            for j in np.flatnonzero(common):
                if j != i and j != k and implied[j, members].all():
                    members.append(int(j))
            members.sort()
            idx = np.array(members)
            covered[np.ix_(idx, idx)] = True
            comps.append(members)
    return comps
