"""Exact arithmetic with square roots (certify/algebraic.py), checked against plain high-precision
decimal evaluation, and the planar witness it gives for irrational configurations of
over-determined exact data."""

from __future__ import annotations

from decimal import Decimal, getcontext
from fractions import Fraction

import numpy as np
import pytest

from locsolve.certify import NO, UNIQUE, certify
from locsolve.certify.algebraic import Tower, level
from locsolve.problem import Problem


def dec(T: Tower, x) -> Decimal:
    """x evaluated with 100 significant digits (the tower's structure, read plainly)."""
    getcontext().prec = 100
    if level(x) == 0:
        return Decimal(x.numerator) / Decimal(x.denominator)
    k, a, b = x
    return dec(T, a) + dec(T, b) * dec(T, T.g[k - 1]).sqrt()


def _tower():
    """Q(sqrt 2, sqrt 3, sqrt(1 + sqrt 2)): a nested root too."""
    T = Tower()
    r2 = T.sqrt(Fraction(2))
    _r3 = T.sqrt(Fraction(3))
    T.sqrt(T.add(Fraction(1), r2))
    assert len(T.g) == 3
    return T


def _random(T, rng, k):
    if k == 0:
        return Fraction(int(rng.integers(-50, 50)), int(rng.integers(1, 20)))
    return T._make(k, _random(T, rng, k - 1), _random(T, rng, k - 1))


def test_products_inverses_and_signs_agree_with_decimal_evaluation():
    T = _tower()
    rng = np.random.default_rng(1)
    tol = Decimal(10) ** -70
    for _ in range(200):
        x, y = _random(T, rng, int(rng.integers(0, 4))), _random(T, rng, int(rng.integers(0, 4)))
        vx, vy = dec(T, x), dec(T, y)
        assert abs(dec(T, T.mul(x, y)) - vx * vy) < tol
        assert abs(dec(T, T.add(x, y)) - (vx + vy)) < tol
        if abs(vx) > tol:
            assert abs(dec(T, T.inv(x)) * vx - 1) < tol
        want = 0 if abs(vx) < tol else (1 if vx > 0 else -1)
        assert T.sign(x) == want
        lo, hi = T.enclose(x)
        assert Decimal(lo.numerator) / lo.denominator <= vx + tol
        assert vx <= Decimal(hi.numerator) / hi.denominator + tol
        assert hi - lo < Fraction(1, 2 ** 100)
        # a square has its root found in the tower, and it squares back exactly
        sq = T.mul(x, x)
        r = T.root_in(sq)
        assert r is not None and T.equal(T.mul(r, r), sq) and T.sign(r) >= 0


def test_signs_of_numbers_very_close_to_zero_and_of_zero():
    T = _tower()
    r2, r3 = T.sqrt(Fraction(2)), T.sqrt(Fraction(3))
    assert len(T.g) == 3  # no new generators for roots already there
    # convergents of sqrt 2: 665857 - 470832 sqrt 2 is 7.5e-7 > 0, the next one below 0
    assert T.sign(T.sub(Fraction(665857), T.scale(r2, 470832))) == 1
    assert T.sign(T.sub(T.scale(r2, 1136689), Fraction(1607521))) == 1
    assert T.sign(T.sub(Fraction(1607521), T.scale(r2, 1136689))) == -1
    # (sqrt 2 + sqrt 3)^2 = 5 + 2 sqrt 6, and sqrt 6 = sqrt 2 sqrt 3 is found, not added
    s = T.add(r2, r3)
    r6 = T.sqrt(Fraction(6))
    assert len(T.g) == 3 and T.equal(r6, T.mul(r2, r3))
    assert T.equal(T.mul(s, s), T.add(Fraction(5), T.scale(r6, 2)))
    # denesting: sqrt(5 + 2 sqrt 6) = sqrt 2 + sqrt 3
    assert T.equal(T.sqrt(T.mul(s, s)), s) and len(T.g) == 3
    # a difference that cancels only in the last digits of a float evaluation
    assert T.sign(T.sub(T.mul(s, T.sub(r3, r2)), Fraction(1))) == 0


