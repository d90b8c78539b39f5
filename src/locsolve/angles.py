"""Angles: wrapping, bearings turned into frame-free angles, and what the solver reads of them.

An angle at P between the directions to A and B relates three squared distances (the law of
cosines, ``s_AB = s_PA + s_PB - 2 sqrt(s_PA s_PB) cos theta``): the solver works with the
interval of ``cos theta`` (:func:`cos_table`).  A signed 2-D angle also gives the orientation
of the triangle (P, A, B) where its range keeps clear of 0 and pi; two triangles of known
orientation that share an edge give an orientation sign of Porta et al. 2016 (face: the edge,
apexes: the other two corners), which is what the distance-space search can use
(:func:`orientations`).  numpy and the standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from locsolve.problem import OPPOSITE, SAME, Angle, Orientation, Problem

#: an angle's range is widened by this much (radians: the rounding of a conversion from
#: degrees or of a difference of bearings, a few ulps of 2 pi) and its cosine's interval by
#: COS_SLACK (numpy's cos is within an ulp or so)
ANGLE_SLACK, COS_SLACK = 1e-13, 4e-16


def wrap(angle):
    """Angles wrapped to [-pi, pi): the ``proj`` of eq. 1 of Piovan et al. 2013.

    By ``mod`` rather than ``arctan2(sin, cos)``, which rounds through the trigonometric
    functions and may return pi itself.
    """
    return np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi


def from_bearings(problem: Problem) -> tuple[Angle, ...]:
    """Every pair of bearings taken at one point, as the signed angle between them (the frame's
    unknown heading cancels): from bearing ``b1`` to ``b2`` the angle ``b2 - b1``, within the
    sum of their reaches (``sigma_factor`` sigmas each: each bearing's error is within its own
    reach, so their difference is within the sum), exact where neither has a sigma.  Pairs
    already given as an angle at that point are left to that angle."""
    by_point: dict[int, list] = {}
    for b in problem.bearings:
        by_point.setdefault(b.pair[0], []).append(b)
    given = {(a.at, frozenset(a.between)) for a in problem.angles}
    k = problem.sigma_factor
    out = []
    for at, seen in by_point.items():
        for i, b1 in enumerate(seen):
            for b2 in seen[i + 1:]:
                if (at, frozenset((b1.pair[1], b2.pair[1]))) in given:
                    continue
                theta = float(wrap(b2.angle - b1.angle))
                reach = k * ((b1.sigma or 0.0) + (b2.sigma or 0.0))
                reach = min(reach, math.pi)
                sigma = None
                if b1.sigma is not None or b2.sigma is not None:
                    sigma = math.hypot(b1.sigma or 0.0, b2.sigma or 0.0)
                out.append(Angle(at=at, between=(b1.pair[1], b2.pair[1]), lower=theta - reach,
                                 upper=theta + reach, signed=True, sigma=sigma))
    return tuple(out)


def all_angles(problem: Problem) -> tuple[Angle, ...]:
    """The problem's angles and those its bearings give (:func:`from_bearings`)."""
    return tuple(problem.angles) + from_bearings(problem)


def triples(angles: Sequence[Angle]) -> np.ndarray:
    """(k, 3) int array of (at, between[0], between[1]) of each angle that says something (its
    unsigned range not all of [0, pi]): the rows the angles add to the rigidity test
    (``graph.rigidity(..., angles=triples(all_angles(problem)))``, as the search's setup does;
    an angle that allows every value constrains nothing, so it must not count as a row)."""
    said = [a for a in angles if unsigned(a) != (0.0, math.pi)]
    return np.array([(a.at, *a.between) for a in said], dtype=np.intp).reshape(-1, 3)


def unsigned(angle: Angle) -> tuple[float, float]:
    """The range of the unsigned angle (in [0, pi]) that ``angle`` allows: a signed range
    folded by ``|wrap(theta)|``."""
    if not angle.signed:
        return float(angle.lower), float(angle.upper)
    lo, hi = float(angle.lower), float(angle.upper)
    if hi - lo >= 2 * math.pi:
        return 0.0, math.pi
    # |wrap| is piecewise linear with kinks at multiples of pi: its extremes over [lo, hi]
    # are at the ends and at the multiples of pi inside
    values = [abs(_fold(lo)), abs(_fold(hi))]
    for m in range(math.ceil(lo / math.pi), math.floor(hi / math.pi) + 1):
        values.append(0.0 if m % 2 == 0 else math.pi)
    return max(0.0, min(values)), min(math.pi, max(values))


def _fold(x: float) -> float:
    """x in [-pi, pi] as it is (exact), else wrapped (its rounding is covered by
    :data:`ANGLE_SLACK` where the solver reads it)."""
    return x if -math.pi <= x <= math.pi else float(wrap(x))


def sign(angle: Angle) -> int:
    """+1 or -1 where a signed angle's range decides the orientation of the triangle
    (at, between[0], between[1]) (counterclockwise: +1), else 0."""
    if not angle.signed:
        return 0
    # decided on the range the solver reads (widened by ANGLE_SLACK): a range that clears 0
    # or pi only by a rounding (two exact bearings half a turn apart, in degrees) decides none
    lo, hi = float(angle.lower) - ANGLE_SLACK, float(angle.upper) + ANGLE_SLACK
    m = math.floor(lo / math.pi)
    if not (m * math.pi < lo and hi < (m + 1) * math.pi):
        return 0  # the range touches or crosses a multiple of pi
    return 1 if m % 2 == 0 else -1


