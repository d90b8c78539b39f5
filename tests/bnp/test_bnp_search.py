"""Statuses, budgets and embedding of the branch-and-prune search."""

from __future__ import annotations

import numpy as np

from locsolve import solve as api_solve
from locsolve.bnp import solve
from locsolve.embed import cholesky_embed, kabsch, squared_distances
from locsolve.io import loads_problem

INFEASIBLE = """\
locsolve: 1
name: bad-triangle
dimension: 2
points: [A, B, C]
distances:
  - {pair: [A, B], value: 1}
  - {pair: [B, C], value: 1}
  - {pair: [A, C], value: 3}
"""

FOUR_BAR = """\
locsolve: 1
name: four-bar
dimension: 2
points: [A, B, C, D]
unknown_max: 10
distances:
  - {pair: [A, B], value: 2}
  - {pair: [B, C], value: 3}
  - {pair: [C, D], value: 2.5}
  - {pair: [D, A], value: 3.5}
"""


def test_infeasible_triangle_names_pair_and_triangle():
    r = solve(loads_problem(INFEASIBLE))
    assert r.status == "infeasible"
    assert r.solutions == []
    # e.g. "the range of B-C through A (triangle B, A, C)": d_BC >= d_AC - d_AB = 2 > 1
    assert "triangle" in r.infeasible_reason
    assert all(x in r.infeasible_reason for x in "ABC")
    assert r.stats.boxes_pending == 0


def test_flexible_four_bar_ends_within_budget_honestly():
    r = solve(loads_problem(FOUR_BAR), max_boxes=300)
    assert r.status == "incomplete"
    assert r.stats.boxes_total == 300
    assert r.stats.boxes_pending > 0
    assert r.looks_continuous
    assert "budget" in r.stop_reason


def test_time_limit_and_interrupt_give_incomplete():
    p = loads_problem(FOUR_BAR)
    r = solve(p, time_limit=1e-9)
    assert r.status == "incomplete" and "time limit" in r.stop_reason
    calls = []
    r = solve(p, should_stop=lambda: len(calls) > 3, progress=lambda *a: calls.append(a))
    assert r.status == "incomplete" and r.stop_reason == "interrupted"
    assert r.stats.boxes_total == 4


def test_pending_queue_bound():
    r = solve(loads_problem(FOUR_BAR), max_pending=5, max_boxes=10_000)
    assert r.status == "incomplete" and "queue" in r.stop_reason
    assert 0 < r.stats.boxes_pending <= 5


def test_api_solve_accepts_a_path(tmp_path):
    f = tmp_path / "tri.yaml"
    f.write_text(INFEASIBLE.replace("value: 3", "value: 1.5"))
    r = api_solve(str(f))
    assert r.status == "complete" and len(r.solutions) == 1


def test_cholesky_embedding_reproduces_exact_distances():
    rng = np.random.default_rng(3)
    for q in (1, 2, 3):
        X = rng.normal(size=(7, q))
        s = squared_distances(X)
        Y, pivot = cholesky_embed(s, q)
        assert pivot > 0
        np.testing.assert_allclose(squared_distances(Y), s, atol=1e-9)


def test_kabsch_recovers_rigid_motion():
    rng = np.random.default_rng(4)
    X = rng.normal(size=(6, 3))
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Y = X @ R + np.array([1.0, -2.0, 0.5])
    R2, t2 = kabsch(X, Y)
    np.testing.assert_allclose(X @ R2 + t2, Y, atol=1e-12)


def test_anchors_fix_the_frame():
    text = INFEASIBLE.replace("value: 3", "value: 1.5") + "anchors:\n  A: [1.0, 1.0]\n  B: [2.0, 1.0]\n"
    r = solve(loads_problem(text))
    X = r.solutions[0].coordinates
    np.testing.assert_allclose(X[0], [1, 1], atol=1e-6)
    np.testing.assert_allclose(X[1], [2, 1], atol=1e-6)


def test_noisy_network_solution_embedding_nearly_fits_every_range():
    """With wide noisy ranges the default tolerance is coarse and the first box may already be
    the solution; its embedding is pulled into the box and then misses no input range by more
    than a few percent of the range widths, and the truth stays inside the box."""
    from locsolve.generate import network

    for seed in range(3):
        p = network(8, 2, radius=0.8, noise_distance=0.01, orient_fraction=0.05, seed=seed)
        widest = (p.upper - p.lower)[p.measured].max()
        r = solve(p, time_limit=30)
        assert r.status == "complete" and r.solutions
        for s in r.solutions:
            assert s.residual <= 0.05 * widest
        truth_s = squared_distances(p.truth)
        assert any(np.all(s.lower <= truth_s + 1e-9) and np.all(truth_s <= s.upper + 1e-9)
                   for s in r.solutions)
