"""Rigid components (graph.rigid_components) and solving a network that is not rigid by them
(bnp/components.py): known cases, the truth inside a solution of every component (seeded
networks, 2-D and 3-D, exact and interval data), the result file and the summary."""

from __future__ import annotations

import re

import numpy as np
import pytest

from locsolve.bnp import solve
from locsolve.embed import squared_distances
from locsolve.generate import network
from locsolve.graph import rigid_components, rigidity
from locsolve.io.hdf5 import read_result, write_result
from locsolve.problem import Problem
from locsolve.report import summary


def graph(n, pairs):
    m = np.zeros((n, n), dtype=bool)
    for a, b in pairs:
        m[a, b] = m[b, a] = True
    return m


TRIANGLE = [(0, 1), (1, 2), (0, 2)]


def test_two_triangles_sharing_a_point():
    m = graph(5, TRIANGLE + [(2, 3), (3, 4), (2, 4)])
    assert rigid_components(m, 2) == [[0, 1, 2], [2, 3, 4]]
    # in 3-D too (a hinge point)
    assert rigid_components(m, 3) == [[0, 1, 2], [2, 3, 4]]


def test_a_disconnected_pair_of_rigid_bodies():
    k4 = [(a, b) for a in range(4) for b in range(a + 1, 4)]
    m = graph(8, k4 + [(a + 4, b + 4) for a, b in k4])
    assert rigid_components(m, 2) == [[0, 1, 2, 3], [4, 5, 6, 7]]
    assert rigid_components(m, 3) == [[0, 1, 2, 3], [4, 5, 6, 7]]


def test_a_flexible_four_bar_is_four_bars():
    m = graph(4, [(0, 1), (0, 2), (2, 3), (1, 3)])
    assert rigid_components(m, 2) == [[0, 1], [0, 2], [1, 3], [2, 3]]
    # with a diagonal it is rigid in 2-D: one component
    assert rigid_components(graph(4, [(0, 1), (0, 2), (2, 3), (1, 3), (0, 3)]), 2) == [
        [0, 1, 2, 3]]


def test_a_rigid_network_is_one_component():
    p = network(30, 2, radius=0.5, seed=1)
    assert rigidity(p.measured, 2).rigid
    assert rigid_components(p.measured, 2) == [list(range(30))]


def test_a_point_measured_to_nothing_is_in_no_component():
    m = graph(4, TRIANGLE)
    assert rigid_components(m, 2) == [[0, 1, 2]]


def two_bodies(seed, q, noise):
    """Two generated rigid networks side by side, unconnected, plus one point hanging on a
    single pair: not rigid; truth known."""
    a = network(7, q, radius=None, noise_distance=noise, seed=seed)
    b = network(6, q, radius=None, noise_distance=noise, seed=seed + 100)
    X = np.vstack([np.asarray(a.truth), np.asarray(b.truth) + 3.0,
                   np.asarray(a.truth)[:1] + 0.5])
    n = len(X)
    s = squared_distances(X)
    meas = np.zeros((n, n), dtype=bool)
    meas[:7, :7] = a.measured
    meas[7:13, 7:13] = b.measured
    meas[13, 0] = meas[0, 13] = True
    lo = np.zeros((n, n))
    hi = np.full((n, n), 100.0)
    lo[:7, :7], hi[:7, :7] = a.lower, a.upper
    lo[7:13, 7:13], hi[7:13, 7:13] = b.lower, b.upper
    lo[13, 0] = lo[0, 13] = hi[13, 0] = hi[0, 13] = s[0, 13]
    np.fill_diagonal(hi, 0.0)
    return Problem(tuple(f"p{i}" for i in range(n)), q, lo, hi, meas, 10.0, truth=X), s


def inside(s, lo, hi, rtol=1e-7):
    slack = rtol * (1.0 + np.abs(s))
    return bool(np.all(lo <= s + slack) and np.all(s <= hi + slack))


@pytest.mark.parametrize("q,noise", [(2, 0.0), (2, 1e-3), (3, 0.0), (3, 1e-3)])
def test_components_keep_the_truth(q, noise, tmp_path):
    for seed in range(2):
        p, s = two_bodies(seed, q, noise)
        r = solve(p, components="on", max_boxes=400)
        assert r.components is not None
        assert r.solutions == [] and r.looks_continuous and "rigid components" in r.continuum
        solved = [c for c in r.components if c.solved]
        assert [list(c.points) for c in solved] == [list(range(7)), list(range(7, 13))]
        assert r.determined() == [True] * 13 + [False]
        for c in solved:
            idx = np.array(c.points)
            sub = s[np.ix_(idx, idx)]
            assert c.status == "complete", (seed, c.stop_reason)
            assert any(inside(sub, x.lower, x.upper) for x in c.solutions), (q, noise, seed)
        assert r.status == "complete"
    # the result file keeps them, and the summary lists them
    path = write_result(r, tmp_path / "two.h5")
    back = read_result(path)
    assert [c.points for c in back.components] == [c.points for c in r.components]
    assert back.determined() == r.determined()
    for c, d in zip(r.components, back.components):
        assert len(c.solutions) == len(d.solutions) and c.status == d.status
        for x, y in zip(c.solutions, d.solutions):
            np.testing.assert_array_equal(x.coordinates, y.coordinates)
    comps = summary(back)["components"]
    assert [c["points"][0] for c in comps if c["solved"]] == ["p0", "p7"]


