"""The best estimate of a solution (locsolve/estimate.py): the maximum-likelihood configuration
under the ranges is as good as a Gauss-Newton fit started from the truth, closer to the truth
than the solver's feasible configuration, inside the solution box and true to the signs."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from locsolve import estimate
from locsolve.anchors import fold
from locsolve.bnp import solve
from locsolve.bounds.smoothing import smooth
from locsolve.embed import embed_box, kabsch, orientation_sign, squared_distances
from locsolve.estimate import best_estimate, cost, range_sigma
from locsolve.generate import network
from locsolve.problem import Orientation, Problem


def anchored(nodes, dim, radius, *, noise=0.01, seed=0, count=None, sigma=None):
    """A random network with its first ``count`` (dim + 2) points anchored at their truth
    (``sigma``: the anchors' position sd), folded."""
    p = network(nodes, dim, radius=radius, noise_distance=noise, seed=seed)
    count = dim + 2 if count is None else count
    anchors = {i: p.truth[i].copy() for i in range(count)}
    anchor_sigma = {} if sigma is None else {i: sigma for i in range(count)}
    return fold(replace(p, anchors=anchors, anchor_sigma=anchor_sigma))


def plain_terms(problem):
    """The cost's terms, pair by pair from the problem's fields: measured, sigma > 0, not
    between two exact anchors nor a pair the fold added between anchors."""
    n = problem.n
    exact = {i for i in problem.anchors if not problem.anchor_sigma.get(i, 0.0) > 0}
    terms = []
    for i in range(n):
        for k in range(i + 1, n):
            if not problem.measured[i, k] or (i in exact and k in exact):
                continue
            if (problem.anchor_pairs is not None and problem.anchor_pairs[i, k]
                    and i in problem.anchors and k in problem.anchors):
                continue
            lo, hi = math.sqrt(problem.lower[i, k]), math.sqrt(problem.upper[i, k])
            s = (hi - lo) / 2 / problem.sigma_factor
            if problem.sigma is not None and math.isfinite(problem.sigma[i, k]):
                s = float(problem.sigma[i, k])
            if s > 0:
                terms.append((i, k, (lo + hi) / 2, s))
    return terms, exact


def plain_cost(problem, X):
    terms, _ = plain_terms(problem)
    total = sum(((math.dist(X[i], X[k]) - v) / s) ** 2 for i, k, v, s in terms)
    for i, sd in problem.anchor_sigma.items():
        if sd > 0:
            total += float(((X[i] - problem.anchors[i]) ** 2).sum()) / sd ** 2
    return total


def gauss_newton(problem, X, iterations=60):
    """The reference: plain Gauss-Newton, the Jacobian built one residual at a time, exact
    anchors held fixed, from X (the truth); a step that raises the cost is halved (a point
    with fewer than q + 1 ranges makes the full step overshoot)."""
    terms, exact = plain_terms(problem)
    q = problem.dimension
    free = [i for i in range(problem.n) if i not in exact]
    col = {p: a * q for a, p in enumerate(free)}
    X = np.array(X, dtype=float)
    for i in exact:
        X[i] = problem.anchors[i]
    for _ in range(iterations):
        rows, res = [], []
        for i, k, v, s in terms:
            d = X[i] - X[k]
            dist = float(np.linalg.norm(d))
            row = np.zeros(len(free) * q)
            if i in col:
                row[col[i]:col[i] + q] = d / dist / s
            if k in col:
                row[col[k]:col[k] + q] = -d / dist / s
            rows.append(row)
            res.append((dist - v) / s)
        for i, sd in problem.anchor_sigma.items():
            if sd > 0:
                for c in range(q):
                    row = np.zeros(len(free) * q)
                    row[col[i] + c] = 1.0 / sd
                    rows.append(row)
                    res.append((X[i, c] - problem.anchors[i][c]) / sd)
        step = np.linalg.lstsq(np.array(rows), -np.array(res), rcond=None)[0]
        before = plain_cost(problem, X)
        for _ in range(40):
            Y = X.copy()
            Y[free] += step.reshape(len(free), q)
            if plain_cost(problem, Y) <= before:
                break
            step = step / 2
        else:
            break
        X = Y
        if np.abs(step).max() < 1e-13:
            break
    return X


def in_box(X, lower, upper, tol=1e-9):
    s = squared_distances(X)
    return bool(((s >= lower - tol) & (s <= upper + tol)).all())


def test_range_sigma_and_cost_follow_the_problem():
    p = replace(anchored(20, 2, 0.5, seed=3), sigma=None)
    sig = range_sigma(p)
    lo, hi = np.sqrt(p.lower), np.sqrt(p.upper)
    assert np.isnan(sig[~p.measured]).all()
    m = p.measured
    assert np.allclose(sig[m], (hi - lo)[m] / 6.0, rtol=1e-12, atol=0)
    # a given sigma replaces the half-width where finite
    j, k = np.flatnonzero(p.measured[5])[:2]
    given = np.full((p.n, p.n), np.nan)
    given[5, j] = given[j, 5] = 0.123
    q = replace(p, sigma=given)
    assert range_sigma(q)[5, j] == 0.123 and range_sigma(q)[5, k] == sig[5, k]
    X = p.truth + np.random.default_rng(0).normal(scale=0.01, size=p.truth.shape)
    assert cost(p, X) == pytest.approx(plain_cost(p, X), rel=1e-12)
    # anchors with a sigma: the prior is a term, the fold's pairs among them are not
    s = anchored(20, 2, 0.5, seed=3, sigma=0.002)
    assert cost(s, X) == pytest.approx(plain_cost(s, X), rel=1e-12)


CASES = [(2, seed) for seed in range(5)] + [(3, seed) for seed in range(5)]


@pytest.mark.parametrize("dim, seed", CASES)
def test_estimate_of_each_solution_beats_gauss_newton_from_the_truth(dim, seed):
    """The solver's solutions of an anchored network: the estimate from a configuration of
    the solution box (its embedding, as the solver had it before the estimate) costs at most
    1 % more than Gauss-Newton from the truth, lies in the solution box and is closer to the
    truth than that configuration."""
    p = anchored(30, dim, 0.5 if dim == 2 else 0.6, seed=seed)
    result = solve(p)
    reference = gauss_newton(p, p.truth)
    assert len(result.solutions) == 1
    for sol in result.solutions:
        start, _ = embed_box(sol.lower, sol.upper, dim, input_lower=sol.lower,
                             input_upper=sol.upper, anchors=p.anchors)
        est = best_estimate(p, [start], sol.lower, sol.upper)
        assert est.inside and in_box(est.coordinates, sol.lower, sol.upper)
        assert est.cost == pytest.approx(cost(p, est.coordinates), rel=1e-12)
        if in_box(reference, sol.lower, sol.upper):  # else the box's optimum costs more
            assert est.cost <= 1.01 * cost(p, reference)
        for i, at in p.anchors.items():
            assert np.array_equal(est.coordinates[i], at)
        err = np.median(np.linalg.norm(est.coordinates - p.truth, axis=1))
        assert err < np.median(np.linalg.norm(start - p.truth, axis=1))


@pytest.mark.parametrize("dim", [2, 3])
def test_larger_networks_in_their_smoothed_ranges(dim):
    """80 points, the box the ranges smoothed, a poor start (the box's embedding) and the
    truth as a second start in the other order: both estimates reach Gauss-Newton's cost."""
    rng_seeds = range(3)
    for seed in rng_seeds:
        p = anchored(80, dim, 0.3 if dim == 2 else 0.45, seed=seed)
        lo, hi, conflict = smooth(p.lower, p.upper)
        assert conflict is None
        X0, _ = embed_box(lo, hi, dim, input_lower=lo, input_upper=hi, anchors=p.anchors)
        reference = cost(p, gauss_newton(p, p.truth))
        est = best_estimate(p, [X0], lo, hi)
        assert est.inside
        assert est.cost <= 1.01 * reference
        assert (np.median(np.linalg.norm(est.coordinates - p.truth, axis=1))
                < np.median(np.linalg.norm(X0 - p.truth, axis=1)))


def test_anchors_with_sigma_move_under_their_prior():
    p = anchored(30, 2, 0.45, seed=1, count=5, sigma=0.003)
    lo, hi, _ = smooth(p.lower, p.upper)
    est = best_estimate(p, [p.truth], lo, hi)
    reference = gauss_newton(p, p.truth)
    assert est.cost <= 1.01 * cost(p, reference)
    moved = [np.linalg.norm(est.coordinates[i] - at) for i, at in p.anchors.items()]
    assert max(moved) > 0 and max(moved) < 3 * 0.003


def test_the_box_is_kept_where_the_optimum_lies_outside():
    """A narrow box around a configuration away from the optimum: the estimate stays in it
    (and costs more than the optimum outside)."""
    p = anchored(25, 2, 0.5, seed=4)
    free = gauss_newton(p, p.truth)
    rng = np.random.default_rng(4)
    Y = free + rng.normal(scale=0.02, size=free.shape)
    for i, at in p.anchors.items():
        Y[i] = at
    s = squared_distances(Y)
    lower, upper = np.maximum(s - 0.002, 0.0), s + 0.002
    for i in p.anchors:  # the anchors' pairs as the fold put them
        for k in p.anchors:
            lower[i, k], upper[i, k] = p.lower[i, k], p.upper[i, k]
    np.fill_diagonal(lower, 0.0)
    np.fill_diagonal(upper, 0.0)
    assert not in_box(free, lower, upper)
    est = best_estimate(p, [Y], lower, upper)
    assert est.inside and in_box(est.coordinates, lower, upper)
    assert cost(p, free) < est.cost < cost(p, Y)


def test_a_fit_that_flips_a_sign_is_refused():
    """Point 3's distances put it just below the line of anchors 0, 1; its sign says it is on
    the side of anchor 2: the fit that crosses is refused, the start (on that side) kept."""
    anchors = {0: np.array([0.0, 0.0]), 1: np.array([1.0, 0.0]), 2: np.array([0.5, 1.0])}
    ml = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 1.0], [0.5, -0.05]])
    d = np.sqrt(squared_distances(ml))
    n = 4
    lower, upper = np.maximum(d - 0.3, 0.0) ** 2, (d + 0.3) ** 2
    np.fill_diagonal(lower, 0.0)
    np.fill_diagonal(upper, 0.0)
    measured = ~np.eye(n, dtype=bool)

    def problem(orientations):
        return fold(Problem(labels=("A", "B", "C", "P"), dimension=2, lower=lower, upper=upper,
                            measured=measured, unknown_max=2.0, anchors=anchors,
                            orientations=orientations))

    start = ml.copy()
    start[3] = [0.5, 0.05]
    free = best_estimate(problem(()), [start], lower, upper)
    assert free.coordinates[3, 1] == pytest.approx(-0.05, abs=1e-6)
    same = Orientation(face=(0, 1), apexes=(2, 3), sign=-1)
    p = problem((same,))
    est = best_estimate(p, [start], lower, upper)
    assert orientation_sign(est.coordinates, same.face, same.apexes) == -1
    assert est.coordinates[3, 1] > 0 and est.cost > free.cost
    # a second start on the wrong side cannot win either
    est = best_estimate(p, [start, ml], lower, upper)
    assert orientation_sign(est.coordinates, same.face, same.apexes) == -1


