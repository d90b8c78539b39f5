"""The flip structure of a measurement graph: clusters that can be reflected through a cut.

A set H of ``dimension`` points whose removal disconnects the measured graph is a *hinge*:
every measured pair runs inside one side or to H, so reflecting one side (the ``points`` of a
:class:`Flip`) through the hyperplane of H (a point in 1-D, a line in 2-D, a plane in 3-D)
keeps every measured distance.  A point of exactly ``dimension`` measured neighbours is the
simplest case (its neighbours are the hinge).  Each such twin meets every measured range, so
it is a solution of its own unless orientation signs forbid it or a path inside the ranges
joins the two (the points would have to cross the hyperplane).  These are the usual reasons a
generically rigid network is not globally rigid (Connelly 2005; Jackson and Jordan 2005).

Pure Python over adjacency lists: for every set R of ``dimension - 1`` points, the cut
vertices of the graph without R (Hopcroft and Tarjan, iterative) complete R to a hinge.  In
3-D that is every pair R up to :data:`ALL_PAIRS_UP_TO` points; above, only pairs within two
hops of each other (a hinge none of whose pairs share a neighbour is then not named: the
search still keeps its twins apart wherever its boxes do, only no flip is reported for it).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np

#: in 3-D, every pair of points seeds the hinge search up to this many points (above, the
#: pairs within two hops: C(n, 2) cut-vertex searches cost about 1 s at 80 points)
ALL_PAIRS_UP_TO = 60
#: points of each side of a flip tried for its pin (:func:`pins`), nearest the hinge first
CANDIDATES = 16


@dataclass(frozen=True)
class Flip:
    """One side of a hinge, reflected through it: ``points`` move, ``hinge`` stays."""

    points: tuple[int, ...]
    hinge: tuple[int, ...]

    def describe(self, labels) -> str:
        """``P16 flips through the plane of P1, P2, P27`` (labels of the points)."""
        where = {1: "the point", 2: "the line of", 3: "the plane of"}.get(
            len(self.hinge), "the hyperplane of")
        moving = ", ".join(labels[i] for i in self.points[:6])
        if len(self.points) > 6:
            moving += f" ... ({len(self.points)} points)"
        verb = "flips" if len(self.points) == 1 else "flip"
        return f"{moving} {verb} through {where} {', '.join(labels[i] for i in self.hinge)}"


def _neighbours(measured: np.ndarray) -> list[list[int]]:
    return [np.flatnonzero(row).tolist() for row in np.asarray(measured, dtype=bool)]


def cut_vertices(adj: list[list[int]], removed: set[int]) -> set[int]:
    """The cut vertices of the graph ``adj`` without the points ``removed``: the points whose
    removal disconnects their connected component (Hopcroft-Tarjan low points, iterative)."""
    n = len(adj)
    depth = [-1] * n
    low = [0] * n
    out: set[int] = set()
    for root in range(n):
        if root in removed or depth[root] >= 0:
            continue
        depth[root] = 0
        children = 0
        stack = [(root, -1, iter(adj[root]))]
        while stack:
            v, parent, it = stack[-1]
            advanced = False
            for w in it:
                if w in removed or w == parent:
                    continue
                if depth[w] < 0:
                    depth[w] = low[w] = depth[v] + 1
                    stack.append((w, v, iter(adj[w])))
                    advanced = True
                    break
                low[v] = min(low[v], depth[w])
            if advanced:
                continue
            stack.pop()
            if parent < 0:
                continue
            low[parent] = min(low[parent], low[v])
            if parent == root:
                children += 1
            elif low[v] >= depth[parent]:
                out.add(parent)
        if children > 1:
            out.add(root)
        low[root] = 0
    return out


def _sides(adj: list[list[int]], hinge: tuple[int, ...]) -> list[list[int]]:
    """The connected components of the graph without ``hinge``."""
    n = len(adj)
    cut = set(hinge)
    seen = [False] * n
    comps = []
    for s in range(n):
        if seen[s] or s in cut:
            continue
        seen[s] = True
        comp, todo = [s], [s]
        while todo:
            v = todo.pop()
            for w in adj[v]:
                if not seen[w] and w not in cut:
                    seen[w] = True
                    comp.append(w)
                    todo.append(w)
        comps.append(sorted(comp))
    return comps


def hinges(measured: np.ndarray, dimension: int) -> list[tuple[int, ...]]:
    """Every set of ``dimension`` points whose removal disconnects the measured graph (of a
    connected graph of more than ``dimension + 1`` points), sorted."""
    adj = _neighbours(measured)
    n = len(adj)
    q = dimension
    if q < 1 or n <= q + 1:
        return []
    if q == 1:
        seeds: list[tuple[int, ...]] = [()]
    elif q == 2:
        seeds = [(v,) for v in range(n)]
    else:
        near = np.asarray(measured, dtype=bool)
        m = near.astype(np.float32)
        two = near | ((m @ m) > 0) | (n <= ALL_PAIRS_UP_TO)
        seeds = [tuple(int(x) for x in c) for c in combinations(range(n), q - 1)
                 if all(two[a, b] for a, b in combinations(c, 2))]
    found: set[tuple[int, ...]] = set()
    for seed, cuts in zip(seeds, cut_table(adj, seeds)):
        for v in cuts:
            found.add(tuple(sorted(seed + (v,))))
    return sorted(found)


def _compiled():
    """The compiled :func:`cut_table` (``_cuts.c``), or None where it was not built."""
    try:
        from locsolve import _cuts
    except ImportError:
        return None
    return _cuts


def cut_table(adj: list[list[int]], seeds, *, compiled: bool = True) -> list[list[int]]:
    """For each set of points in ``seeds``, the cut vertices of the graph ``adj`` without them
    (:func:`cut_vertices` of each, sorted): in C where ``_cuts.c`` was built (3-D asks for one
    search per pair of points, seconds of Python at 100 points), else in Python."""
    kernel = _compiled() if compiled else None
    if kernel is None or not seeds:
        return [sorted(cut_vertices(adj, set(seed))) for seed in seeds]
    n = len(adj)
    indptr = np.zeros(n + 1, dtype=np.int64)
    indptr[1:] = np.cumsum([len(a) for a in adj])
    indices = np.array([w for a in adj for w in a], dtype=np.int64)
    table = np.array(seeds, dtype=np.int64).reshape(len(seeds), -1)
    out = np.zeros((len(seeds), n), dtype=np.uint8)
    kernel.cut_table(indptr, indices, np.ascontiguousarray(table), out)
    return [np.flatnonzero(row).tolist() for row in out]


def find_flips(measured: np.ndarray, dimension: int, orientations=(),
               triangles=()) -> list[Flip]:
    """The flips of the measured graph: for each hinge (:func:`hinges`), each side but the
    largest (ties: the one holding the lowest point stays), as the points that move.  A flip
    is left out when an orientation sign (``face``, ``apexes``, ``sign`` != 0) involves points
    of both the moving side and the rest: the reflection changes such a sign, so the twin is
    not a solution (a sign among points of one side and the hinge only is kept by it).  Also
    when it turns some of the ``triangles`` (signed angles' triangles of decided orientation,
    (at, b, c) rows) but not all: a triangle among the moving side and the hinge turns the
    other way, one on the rest's side does not, and the twin turns them differently than
    any configuration of the data (turning all of them is the mirror image)."""
    adj = _neighbours(measured)
    out: list[Flip] = []
    for hinge in hinges(measured, dimension):
        # sides attached to the hinge (another component of a disconnected graph moves anyway)
        sides = [s for s in _sides(adj, hinge) if any(w in hinge for v in s for w in adj[v])]
        if len(sides) < 2:
            continue
        keep = max(range(len(sides)), key=lambda k: (len(sides[k]), -sides[k][0]))
        for k, side in enumerate(sides):
            if k == keep:
                continue
            moving = set(side)
            # each hinge point measured to both the moving side and the rest: otherwise a
            # smaller cut does the work, a flex rather than a flip (not rigid)
            if not all(any(w in moving for w in adj[h]) and
                       any(w not in moving and w not in hinge for w in adj[h]) for h in hinge):
                continue
            if any(_crosses(o, moving, set(hinge)) for o in orientations
                   if getattr(o, "sign", 0) != 0):
                continue
            turned = {bool(set(map(int, t)) & moving) for t in triangles}
            if len(turned) > 1:
                continue
            out.append(Flip(points=tuple(side), hinge=hinge))
    return out


def _crosses(o, moving: set[int], hinge: set[int]) -> bool:
    pts = set(o.face) | set(o.apexes)
    rest = pts - hinge
    return bool(rest & moving) and bool(rest - moving)


def flip_simplices(f: Flip, measured: np.ndarray, per_side: int = 3
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Two (k, dimension + 1) arrays of simplices that tell the flip's twins apart: first
    those of the moving side (the reflection reverses their orientation), then those of the
    rest (it keeps theirs).  Each side: the hinge with one of its points, those with most
    measured neighbours in the hinge first, and measured cliques of ``dimension + 1`` of its
    points and the hinge's (all their ranges narrow), nearest the hinge first; up to
    ``per_side`` of each kind.  Where one of each side cannot flatten the twins are in
    different regions (distance space knows orientations only relative to each other)."""
    measured = np.asarray(measured, dtype=bool)
    h = list(f.hinge)
    moving = set(f.points)
    rest = set(range(len(measured))) - moving - set(h)
    return _side_simplices(measured, h, moving, per_side), _side_simplices(measured, h, rest,
                                                                           per_side)


