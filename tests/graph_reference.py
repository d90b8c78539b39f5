"""Solver-independent references for counts that tests/bnp/test_local.py used to pin from the
solver's own output (issue 26, item 2).  Plain Python and numpy; nothing of ``locsolve``:

* :func:`pebble_components`: the rigid components of a planar graph by the (2, 3) pebble game
  (Jacobs and Hendrickson, J. Comput. Phys. 137:346, 1997), a combinatorial algorithm (Laman's
  count, no realization, no rank), where ``locsolve.graph.rigid_components`` ranks a rigidity
  matrix at a random realization;
* :func:`brute_force_flips`: the flips of a graph in the sense of ``locsolve/flips.py``'s
  docstring (a hinge of ``q`` points whose removal disconnects the graph; every side but the
  largest reflects through it), the hinges found by removing every ``q``-set of points and
  counting components by breadth-first search, where ``locsolve.flips`` runs Hopcroft-Tarjan
  low points per seed (in C where built);
* :func:`branch_realizations`: the distinct configurations of interval data by trilateration
  over every branch (each next point on either side of the hyperplane of ``q`` placed
  neighbours), each partial configuration pulled into the ranges among its placed points by a
  plain Gauss-Newton on the range violations, a branch dropped when no pull gets it inside.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

# --- the (2, 3) pebble game -------------------------------------------------------------------


class _PebbleGame:
    """Pebbles on the vertices, independent edges directed away from the vertex whose pebble
    covers them (``out[u]`` holds v for the edge u -> v)."""

    def __init__(self, n: int):
        self.pebbles = [2] * n
        self.out: list[set[int]] = [set() for _ in range(n)]

    def _fetch(self, u: int, pinned: set[int]) -> bool:
        """One more free pebble on ``u``: a depth-first search along directed edges for a vertex
        outside ``pinned`` holding a free pebble, whose path is then reversed."""
        parent = {u: -1}
        stack = [u]
        while stack:
            v = stack.pop()
            for w in self.out[v]:
                if w in parent:
                    continue
                parent[w] = v
                if w not in pinned and self.pebbles[w] > 0:
                    self.pebbles[w] -= 1
                    self.pebbles[u] += 1
                    while parent[w] >= 0:  # reverse the path u -> ... -> w
                        p = parent[w]
                        self.out[p].remove(w)
                        self.out[w].add(p)
                        w = p
                    return True
                stack.append(w)
        return False

    def gather(self, u: int, v: int, want_u: int, want_v: int) -> int:
        """Free pebbles gathered on u and v (up to want_u on u, want_v on v)."""
        while self.pebbles[u] < want_u and self._fetch(u, {u, v}):
            pass
        while self.pebbles[v] < want_v and self._fetch(v, {u, v}):
            pass
        return self.pebbles[u] + self.pebbles[v]

    def insert(self, u: int, v: int) -> bool:
        """The edge (u, v) is independent iff 4 pebbles can be gathered on its ends; then one
        of u's covers it."""
        if self.gather(u, v, 2, 2) < 4:
            return False
        self.pebbles[u] -= 1
        self.out[u].add(v)
        return True

    def cluster(self, u: int, v: int) -> set[int]:
        """The rigid component of the edge (u, v): with 3 pebbles held on u and v, the vertices
        from which no free pebble elsewhere can be reached."""
        got = self.gather(u, v, 2, 1)
        assert got == 3, "3 pebbles can always be gathered on an edge of a Laman-sparse graph"
        n = len(self.pebbles)
        reaches = [False] * n
        into: list[list[int]] = [[] for _ in range(n)]
        for a in range(n):
            for b in self.out[a]:
                into[b].append(a)
        todo = [w for w in range(n) if w not in (u, v) and self.pebbles[w] > 0]
        for w in todo:
            reaches[w] = True
        while todo:
            b = todo.pop()
            for a in into[b]:
                if not reaches[a]:
                    reaches[a] = True
                    todo.append(a)
        return {w for w in range(n) if not reaches[w]} | {u, v}


