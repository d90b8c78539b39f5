"""Interval arithmetic on numpy arrays, rounded outward: the one home of it.

Three forms, each sound: ``(lo, hi)`` pairs widened by a relative ``REL`` plus an absolute
``atol`` (the projection and smoothing bounds); ``(lo, hi)`` pairs with every operation rounded
one ulp outward (``iv_*``: the certificates and the uncertainty enclosure); and
midpoint-radius products with Higham's bounds on the rounding of a dot product
(:func:`mid_rad`, :func:`mul_real_interval`, :func:`abs_mul`: the Krawczyk steps).  Floating-point
error can never cut off a true endpoint (docs/method.md, "Soundness").
"""

from __future__ import annotations

import numpy as np

from locsolve.numerics import REL, SLACK, TINY, U


def widen(lo, hi, atol=0.0):
    """Widen [lo, hi] outward by REL relative plus ``atol``."""
    return lo - (REL * np.abs(lo) + atol), hi + (REL * np.abs(hi) + atol)


def sqrt_iv(lo, hi):
    """Interval square root of a non-negative interval (negative parts clipped to 0)."""
    return np.sqrt(np.maximum(lo, 0.0)), np.sqrt(np.maximum(hi, 0.0))


def square_iv(lo, hi):
    """Exact range of x**2 for x in [lo, hi]."""
    a, b = lo * lo, hi * hi
    sq_hi = np.maximum(a, b)
    sq_lo = np.where((lo <= 0.0) & (hi >= 0.0), 0.0, np.minimum(a, b))
    return sq_lo, sq_hi


def hull_of_intersections(lo, hi, alo, ahi, blo, bhi):
    """HULL([lo,hi] & [alo,ahi], [lo,hi] & [blo,bhi]); HULL(x, empty) = x.

    Returns (lo, hi, empty) where ``empty`` marks entries where both intersections are empty.
    """
    l1, h1 = np.maximum(lo, alo), np.minimum(hi, ahi)
    l2, h2 = np.maximum(lo, blo), np.minimum(hi, bhi)
    e1, e2 = l1 > h1, l2 > h2
    out_lo = np.where(e1, l2, np.where(e2, l1, np.minimum(l1, l2)))
    out_hi = np.where(e1, h2, np.where(e2, h1, np.maximum(h1, h2)))
    return out_lo, out_hi, e1 & e2


def signed_sqrt_hull(lo, hi, rlo, rhi):
    """Intersect [lo, hi] with +-sqrt([rlo, rhi]) and take the hull of the two parts.

    Used where |x| = sqrt(r) is known (eq. 20 of Porta et al. 2016 and its relatives).
    Returns (lo, hi, empty).
    """
    wlo, whi = sqrt_iv(rlo, rhi)
    empty_r = rhi < 0.0
    out_lo, out_hi, empty = hull_of_intersections(lo, hi, wlo, whi, -whi, -wlo)
    return out_lo, out_hi, empty | empty_r


def fallback_hull(lo, hi, exact, loose):
    """HULL of the intersections with the ``exact`` candidates ``(alo, ahi, blo, bhi)``, or,
    where those miss, with the ``loose`` ones (the same candidates widened by a rounding slack).

    A box is called empty only when even the loose candidates miss: exact data (collinear
    points, zero-width ranges) touches at a single value, and rounding must not turn that touch
    into emptiness, while the exact candidates keep the reduction tight elsewhere.
    This is the one home of that exact/loose emptiness rule.  Returns (lo, hi, empty).
    """
    nl, nh, e0 = hull_of_intersections(lo, hi, *exact)
    sl, sh, e = hull_of_intersections(lo, hi, *loose)
    use = e0 & ~e
    return np.where(use, sl, nl), np.where(use, sh, nh), e


def slack_hull(lo, hi, alo, ahi, blo, bhi, slack=SLACK):
    """:func:`fallback_hull` with the loose candidates widened by ``slack``."""
    return fallback_hull(lo, hi, (alo, ahi, blo, bhi),
                         (alo - slack, ahi + slack, blo - slack, bhi + slack))