def test_rigid_and_small_networks_are_not_split():
    p = network(14, 2, radius=None, noise_distance=1e-3, seed=0)
    r = solve(p, components="on", max_boxes=50)
    assert r.components is None and summary(r)["components"] is None
    # auto: a small flexible problem keeps the search of the whole (the corpus' four-bar);
    # above auto_axes_above points it is split
    m = graph(4, [(0, 1), (0, 2), (2, 3), (1, 3)])
    s = squared_distances(np.array([[0.0, 0], [4, 0], [0, 1.5], [3.5, 2]]))
    p = Problem(("A", "B", "C", "D"), 2, np.where(m, s, 0.0), np.where(m, s, 100.0) * (1 - np.eye(4)),
                m, 10.0)
    assert solve(p, max_boxes=30).components is None
    assert len(solve(p, max_boxes=30, components="on").components) == 4
    p, _ = two_bodies(0, 2, 1e-3)
    assert solve(p, max_boxes=30).components is not None
    assert solve(p, max_boxes=30, components="off").components is None


def test_an_infeasible_component_makes_the_network_infeasible():
    p, s = two_bodies(0, 2, 0.0)
    hi = p.upper.copy()
    lo = p.lower.copy()
    lo[8, 9] = lo[9, 8] = hi[8, 9] = hi[9, 8] = 4 * s[8, 9] + 1.0  # breaks body 2
    p = Problem(p.labels, 2, lo, hi, p.measured, p.unknown_max)
    # bound smoothing of the whole sees this one: infeasible as a whole, not split
    for components in ("on", "auto"):
        r = solve(p, components=components, max_boxes=200)
        assert r.status == "infeasible" and r.components is None
        assert "p8-p9" in r.infeasible_reason, r.infeasible_reason
    # a conflict only a component's search finds (a planar K4 of unit distances: every
    # triangle inequality holds) beside a triangle and a point measured to nothing
    k4 = [(a, b) for a in range(4) for b in range(a + 1, 4)]
    m = graph(8, k4 + [(4, 5), (5, 6), (4, 6)])
    s = np.where(m, 1.0, 0.0)
    p = Problem(tuple(f"p{i}" for i in range(8)), 2, s, np.where(m, 1.0, 100.0) * (1 - np.eye(8)),
                m, 10.0)
    r = solve(p, max_boxes=200)  # auto: not connected, so split
    assert r.status == "infeasible" and r.components is not None
    assert re.match(r"component 1 \(p0, p1, p2, p3\)", r.infeasible_reason), r.infeasible_reason


def test_a_smoothing_conflict_in_a_component_too_small_to_solve():
    # 3-D: a triangle (fewer than 4 points: not solved on its own) breaking the triangle
    # inequality, and a point measured to nothing: infeasible, not "complete"
    m = graph(4, TRIANGLE)
    s = np.zeros((4, 4))
    for (a, b), v in zip(TRIANGLE, (1.0, 1.0, 9.0)):
        s[a, b] = s[b, a] = v
    p = Problem(("A", "B", "C", "D"), 3, s, np.where(m, s, 100.0) * (1 - np.eye(4)), m, 10.0)
    for components in ("auto", "on", "off"):
        r = solve(p, components=components)
        assert r.status == "infeasible" and "bound smoothing" in r.infeasible_reason


def four_points_one_never_measured():
    """P1, P2, P3 a 3-4-5 triangle measured with ranges, P4 measured to nothing (2-D)."""
    X = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [1.0, 1.0]])
    s = squared_distances(X)
    m = graph(4, TRIANGLE)
    lo = np.where(m, s - 0.01, 0.0)
    hi = np.where(m, s + 0.01, 100.0) * (1 - np.eye(4))
    return Problem(("P1", "P2", "P3", "P4"), 2, lo, hi, m, 10.0, truth=X), s