def test_without_anchors_the_estimate_is_in_the_first_start_frame():
    p = network(25, 2, radius=0.5, noise_distance=0.01, seed=6)
    lo, hi, _ = smooth(p.lower, p.upper)
    rng = np.random.default_rng(6)
    start = p.truth @ np.array([[0.6, -0.8], [0.8, 0.6]]) + [3.0, -1.0]
    other = p.truth + rng.normal(scale=0.01, size=p.truth.shape)
    est = best_estimate(p, [start, other], lo, hi)
    R, t = kabsch(est.coordinates, start)
    assert np.allclose(R, np.eye(2), atol=1e-9) and np.allclose(t, 0.0, atol=1e-9)
    assert est.cost <= 1.01 * cost(p, gauss_newton(p, p.truth))


def test_exact_pairs_are_met():
    """Pairs given sigma 0 (zero-width ranges at the truth's distance) are constraints."""
    p = anchored(25, 2, 0.5, seed=2)
    s = squared_distances(p.truth)
    sigma = np.full((p.n, p.n), np.nan)
    lower, upper = p.lower.copy(), p.upper.copy()
    for i, k in [(5, 9), (9, 14), (14, 20)]:
        if p.measured[i, k]:
            sigma[i, k] = sigma[k, i] = 0.0
            lower[i, k] = lower[k, i] = upper[i, k] = upper[k, i] = s[i, k]
    p = replace(p, lower=lower, upper=upper, sigma=sigma)
    lo, hi, _ = smooth(p.lower, p.upper)
    est = best_estimate(p, [p.truth], lo, hi)
    assert est.inside
    got = squared_distances(est.coordinates)
    exact = sigma == 0
    assert exact.any() and np.allclose(got[exact], s[exact], rtol=1e-8, atol=0)


def test_conjugate_gradients_give_the_dense_step(monkeypatch):
    """Above DENSE_LIMIT unknowns the steps are solved by conjugate gradients: the same fit."""
    p = anchored(60, 3, 0.5, seed=5)
    lo, hi, _ = smooth(p.lower, p.upper)
    X0, _ = embed_box(lo, hi, 3, input_lower=lo, input_upper=hi, anchors=p.anchors)
    dense = best_estimate(p, [X0], lo, hi)
    monkeypatch.setattr(estimate, "DENSE_LIMIT", 0)
    cg = best_estimate(p, [X0], lo, hi)
    assert cg.cost == pytest.approx(dense.cost, rel=1e-6)
    assert np.allclose(cg.coordinates, dense.coordinates, atol=1e-6)
