"""The fast paths of small problems give the very numbers of the plain ones (issue: batches
of small problems): the sampled radius's walks taken together are the walks one by one, the
cell sweep's per-axis distances are the per-cell ones, the dense normal equations without
rows between two variables are the bincount's, and the graph facts kept for a campaign's
snapshots are those computed afresh.  Bitwise, not approximately."""

from __future__ import annotations

import numpy as np
import pytest

import locsolve
from locsolve import generate
from locsolve.anchors import reach
from locsolve.bnp import prepare as prep
from locsolve.bounds.interval import down, up
from locsolve.estimate import _signs_kept, fit_model
from locsolve.flips import find_flips
from locsolve.graph import is_connected, rigidity
from locsolve.sampling import SAMPLE_BISECTIONS, _angles_kept, _box_test, _farthest_all, _sample_directions
from locsolve.uncertainty import (
    _cell_edges,
    cell_sweep,
    initial_boxes,
    neighbour_table,
    sweep,
)


def one_by_one_meets(problem, lower, upper):
    """The box test of one configuration, pair by pair as before the batched one."""
    n, q = lower.shape[0], problem.dimension
    iu, ju = np.triu_indices(n, 1)
    L, U = lower[iu, ju], upper[iu, ju]
    held = np.array(sorted(problem.anchors), dtype=np.intp)
    at_anchor = np.array([problem.anchors[i] for i in held], dtype=np.float64).reshape(-1, q)
    reaches = np.array([reach(problem, i) for i in held], dtype=np.float64)
    from locsolve.angles import all_angles, cos_table

    angles = all_angles(problem)
    table = cos_table(angles) if angles else None

    def meets(Y):
        d = Y[iu] - Y[ju]
        s = np.einsum("pk,pk->p", d, d)
        if not ((s >= L) & (s <= U)).all() or not _signs_kept(problem, Y):
            return False
        if table is not None and not _angles_kept(Y, table):
            return False
        off = Y[held] - at_anchor
        return bool((np.sqrt(np.einsum("pk,pk->p", off, off)) <= reaches).all())

    return meets