def pebble_components(measured: np.ndarray) -> list[frozenset[int]]:
    """The rigid components of the planar graph ``measured`` (each a set of at least two
    points; components share at most one point): every edge played into the pebble game,
    then the cluster of each edge not yet in one."""
    measured = np.asarray(measured, dtype=bool)
    n = len(measured)
    edges = [(int(i), int(k)) for i, k in zip(*np.nonzero(np.triu(measured, 1)))]
    game = _PebbleGame(n)
    for u, v in edges:
        game.insert(u, v)
    done: set[tuple[int, int]] = set()
    out: list[frozenset[int]] = []
    for u, v in edges:
        if (u, v) in done:
            continue
        comp = frozenset(game.cluster(u, v))
        out.append(comp)
        done |= {(a, b) for a, b in itertools.combinations(sorted(comp), 2) if measured[a, b]}
    return out


# --- flips by brute force -------------------------------------------------------------------


def _components(adj: list[set[int]], removed: set[int]) -> list[list[int]]:
    seen = set(removed)
    out = []
    for s in range(len(adj)):
        if s in seen:
            continue
        seen.add(s)
        comp, todo = [s], [s]
        while todo:
            v = todo.pop()
            for w in adj[v]:
                if w not in seen:
                    seen.add(w)
                    comp.append(w)
                    todo.append(w)
        out.append(sorted(comp))
    return out


def brute_force_flips(measured: np.ndarray, q: int) -> set[tuple[tuple[int, ...], tuple[int, ...]]]:
    """``{(moving points, hinge)}`` of a connected graph: every ``q``-set H whose removal
    leaves more than one component attached to H; each such side but the largest (ties: the
    one holding the lowest point stays) moves, when every hinge point is measured to both
    the moving side and the rest (otherwise a smaller cut frees it: a flex, not a flip)."""
    measured = np.asarray(measured, dtype=bool)
    n = len(measured)
    adj = [set(np.flatnonzero(row).tolist()) for row in measured]
    out = set()
    for hinge in itertools.combinations(range(n), q):
        h = set(hinge)
        sides = [s for s in _components(adj, h) if any(adj[v] & h for v in s)]
        if len(sides) < 2:
            continue
        keep = max(sides, key=lambda s: (len(s), -s[0]))
        for side in sides:
            if side is keep:
                continue
            moving = set(side)
            if all(adj[x] & moving and adj[x] - moving - h for x in hinge):
                out.add((tuple(side), hinge))
    return out


def reflect_through(X: np.ndarray, moving, hinge) -> np.ndarray:
    """X with the points ``moving`` reflected through the hyperplane of the ``hinge`` points."""
    X = np.asarray(X, dtype=float)
    origin = X[hinge[0]]
    basis = np.linalg.qr((X[list(hinge[1:])] - origin).T)[0] if len(hinge) > 1 else np.zeros((X.shape[1], 0))
    Y = X.copy()
    d = X[list(moving)] - origin
    along = d @ basis @ basis.T
    Y[list(moving)] = origin + 2.0 * along - d
    return Y


# --- interval data: trilateration over the branches -----------------------------------------


def squared(x: np.ndarray) -> np.ndarray:
    d = x[:, None, :] - x[None, :, :]
    return np.einsum("ijk,ijk->ij", d, d)


def _classical_mds(s: np.ndarray, q: int) -> np.ndarray:
    m = len(s)
    j = np.eye(m) - 1.0 / m
    w, v = np.linalg.eigh(-0.5 * j @ s @ j)
    w, v = w[::-1][:q], v[:, ::-1][:, :q]
    return v * np.sqrt(np.maximum(w, 0.0))


