"""Each point's uncertainty (locsolve/uncertainty.py; the sampled inner bound
locsolve/sampling.py): the enclosure holds every configuration of the box (randomized, 2-D and
3-D, with and without anchor sigma; without anchors in the gauge frame), the vectorized sweep
is the plain loop's, the sampled inner bound stays below the outer one, and the outer one is
tight enough to be read."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from locsolve.anchors import fold, reach
from locsolve.bounds.smoothing import smooth
from locsolve.embed import embed_box, squared_distances
from locsolve.estimate import best_estimate
from locsolve.generate import network
from locsolve.sampling import sampled_radius
from locsolve.uncertainty import (
    cell_sweep,
    enclosure,
    gauge_frame,
    gauge_radius,
    initial_boxes,
    neighbour_table,
    radius,
    sweep,
    sweep_numpy,
)


def dn(x):
    return math.nextafter(x, -math.inf)


def up(x):
    return math.nextafter(x, math.inf)


def plain_sweep(Xlo, Xhi, lower, upper):
    """The reference: one Jacobi sweep of HC4-revise, pair by pair and coordinate by
    coordinate in Python floats (each operation rounded outward by one ulp)."""
    n, q = Xlo.shape
    out_lo, out_hi = Xlo.copy(), Xhi.copy()
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            d_lo = [dn(Xlo[i, m] - Xhi[j, m]) for m in range(q)]
            d_hi = [up(Xhi[i, m] - Xlo[j, m]) for m in range(q)]
            s_lo, s_hi = [], []
            for m in range(q):
                a, b = d_lo[m], d_hi[m]
                near = a * a if a > 0 else b * b if b < 0 else 0.0
                s_lo.append(max(dn(near), 0.0))
                s_hi.append(up(max(a * a, b * b)))
            for k in range(q):
                rest_lo = rest_hi = 0.0
                for m in range(q):
                    if m != k:
                        rest_lo, rest_hi = dn(rest_lo + s_lo[m]), up(rest_hi + s_hi[m])
                lo_k = max(s_lo[k], dn(float(lower[i, j]) - rest_hi))
                hi_k = min(s_hi[k], up(float(upper[i, j]) - rest_lo))
                r_lo = max(dn(math.sqrt(max(lo_k, 0.0))), 0.0)
                r_hi = up(math.sqrt(max(hi_k, 0.0)))
                parts = [(max(d_lo[k], r_lo), min(d_hi[k], r_hi)),
                         (max(d_lo[k], -r_hi), min(d_hi[k], -r_lo))]
                parts = [p for p in parts if p[0] <= p[1]]
                if not parts or lo_k > hi_k:
                    parts = [(d_lo[k], d_hi[k])]
                lo = min(p[0] for p in parts)
                hi = max(p[1] for p in parts)
                out_lo[i, k] = max(out_lo[i, k], dn(Xlo[j, k] + lo))
                out_hi[i, k] = min(out_hi[i, k], up(Xhi[j, k] + hi))
    return out_lo, out_hi


def anchored(nodes, dim, radius_, *, seed, count=None, sigma=0.0, noise=0.01):
    """A network whose first ``count`` points are anchors: at their truth, or (``sigma``) at a
    survey of it within ``sigma_factor * sigma``."""
    p = network(nodes, dim, radius=radius_, noise_distance=noise, seed=seed)
    count = dim + 2 if count is None else count
    rng = np.random.default_rng(seed + 100)
    anchors = {}
    for i in range(count):
        off = rng.normal(size=dim)
        anchors[i] = p.truth[i] + (2.5 * sigma * rng.random()) * off / np.linalg.norm(off)
    anchor_sigma = {i: sigma for i in range(count)} if sigma else {}
    return fold(replace(p, anchors=anchors, anchor_sigma=anchor_sigma))


def fixed_of(p):
    return {i: (np.asarray(x, dtype=float), reach(p, i)) for i, x in p.anchors.items()}


def inside(Xlo, Xhi, X):
    return bool(((X >= Xlo) & (X <= Xhi)).all())


@pytest.mark.parametrize("q", [2, 3])
@pytest.mark.parametrize("sweep", [sweep_numpy, sweep])
def test_the_vectorized_sweep_is_the_plain_loop(q, sweep):
    rng = np.random.default_rng(q)
    for trial in range(4):
        n = 7
        X = rng.random((n, q))
        s = squared_distances(X)
        w = rng.random((n, n)) * 0.05
        w = w + w.T
        lower, upper = np.maximum(s - w, 0.0), s + w
        lower[rng.random((n, n)) < 0.3] = 0.0  # some pairs give nothing below
        lower = np.minimum(lower, lower.T)
        np.fill_diagonal(lower, 0.0)
        np.fill_diagonal(upper, 0.0)
        half = rng.random((n, q)) * (0.02 if trial < 2 else 0.5)
        Xlo, Xhi = X - half, X + rng.random((n, q)) * 0.3
        got = sweep(Xlo, Xhi, lower, upper)
        want = plain_sweep(Xlo, Xhi, lower, upper)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
        assert inside(*got, X)  # X meets every range: no sweep may cut it off
        assert (got[0] >= Xlo).all() and (got[1] <= Xhi).all()
    # in blocks of rows: the same
    import locsolve.uncertainty as u
    old = u.BLOCK
    try:
        u.BLOCK = 3 * q
        again = sweep_numpy(Xlo, Xhi, lower, upper)
    finally:
        u.BLOCK = old
    assert np.array_equal(again[0], got[0]) and np.array_equal(again[1], got[1])


def test_initial_boxes_from_the_fixed_points():
    lower = np.zeros((3, 3))
    upper = np.array([[0.0, 4.0, 1.0], [4.0, 0.0, 9.0], [1.0, 9.0, 0.0]])
    fixed = {0: (np.array([1.0, 2.0]), 0.0), 1: (np.array([3.0, 2.0]), 0.5)}
    lo, hi = initial_boxes(lower, upper, 2, fixed)
    assert lo[0, 0] <= 1.0 <= hi[0, 0] and hi[0, 0] - lo[0, 0] < 1e-12
    # point 1: within its reach 0.5 of (3, 2) and within 2 of point 0
    assert lo[1, 0] <= 2.5 and 3.0 <= hi[1, 0] < 3.0 + 1e-12
    assert lo[1, 1] <= 1.5 and 2.5 <= hi[1, 1] < 2.5 + 1e-12
    # point 2: within 1 of point 0 and 3.5 of point 1
    assert lo[2, 0] <= 0.0 and hi[2, 0] >= 2.0 and lo[2, 1] <= 1.0 and hi[2, 1] >= 3.0
    assert hi[2, 0] - lo[2, 0] < 2.0 + 1e-12
    lo, hi = initial_boxes(lower, upper, 2, {})
    assert np.isinf(lo).all() and np.isinf(hi).all()
    assert np.isinf(radius(lo, hi, np.zeros((3, 2)))).all()


def test_radius_is_the_farthest_corner_rounded_up():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(50, 3))
    Xlo = X - rng.random((50, 3))
    Xhi = X + rng.random((50, 3))
    Y = X + 0.3 * rng.normal(size=X.shape)  # not necessarily inside
    r = radius(Xlo, Xhi, Y)
    corners = np.maximum(np.abs(Y - Xlo), np.abs(Xhi - Y))
    exact = np.sqrt((corners ** 2).sum(axis=1))
    assert (r >= exact).all() and np.allclose(r, exact, rtol=1e-14)


SOUND = [(2, 30, 0.5, 0.0), (2, 40, 0.4, 0.003), (3, 30, 0.6, 0.0), (3, 35, 0.6, 0.003)]


@pytest.mark.parametrize("dim, nodes, rad, sigma", SOUND)
def test_every_truth_point_is_in_its_enclosure(dim, nodes, rad, sigma, kernel):
    """Randomized soundness: the truth meets the smoothed ranges, so it lies in its
    boxes, within radius of any configuration given, and the sampled inner bound stays
    below the outer one (the compiled sweeps and walks, and numpy's)."""
    rng = np.random.default_rng(dim * 10 + nodes)
    for seed in range(3):
        p = anchored(nodes, dim, rad, seed=seed, sigma=sigma)
        s = squared_distances(p.truth)
        assert ((s >= p.lower) & (s <= p.upper)).all()  # generate truncates its noise
        lower, upper, conflict = smooth(p.lower, p.upper)
        assert conflict is None
        Xlo, Xhi = enclosure(lower, upper, dim, fixed_of(p))
        assert inside(Xlo, Xhi, p.truth)
        start, _ = embed_box(lower, upper, dim, input_lower=lower, input_upper=upper,
                             anchors=p.anchors)
        est = best_estimate(p, [start], lower, upper)
        if est.inside:  # a configuration of the box itself: inside too
            assert inside(Xlo, Xhi, est.coordinates)
        others = [est.coordinates, start, p.truth + rng.normal(scale=0.05, size=p.truth.shape),
                  rng.uniform(Xlo, Xhi)]
        for X in others:
            assert (np.linalg.norm(p.truth - X, axis=1) <= radius(Xlo, Xhi, X)).all()
        inner = sampled_radius(p, lower, upper, est.coordinates, np.random.default_rng(seed),
                               samples=6)
        assert (inner <= radius(Xlo, Xhi, est.coordinates)).all()
        assert (inner > 0).any()


def test_a_fixed_point_within_reach():
    """An anchor with a sigma lies anywhere within its reach of its coordinates: its box is
    no wider than that ball's and holds the truth (the coordinates are a survey of it)."""
    p = anchored(30, 2, 0.5, seed=4, sigma=0.01)
    lower, upper, _ = smooth(p.lower, p.upper)
    Xlo, Xhi = enclosure(lower, upper, 2, fixed_of(p))
    for i, (c, r) in fixed_of(p).items():
        assert r == pytest.approx(0.03)
        assert np.linalg.norm(p.truth[i] - c) > 0
        assert inside(Xlo[i], Xhi[i], p.truth[i])
        assert (Xlo[i] >= c - r * (1 + 1e-12)).all() and (Xhi[i] <= c + r * (1 + 1e-12)).all()


@pytest.mark.parametrize("q", [2, 3])
def test_the_gauge_frame_is_the_frame_of_to_gauge(q):
    """gauge_frame keeps arithmetic of its own (its comment says why), but its frame is
    certify.gauge.to_gauge's: the same coordinates up to rounding, and with the last sign open
    the same two mirror images."""
    from locsolve.certify.gauge import to_gauge

    rng = np.random.default_rng(q)
    for _ in range(200):
        n = int(rng.integers(q + 1, 10))
        X = rng.normal(size=(n, q))
        idx = [int(i) for i in rng.permutation(n)]
        for frame in (tuple(idx[:q + 1]), tuple(idx[:q])):
            Z = to_gauge(X, frame)
            mine = [Z] if len(frame) == q + 1 else [Z, Z * np.r_[np.ones(q - 1), -1.0]]
            views = gauge_frame(X, frame)
            assert len(views) == len(mine)
            near = {j for v in views for j, m in enumerate(mine) if np.abs(v - m).max() < 1e-9}
            assert near == set(range(len(mine)))  # each view one of to_gauge's, none left out


@pytest.mark.parametrize("dim, seed", [(2, 0), (2, 1), (3, 0), (3, 1)])
def test_without_anchors_in_the_gauge_frame(dim, seed):
    """No anchors: the truth, moved into the gauge frame of coordinate_box, lies within the
    gauge radius of the estimate moved there (the worse mirror image where a sign is open)."""
    p = network(20, dim, radius=0.7 if dim == 2 else 0.9, noise_distance=0.01, seed=seed)
    lower, upper, _ = smooth(p.lower, p.upper)
    start, _ = embed_box(lower, upper, dim, input_lower=lower, input_upper=upper)
    est = best_estimate(p, [start], lower, upper)
    found = gauge_radius(lower, upper, dim, est.coordinates)
    assert found is not None
    r, frame = found
    assert len(frame) in (dim, dim + 1) and all(isinstance(i, int) for i in frame)
    T = gauge_frame(p.truth, frame)
    views = gauge_frame(est.coordinates, frame)
    # the truth's representative (either mirror when open) within the radius of the estimate's
    assert any((np.linalg.norm(t - v, axis=1) <= r).all() for t in T for v in views)
    # distances kept: the gauge is a rigid motion
    assert np.allclose(squared_distances(views[0]), squared_distances(est.coordinates),
                       atol=1e-12)
    inner = sampled_radius(p, lower, upper, est.coordinates, np.random.default_rng(seed),
                           samples=6)
    assert (inner <= r).all()


def test_cell_sweep_cuts_what_boxes_do_not():
    """A point ranged by three fixed points: HC4 alone stalls at a box of the annuli's bounding
    squares; the cells shrink it to their intersection, and keep the truth."""
    anchors = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    x = np.array([0.6, 0.7])
    X = np.vstack([anchors, x])
    s = squared_distances(X)
    d = np.sqrt(s)
    lower, upper = np.maximum(d - 0.03, 0.0) ** 2, (d + 0.03) ** 2
    lower[:3, :3], upper[:3, :3] = s[:3, :3], s[:3, :3]
    np.fill_diagonal(lower, 0.0)
    np.fill_diagonal(upper, 0.0)
    fixed = {i: (anchors[i], 0.0) for i in range(3)}
    hc4 = enclosure(lower, upper, 2, fixed, grid=0)
    cells = enclosure(lower, upper, 2, fixed)
    assert inside(*hc4, X) and inside(*cells, X)
    assert radius(*cells, X)[3] < 0.5 * radius(*hc4, X)[3]
    assert radius(*cells, X)[3] < 0.15
    table = neighbour_table(lower, upper, fixed)
    assert set(table[3]) == {0, 1, 2}
    lo, hi = cell_sweep(*hc4, lower, upper, table, 8)
    assert inside(lo, hi, X) and (lo >= hc4[0]).all() and (hi <= hc4[1]).all()


def test_the_enclosure_is_tight_enough_to_read():
    """2-D, 30 points in the unit square, ranges +-3 x 0.01 within 0.5, 4 anchors: the median
    radius is below a fifth of the side (measured: about 0.09)."""
    medians = []
    for seed in range(3):
        p = anchored(30, 2, 0.5, seed=seed, count=4)
        lower, upper, _ = smooth(p.lower, p.upper)
        Xlo, Xhi = enclosure(lower, upper, 2, fixed_of(p))
        medians.append(float(np.median(radius(Xlo, Xhi, p.truth))))
    assert max(medians) < 0.2, medians
    assert np.median(medians) < 0.12, medians
