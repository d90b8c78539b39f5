"""Small interval helpers on numpy arrays (lo, hi pairs), rounded outward.

Rounding: every derived bound is widened by a relative ``REL`` plus an absolute ``atol`` so
that floating-point error can never cut off a true endpoint (method notes, "Soundness").
"""

from __future__ import annotations

import numpy as np

from locsolve.numerics import REL, SLACK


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
