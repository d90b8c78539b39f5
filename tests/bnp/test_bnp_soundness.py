"""Soundness: a configuration that satisfies the input is never cut away.

Random point sets in 1-D, 2-D and 3-D, ranges around their true squared distances (some
exact, some intervals, some unknown), orientation signs taken from the truth.  The truth must
be inside the box after smoothing, after every sweep of projection range reduction, and at
the end inside some solution box (or some pending box of an incomplete search).
"""

from __future__ import annotations

import numpy as np
import pytest

from locsolve.bnp import solve
from locsolve.bounds.contract import make_plan, sweep
from locsolve.bounds.smoothing import smooth
from locsolve.embed import orientation_sign, squared_distances
from locsolve.problem import Orientation, Problem


def random_problem(seed: int, q: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(q + 2, q + 5))
    X = rng.uniform(-1, 1, (n, q)) * rng.choice([0.1, 1.0, 10.0])
    s = squared_distances(X)
    meas = np.triu(rng.random((n, n)) < 0.75, 1)
    meas = meas | meas.T
    kind = rng.choice(["exact", "tight", "wide"])
    width = {"exact": 0.0, "tight": 1e-3, "wide": 0.05}[kind]
    w = width * (s + s.max() * 0.01) * rng.random((n, n))
    a, b = rng.random((n, n)), rng.random((n, n))
    unknown_max = 2.0 * np.sqrt(s.max()) + 1.0
    lo = np.where(meas, np.maximum(s - w * a, 0.0), 0.0)
    hi = np.where(meas, s + w * b, unknown_max**2)
    lo, hi = np.triu(lo, 1) + np.triu(lo, 1).T, np.triu(hi, 1) + np.triu(hi, 1).T
    orientations = []
    for _ in range(int(rng.integers(0, 4))):
        pts = [int(x) for x in rng.permutation(n)[: q + 2]]
        sign = orientation_sign(X, pts[:q], pts[q:])
        orientations.append(Orientation(tuple(pts[:q]), (pts[q], pts[q + 1]), sign))
    p = Problem(tuple(f"p{i}" for i in range(n)), q, lo, hi, meas, unknown_max,
                orientations=tuple(orientations))
    return p, s


def inside(s, lo, hi, rtol=1e-9):
    slack = rtol * (1.0 + np.abs(s))
    return bool(np.all(lo <= s + slack) and np.all(s <= hi + slack))


@pytest.mark.parametrize("q", [1, 2, 3])
@pytest.mark.parametrize("mode,subset", [("monotone", None), ("interval", None), ("monotone", 2)])
def test_truth_survives_every_reduction(q, mode, subset, kernel):
    """...and the reductions do real work: in at least a quarter of the problems the eight
    sweeps halve the total width of the smoothed box (a sweep that changed nothing would keep
    the truth trivially).  Under both kernels (the ``kernel`` fixture)."""
    halved = 0
    for seed in range(40):
        p, s = random_problem(1000 * q + seed, q)
        scale = p.upper[p.measured].max()
        lo, hi, conflict = smooth(p.lower / scale, p.upper / scale)
        assert conflict is None, seed
        assert inside(s / scale, lo, hi), f"smoothing cut the truth (seed {seed})"
        width = (hi - lo).sum()
        plan = make_plan(p.n, q, p.orientations, mode=mode, axes_per_sweep=subset, seed=seed)
        for step in range(8):
            lo, hi, empty = sweep(plan, lo, hi, part=step)
            assert not empty, f"sweep {step} emptied a box holding the truth (seed {seed})"
            assert inside(s / scale, lo, hi), f"sweep {step} cut the truth (seed {seed})"
            lo, hi, conflict = smooth(lo, hi)
            assert conflict is None
        halved += (hi - lo).sum() < 0.5 * width
    assert halved >= 10, halved