def _truth(nested: bool):
    """Two equilateral triangles on a common side (P3, P4 at heights +-sqrt 3 / 2) and a fifth
    point on the far side; ``nested``: P6 at (1/2, sqrt 7 / 2) from P1, P2, and P7 from P3 and
    P6, whose squared distance (10 - 2 sqrt 21) / 4 is irrational: a nested root."""
    getcontext().prec = 60
    h, h7 = Decimal(3).sqrt() / 2, Decimal(7).sqrt() / 2
    half = Decimal("0.5")
    pts = [(Decimal(0), Decimal(0)), (Decimal(1), Decimal(0)), (half, h), (half, -h),
           (Decimal(2), Decimal(0))]
    S = {(0, 1): 1, (0, 2): 1, (1, 2): 1, (0, 3): 1, (1, 3): 1, (2, 3): 3, (1, 4): 1, (3, 4): 3}
    if nested:
        pts.append((half, h7))
        L = (h7 - h) ** 2  # P3-P6, on the line x = 1/2
        pts.append((half + (1 - L / 4).sqrt(), (h + h7) / 2))
        S.update({(0, 5): 2, (1, 5): 2, (2, 6): 1, (5, 6): 1})
    return pts, S


def _rhombus_problem(extra: float = 0.0, nested: bool = False):
    """Every squared distance a float exactly, the coordinates irrational in every frame; all
    but one of the pairs would fix the configuration."""
    pts, S = _truth(nested)
    S[2, 3] = S[2, 3] + extra
    X = np.array([[float(a), float(b)] for a, b in pts])
    n = len(pts)
    measured = np.zeros((n, n), dtype=bool)
    lower, upper = np.zeros((n, n)), np.full((n, n), 36.0)
    np.fill_diagonal(upper, 0.0)
    for (i, j), v in S.items():
        measured[i, j] = measured[j, i] = True
        lower[i, j] = lower[j, i] = upper[i, j] = upper[j, i] = v
    p = Problem(tuple(f"P{i}" for i in range(n)), 2, lower, upper, measured, 6.0)
    s = ((X[:, None] - X[None]) ** 2).sum(-1)
    lo, hi = np.maximum(s - 1e-8, 0.0), s + 1e-8
    lo[measured], hi[measured] = lower[measured], upper[measured]
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    return p, lo, hi, X


@pytest.mark.parametrize("nested", [False, True])
def test_an_irrational_configuration_of_over_determined_exact_data_is_unique(nested):
    p, lo, hi, X = _rhombus_problem(nested=nested)
    c = certify(p, lo, hi, X + 1e-9)
    assert c.kind == UNIQUE, c.reason
    assert 0 < c.radius < 1e-14
    # every distance (measured or not) within 2 sqrt(2) radius of the exact one, in decimals
    truth, _ = _truth(nested)
    W = [[Decimal(float(v)) for v in row] for row in c.coordinates]
    slack = 2 * Decimal(2).sqrt() * Decimal(float(c.radius))
    for i in range(len(truth)):
        for j in range(i + 1, len(truth)):
            d_true = sum((a - b) ** 2 for a, b in zip(truth[i], truth[j]))
            d_got = sum((a - b) ** 2 for a, b in zip(W[i], W[j]))
            assert abs(d_got.sqrt() - d_true.sqrt()) <= slack, (i, j)


def test_an_inconsistent_irrational_configuration_is_not_unique():
    # 3 + 2^-40: far below the solver's slack, inconsistent with the rest exactly
    p, lo, hi, X = _rhombus_problem(extra=2.0 ** -40)
    c = certify(p, lo, hi, X)
    assert c.kind == NO and c.reason.startswith("at most one"), c.reason
    assert "square roots" in c.reason


# --- 3-D: the spatial witness --------------------------------------------------------------------


