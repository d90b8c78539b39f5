"""The Krawczyk contractor (bounds/newton.py) never loses the truth, and it does contract.

Random exact and interval problems in 2-D and 3-D, boxes around the truth, near-singular poses
(points almost on the line or plane of the gauge), with known truth: the gauge-fixed truth lies
in the coordinate box, and its squared distances in every box the contractor returns.
"""

from __future__ import annotations

import numpy as np
import pytest

from locsolve.bounds.newton import coordinate_box, krawczyk


def _gauge(X, gauge):
    """The truth moved into the contractor's gauge: a at 0, b on +x, c (2-D: y > 0; 3-D: in
    the xy-plane, y > 0), d at z > 0 (a reference that is None leaves that sign free)."""
    a, b = gauge[0], gauge[1]
    Y = X - X[a]
    q = X.shape[1]
    e1 = Y[b] / np.linalg.norm(Y[b])
    if q == 2:
        R = np.array([e1, [-e1[1], e1[0]]])
        Z = Y @ R.T
        c = gauge[2]
        if c is not None and Z[c, 1] < 0:
            Z[:, 1] *= -1
        return Z, c is None
    c = gauge[2]
    v = Y[c] - (Y[c] @ e1) * e1
    e2 = v / np.linalg.norm(v)
    e3 = np.cross(e1, e2)
    Z = Y @ np.array([e1, e2, e3]).T
    d = gauge[3]
    if d is not None and Z[d, 2] < 0:
        Z[:, 2] *= -1
    return Z, d is None


def _box(rng, X, *, spread, exact=True, degenerate=False):
    s = ((X[:, None] - X[None]) ** 2).sum(-1)
    scale = s.max()
    n = len(X)
    w_lo = rng.random((n, n)) * spread * scale
    w_hi = rng.random((n, n)) * spread * scale
    w_lo, w_hi = np.triu(w_lo, 1) + np.triu(w_lo, 1).T, np.triu(w_hi, 1) + np.triu(w_hi, 1).T
    if exact:  # every pair exact (measured) but three, which are loose (unknown, narrowed)
        iu = np.transpose(np.triu_indices(n, 1))
        loose = np.zeros((n, n), dtype=bool)
        for i, k in iu[rng.choice(len(iu), size=3, replace=False)]:
            loose[i, k] = loose[k, i] = True
        w_lo, w_hi = np.where(loose, w_lo, 0.0), np.where(loose, w_hi, 0.0)
    lo = np.maximum(s - w_lo, 0.0) / scale
    hi = (s + w_hi) / scale
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    return lo, hi, s / scale, X / np.sqrt(scale)


def _points(rng, n, q, degenerate):
    X = rng.random((n, q))
    if degenerate:  # a point almost on the line (2-D) or plane (3-D) of three others
        t = rng.random(q)
        X[-1] = X[0] + (X[1] - X[0]) * t[0] + (0 if q == 2 else (X[2] - X[0]) * t[1])
        X[-1] += rng.normal(size=q) * 1e-6
    return X


@pytest.mark.parametrize("q", [2, 3])
@pytest.mark.parametrize("degenerate", [False, True])
@pytest.mark.parametrize("exact", [True, False])
def test_the_truth_survives_every_krawczyk_step(q, degenerate, exact):
    rng = np.random.default_rng(100 * q + 10 * degenerate + exact)
    contracted = 0
    for trial in range(60):
        n = int(rng.integers(q + 2, 9))
        X = _points(rng, n, q, degenerate)
        spread = float(10 ** rng.uniform(-7, -2))
        lo, hi, s, Xs = _box(rng, X, spread=spread, exact=exact)
        box = coordinate_box(lo, hi, q)
        if box is not None:
            Xlo, Xhi, free, gauge = box
            Z, _ = _gauge(Xs, gauge)
            tol = 1e-9
            assert (Xlo - tol <= Z).all() and (Z <= Xhi + tol).all(), (trial, gauge)
            assert not free[gauge[0]].any() and not free[gauge[1], 1:].any()
        step = krawczyk(lo, hi, q)
        if step is None:
            continue
        assert not step.empty, trial
        eps = 1e-12 * (1 + s)
        assert (step.lower - eps <= s).all() and (s <= step.upper + eps).all(), trial
        if (step.upper - step.lower).max() < 0.5 * (hi - lo).max():
            contracted += 1
    # not vacuous: near an exact truth the contractor does shrink boxes
    assert contracted >= (20 if exact else 0)


def test_krawczyk_is_quadratic_near_a_regular_solution():
    rng = np.random.default_rng(7)
    X = rng.random((6, 3))
    lo, hi, _s, _ = _box(rng, X, spread=1e-4, exact=True)
    step = krawczyk(lo, hi, 3, iterations=6)
    assert step is not None and not step.empty and step.inside
    assert (step.upper - step.lower).max() < 1e-9 < (hi - lo).max()


def test_an_empty_box_can_be_proved_empty():
    rng = np.random.default_rng(3)
    X = rng.random((5, 2))
    lo, hi, s, _ = _box(rng, X, spread=1e-6, exact=False)
    # push one exact pair away from any configuration near the others
    lo[0, 1] = lo[1, 0] = hi[0, 1] = hi[1, 0] = s[0, 1] * 1.2
    step = krawczyk(lo, hi, 2)
    assert step is not None and step.empty


def test_the_real_times_interval_product_covers_the_rounding_of_its_own_radius():
    """|M| r computed in floating point can fall short of the exact |M| r by about L u
    relative (here 64 ones, then thousands of u that each round away): the radius must cover
    that as well as the rounding of the midpoint (checked in exact rationals)."""
    from fractions import Fraction

    from locsolve.bounds.interval import abs_mul, mul_real_interval
    from locsolve.numerics import U

    n = 4000
    r = np.full(n, U)
    r[:64] = 1.0
    exact = sum(Fraction(float(x)) for x in r)
    for M, c in ((np.ones((2, n)), np.zeros(n)), (np.ones((1, n)), np.zeros((n, 3)))):
        rr = r if c.ndim == 1 else np.tile(r[:, None], (1, 3))
        mid, rad = mul_real_interval(M, c, rr)
        assert (mid == 0).all()
        assert all(Fraction(float(v)) >= exact for v in np.ravel(rad))
    assert Fraction(float(abs_mul(np.ones((1, n)), r)[0])) >= exact
    # the midpoint's own rounding: 1 + u + u + ... rounds to 1, the exact sum does not
    rng = np.random.default_rng(7)
    M = rng.normal(size=(3, 500))
    c = rng.normal(size=500) * 2.0 ** rng.integers(-30, 30, size=500)
    mid, rad = mul_real_interval(M, c, np.zeros(500))
    for i in range(3):
        e = sum(Fraction(float(a)) * Fraction(float(b)) for a, b in zip(M[i], c))
        assert abs(Fraction(float(mid[i])) - e) <= Fraction(float(rad[i]))
