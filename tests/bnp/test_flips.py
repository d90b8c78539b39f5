"""Flips (issue 22): the hinges of the measured graph against brute force, the flatness proof
against configurations that do flatten, and whole solves on networks with a point of
``dimension`` neighbours or a cluster on a hinge: the truth and its twin (built here by a
reflection of our own, not the solver's) lie in distinct solutions, and the count says what
is proven."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from locsolve.bnp import solve
from locsolve.bnp.local import flat_free, region_key
from locsolve.flips import find_flips, hinges
from locsolve.graph import connected_components, is_connected
from locsolve.io.hdf5 import read_result, write_result
from locsolve.problem import Orientation, Problem
from locsolve.report import count_phrase, summary


def brute_hinges(measured, q):
    n = len(measured)
    out = []
    for H in combinations(range(n), q):
        keep = np.setdiff1d(np.arange(n), H)
        if len(connected_components(measured[np.ix_(keep, keep)])) > 1:
            out.append(tuple(H))
    return out


def test_hinges_are_every_separating_set_of_dimension_points():
    rng = np.random.default_rng(0)
    tried = 0
    for _ in range(400):
        n, q = int(rng.integers(5, 12)), int(rng.integers(1, 4))
        M = np.triu(rng.random((n, n)) < rng.uniform(0.2, 0.7), 1)
        M = M | M.T
        # connected, and no smaller set separates (as in a rigid graph)
        if not is_connected(M) or (q > 1 and brute_hinges(M, q - 1)):
            continue
        tried += 1
        assert hinges(M, q) == (brute_hinges(M, q) if n > q + 1 else [])
    assert tried > 50


def own_reflection(T, hinge, points):
    """T with ``points`` mirrored through the affine hull of ``hinge`` (least squares on
    the hinge's own basis: independent of locsolve.embed.reflect)."""
    H = T[list(hinge)]
    base = H[0]
    E = (H[1:] - base).T  # q x (q - 1)
    Q, _ = np.linalg.qr(E) if E.size else (np.zeros((T.shape[1], 0)), None)
    Y = T.copy()
    for i in points:
        v = T[i] - base
        along = Q @ (Q.T @ v)
        Y[i] = base + along - (v - along)
    return Y


def hinged(q, *, cluster, lift, seed):
    """A rigid noisy network of complete blocks (a chain of blocks of q + 3 points sharing
    q + 1 points, each block complete), and a cluster of ``cluster`` points measured to each
    other and to exactly one hinge of q points of it, ``lift`` off the hinge's hyperplane:
    (problem, hinge, cluster indices).  Ranges +- 3e-3 around the true distances."""
    rng = np.random.default_rng(seed)
    blocks, size, n0 = 3, q + 3, 0
    pts, pairs = [], set()
    for b in range(blocks):
        start = 0 if b == 0 else n0 - (q + 1)
        new = size if b == 0 else size - (q + 1)
        pts.extend(rng.uniform(0, 1, (new, q)) + np.r_[0.8 * b, np.zeros(q - 1)])
        members = list(range(start, n0 + new))
        n0 += new
        pairs |= {(i, k) for i, k in combinations(members, 2)}
    T = np.array(pts)
    hinge = tuple(range(n0 - q, n0))
    H = T[list(hinge)]
    normal = np.linalg.svd(H[1:] - H[0])[2][-1]
    centre = H.mean(axis=0)
    add = [centre + lift * normal + 0.3 * rng.standard_normal(q) * np.r_[np.ones(q - 1), 0.3]
           for _ in range(cluster)]
    T = np.vstack([T, add])
    n = len(T)
    idx = list(range(n0, n))
    pairs |= {(i, k) for i, k in combinations(idx, 2)}
    pairs |= {(h, i) for h in hinge for i in idx}
    lower, upper = np.zeros((n, n)), np.zeros((n, n))
    measured = np.zeros((n, n), dtype=bool)
    unknown = 4.0 * q
    upper[:] = unknown ** 2
    np.fill_diagonal(upper, 0.0)
    for i, k in pairs:
        d = float(np.linalg.norm(T[i] - T[k]))
        lower[i, k] = lower[k, i] = max(d - 3e-3, 0.0) ** 2
        upper[i, k] = upper[k, i] = (d + 3e-3) ** 2
        measured[i, k] = measured[k, i] = True
    p = Problem(labels=tuple(f"P{i}" for i in range(n)), dimension=q, lower=lower,
                upper=upper, measured=measured, unknown_max=unknown, truth=T)
    return p, hinge, tuple(idx)


@pytest.mark.parametrize("q,cluster", [(2, 1), (2, 3), (3, 1), (3, 2)])
def test_the_flip_of_a_cluster_on_a_hinge_is_found(q, cluster):
    p, hinge, idx = hinged(q, cluster=cluster, lift=0.3, seed=q)
    flips = find_flips(p.measured, q)
    assert [(f.points, f.hinge) for f in flips] == [(idx, hinge)]
    assert "flip" in flips[0].describe(p.labels)


def test_an_orientation_sign_across_the_hinge_fixes_the_flip():
    p, hinge, idx = hinged(2, cluster=1, lift=0.3, seed=2)
    face, apexes = hinge, (idx[0], 0)  # the moving point and a point of the rest
    signed = Orientation(face=face, apexes=apexes, sign=1)
    assert find_flips(p.measured, 2, [signed]) == []
    inside = Orientation(face=face, apexes=(0, 1), sign=1)  # one side only: still a flip
    assert len(find_flips(p.measured, 2, [inside])) == 1


@pytest.mark.parametrize("q", [2, 3])
def test_flat_free_never_claims_a_simplex_that_flattens(q):
    """Sound: boxes around a flat simplex (random, random widths) are never flat-free; and
    a simplex well off flat with narrow ranges is (the proof has power)."""
    rng = np.random.default_rng(10 + q)
    for _ in range(60):
        F = np.zeros((q + 1, q))
        F[:, : q - 1] = rng.uniform(0, 1, (q + 1, q - 1))  # all in one hyperplane
        s = ((F[:, None] - F[None]) ** 2).sum(-1)
        lo = np.maximum(s - rng.uniform(0, 0.05, s.shape), 0.0)
        hi = s + rng.uniform(0, 0.05, s.shape)
        lo, hi = np.minimum(lo, lo.T), np.maximum(hi, hi.T)
        np.fill_diagonal(lo, 0.0)
        np.fill_diagonal(hi, 0.0)
        assert not flat_free(lo, hi, np.arange(q + 1)[None]).any()
    X = np.vstack([np.eye(q), np.zeros(q), ])  # a unit simplex corner: far from flat
    s = ((X[:, None] - X[None]) ** 2).sum(-1)
    assert flat_free(np.maximum(s - 1e-3, 0.0) * (1 - np.eye(q + 1)), s + 1e-3 * (1 - np.eye(q + 1)),
                     np.arange(q + 1)[None]).all()


def test_region_keys_tell_twins_apart_in_3d():
    p, hinge, idx = hinged(3, cluster=1, lift=0.3, seed=3)
    T = p.truth
    Y = own_reflection(T, hinge, idx)
    simp = np.array([list(hinge) + [idx[0]], list(hinge) + [0]])
    assert region_key(T, simp) != region_key(Y, simp)
    assert region_key(T, simp) == region_key(-T, simp)  # a reflection of the whole: the same


def containing(result, C):
    s = ((C[:, None] - C[None]) ** 2).sum(-1)
    pad = 1e-9 * (1.0 + s)
    return [j for j, S in enumerate(result.solutions)
            if ((s >= S.lower - pad) & (s <= S.upper + pad)).all()]


@pytest.mark.parametrize("q,cluster,seed", [(2, 1, 1), (2, 3, 2), (3, 1, 3), (3, 2, 5)])
def test_the_truth_and_its_twin_are_distinct_solutions(q, cluster, seed, tmp_path):
    p, hinge, idx = hinged(q, cluster=cluster, lift=0.3, seed=seed)
    Y = own_reflection(p.truth, hinge, idx)
    sY = ((Y[:, None] - Y[None]) ** 2).sum(-1)
    assert np.all((sY >= p.lower) & (sY <= p.upper) | ~p.measured)  # the twin meets every range
    r = solve(p, time_limit=60)
    assert str(r.status) == "complete"
    a, b = containing(r, p.truth), containing(r, Y)
    assert a and b and any(i != j for i in a for j in b), (a, b, len(r.solutions))
    assert len(r.solutions) >= 2
    assert [(f.points, f.hinge) for f in r.ambiguities] == [(idx, hinge)]
    s = summary(r)
    assert s["ambiguities"][0]["points"] == [p.labels[i] for i in idx]
    back = read_result(write_result(r, tmp_path / "r.h5"))
    assert [(f.points, f.hinge) for f in back.ambiguities] == [(idx, hinge)]
    assert [x.proof for x in back.solutions] == [x.proof for x in r.solutions]
    assert count_phrase(summary(back)) == count_phrase(s)


def test_a_count_is_a_claim():
    """``N solutions`` only when each is proven; otherwise ``at least`` with the split."""
    sol = lambda proof: {"proof": proof}  # noqa: E731
    assert count_phrase({"solutions": [sol("unique"), sol("narrow")]}) == "2 solutions"
    assert count_phrase({"solutions": [sol("narrow"), sol(None)]}) == (
        "at least 2 solutions (1 proven single, 1 region that may hold more)")
    assert count_phrase({"solutions": [sol(None)]}) == (
        "at least 1 solution (0 proven single, 1 region that may hold more)")


def test_a_regions_spread_bounds_how_far_its_points_move():
    """Generated 2-D 30, seed 202 (four regions: two wide ones): configurations of a region's
    box (its coordinates, and others pulled into the box from perturbed starts), put in the
    frame the spread names, differ point by point by at most the spread."""
    from test_newton import _gauge

    from locsolve.bounds.newton import coordinate_box
    from locsolve.embed import pull, residual
    from locsolve.generate import network

    p = network(30, 2, radius=0.380999060763646, noise_distance=1e-3, seed=202)
    r = solve(p, time_limit=60)
    regions = [s for s in r.solutions if not s.proof]
    assert regions and all(s.spread is not None for s in regions)
    rng = np.random.default_rng(5)
    moved = 0
    for s in regions:
        lo, hi = np.maximum(s.lower, p.lower), np.minimum(s.upper, p.upper)
        gauge = coordinate_box(s.lower, s.upper, 2)[3]
        assert tuple(gauge[:2]) == s.spread_frame
        X = np.asarray(s.coordinates)
        ZX, _ = _gauge(X, gauge)
        for _ in range(8):
            Y = pull(X + 0.02 * rng.standard_normal(X.shape), lo, hi, margin=0.1, iterations=100)
            if residual(Y, lo, hi) > 0:
                continue
            ZY, _ = _gauge(Y, gauge)
            d = np.linalg.norm(ZX - ZY, axis=1)
            assert (d <= s.spread * (1 + 1e-9) + 1e-12).all()
            moved += 1
    assert moved >= 5


def test_a_narrow_box_that_holds_proven_twins_is_split(monkeypatch):
    """The hinged 2-D network with a 3-point cluster: its twins differ by less than the
    solution width on every pair, so the root box is one solution box by the widths alone;
    the twins' simplices cannot flatten, so the box is split: 2 solutions.  The control:
    without the twin check of narrow boxes, 1."""
    from locsolve.bnp.prepare import Setup

    p, _hinge, _idx = hinged(2, cluster=3, lift=0.3, seed=2)
    r = solve(p, time_limit=60)
    assert len(r.solutions) == 2 and all(s.proof == "narrow" for s in r.solutions)
    monkeypatch.setattr(Setup, "twin_pair", lambda self, lo, hi, stop=None: (None, None))
    assert len(solve(p, time_limit=60).solutions) == 1


def test_boxes_joined_through_a_pending_box_are_not_keyed_apart():
    """The review's case: a point measured to two others only, its two sides in two touching
    solution boxes A and B whose ranges keep it off the line, and a pending box P where it
    may cross the line (a path of configurations runs A -> P -> B).  The keys must come from
    a hull that holds P: one solution (keyed from A and B alone, two)."""
    from locsolve.bnp.box import Box
    from locsolve.bnp.finish import finish
    from locsolve.bnp.prepare import prepare
    from locsolve.bnp.search import SearchRecord
    from locsolve.embed import squared_distances
    from locsolve.options import make

    base = [[0, 0], [1, 0], [0.5, 0.8]]
    X = np.array(base + [[0.5, 0.3]], float)
    Y = np.array(base + [[0.5, -0.3]], float)  # its twin through the line of P0, P1
    n, U = 4, 3.0
    meas = np.zeros((n, n), bool)
    for i, k in [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)]:
        meas[i, k] = meas[k, i] = True
    S = squared_distances(X)
    lower, upper = np.zeros((n, n)), np.full((n, n), U * U)
    np.fill_diagonal(upper, 0)
    for i, k in zip(*np.nonzero(np.triu(meas, 1))):
        lower[i, k] = lower[k, i] = S[i, k] - 1e-3
        upper[i, k] = upper[k, i] = S[i, k] + 1e-3
    for i in (0, 1):  # P3 can pass through the line of P0, P1 (squared distance 0.25 there)
        lower[i, 3] = lower[3, i] = 0.2
        upper[i, 3] = upper[3, i] = 0.36
    p = Problem(labels=tuple(f"P{i}" for i in range(n)), dimension=2, lower=lower,
                upper=upper, measured=meas, unknown_max=U)
    setup = prepare(p, make())
    sc = setup.scale
    rlo, rhi = setup.root

    def box(lo_over, hi_over, point=None, path=()):
        lo, hi = rlo.copy(), rhi.copy()
        for (i, k), v in lo_over.items():
            lo[i, k] = lo[k, i] = v / sc
        for (i, k), v in hi_over.items():
            hi[i, k] = hi[k, i] = v / sc
        return Box(lo, hi, path, point=None if point is None else point / np.sqrt(sc))

    off = {(0, 3): 0.33, (1, 3): 0.33}
    A = box({**off, (2, 3): 0.2}, {(2, 3): 0.7}, X, (0, 0))
    B = box({**off, (2, 3): 0.7}, {(2, 3): 1.3}, Y, (0, 1))
    P = box({(2, 3): 0.2}, {(0, 3): 0.33, (1, 3): 0.33, (2, 3): 1.3}, None, (1,))
    for y in np.linspace(0.3, -0.3, 601):  # the path: every configuration in A, B or P
        s = squared_distances(np.array(base + [[0.5, y]]) / np.sqrt(sc))
        assert any(((s >= b.lower - 1e-15) & (s <= b.upper + 1e-15)).all() for b in (A, B, P))
    r = finish(p, setup, [SearchRecord(solutions=[A, B], pending=[P])])
    assert str(r.status) == "incomplete" and len(r.solutions) == 1
    # the control: without the pending box the two are proven apart (a complete search that
    # had emptied P instead)
    assert len(finish(p, setup, [SearchRecord(solutions=[A, B])]).solutions) == 2