@pytest.mark.parametrize("q", [1, 2, 3])
def test_truth_inside_some_solution_box(q, kernel):
    outcomes = {"complete": 0, "incomplete": 0}
    # the numpy pipeline (ten to forty times slower a sweep) on the first eight seeds
    # (it is the compiled kernel's bit for bit: tests/bounds/test_sweep_kernel.py)
    for seed in range(50 if kernel != "numpy" else 8):
        p, s = random_problem(7000 + 100 * q + seed, q)
        r = solve(p, max_boxes=150 if q < 3 else 50, save_tree=True)
        assert r.status in outcomes, (seed, r.status, r.infeasible_reason)
        outcomes[r.status] += 1
        held = [inside(s, sol.lower, sol.upper, 1e-7) for sol in r.solutions]
        if r.status == "incomplete":
            held += [inside(s, t.lower, t.upper, 1e-7) for t in r.tree if t.kind == "pending"]
        if r.components is not None:  # a disconnected graph, solved by its components:
            # the truth of each solved one in one of its solutions
            solved = [c for c in r.components if c.solved]
            held = [bool(solved) and all(any(
                inside(s[np.ix_(c.points, c.points)], sol.lower, sol.upper, 1e-7)
                for sol in c.solutions) or c.status == "incomplete" for c in solved)]
        assert any(held), f"truth lost (q={q}, seed {seed})"
    assert outcomes["complete"] > 0


@pytest.mark.parametrize("q", [2, 3])
def test_exact_data_with_collinear_triples_is_not_declared_infeasible(q):
    """Exact ranges touch the reductions' candidates at single values; with a point on the
    line through two others, rounding once turned such a touch into 'infeasible' (found by
    review: 6 of 30 random 2-D cases)."""
    for seed in range(12):
        rng = np.random.default_rng(500 + seed)
        n = q + 4
        X = rng.uniform(-1, 1, (n, q))
        a, b = rng.choice(n - 1, 2, replace=False)
        X[n - 1] = X[a] + 0.1 * (X[b] - X[a])  # on the line through two others
        s = squared_distances(X)
        meas = np.triu(rng.random((n, n)) < 0.85, 1)
        meas = meas | meas.T
        umax = 2 * np.sqrt(s.max()) + 1
        lo = np.where(meas, s, 0.0)
        hi = np.where(meas, s, umax**2)
        np.fill_diagonal(hi, 0.0)
        p = Problem(tuple(f"p{i}" for i in range(n)), q, lo, hi, meas, umax)
        r = solve(p, max_boxes=400, save_tree=True)
        assert r.status != "infeasible", (q, seed, r.infeasible_reason)
        held = [inside(s, sol.lower, sol.upper, 1e-7) for sol in r.solutions]
        if r.status == "incomplete":
            held += [inside(s, t.lower, t.upper, 1e-7) for t in r.tree if t.kind == "pending"]
        assert any(held), (q, seed)


def test_exact_data_with_two_close_points_is_not_declared_infeasible():
    """Exact distances of five random planar points, two of them 1e-5 apart (a valid axis,
    100 x MIN_AXIS in internal units): every such problem is realizable.  Before projection's
    rounding carried the 1 / d_ab of its division, 10 of these 15 were declared infeasible
    ('projection range reduction emptied the root box'; seed 0 was one)."""
    infeasible = []
    for seed in range(15):
        rng = np.random.default_rng(seed)
        n, q = 5, 2
        X = rng.uniform(-1, 1, (n, q))
        v = rng.normal(size=q)
        X[1] = X[0] + 1e-5 * v / np.linalg.norm(v)
        s = squared_distances(X)
        meas = ~np.eye(n, dtype=bool)
        p = Problem(tuple(f"p{i}" for i in range(n)), q, s.copy(), s.copy(), meas, 10.0)
        r = solve(p, max_boxes=50)
        if r.status == "infeasible":
            infeasible.append((seed, r.infeasible_reason))
    assert not infeasible, infeasible