def _side_simplices(measured: np.ndarray, hinge: list[int], side: set[int], per_side: int
                    ) -> np.ndarray:
    q1 = len(hinge) + 1
    near = [int(x) for x in np.flatnonzero(measured[hinge].any(axis=0)) if x in side]
    near.sort(key=lambda x: (-int(measured[x, hinge].sum()), x))
    rows = [hinge + [x] for x in near[:per_side]]
    # cliques of the side and the hinge, grown from the side's points nearest the hinge
    allowed = side | set(hinge)
    found: set[tuple[int, ...]] = set()
    for x in near + sorted(side - set(near)):
        if len(found) >= per_side:
            break
        nb = [y for y in np.flatnonzero(measured[x]) if y in allowed]
        for c in combinations(nb, q1 - 1):
            if all(measured[a, b] for a, b in combinations(c, 2)):
                found.add(tuple(sorted((x,) + tuple(int(y) for y in c))))
                break
    rows.extend(list(c) for c in sorted(found)[:per_side])
    return np.array(rows, dtype=np.intp).reshape(-1, q1)


def simplices(flips: list[Flip], measured: np.ndarray, per_side: int = 3) -> np.ndarray:
    """(k, dimension + 1): the simplices of :func:`flip_simplices` of every flip, stacked."""
    if not flips:
        return np.zeros((0, 0), dtype=np.intp)
    return np.concatenate([a for f in flips for a in flip_simplices(f, measured, per_side)])


