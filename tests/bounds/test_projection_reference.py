"""project / backproject (locsolve.bounds.projection) against their plain-loop references
(tests/reference.py), and their soundness around true configurations.

Boxes are drawn around random configurations of m points (m = 3..8: the sizes a 2-D problem
projects once and a 3-D problem twice) in 1-3 dimensions, with random widening, and in
degenerate shapes: every range exact (zero width), all points on a line, some unknown pairs
([0, 16]), two points closer than MIN_AXIS (an axis too short to use) or just above it.
Every draw is seeded.

Tolerance of the comparisons: ``rtol = atol = 1e-14``.  The loops evaluate the same formulas
with the same IEEE double operations in mostly the same order, so they differ from the kernels
only where the order of a rounded operation differs (a few ulps of operands that are O(1) here,
the kernels' internal units: about 1e-15); the tolerance must stay below the smallest widening
that a missed or doubled rounding step would leave (ATOL = 1e-13 absolute, REL = 1e-12
relative), or the comparison could not see one.  Measured over these draws: at most 4.4e-16;
setting any one of ATOL, REL, OPERAND_REL or SLACK to 0 in the reference fails the comparison.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from locsolve.bounds.projection import MIN_AXIS, axes_of, backproject, project
from reference import backproject_loop, project_loop

RTOL = ATOL = 1e-14
KINDS = ["interval", "exact", "collinear", "unknown", "short", "near-short"]
MODES = ["monotone", "interval"]
SIZES = [3, 4, 5, 6, 8]


def configuration(rng, m, kind):
    q = int(rng.integers(1, 4)) if kind != "collinear" else int(rng.integers(2, 4))
    X = rng.uniform(-1.0, 1.0, (m, q))
    if kind == "collinear":
        X = X[:1] + rng.uniform(-1.0, 1.0, (m, 1)) * rng.normal(size=(1, q))
    elif kind in ("short", "near-short"):
        i, k = rng.choice(m, 2, replace=False)
        direction = rng.normal(size=q)
        gap = 0.3 * MIN_AXIS if kind == "short" else 3.0 * MIN_AXIS
        X[k] = X[i] + gap * direction / np.linalg.norm(direction)
    return X


def squared(X):
    d = X[:, None, :] - X[None, :, :]
    return np.einsum("ijk,ijk->ij", d, d)


def box_around(rng, X, kind):
    """Ranges around the true squared distances of X (symmetric, zero diagonal)."""
    m = len(X)
    s = squared(X)
    width = 0.0 if kind in ("exact", "collinear") else rng.choice([1e-3, 0.05, 0.3])
    w = width * (1.0 + s) * rng.random((m, m))
    lo = np.maximum(s - w * rng.random((m, m)), 0.0)
    hi = s + w * rng.random((m, m))
    if kind == "unknown":
        unk = rng.random((m, m)) < 0.3
        lo, hi = np.where(unk, 0.0, lo), np.where(unk, 16.0, hi)
    lo, hi = np.triu(lo, 1), np.triu(hi, 1)
    return lo + lo.T, hi + hi.T


def draw(seed, m, kind, B=4):
    """B boxes of m points, each around its own configuration: (X (B, m, q) list, lo, hi)."""
    rng = np.random.default_rng(seed)
    Xs, los, his = [], [], []
    for _ in range(B):
        X = configuration(rng, m, kind)
        lo, hi = box_around(rng, X, kind)
        Xs.append(X)
        los.append(lo)
        his.append(hi)
    sel = None
    if rng.random() < 0.4:  # a subset of the axes, as a sweep over a large network takes
        A = len(axes_of(m)[0])
        sel = np.sort(rng.choice(A, int(rng.integers(1, A + 1)), replace=False))
    return Xs, np.array(los), np.array(his), sel


def truth_of_projection(X, sel=None):
    """For each axis (a, b) of X: D, t_i, the child's squared distances (point 0 = a = b),
    computed from the coordinates (nan where a and b coincide)."""
    m = len(X)
    a_, b_, others = axes_of(m)
    rows = range(len(a_)) if sel is None else sel
    D, T, C = [], [], []
    for r in rows:
        a, b, o = a_[r], b_[r], others[r]
        v = X[b] - X[a]
        d = float(np.linalg.norm(v))
        u = v / d if d > 0 else np.full_like(v, np.nan)
        t = (X[o] - X[a]) @ u
        P = np.vstack([X[a], X[o]])
        P = P - np.outer((P - X[a]) @ u, u)
        D.append(d)
        T.append(t)
        C.append(squared(P))
    return np.array(D), np.array(T), np.array(C)


def shrink_towards(lo, hi, target, rng):
    """Random sub-ranges of [lo, hi] that still hold ``target`` (clipped into the range),
    symmetric with a zero diagonal: what a sound reduction of the children could return."""
    n = lo.shape[-1]
    target = np.clip(np.nan_to_num(target, nan=0.0), lo, hi)
    u, v = rng.random(lo.shape), rng.random(lo.shape)
    u = np.where(rng.random(lo.shape) < 0.2, 1.0, u)  # some collapse onto the target
    up = np.triu_indices(n, 1)
    nlo, nhi = np.zeros_like(lo), np.zeros_like(hi)
    nlo[..., up[0], up[1]] = (lo + u * (target - lo))[..., up[0], up[1]]
    nhi[..., up[0], up[1]] = (hi - v * (hi - target))[..., up[0], up[1]]
    return nlo + np.swapaxes(nlo, -1, -2), nhi + np.swapaxes(nhi, -1, -2)


def close(got, want, what):
    np.testing.assert_allclose(got, want, rtol=RTOL, atol=ATOL, err_msg=what)


CASES = [(m, kind) for m in SIZES for kind in KINDS]


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("m,kind", CASES)
def test_project_matches_loop(m, kind, mode):
    for rep in range(3):
        _, lo, hi, sel = draw(100 * m + 10 * KINDS.index(kind) + rep, m, kind)
        c_lo, c_hi, info = project(lo, hi, mode=mode, sel=sel)
        r_lo, r_hi, ref = project_loop(lo, hi, mode=mode, sel=sel)
        np.testing.assert_array_equal(info.valid, ref.valid)
        np.testing.assert_array_equal(info.empty, ref.empty)
        close(c_lo, r_lo, "child lower")
        close(c_hi, r_hi, "child upper")
        for name in ("D", "T", "delta"):
            for got, want in zip(getattr(info, name), getattr(ref, name)):
                close(got, want, name)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("m,kind", CASES)
def test_backproject_matches_loop(m, kind, mode):
    for rep in range(3):
        seed = 5000 + 100 * m + 10 * KINDS.index(kind) + rep
        Xs, lo, hi, sel = draw(seed, m, kind)
        rng = np.random.default_rng(seed)
        c_lo, c_hi, info = project(lo, hi, mode=mode, sel=sel)
        if rep < 2:  # reduced children that still hold the truth
            target = np.concatenate([truth_of_projection(X, sel)[2] for X in Xs])
        else:  # arbitrary sub-ranges: many become empty
            target = c_lo + rng.random(c_lo.shape) * (c_hi - c_lo)
            target = np.triu(target, 1) + np.swapaxes(np.triu(target, 1), -1, -2)
        n_lo, n_hi = shrink_towards(c_lo, c_hi, target, rng)
        n_empty = rng.random(len(n_lo)) < 0.05
        got_lo, got_hi, got_empty = backproject(lo, hi, info, n_lo, n_hi, n_empty)
        ref_lo, ref_hi, ref_empty = backproject_loop(lo, hi, info, n_lo, n_hi, n_empty)
        np.testing.assert_array_equal(got_empty, ref_empty)
        keep = ~got_empty  # the bounds of an empty box mean nothing
        close(got_lo[keep], ref_lo[keep], "lower")
        close(got_hi[keep], ref_hi[keep], "upper")


def inside(value, lo, hi, tol=1e-9):
    """value in [lo, hi] up to ``tol`` relative (the truth is computed in floating point)."""
    slack = tol * (1.0 + np.abs(value))
    return bool(np.all(lo <= value + slack) and np.all(value <= hi + slack))


SOUND_KINDS = ["interval", "exact", "collinear", "unknown", "short", "near-short"]


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("kind", SOUND_KINDS)
def test_truth_stays_inside_projection_and_back_projection(kind, mode):
    """Around a true configuration: D, t_i, t_i - t_j and the projected squared distances
    lie in what ``project`` returns for every usable axis (none is declared empty), and after
    reducing the children to any sub-ranges that still hold the projected truth,
    ``backproject`` keeps the true squared distances and does not declare the box empty.
    The monotone children lie inside the interval-arithmetic ones (the ablation)."""
    for m in SIZES:
        seed = 9000 + 100 * m + SOUND_KINDS.index(kind)
        Xs, lo, hi, sel = draw(seed, m, kind)
        rng = np.random.default_rng(seed)
        c_lo, c_hi, info = project(lo, hi, mode=mode, sel=sel)
        A = info.valid.shape[1]
        truths = [truth_of_projection(X, sel) for X in Xs]
        for box, (D, T, C) in enumerate(truths):
            use = info.valid[box]
            assert not info.empty[box][use].any(), (m, box)
            assert inside(D[use], info.D[0][box][use], info.D[1][box][use])
            assert inside(T[use], info.T[0][box][use], info.T[1][box][use])
            dT = T[:, :, None] - T[:, None, :]
            assert inside(dT[use], info.delta[0][box][use], info.delta[1][box][use])
            rows = slice(box * A, (box + 1) * A)
            assert inside(C[use], c_lo[rows][use], c_hi[rows][use]), (m, box)
        if mode == "monotone":
            i_lo, i_hi, _ = project(lo, hi, mode="interval", sel=sel)
            assert np.all(i_lo <= c_lo + 1e-12) and np.all(c_hi <= i_hi + 1e-12)
        target = np.concatenate([C for _, _, C in truths])
        n_lo, n_hi = shrink_towards(c_lo, c_hi, target, rng)
        b_lo, b_hi, b_empty = backproject(lo, hi, info, n_lo, n_hi, np.zeros(len(n_lo), bool))
        assert not b_empty.any(), m
        for box, X in enumerate(Xs):
            assert inside(squared(X), b_lo[box], b_hi[box]), (m, box)
        assert np.all(b_lo >= lo) and np.all(b_hi <= hi)  # a reduction, never a widening


def exact_misses(s, mode):
    """Exact data ``s``: by how much each usable axis's children miss the exact values of
    h_i^2 = s_ai - (s_ai + s_ab - s_bi)^2 / (4 s_ab) (eq. 8) and
    s'_ij = s_ij - (s_ai - s_bi - s_aj + s_bj)^2 / (4 s_ab), computed in rational arithmetic
    from the very floats of the box; returns [(d_ab, largest miss)].  A negative exact value
    (the floats are not quite realizable) counts as 0: the children clip at 0."""
    c_lo, c_hi, info = project(s[None], s[None], mode=mode)
    a_, b_, others = axes_of(len(s))
    S = [[Fraction(v) for v in row] for row in s.tolist()]
    out = []
    for ax, (a, b, o) in enumerate(zip(a_, b_, others)):
        if not info.valid[0, ax]:
            continue
        worst = Fraction(0)
        for p, i in enumerate(o):
            for r, j in enumerate(o):
                if p == r:
                    n = S[a][i] + S[a][b] - S[b][i]
                    value, row, col = S[a][i] - n * n / (4 * S[a][b]), 0, p + 1
                else:
                    n = S[a][i] - S[b][i] - S[a][j] + S[b][j]
                    value, row, col = S[i][j] - n * n / (4 * S[a][b]), p + 1, r + 1
                lo, hi = Fraction(c_lo[ax, row, col]), Fraction(c_hi[ax, row, col])
                worst = max(worst, lo - max(value, Fraction(0)), value - hi)
        out.append((math.sqrt(s[a, b]), float(worst)))
    return out


def exact_boxes(seed, gap):
    """Exact data of 5 random points, points 0 and 1 at distance ``gap`` (None: at random)."""
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1.0, 1.0, (5, int(rng.integers(1, 4))))
    if gap is not None:
        v = rng.normal(size=X.shape[1])
        X[1] = X[0] + gap * v / np.linalg.norm(v)
    return squared(X)


@pytest.mark.parametrize("mode", MODES)
def test_children_hold_the_exact_values_of_exact_data(mode):
    """Outward rounding, checked in exact arithmetic: for axes of length >= 0.01 (internal
    units) the children hold the exact eq. 8 and s'_ij of the box's own floats."""
    checked = 0
    for seed in range(60):
        for D, miss in exact_misses(exact_boxes(seed, [None, 0.01, 0.1][seed % 3]), mode):
            if D >= 0.01:
                assert miss <= 0, (seed, D, miss)
                checked += 1
    assert checked >= 400  # the draw really has that many long axes


@pytest.mark.parametrize("mode", MODES)
def test_children_hold_the_exact_values_on_short_axes(mode):
    """As above for axes from 1e-6 to 1e-4 long (valid: above MIN_AXIS = 1e-7).  Before the
    rounding of h_i^2 and t_i - t_j carried the 1 / d_ab of their division, seed 1, gap 1e-6
    (monotone) missed its exact value by 3.5e-10."""
    misses = [(seed, gap, D, miss) for gap in (1e-6, 1e-5, 1e-4) for seed in range(10)
              for D, miss in exact_misses(exact_boxes(seed, gap), mode) if miss > 0]
    assert not misses, misses[:5]