def test_a_point_never_measured_is_split_off_by_default():
    # the search of the whole ran 28 s to its 100 000-box budget (the case)
    import time

    p, s = four_points_one_never_measured()
    start = time.perf_counter()
    r = solve(p)
    assert time.perf_counter() - start < 5.0
    assert r.status == "complete" and r.components is not None
    assert r.stats.boxes_total < 100
    solved = [c for c in r.components if c.solved]
    assert [c.points for c in solved] == [(0, 1, 2)]
    assert len(solved[0].solutions) == 1 and solved[0].status == "complete"
    assert inside(s[:3, :3], solved[0].solutions[0].lower, solved[0].solutions[0].upper)
    assert r.determined() == [True, True, True, False]
    assert "not determined: P4" in r.continuum
    assert summary(r)["components"] is not None
    # off, when asked: the search of the whole, as before
    off = solve(p, components="off", max_boxes=300)
    assert off.components is None and off.status == "incomplete"


def test_two_networks_no_range_ties_are_split_by_default():
    # two rigid bodies and nothing between them, 13 points or fewer: auto splits them
    k4 = [(a, b) for a in range(4) for b in range(a + 1, 4)]
    X = np.array([[0, 0], [2, 0], [2, 1.5], [0.3, 1.8],
                  [5, 5], [6.5, 5.2], [6, 7], [4.8, 6.4]], dtype=float)
    s = squared_distances(X)
    m = graph(8, k4 + [(a + 4, b + 4) for a, b in k4])
    lo = np.where(m, s * 0.999, 0.0)
    hi = np.where(m, s * 1.001, 100.0) * (1 - np.eye(8))
    p = Problem(tuple(f"q{i}" for i in range(8)), 2, lo, hi, m, 10.0, truth=X)
    r = solve(p)
    assert r.status == "complete" and r.components is not None
    assert [c.points for c in r.components] == [(0, 1, 2, 3), (4, 5, 6, 7)]
    for c in r.components:
        idx = np.array(c.points)
        assert c.solved and c.status == "complete" and len(c.solutions) == 1
        assert inside(s[np.ix_(idx, idx)], c.solutions[0].lower, c.solutions[0].upper)
    assert r.determined() == [True] * 8
    # a connected flexible network of as few points keeps the search of the whole (the
    # four-bar above); --components off keeps it for this one too
    assert solve(p, components="off", max_boxes=50).components is None


def test_anchors_tie_a_point_measured_only_through_them():
    # P4 is measured to nothing but is an anchor beside P1 and P2: the anchors' distances
    # (locsolve.anchors.fold, in solve) connect it, so the network is rigid and not split
    X = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0], [1.0, 1.0]])
    s = squared_distances(X)
    m = graph(4, [(0, 2), (1, 2)])
    p = Problem(("P1", "P2", "P3", "P4"), 2, np.where(m, s - 0.01, 0.0),
                np.where(m, s + 0.01, 100.0) * (1 - np.eye(4)), m, 10.0,
                anchors={0: X[0], 1: X[1], 3: X[3]})
    r = solve(p)
    assert r.components is None and r.status == "complete" and r.solutions


def test_a_result_by_components_says_so_in_its_count_and_batch_row(tmp_path):
    """Issue 23: a problem solved by rigid components is not "0 solutions"."""
    from cases import TWO_TRIANGLES
    from locsolve.batch import solve_one
    from locsolve.report import _batch_count, count_phrase, summary

    path = tmp_path / "two.yaml"
    path.write_text(TWO_TRIANGLES, encoding="utf-8")
    import locsolve
    from locsolve.io import load_problem

    r = locsolve.solve(load_problem(path), components="on")
    assert count_phrase(summary(r)) == "2 rigid components, 1 solution each; G not determined"
    row = solve_one((str(path), tmp_path / "two.h5", {"components": "on"}))
    assert row["components"] == [1, 1] and _batch_count(row) == "2 parts: 1+1"


def test_compare_scores_a_solve_by_components_component_by_component(tmp_path):
    """Issue 23, item 4: bnp on a network solved by components is scored, not 'nothing'."""
    from cases import TWO_TRIANGLES
    from locsolve.evaluate import evaluate
    from locsolve.io import loads_problem
    from locsolve.methods import run

    truth = ("truth:\n  A: [0, 0]\n  B: [3, 0]\n  C: [3, 4]\n  D: [10, 10]\n  E: [13, 10]\n"
             "  F: [13, 14]\n  G: [5, 5]\n")
    p = loads_problem(TWO_TRIANGLES + truth)
    est = run("bnp", p)
    assert est.status == "ok" and len(est.info["components"]) == 2
    row = evaluate(p, est)
    assert row["components"] == 2 and row["solutions"] == 2
    assert row["rmse"] < 1e-9 and row["in_range"] == 1.0
    # a wrong component is seen: move one triangle's truth out of shape
    bad = loads_problem(TWO_TRIANGLES + truth.replace("F: [13, 14]", "F: [14, 14]"))
    assert evaluate(bad, run("bnp", bad))["rmse"] > 0.1