@dataclass(frozen=True)
class Pin:
    """An orientation sign that holds one flip (``flip``, an index into the flips) on one
    side: ``moving`` (a point of the flip's side) and ``rest`` (a point of the other side)
    on the same side of the hyperplane of ``hinge``.  Its flip's reflection moves ``moving``
    alone of the pin's points, so it turns the pin over; every other pinned flip moves all
    of the pin's points or none (:func:`pins`), so it keeps it."""

    flip: int
    hinge: tuple[int, ...]
    moving: int
    rest: int

    @property
    def points(self) -> tuple[int, ...]:
        """The hinge, then the moving point and the rest point (a row of the pin test)."""
        return self.hinge + (self.moving, self.rest)


def height(s: np.ndarray, hinge, v: int) -> float:
    """The distance of point ``v`` from the hyperplane of ``hinge``, from squared distances
    ``s`` (a Gram matrix about the hinge's first point; 0 where they do not span it)."""
    pts = list(hinge[1:]) + [v]
    o = hinge[0]
    G = 0.5 * (s[o, pts][:, None] + s[o, pts][None, :] - s[np.ix_(pts, pts)])
    base = float(np.linalg.det(G[:-1, :-1])) if len(pts) > 1 else 1.0
    if base <= 0.0:
        return 0.0
    return float(np.sqrt(max(float(np.linalg.det(G)) / base, 0.0)))


def pins(flips: list[Flip], measured: np.ndarray, s: np.ndarray | None = None
         ) -> tuple[Pin, ...] | None:
    """One :class:`Pin` per flip such that no other flip's reflection moves some of a pin's
    points but not all (each pin's points lie in one flip's moving side and hinge, or in its
    rest and hinge), or None where some flip has no such pin (flips that move one another's
    hinges).  Then each configuration of the data turns into exactly one that keeps every
    pin by reflecting the flips whose pins it breaks, in any fixed order: the configurations
    are those that keep the pins and their 2^k flip twins.

    Of the candidates, first the points measured to most of the hinge, then (``s``: squared
    distances, estimates) the farthest from its hyperplane: a pin whose apexes are far off
    it is decided by a wide box (a point nearly on the hinge's line decides nothing)."""
    measured = np.asarray(measured, dtype=bool)
    n = len(measured)
    out = []
    for k, f in enumerate(flips):
        hinge = set(f.hinge)
        moving = set(f.points)
        others = [(set(g.points), set(g.hinge)) for j, g in enumerate(flips) if j != k]
        if not _fits(hinge, others):
            return None
        near = [[v for v in _ranked(side, f.hinge, measured, s) if _fits(hinge | {v}, others)]
                [:CANDIDATES] for side in (moving, set(range(n)) - moving - hinge)]
        pin = next((Pin(k, f.hinge, m, r) for m in near[0] for r in near[1]
                    if _fits(hinge | {m, r}, others)), None)
        if pin is None:
            return None
        out.append(pin)
    return tuple(out)


def _fits(points: set[int], others: list[tuple[set[int], set[int]]]) -> bool:
    """Whether each flip of ``others`` ((moving, hinge) sets) moves all of ``points`` or none:
    they lie in its moving side and hinge, or off its moving side."""
    return all(points <= m | h or not points & m for m, h in others)


def _ranked(side: set[int], hinge: tuple[int, ...], measured: np.ndarray,
            s: np.ndarray | None) -> list[int]:
    """``side``'s points, those measured to most of the hinge first, then the farthest
    from its hyperplane (by the squared distances ``s``, where given)."""
    def key(v: int) -> tuple:
        far = 0.0 if s is None else -height(s, hinge, v)
        return (-int(measured[v, list(hinge)].sum()), far, v)

    return sorted(side, key=key)