def _two_sides(centres: np.ndarray, r2: np.ndarray) -> list[np.ndarray]:
    """The two points at squared distances ``r2`` from the ``q`` centres, mirror images through
    their hyperplane (their foot twice when the spheres miss: the pull decides)."""
    p0 = centres[0]
    a = centres[1:] - p0
    b = 0.5 * (r2[0] - r2[1:] + (a * a).sum(axis=1))
    foot = p0 + a.T @ np.linalg.solve(a @ a.T, b)
    normal = np.linalg.svd(a)[2][-1]
    h = math.sqrt(max(r2[0] - float(((foot - p0) ** 2).sum()), 0.0))
    return [foot + h * normal, foot - h * normal]


def pull_inside(x: np.ndarray, lower: np.ndarray, upper: np.ndarray, measured: np.ndarray,
                *, iterations: int = 60, margin: float = 0.05) -> np.ndarray | None:
    """Gauss-Newton on the violations of the measured ranges (each squared distance towards
    its range shrunk by ``margin`` of its width at both ends): the configuration once every
    measured pair is strictly inside its range, None when it does not get there."""
    n, q = x.shape
    iu, ju = np.nonzero(np.triu(measured, 1))
    w = upper[iu, ju] - lower[iu, ju]
    lo, hi = lower[iu, ju] + margin * w, upper[iu, ju] - margin * w
    rows = np.arange(len(iu))
    for _ in range(iterations):
        d = x[iu] - x[ju]
        s = np.einsum("pk,pk->p", d, d)
        if np.all((s > lower[iu, ju]) & (s < upper[iu, ju])):
            return x
        r = s - np.clip(s, lo, hi)
        J = np.zeros((len(iu), n, q))
        J[rows, iu] = 2.0 * d
        J[rows, ju] = -2.0 * d
        step = np.linalg.lstsq(J.reshape(len(iu), n * q), -r, rcond=None)[0]
        x = x + step.reshape(n, q)
    return None


def aligned_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The largest distance of a point of ``a`` from its place in ``b`` after the best rigid
    motion or reflection of ``b`` onto ``a`` (centroids matched, orthogonal Procrustes)."""
    a0, b0 = a - a.mean(axis=0), b - b.mean(axis=0)
    u, _, vt = np.linalg.svd(b0.T @ a0)
    return float(np.linalg.norm(b0 @ (u @ vt) - a0, axis=1).max())


def _build_order(measured: np.ndarray, q: int):
    """A first (q+1)-clique of measured pairs, then each next point (lowest index first) with
    its first q measured neighbours among the placed points."""
    n = len(measured)
    clique = next(c for c in itertools.combinations(range(n), q + 1)
                  if all(measured[i, k] for i, k in itertools.combinations(c, 2)))
    order, parents = list(clique), {}
    while len(order) < n:
        j = next(j for j in range(n) if j not in order
                 and sum(measured[i, j] for i in order) >= q)
        parents[j] = [i for i in order if measured[i, j]][:q]
        order.append(j)
    return list(clique), order, parents


def branch_realizations(lower: np.ndarray, upper: np.ndarray, measured: np.ndarray, q: int,
                        *, merge: float) -> list[np.ndarray]:
    """Configurations meeting every measured range, one per cluster: trilateration from the
    range midpoints over both sides of every placement, each partial configuration pulled into
    the ranges among its placed points (:func:`pull_inside`), a branch kept only when it gets
    inside, branches that end within ``merge`` of each other (:func:`aligned_gap`) kept once."""
    mid = 0.5 * (lower + upper)
    clique, order, parents = _build_order(measured, q)
    n = len(measured)
    x0 = np.zeros((n, q))
    x0[clique] = _classical_mds(mid[np.ix_(clique, clique)], q)
    live, placed = [x0], list(clique)
    for j in order[q + 1:]:
        now = placed + [j]
        sub = np.ix_(now, now)
        grown: list[np.ndarray] = []
        for x in live:
            for c in _two_sides(x[parents[j]], mid[j, parents[j]]):
                y = x.copy()
                y[j] = c
                z = pull_inside(y[now], lower[sub], upper[sub], measured[sub])
                if z is None:
                    continue
                y[now] = z
                if not any(aligned_gap(y[now], g[now]) < merge for g in grown):
                    grown.append(y)
        live, placed = grown, now
    return live
