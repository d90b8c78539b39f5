"""Floating-point tolerances of the interval steps and the embedding, in one place.

The solver works in internal units where the largest measured squared distance is 1, so the
absolute constants below are relative to the problem's scale.  Each one widens a bound
outward or decides emptiness; none may ever cut off a true configuration (docs/method.md,
"Soundness").
"""

from __future__ import annotations

import numpy as np

#: unit roundoff of float64 (half the machine epsilon): the u of Higham 2002's error bounds
U = float(np.finfo(float).eps / 2)
#: the smallest positive normal float64: one underflow per product term in rounding bounds
TINY = float(np.finfo(float).tiny)
#: Levenberg damping of normal equations N, relative to their mean diagonal (trace / size):
#: small enough to leave a well-posed step alone, large enough for a rank-deficient gauge
DAMPING = 1e-9

#: relative outward widening of every computed bound: about 4500 ulps (u = 2^-53) of float64
REL = 1e-12
#: absolute outward widening of every computed bound (internal units): covers results near 0,
#: where a relative widening vanishes
ATOL = 1e-13
#: rounding relative to the operands where a difference can cancel (x^2 - t^2, s - dt^2): a
#: few ulps of the largest operand, since the error is that of the operands, not the result's
OPERAND_REL = 4e-16
#: rounding slack for emptiness decisions (internal units): exact data touches at a single
#: value, and rounding must not turn that touch into emptiness
SLACK = 1e-9
#: an axis shorter than this (internal units) is not projected along: t_i would be unbounded
MIN_AXIS = 1e-7
#: smoothing squares distances back with this many REL per point (n additions per bound), plus
#: this absolute amount
SQUARE_ABS = 1e-15
#: merging solution boxes: they touch within max(merge_slack x tolerance, this)
MERGE_FLOOR = 1e-9
#: an orientation determinant this small (relative to scale^q) is "on the face": sign 0
ORIENTATION_RTOL = 1e-9
#: Gauss-Newton refinement of an embedding stops when a step is this small relative to X
REFINE_STEP_RTOL = 1e-15
#: a configuration counts as infinitesimally rigid when the smallest of its ``required_rank``
#: singular values is at least this fraction of the largest (below it the first-order widths
#: of the local solution test are meaningless)
RANK_RTOL = 1e-8


def crossed(lo, hi, slack=SLACK):
    """Where ``lo`` exceeds ``hi`` by more than the rounding slack: a range that is empty,
    not merely rounded (one rule for every emptiness test of the interval steps; the
    exact/loose candidates rule built on it is :func:`locsolve.bounds.interval.fallback_hull`)."""
    return lo > hi + slack


def median(x) -> float:
    """``np.median`` of a 1-D array, bit for bit (the middle of the sorted values, or the
    mean of the two middle ones, ``(a + b) / 2`` as numpy's mean of two makes it), without
    its overhead (tens of microseconds a call: a small problem's finish asks for several);
    NaN where ``x`` holds one, as numpy."""
    s = np.sort(np.asarray(x, dtype=np.float64).ravel())
    n = s.size
    if n == 0 or np.isnan(s[-1]):
        return float("nan")
    m = n // 2
    return float(s[m]) if n % 2 else float((s[m - 1] + s[m]) / 2.0)