@pytest.mark.parametrize("n,seed", [(8, 1), (10, 2), (12, 3)])
def test_over_determined_exact_3d_networks_are_unique(n, seed):
    """Exact generated 3-D networks (truth on a grid: consistent data) with more measured
    pairs than 3 n - 6: every solution proved, and the reported coordinates meet every exact
    pair to within what their radius allows (plain float check)."""
    from locsolve.bnp import solve
    from locsolve.generate import network

    p = network(n, 3, radius=0.8, seed=seed)
    assert int(np.triu(p.measured, 1).sum()) > 3 * n - 6
    r = solve(p)
    assert r.status == "complete" and r.solutions
    for s in r.solutions:
        assert s.certified == UNIQUE, s.certified_reason
        X = s.coordinates
        i, k = np.nonzero(np.triu(p.measured, 1))
        d = np.sqrt(((X[i] - X[k]) ** 2).sum(axis=1))
        assert np.all(np.abs(d - np.sqrt(p.lower[i, k])) <= 4 * s.certified_radius + 1e-15)


def test_an_inconsistent_3d_network_is_not_unique():
    """A redundant exact value (its pair can go without losing rigidity, so the others fix
    it) off by 2^-40 of the scale: far below the solver's slack, so the box is found, but no
    configuration meets the data exactly and nothing is proved."""
    from locsolve.bnp import solve
    from locsolve.generate import network
    from locsolve.graph import rigidity

    p = network(8, 3, radius=0.8, seed=1)
    for i, k in np.argwhere(np.triu(p.measured, 1)):
        without = p.measured.copy()
        without[i, k] = without[k, i] = False
        if rigidity(without, 3).rigid:
            break
    else:
        raise AssertionError("no redundant pair")
    bad = p.lower[i, k] + 2.0 ** -40
    p.lower[i, k] = p.lower[k, i] = p.upper[i, k] = p.upper[k, i] = bad
    r = solve(p)
    assert r.solutions
    assert all(s.certified == NO and s.certified_reason.startswith("at most one")
               for s in r.solutions), [s.certified_reason for s in r.solutions]


def _witness_one_by_one(X, checks):
    """The reference of certify.exact._exact_witness: one dyadic grid at a time."""
    import math

    from locsolve.certify.checks import point_meets
    from locsolve.embed import squared_distances

    top = float(np.abs(X).max())
    if top == 0 or not np.isfinite(top):
        return None
    e_top = math.frexp(top)[1]
    exact = checks.lo == checks.hi
    for e in range(e_top, e_top - 54, -1):
        h = math.ldexp(1.0, e)
        W = np.round(X / h) * h
        s = squared_distances(W)[checks.iu, checks.ju]
        if (s != checks.lo)[exact].any():
            continue
        if point_meets(W, checks):
            return W
    return None


@pytest.mark.parametrize("seed", range(6))
def test_exact_witness_blocks_as_one_by_one(seed):
    # dyadic configurations (found at some grid), perturbed ones, irrational ones (none)
    from locsolve.certify.checks import Checks
    from locsolve.certify.exact import _exact_witness
    from locsolve.embed import squared_distances

    rng = np.random.default_rng(seed)
    n, q = 6, 2 + seed % 2
    for kind in ("dyadic", "near", "irrational"):
        if kind == "irrational":
            Y = rng.normal(size=(n, q))
        else:
            Y = rng.integers(-40, 40, size=(n, q)) * 2.0 ** int(rng.integers(-12, 4))
        iu, ju = np.triu_indices(n, 1)
        s = squared_distances(Y)[iu, ju]
        lo, hi = s.copy(), s.copy()
        wide = rng.random(len(s)) < 0.3  # some pairs ranges, the rest exact
        lo[wide], hi[wide] = 0.9 * s[wide], 1.1 * s[wide]
        X = Y + (rng.normal(size=Y.shape) * 1e-9 if kind == "near" else 0.0)
        checks = Checks(iu, ju, lo, hi, ())
        want, got = _witness_one_by_one(X, checks), _exact_witness(X, checks)
        assert (want is None) == (got is None)
        if want is not None:
            assert np.array_equal(want, got)
        if kind == "dyadic":
            assert got is not None  # the test can fail: a witness exists on some grid
