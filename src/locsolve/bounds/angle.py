"""The angle contractor: an angle at P between A and B reduces the box of squared distances.

With ``a = s_PA``, ``b = s_PB``, ``s = s_AB`` and ``c = cos theta`` in ``[c_lo, c_hi]`` (the
angle's range, :func:`locsolve.angles.cos_table`), the law of cosines

    s = a + b - 2 c sqrt(a b)

holds for every configuration (for a = 0 or b = 0 whatever c is).  :func:`revise` narrows the
three ranges of each angle, HC4-revise style (Benhamou et al. 1999), every operation rounded
outward (``bounds.interval``):

* forward, ``s`` within the range of the right side over the box.  With ``x = sqrt a``,
  ``y = sqrt b`` it is ``x^2 + y^2 - 2 c x y``, decreasing in ``c`` (x, y >= 0) and convex in
  ``(x, y)`` for ``|c| <= 1``: the largest value is at ``c_lo`` and a corner, the smallest at
  ``c_hi`` on the box's boundary (the only stationary point is the origin): on the edge
  ``x = x0`` it is ``x0^2 (1 - c^2) + dist(c x0, [y0, y1])^2``, and alike on the others;
* backward, ``x`` a root of ``x^2 - 2 c y x + (y^2 - s) = 0``, so ``x in c y +- sqrt(s - b
  (1 - c^2))`` over the box's ``c, y, s`` (the hull of both branches within the box), and
  ``y`` alike from the narrowed ``x`` and ``s``.

Each step keeps every configuration of the box, so the result is sound; the signs of signed
2-D angles reach the search as orientation signs instead (:func:`locsolve.angles.orientations`).
"""

from __future__ import annotations

import numpy as np

from locsolve.bounds.contractors import Step
from locsolve.bounds.interval import (
    down,
    hull_of_intersections,
    iv_det,
    iv_mul,
    iv_sqr,
    iv_sub,
    up,
)
from locsolve.bounds.newton import coordinate_box
from locsolve.numerics import REL, SLACK


def _sqrt(lo, hi):
    """Interval square root, rounded outward (negative parts clipped)."""
    return (np.maximum(down(np.sqrt(np.maximum(lo, 0.0))), 0.0),
            up(np.sqrt(np.maximum(hi, 0.0))))


def _law_hi(a, b, c):
    """An upper bound of ``a + b - 2 c sqrt(a b)`` at the point (a, b, c)."""
    root = iv_mul(_sqrt(a, a), _sqrt(b, b))
    twice = iv_mul((2.0 * c, 2.0 * c), root)
    return up(up(a + b) - twice[0])


def _edge_min(x0, ylo, yhi, c, kk):
    """A lower bound of ``min over y in [ylo, yhi] of x0^2 + y^2 - 2 c x0 y`` (c >= 0, x0 given
    as its square ``x0``): ``x0^2 (1 - c^2) + dist(c x0, [ylo, yhi])^2``."""
    r = _sqrt(x0, x0)
    cx_lo, cx_hi = down(c * r[0]), up(c * r[1])
    dist = np.maximum(np.maximum(down(ylo - cx_hi), down(cx_lo - yhi)), 0.0)
    return down(down(x0 * kk) + down(dist * dist))


def _forward(A, B, S, C):
    """``s`` within the range of the law's right side over the box (see the module)."""
    c_lo, c_hi = C
    f_hi = np.maximum(np.maximum(_law_hi(A[0], B[0], c_lo), _law_hi(A[0], B[1], c_lo)),
                      np.maximum(_law_hi(A[1], B[0], c_lo), _law_hi(A[1], B[1], c_lo)))
    # c_hi <= 0: the right side increases in x and y, its least value at the lower corner
    corner = iv_sub((down(A[0] + B[0]), up(A[0] + B[0])),
                    iv_mul((2.0 * c_hi, 2.0 * c_hi),
                           iv_mul(_sqrt(A[0], A[0]), _sqrt(B[0], B[0]))))[0]
    cp = np.maximum(c_hi, 0.0)
    kk = np.maximum(down(1.0 - up(cp * cp)), 0.0)
    Y, X = _sqrt(*B), _sqrt(*A)
    edges = np.minimum(np.minimum(_edge_min(A[0], Y[0], Y[1], cp, kk),
                                  _edge_min(A[1], Y[0], Y[1], cp, kk)),
                       np.minimum(_edge_min(B[0], X[0], X[1], cp, kk),
                                  _edge_min(B[1], X[0], X[1], cp, kk)))
    f_lo = np.maximum(np.where(c_hi <= 0.0, corner, edges), 0.0)
    return np.maximum(S[0], f_lo), np.minimum(S[1], f_hi)


def _backward(A, B, S, C):
    """``a`` narrowed to the squares of ``x in c y +- sqrt(s - b (1 - c^2))`` (see the module);
    returns ``(lo, hi, empty)``."""
    Y = _sqrt(*B)
    cy = iv_mul(C, Y)
    c2 = iv_sqr(C)
    k = (np.maximum(down(1.0 - c2[1]), 0.0), up(1.0 - c2[0]))
    d = iv_sub(S, iv_mul(B, k))
    r = _sqrt(*d)
    minus = (down(cy[0] - r[1]), up(cy[1] - r[0]))
    plus = (down(cy[0] + r[0]), up(cy[1] + r[1]))
    X = _sqrt(*A)
    lo, hi, empty = hull_of_intersections(X[0], X[1], *minus, *plus)
    lo = np.maximum(lo, 0.0)
    empty = empty | (d[1] < 0.0)
    a_lo = np.maximum(A[0], down(lo * lo))
    a_hi = np.minimum(A[1], up(hi * hi))
    return a_lo, a_hi, empty | (a_lo > a_hi)