def slack_sqrt_hull(lo, hi, rlo, rhi, slack=SLACK):
    """:func:`signed_sqrt_hull` with :func:`fallback_hull`'s emptiness rule; the loose
    candidates also slack the square root's argument (sqrt turns a rounding error eps near 0
    into sqrt(eps))."""
    wlo, whi = sqrt_iv(rlo, rhi)
    wlo_s = np.sqrt(np.maximum(rlo - slack, 0.0)) - slack
    whi_s = np.sqrt(np.maximum(rhi + slack, 0.0)) + slack
    whi = np.where(rhi < 0.0, -np.inf, whi)  # no exact candidate at all
    out_lo, out_hi, empty = fallback_hull(lo, hi, (wlo, whi, -whi, -wlo),
                                          (wlo_s, whi_s, -whi_s, -wlo_s))
    return out_lo, out_hi, empty | (rhi < -slack)


# --- (lo, hi) pairs, each operation rounded one ulp outward -----------------------------------

def down(x):
    """The next float toward -inf: a lower bound rounded outward."""
    return np.nextafter(x, -np.inf)


def up(x):
    """The next float toward +inf: an upper bound rounded outward."""
    return np.nextafter(x, np.inf)


def iv_add(a, b):
    return down(a[0] + b[0]), up(a[1] + b[1])


def iv_sub(a, b):
    return down(a[0] - b[1]), up(a[1] - b[0])


def iv_mul(a, b):
    p = np.stack([a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1]])
    return down(p.min(axis=0)), up(p.max(axis=0))


def iv_sqr(a):
    lo2, hi2 = a[0] * a[0], a[1] * a[1]
    hi = up(np.maximum(lo2, hi2))
    lo = np.where((a[0] <= 0.0) & (a[1] >= 0.0), 0.0,
                  np.maximum(down(np.minimum(lo2, hi2)), 0.0))
    return lo, hi


def iv_sqdist(Xlo, Xhi, iu, ju):
    """Enclosure of the squared distances of pairs (iu, ju) over the coordinate box.

    Every axis at once (``Xlo[iu]`` is (pairs, q)), then the axes' squares added in order,
    each sum rounded outward: per element the operations of one axis at a time.  ``Xlo``
    may also be a flat vector with ``iu``, ``ju`` (pairs, q) indices into it."""
    dlo, dhi = iv_sub((Xlo[iu], Xhi[iu]), (Xlo[ju], Xhi[ju]))
    slo, shi = iv_sqr((dlo, dhi))
    lo, hi = slo[..., 0], shi[..., 0]
    for k in range(1, slo.shape[-1]):
        lo, hi = down(lo + slo[..., k]), up(hi + shi[..., k])
    return np.maximum(lo, 0.0), hi  # a sum of squares: never below 0


def iv_angle_terms(Xlo, Xhi, points):
    """For angles (at, a, b) (``points`` (k, 3)) over the coordinate box: enclosures of
    ``N = u . v`` and ``M = |u| |v|`` with ``u = x_a - x_at``, ``v = x_b - x_at``, so that
    ``cos theta = N / M`` (each (lo, hi) of (k,) arrays)."""
    p, a, b = np.asarray(points, dtype=np.intp).reshape(-1, 3).T
    return iv_angle_boxes((Xlo[p], Xhi[p]), (Xlo[a], Xhi[a]), (Xlo[b], Xhi[b]))