def one_by_one_walk(E, free, h, meets, size, rng):
    """The walk of one direction: doubling while inside, then bisections (the reference)."""
    top = float(np.abs(h).max())
    if not (np.isfinite(h).all() and top > 0):
        return None

    def at(alpha):
        Y = E.copy()
        Y[free] += alpha * h
        return Y

    sign = 1.0 if rng.random() < 0.5 else -1.0
    lo, hi = 0.0, sign * 1e-6 * size / top
    while abs(hi) * top < size and meets(at(hi)):
        lo, hi = hi, 2.0 * hi
    for _ in range(SAMPLE_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if meets(at(mid)) else (lo, mid)
    return None if lo == 0.0 else at(lo)


def _problems():
    yield generate.campaign(dim=2, robots=1, poses=3, seed=3)
    yield generate.campaign(dim=2, robots=1, poses=2, anchor_sigma=0.05, seed=4)
    yield generate.campaign(dim=2, robots=1, poses=2, bearings=True, seed=5)
    yield generate.campaign(dim=3, robots=1, poses=2, seed=6)
    yield generate.network(7, 2, noise_distance=0.01, orient_fraction=0.05, seed=7)


@pytest.mark.parametrize("k", range(5))
def test_the_walks_together_are_the_walks_one_by_one(k, kernel):
    problem = list(_problems())[k]
    r = locsolve.solve(problem)
    s = r.solutions[0]
    E = s.estimate if problem.anchors else s.coordinates
    fit = fit_model(problem)
    D = _sample_directions(fit, E, np.random.default_rng(1), 12)
    assert D is not None
    hs = [D[:, j].reshape(-1, problem.dimension) for j in range(D.shape[1])]
    hs.append(np.zeros_like(hs[0]))  # a direction without motion: no walk, no draw
    size = float(np.sqrt(s.upper.max()))
    reference = one_by_one_meets(problem, s.lower, s.upper)
    rng_a, rng_b = np.random.default_rng(9), np.random.default_rng(9)
    want = [one_by_one_walk(E, fit.free, h, reference, size, rng_a) for h in hs]
    got = _farthest_all(E, fit.free, hs, _box_test(problem, s.lower, s.upper, E, fit.free),
                        size, rng_b)
    assert any(w is not None for w in want)
    for a, b in zip(want, got):
        assert (a is None) == (b is None)
        if a is not None:
            assert np.array_equal(a, b)
    assert rng_a.random() == rng_b.random()  # the same draws, in the same order
    # the batched test on any configurations: the one-by-one verdicts
    rng = np.random.default_rng(2)
    Ys = E[None] + rng.normal(scale=0.05, size=(40,) + E.shape)
    Ys[:, [i for i in range(problem.n) if i not in set(fit.free.tolist())]] = \
        E[[i for i in range(problem.n) if i not in set(fit.free.tolist())]]
    batched = _box_test(problem, s.lower, s.upper, E, fit.free)(Ys)
    assert batched.tolist() == [reference(Y) for Y in Ys]
    assert _box_test(problem, s.lower, s.upper)(Ys).tolist() == batched.tolist()


@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_sampled_distances_at_once_are_the_ones_by_one(q):
    """sampled_radius's distances of every configuration found at once (one norm over
    (k, n, q)): the running maximum of each one's, as before."""
    rng = np.random.default_rng(q)
    for _ in range(50):
        n, k = int(rng.integers(1, 12)), int(rng.integers(1, 9))
        E = rng.normal(size=(n, q)) * 10.0 ** rng.integers(-3, 4)
        found = [E + rng.normal(size=(n, q)) * 10.0 ** rng.integers(-8, 3) for _ in range(k)]
        want = np.zeros(n)
        for Y in found:
            want = np.maximum(want, np.linalg.norm(Y - E, axis=1))
        got = np.maximum(np.zeros(n), np.linalg.norm(np.array(found) - E, axis=2).max(axis=0))
        assert np.array_equal(got.view(np.int64), want.view(np.int64))


def per_cell_sweep(Xlo, Xhi, lower, upper, table, grid):
    """The cell sweep cell by cell over (b, K, C, q), as before the per-axis one."""
    n, q = Xlo.shape
    edges, cells = _cell_edges(Xlo, Xhi, grid)
    axis = np.arange(q)
    I = np.arange(n)
    clo, chi = edges[I][:, axis, cells], edges[I][:, axis, cells + 1]
    J = table
    pad = J < 0
    Jc = np.maximum(J, 0)
    blo, bhi = Xlo[Jc], Xhi[Jc]
    L = np.where(pad, 0.0, lower[I[:, None], Jc])
    U = np.where(pad, np.inf, upper[I[:, None], Jc])
    dlo = down(clo[:, None, :, :] - bhi[:, :, None, :])
    dhi = up(chi[:, None, :, :] - blo[:, :, None, :])
    near = np.maximum(down(np.where(dlo > 0, dlo * dlo, np.where(dhi < 0, dhi * dhi, 0.0))), 0.0)
    far = up(np.maximum(dlo * dlo, dhi * dhi))
    s_lo, s_hi = near[..., 0], far[..., 0]
    for k in range(1, q):
        s_lo, s_hi = down(s_lo + near[..., k]), up(s_hi + far[..., k])
    ok = ((s_lo <= U[:, :, None]) & (s_hi >= L[:, :, None])).all(axis=1)
    some = ok.any(axis=1)
    lo = np.where(ok[:, :, None], clo, np.inf).min(axis=1)
    hi = np.where(ok[:, :, None], chi, -np.inf).max(axis=1)
    return (np.where(some[:, None], np.maximum(Xlo, lo), Xlo),
            np.where(some[:, None], np.minimum(Xhi, hi), Xhi))


@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_cell_sweep_per_axis_is_the_cell_by_cell_one(q):
    rng = np.random.default_rng(q)
    cut = 0
    for _ in range(30):
        n = int(rng.integers(4, 10))
        X = rng.uniform(0, 10, (n, q))
        D = ((X[:, None] - X[None]) ** 2).sum(-1)
        w = rng.uniform(0.0, 0.2, (n, n))
        w = w + w.T
        lower, upper = np.maximum(D * (1 - w), 0.0), D * (1 + w)
        np.fill_diagonal(lower, 0.0)
        np.fill_diagonal(upper, 0.0)
        fixed = {i: (X[i], float(rng.choice([0.0, 0.05]))) for i in range(q + 1)}
        Xlo, Xhi = sweep(*initial_boxes(lower, upper, q, fixed), lower, upper)
        table = neighbour_table(lower, upper, fixed, count=3)
        table[rng.uniform(size=table.shape) < 0.2] = -1  # padding too
        for grid in (2, 4, 8):
            want = per_cell_sweep(Xlo, Xhi, lower, upper, table, grid)
            got = cell_sweep(Xlo, Xhi, lower, upper, table, grid)
            assert np.array_equal(want[0], got[0]) and np.array_equal(want[1], got[1])
            cut += not np.array_equal(got[0], Xlo)
    assert cut  # the sweeps did cut


def test_dense_without_rows_between_variables_is_the_bincounts():
    problem = generate.campaign(dim=2, robots=1, poses=3, seed=8)  # poses range anchors only
    fit = fit_model(problem, problem.lower, problem.upper)
    fit.mu = 1.0
    X = np.random.default_rng(0).uniform(0, 8, (problem.n, 2))
    _, _, parts, blocks = fit.system(X)
    vi, vj = parts[0], parts[1]
    assert not ((vi < fit.nf) & (vj < fit.nf)).any()
    N = fit.nf * 2
    want = np.bincount(np.zeros(0, dtype=np.intp), np.zeros(0), minlength=N * N).astype(
        np.float64).reshape(N, N)
    for p in range(2):
        for s in range(2):
            want[np.arange(fit.nf) * 2 + p, np.arange(fit.nf) * 2 + s] += blocks[:, p, s]
    assert np.array_equal(fit.dense(parts, blocks), want)


def test_the_graph_facts_kept_are_those_computed_afresh():
    p = generate.network(9, 2, noise_distance=0.01, orient_fraction=0.05, seed=3)
    prep._graph_facts.clear()
    first = prep.graph_facts(p.measured, 2, None, tuple(p.orientations))
    kept = prep.graph_facts(p.measured.copy(), 2, None, tuple(p.orientations))
    assert kept is first  # kept, not recomputed
    rig = rigidity(p.measured, 2)
    flips = tuple(find_flips(p.measured, 2, p.orientations)) if rig.rigid and is_connected(
        p.measured) else ()
    assert first == (rig, rig.rigid, flips)
    # another graph, or other signs: its own facts
    other = p.measured.copy()
    other[0, 1:] = other[1:, 0] = False
    assert prep.graph_facts(other, 2, None, ())[0] == rigidity(other, 2)
    # a solve with the facts kept is a solve without them
    a = locsolve.solve(p)
    prep._graph_facts.clear()
    b = locsolve.solve(p)
    assert [s.coordinates.tolist() for s in a.solutions] == \
        [s.coordinates.tolist() for s in b.solutions]
    assert a.ambiguities == b.ambiguities and a.stats.boxes_total == b.stats.boxes_total


def every_row_reseat(fit, X, tables):
    """The reseat with every point's candidates, as before the free points' alone."""
    from locsolve.levenberg import _point_costs, _trilaterations

    nb, nv, nw = tables
    cand = _trilaterations(X, nb, nv, fit.q)
    if cand.shape[1] == 0:
        return None
    here = _point_costs(X, nb, nv, nw, X[:, None, :])[:, 0]
    with np.errstate(invalid="ignore"):
        there = _point_costs(X, nb, nv, nw, np.nan_to_num(cand, nan=0.0))
    there[np.isnan(cand).any(axis=-1)] = np.inf
    best = np.argmin(there, axis=1)
    gain = here - there[np.arange(fit.n), best]
    move = np.zeros(fit.n, dtype=bool)
    move[fit.free] = gain[fit.free] > 1.0
    move[fit.prior] = False
    if not move.any():
        return None
    Y = X.copy()
    Y[move] = cand[move, best[move]]
    return Y


@pytest.mark.parametrize("k", range(5))
def test_the_reseat_of_the_free_points_is_the_reseat_of_every_point(k):
    from locsolve.levenberg import _neighbours, _reseat

    problem = [generate.network(8, 2, noise_distance=0.01, seed=1),
               generate.network(8, 3, noise_distance=0.01, seed=2),
               generate.campaign(dim=2, robots=2, poses=3, seed=3),
               generate.campaign(dim=2, robots=2, poses=2, anchor_sigma=0.05, seed=4),
               generate.campaign(dim=3, robots=1, poses=3, seed=5)][k]
    fit = fit_model(problem)
    tables = _neighbours(fit)
    rng = np.random.default_rng(k)
    moved = 0
    for _ in range(20):
        X = np.asarray(problem.truth, dtype=float) + rng.normal(scale=rng.choice([0.05, 1.0]),
                                                                size=(problem.n, problem.dimension))
        want, got = every_row_reseat(fit, X, tables), _reseat(fit, X, tables)
        assert (want is None) == (got is None)
        if want is not None:
            assert np.array_equal(want, got)
            moved += 1
    assert moved  # some points did move
