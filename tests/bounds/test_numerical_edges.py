"""Numerical edge cases: zero widths, coincident points, flat configurations, extreme units."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.embed import squared_distances
from locsolve.io import load_problem
from locsolve.problem import Problem


def exact_problem(X, measured, unknown_max=None):
    n, q = X.shape
    s = squared_distances(X)
    umax = unknown_max or 2 * np.sqrt(s.max()) + 1
    lo = np.where(measured, s, 0.0)
    hi = np.where(measured, s, umax**2)
    np.fill_diagonal(hi, 0.0)
    return Problem(tuple(f"p{i}" for i in range(n)), q, lo, hi, measured, umax), s


def complete_graph(n):
    m = np.ones((n, n), bool)
    np.fill_diagonal(m, False)
    return m


def truth_in_some_solution(r, s, rtol=1e-6):
    slack = rtol * (1 + s.max())
    return any(np.all(sol.lower <= s + slack) and np.all(s <= sol.upper + slack)
               for sol in r.solutions)


@pytest.mark.parametrize("scale", [1e-6, 1.0, 1e6])
def test_units_do_not_matter(scale):
    base = load_problem(PROBLEMS / "robots6-free.yaml")
    p = replace(base, lower=base.lower * scale**2, upper=base.upper * scale**2,
                unknown_max=base.unknown_max * scale)
    r = solve(p)
    ref = solve(base)
    assert r.status == "complete" and len(r.solutions) == 8
    assert r.stats.boxes_total == ref.stats.boxes_total
    for a, b in zip(sorted(s.lower[0, 3] for s in r.solutions),
                    sorted(s.lower[0, 3] for s in ref.solutions)):
        assert a == pytest.approx(b * scale**2, rel=1e-6)
    assert all(s.residual <= 1e-9 * scale**2 for s in r.solutions)


@pytest.mark.parametrize("scale", [1e-6, 1e6])
def test_units_do_not_matter_for_exact_3d(scale):
    base = load_problem(PROBLEMS / "octahedral.yaml")
    p = replace(base, lower=base.lower * scale**2, upper=base.upper * scale**2,
                unknown_max=base.unknown_max * scale)
    r = solve(p)
    assert r.status == "complete" and len(r.solutions) == 6


FLAT = {
    # collinear: four points on a line and one off it, one pair left out
    "collinear": ([[0.0, 0.0], [1.0, 0.0], [2.5, 0.0], [4.0, 0.0], [1.0, 2.0]], (2, 4)),
    # coplanar: four points in a plane and an apex above it
    "coplanar": ([[0, 0, 0], [2, 0, 0], [0, 2, 0], [2, 2, 0], [1, 1, 1.5]], (3, 4)),
    # coincident: two points at the same place
    "coincident": ([[0.0, 0.0], [3.0, 0.0], [3.0, 0.0], [1.0, 2.0]], (0, 2)),
}


@pytest.mark.parametrize("case", sorted(FLAT))
def test_degenerate_configurations(case):
    points, (i, k) = FLAT[case]
    X = np.array(points, float)
    m = complete_graph(len(X))
    m[i, k] = m[k, i] = False
    p, s = exact_problem(X, m)
    r = solve(p, max_boxes=2000)
    assert r.status == "complete"
    assert truth_in_some_solution(r, s)


def test_zero_width_intervals_among_wide_ones():
    X = np.array([[0.0, 0.0], [4.0, 0.0], [1.0, 3.0], [3.5, 2.0]])
    p, s = exact_problem(X, complete_graph(4))
    lo, hi = p.lower.copy(), p.upper.copy()
    lo[0, 3] = lo[3, 0] = s[0, 3] * 0.99
    hi[0, 3] = hi[3, 0] = s[0, 3] * 1.01
    r = solve(replace(p, lower=lo, upper=hi))
    assert r.status == "complete" and truth_in_some_solution(r, s)