def triangles(angles: Sequence[Angle]) -> tuple[np.ndarray, np.ndarray] | None:
    """``(points (k, 3), sign (k,))``: the triangles (at, between[0], between[1]) whose
    orientation the signed angles decide (:func:`sign`), and that orientation (+1:
    counterclockwise); None where none is decided.  Every configuration of the problem turns
    them all so, or (without anchors to fix the handedness) its mirror image does."""
    decided = [(a, sign(a)) for a in angles]
    decided = [(a, s) for a, s in decided if s]
    if not decided:
        return None
    pts = np.array([(a.at, *a.between) for a, _ in decided], dtype=np.intp).reshape(-1, 3)
    return pts, np.array([s for _, s in decided], dtype=np.intp)


def cos_table(angles: Sequence[Angle]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(points, c_lo, c_hi)``: (k, 3) int array of (at, between[0], between[1]) and the
    interval of each angle's cosine, the range widened by :data:`ANGLE_SLACK` and the cosine
    by :data:`COS_SLACK` (cos is decreasing on [0, pi])."""
    pts = np.array([(a.at, *a.between) for a in angles], dtype=np.intp).reshape(-1, 3)
    ranges = np.array([unsigned(a) for a in angles], dtype=np.float64).reshape(-1, 2)
    lo = np.maximum(ranges[:, 0] - ANGLE_SLACK, 0.0)
    hi = np.minimum(ranges[:, 1] + ANGLE_SLACK, math.pi)
    c_lo = np.where(hi >= math.pi, -1.0, np.maximum(np.cos(hi) - COS_SLACK, -1.0))
    c_hi = np.where(lo <= 0.0, 1.0, np.minimum(np.cos(lo) + COS_SLACK, 1.0))
    return pts, c_lo, c_hi


def _anchor_triangles(problem: Problem, edges: set[frozenset[int]]) -> list[tuple]:
    """``(triangle, sign)`` for anchor triangles on the given edges whose orientation no
    position within the anchors' reach (``sigma_factor`` sigmas) can change: for each edge of
    two anchors, the other anchor farthest from its line."""
    if problem.dimension != 2 or len(problem.anchors) < 3:
        return []
    reach = {i: problem.sigma_factor * problem.anchor_sigma.get(i, 0.0) for i in problem.anchors}
    out = []
    for edge in edges:
        u, v = sorted(edge)
        if u not in problem.anchors or v not in problem.anchors:
            continue
        pu, pv = problem.anchors[u], problem.anchors[v]
        base = float(np.linalg.norm(pv - pu))
        if base == 0.0:
            continue
        best = None
        for w, pw in problem.anchors.items():
            if w in (u, v):
                continue
            cross = float((pv - pu)[0] * (pw - pu)[1] - (pv - pu)[1] * (pw - pu)[0])
            height = abs(cross) / base
            far = max(float(np.linalg.norm(pw - pu)), float(np.linalg.norm(pw - pv)))
            # moving u and v by their reaches moves the line by at most this much at w
            slack = (reach[u] + reach[v]) * (1.0 + far / base) + reach[w]
            margin = height - 2.0 * slack - 1e-9 * (base + far)
            if margin > 0 and (best is None or margin > best[0]):
                best = (margin, w, 1 if cross > 0 else -1)
        if best is not None:
            out.append(((u, v, best[1]), best[2]))
    return out


def orientations(problem: Problem, angles: Sequence[Angle] | None = None
                 ) -> tuple[Orientation, ...]:
    """The orientation signs that the signed angles imply (2-D): every two triangles of known
    orientation sharing an edge ``(u, v)`` (those of the signed angles whose sign is decided,
    :func:`sign`, and anchor triangles on their edges that the anchors' reach cannot turn) put
    their third corners on the same side of the line uv or on opposite sides.  Each edge's
    triangles are compared with its first, so k triangles on an edge give k - 1 signs."""
    if problem.dimension != 2:
        return ()
    angles = all_angles(problem) if angles is None else angles
    known: list[tuple[tuple[int, int, int], int]] = []
    for ang in angles:
        s = sign(ang)
        if s:
            known.append(((ang.at, ang.between[0], ang.between[1]), s))
    if not known:
        return ()
    edges = {frozenset(e) for tri, _ in known
             for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[0], tri[2]))}
    known += _anchor_triangles(problem, edges)
    by_edge: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for (a, b, c), s in known:
        for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
            # orient(u, v, w) = orient(a, b, c) for the cyclic order; the edge kept sorted
            key, side = ((u, v), s) if u < v else ((v, u), -s)
            by_edge.setdefault(key, []).append((w, side))
    out: dict[tuple, Orientation] = {}
    for (u, v), apexes in by_edge.items():
        w0, s0 = apexes[0]
        for w, s in apexes[1:]:
            if w == w0:
                continue
            four = (u, v, min(w0, w), max(w0, w))
            if four not in out:
                out[four] = Orientation(face=(u, v), apexes=(w0, w),
                                       sign=SAME if s == s0 else OPPOSITE)
    return tuple(out.values())