def revise(a, b, s, c):
    """One HC4-revise of k angles: ``a, b, s, c`` are ``(lo, hi)`` pairs of (k,) arrays (the
    squared distances P-A, P-B, A-B and the cosine); returns the narrowed ``a, b, s`` and a
    (k,) mask of the angles no configuration of the box meets."""
    with np.errstate(invalid="ignore", over="ignore"):
        s_lo, s_hi = _forward(a, b, s, c)
        empty = s_lo > s_hi
        s2 = (s_lo, np.maximum(s_hi, s_lo))
        a_lo, a_hi, ea = _backward(a, b, s2, c)
        a2 = (a_lo, np.maximum(a_hi, a_lo))
        b_lo, b_hi, eb = _backward(b, a2, s2, c)
        b2 = (b_lo, np.maximum(b_hi, b_lo))
    return a2, b2, s2, empty | ea | eb


class Turns:
    """The triangles whose orientation signed angles decide (``points`` (k, 3): at, b, c;
    ``signs`` (k,): +1 counterclockwise) as a test of a 2-D box: the box is empty where its
    gauge-fixed coordinates (``bounds.newton.coordinate_box``, which encloses a representative
    of every configuration of the box) turn one triangle as its sign says and another the
    other way, outward-rounded.  Every configuration of the data turns them all as the signs
    say, its mirror image all the other way; orientation signs carry only the pairs of
    triangles that share an edge, this any two.  The box itself is never narrowed."""

    name = "turn"

    def __init__(self, points: np.ndarray, signs: np.ndarray):
        self.points = np.asarray(points, dtype=np.intp).reshape(-1, 3)
        self.signs = np.asarray(signs, dtype=np.intp)

    def __call__(self, lower: np.ndarray, upper: np.ndarray) -> Step:
        box = coordinate_box(lower, upper, 2)
        if box is None:
            return Step(lower, upper, False, applied=False)
        Xlo, Xhi = box[0], box[1]
        p, b, c = self.points.T
        cols = [[iv_sub((Xlo[v, r], Xhi[v, r]), (Xlo[p, r], Xhi[p, r])) for r in range(2)]
                for v in (b, c)]
        lo, hi = iv_det(cols)
        turn = np.where(lo > 0, 1, np.where(hi < 0, -1, 0)) * self.signs
        return Step(lower, upper, bool((turn == 1).any() and (turn == -1).any()))


def _loose(iv, slack: float):
    """``iv`` widened by ``slack`` absolute and REL relative (squared distances stay >= 0)."""
    return (np.maximum(iv[0] - (slack + REL * np.abs(iv[0])), 0.0),
            iv[1] + (slack + REL * np.abs(iv[1])))


class Angles:
    """The angles of a problem (``points`` (k, 3): at, between[0], between[1]; ``c_lo``,
    ``c_hi``: their cosines' intervals) as a contractor: one :func:`revise` of every angle from
    the box given, each pair kept at the intersection of what its angles allow (Jacobi).

    A box is called empty only when even the box loosened by ``numerics.SLACK`` (and the
    cosines by as much) misses an angle: exact data (collinear points, zero-width ranges)
    touches at a single value, and a rounding of the data must not turn that touch into
    emptiness (the rule of ``bounds.interval.fallback_hull``); where only the exact box
    misses, the box is returned as it was."""

    name = "angle"

    def __init__(self, points: np.ndarray, c_lo: np.ndarray, c_hi: np.ndarray):
        self.points = np.asarray(points, dtype=np.intp).reshape(-1, 3)
        self.c = (np.asarray(c_lo, dtype=np.float64), np.asarray(c_hi, dtype=np.float64))

    def __call__(self, lower: np.ndarray, upper: np.ndarray) -> Step:
        p, i, k = self.points.T
        pairs = ((p, i), (p, k), (i, k))
        a0, b0, s0 = ((lower[u, v], upper[u, v]) for u, v in pairs)
        a, b, s, empty = revise(a0, b0, s0, self.c)
        lo, hi = lower.copy(), upper.copy()
        if not empty.any():
            for (u, v), new in zip(pairs, (a, b, s)):
                for x, y in ((u, v), (v, u)):
                    np.maximum.at(lo, (x, y), new[0])
                    np.minimum.at(hi, (x, y), new[1])
            if not (lo > hi).any():
                return Step(lo, hi, False)
        # the exact box misses an angle: empty only if the loosened one does too
        c = (np.maximum(self.c[0] - SLACK, -1.0), np.minimum(self.c[1] + SLACK, 1.0))
        loose = revise(_loose(a0, SLACK), _loose(b0, SLACK), _loose(s0, SLACK), c)[3]
        return Step(lower, upper, bool(loose.any()))