def iv_angle_boxes(P, A, B):
    """:func:`iv_angle_terms` for boxes given as ``(lo, hi)`` arrays (..., q) of the point at
    which each angle is taken (P) and the two others (A, B), broadcast together."""
    N = Su = Sv = None
    for k in range(P[0].shape[-1]):
        p_k = (P[0][..., k], P[1][..., k])
        u = iv_sub((A[0][..., k], A[1][..., k]), p_k)
        v = iv_sub((B[0][..., k], B[1][..., k]), p_k)
        terms = (iv_mul(u, v), iv_sqr(u), iv_sqr(v))
        if N is None:
            N, Su, Sv = terms
        else:
            N, Su, Sv = iv_add(N, terms[0]), iv_add(Su, terms[1]), iv_add(Sv, terms[2])
    assert N is not None and Su is not None and Sv is not None  # dimension >= 1
    P = iv_mul(Su, Sv)
    M = np.maximum(down(np.sqrt(np.maximum(P[0], 0.0))), 0.0), up(np.sqrt(np.maximum(P[1], 0.0)))
    return N, M


def angles_hold(N, M, c_lo, c_hi):
    """(k,) True where every configuration of the box has ``cos theta = N / M`` within
    ``[c_lo, c_hi]`` (and ``M > 0``: the angle is defined)."""
    return ((M[0] > 0.0) & (N[0] >= iv_mul((c_lo, c_lo), M)[1])
            & (N[1] <= iv_mul((c_hi, c_hi), M)[0]))


def angles_possible(N, M, c_lo, c_hi):
    """(k,) False where no configuration of the box has ``c_lo M <= N <= c_hi M``: the box
    misses the angle (where M may be 0 every N is possible)."""
    return (N[1] >= iv_mul((c_lo, c_lo), M)[0]) & (N[0] <= iv_mul((c_hi, c_hi), M)[1])


def iv_det(cols):
    """Enclosure of det [c_1 ... c_q] for a list of q columns, each a list of q (lo, hi)
    entries (Laplace expansion along the first column; q <= 3)."""
    q = len(cols)
    if q == 1:
        return cols[0][0]
    total = None
    for r in range(q):
        minor = [[col[i] for i in range(q) if i != r] for col in cols[1:]]
        term = iv_mul(cols[0][r], iv_det(minor))
        if r % 2:
            term = (-term[1], -term[0])
        total = term if total is None else iv_add(total, term)
    return total


# --- midpoint-radius products (Rump 1999; Higham 2002, Sec. 3.1) ------------------------------

def mid_rad(lo, hi):
    """Midpoint and a radius that covers [lo, hi] despite rounding."""
    c = 0.5 * (lo + hi)
    r = np.maximum(hi - c, c - lo)
    return c, r * (1.0 + 4.0 * U) + TINY


def mul_real_interval(M, bc, br, dot=np.matmul):
    """Real ``M`` times the midpoint-radius interval ``bc ± br`` (vector or matrix): a midpoint
    and a radius that covers the exact product and the rounding of both (``dot``: the
    products, ``@`` or one with its sums in a fixed order: the bound holds for any order).

    With ``L`` the inner dimension and ``gamma_L = L u / (1 - L u)`` (Higham 2002, Sec. 3.1):
    ``|fl(M bc) - M bc| <= gamma_L |M| |bc|`` and each computed product of non-negative
    factors is at least ``(1 - gamma_L)`` times the exact one, so ``(|M| br + g |M| |bc|)
    (1 + g)`` with ``g = 2 (L + 3) u`` bounds the radius despite the rounding of ``|M| br``
    itself (which a factor of a few u alone does not cover for L in the hundreds); plus one
    underflow per product term.  ``1 + g`` is exact (g an even multiple of u)."""
    L = M.shape[-1]
    g = 2.0 * (L + 3) * U
    A = np.abs(M)
    return dot(M, bc), (dot(A, br) + g * dot(A, np.abs(bc))) * (1.0 + g) + (L + 1) * TINY


def abs_mul(A, b, dot=np.matmul):
    """An upper bound of the exact ``A @ b`` for non-negative ``A`` and ``b`` (``dot`` as
    :func:`mul_real_interval`'s)."""
    L = A.shape[-1]
    g = 2.0 * (L + 3) * U
    return dot(A, b) * (1.0 + g) + (L + 1) * TINY