def test_a_network_solved_by_components_reports_their_flips():
    """Two copies of a hinged network, unconnected (solved by components): each component
    has its flip and its two solutions; the result names both flips in the problem's labels,
    in the JSON summary and in the rendered summary."""
    import io

    from rich.console import Console

    from locsolve.report import render

    p1, hinge, idx = hinged(2, cluster=1, lift=0.3, seed=1)
    m = p1.n
    n = 2 * m
    lower, upper = np.zeros((n, n)), np.full((n, n), (2 * p1.unknown_max) ** 2)
    np.fill_diagonal(upper, 0.0)
    measured = np.zeros((n, n), dtype=bool)
    for off in (0, m):
        part = slice(off, off + m)
        lower[part, part], upper[part, part] = p1.lower, p1.upper
        measured[part, part] = p1.measured
    p = Problem(labels=tuple(f"Q{i}" for i in range(n)), dimension=2, lower=lower,
                upper=upper, measured=measured, unknown_max=2 * p1.unknown_max)
    r = solve(p, components="on", time_limit=60)
    assert [len(c.solutions) for c in r.components if c.solved] == [2, 2]
    want = [(idx, hinge), (tuple(i + m for i in idx), tuple(h + m for h in hinge))]
    assert [(f.points, f.hinge) for f in r.ambiguities] == want
    s = summary(r)
    assert [a["points"] for a in s["ambiguities"]] == [[f"Q{i}" for i in pts] for pts, _ in want]
    out = io.StringIO()
    render(s, Console(file=out, width=200))
    assert f"Q{idx[0] + m} flips through the line of" in out.getvalue()


def test_the_compiled_cut_table_is_the_python_search():
    """_cuts.c runs flips.cut_vertices for many removed sets: the same sets on random graphs
    (sparse and dense, disconnected too), with 0, 1 and 2 points removed."""
    from locsolve import flips

    assert flips._compiled() is not None, "the _cuts extension was not built"
    rng = np.random.default_rng(31)
    for _trial in range(40):
        n = int(rng.integers(3, 40))
        m = rng.uniform(size=(n, n)) < rng.uniform(0.05, 0.5)
        m = np.triu(m, 1)
        m = m | m.T
        adj = flips._neighbours(m)
        for k in (0, 1, 2):
            seeds = [tuple(int(x) for x in rng.choice(n, size=k, replace=False))
                     for _ in range(12)]
            assert flips.cut_table(adj, seeds) == flips.cut_table(adj, seeds, compiled=False)
