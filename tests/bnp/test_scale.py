"""Large networks beyond n^2 work per step (issue 25): the reductions and fits that make a
500- or 1000-point solve fit its time and memory, each checked against what it replaces or
against the truth of generated networks.

- the axis tables (``projection.axis_ends``, ``others_of``): the rows of the (A, m-2) table
  they replace, which a plan of 500 points no longer builds (0.5 GB);
- compiled smoothing (``_sweep.smooth_pass``): numpy's pass bit for bit, over every pivot or a
  list of them; a large smoothing's early end (``SETTLE_POINTS``) only ever looser than the
  passes to the end;
- region contraction (``sweeps.RegionSweep``: the regions with work only, each smoothed and
  swept in turn, settled regions carried to a box's halves, the halves' smoothing restricted
  to the regions swept): the truth stays inside every reduced box, down the branch that holds
  it, under both kernels;
- the large-network local test (``bnp/large_network.py``): its normal equations, pairs,
  first-order widths and cuts against the dense ones, and whole solves that keep the truth;
- the size limit of a region-by-region reduction (``limits.region_plan``, ``memory_estimate``).
"""

from __future__ import annotations

from unittest import mock

import numpy as np
import pytest
from test_chosen_combinations import inside, truth_of
from test_large_soundness import containing_truth, held, lost

from locsolve import generate, scenario_limits
from locsolve.anchors import fold
from locsolve.bnp import large_network, limits, local, solve
from locsolve.bnp.box import Box, split
from locsolve.bnp.prepare import prepare
from locsolve.bnp.search import _between
from locsolve.bounds import kernel, smoothing
from locsolve.bounds.contract import contract, make_plan
from locsolve.bounds.projection import TABLE_POINTS, _axes, axes_of, axis_ends, others_of
from locsolve.embed import normal_equations, squared_distances, upper_pairs
from locsolve.errors import ProblemSizeError
from locsolve.graph import is_connected, regions, rigidity
from locsolve.options import Options

#: slack of the truth checks, relative (as test_large_soundness: problem units, squared
#: distances of at most 2)
RTOL = 1e-12


def network(n: int, q: int = 2, *, degree: float = 10.0, noise: float = 1e-3, seed: int = 0):
    """The generated network of about ``degree`` neighbours of the first seed from ``seed``
    that is connected and generically rigid (the generator's limit lifted to the
    region-by-region one, as scripts/bench_scale.py does), and its truth's squared
    distances; the ranges stretched to the truth where a draw left it outside."""
    if q == 2:
        radius = float(np.sqrt(degree / ((n - 1) * np.pi))) * 1.1
    else:
        radius = float((degree / ((n - 1) * 4.0 / 3.0 * np.pi)) ** (1.0 / 3.0)) * 1.2
    for k in range(seed, seed + 50):
        with mock.patch.object(scenario_limits, "MAX_NODES", limits.MAX_REGION_POINTS):
            p = generate.network(n, q, radius=radius, noise_distance=noise, seed=k)
        if is_connected(p.measured) and rigidity(p.measured, q).rigid:
            s = truth_of(p)
            return containing_truth(p, s), s
    raise AssertionError(f"no rigid network of {n} points from seed {seed}")


def test_axis_tables_are_the_rows_of_the_full_table():
    for m in range(2, 30):
        a, b, others = axes_of(m)
        want = np.array([[i for i in range(m) if i not in (x, y)] for x, y in zip(a, b)],
                        dtype=np.intp).reshape(len(a), m - 2)
        assert others.dtype == want.dtype and np.array_equal(others, want)
        assert np.array_equal(others_of(m, a, b), want)
        ea, eb = axis_ends(m)
        assert np.array_equal(ea, a) and np.array_equal(eb, b) and not ea.flags.writeable
    m = TABLE_POINTS + 7  # above it the selected rows are made, not cut from the table
    sel = np.array([0, 5, 100, m * (m - 1) // 2 - 1])
    a, b, others = _axes(m, sel)
    full = axes_of(m)
    assert np.array_equal(others, full[2][sel]) and np.array_equal(a, full[0][sel])


def _random_bounds(rng, n: int, trial: int):
    X = rng.uniform(size=(n, 2))
    s = ((X[:, None] - X[None]) ** 2).sum(-1)
    lo = s * rng.uniform(0.0, 1.0, size=(n, n))
    hi = s * rng.uniform(1.0, 3.0, size=(n, n))
    lo, hi = np.minimum(lo, lo.T), np.maximum(hi, hi.T)
    unknown = rng.uniform(size=(n, n)) < 0.5
    unknown = unknown | unknown.T
    lo[unknown], hi[unknown] = 0.0, 4.0
    if trial % 5 == 0:
        hi[rng.uniform(size=(n, n)) < 0.05] = np.inf
    if trial % 7 == 0:
        lo[rng.uniform(size=(n, n)) < 0.05] = np.nan
    if trial % 11 == 0:  # not symmetric, a diagonal that is not 0
        lo = rng.uniform(size=(n, n))
        hi = lo + rng.uniform(size=(n, n))
    return np.sqrt(np.maximum(lo, 0.0)), np.sqrt(np.maximum(hi, 0.0))


def test_compiled_smoothing_is_numpys_pass_bit_for_bit():
    assert kernel.compiled is not None, "locsolve.bounds._sweep was not built"
    rng = np.random.default_rng(25)
    for trial in range(200):
        n = int(rng.integers(1, 45))
        lo, hi = _random_bounds(rng, n, trial)
        pivots = None
        if trial % 3 == 1 and n:
            pivots = rng.choice(n, int(rng.integers(1, n + 1)), replace=bool(trial % 2))
            pivots = pivots.astype(np.int64)
        a, b = lo.copy(), hi.copy()
        smoothing._pass_numpy(a, b, pivots=pivots)
        c, d = lo.copy(), hi.copy()
        smoothing._pass(c, d, pivots=pivots)
        for x, y in ((a, c), (b, d)):
            assert np.array_equal(x, y, equal_nan=True), trial
            assert (np.signbit(x) == np.signbit(y)).all(), trial
        if n:
            j = int(rng.integers(n))
            smoothing._pass_numpy(a, b, j)
            smoothing._pass(c, d, j)
            assert np.array_equal(a, c, equal_nan=True) and np.array_equal(b, d, equal_nan=True)


def test_smoothing_over_some_pivots_is_the_same_under_both_kernels(monkeypatch):
    rng = np.random.default_rng(3)
    for trial in range(40):
        n = int(rng.integers(3, 30))
        lo, hi = _random_bounds(rng, n, trial)
        lo2, hi2 = lo * lo, hi * hi
        pivots = np.sort(rng.choice(n, int(rng.integers(1, n + 1)), replace=False))
        got = smoothing.smooth(lo2, hi2, pivots=pivots)
        monkeypatch.setattr(kernel, "compiled", None)
        want = smoothing.smooth(lo2, hi2, pivots=pivots)
        monkeypatch.undo()
        assert np.array_equal(got[0], want[0], equal_nan=True), trial
        assert np.array_equal(got[1], want[1], equal_nan=True), trial
        assert got[2] == want[2], trial


def test_a_large_smoothing_ends_looser_than_every_pass_and_keeps_the_truth():
    p, s = network(160, seed=1)
    lower, upper = p.lower / p.upper.max(), p.upper / p.upper.max()
    settled = smoothing.smooth(lower, upper)
    with mock.patch.object(smoothing, "SETTLE_POINTS", 10 ** 9):
        full = smoothing.smooth(lower, upper, max_passes=50)
    assert settled[2] is None and full[2] is None
    # an early end only skips tightenings (every pass only tightens): looser, by rounding
    assert (settled[0] <= full[0]).all() and (settled[1] >= full[1]).all()
    width = np.maximum(full[1] - full[0], 1e-300)
    assert float(((full[0] - settled[0]) / width).max()) < 1e-6
    assert float(((settled[1] - full[1]) / width).max()) < 1e-6
    assert inside(s / p.upper.max(), settled[0], settled[1], RTOL)


def _setup(p, **options):
    p = fold(p)
    setup = prepare(p, Options.from_problem(p, **options))
    return p, setup


def _down_the_branch(q: int, n: int, seed: int, size: int, depths: int, max_sweeps: int
                     ) -> list[int]:
    """From the root, each box contracted with its regions (settled ones carried, the
    bisected pair's regions and the halves' smoothing as the search does) and bisected, the
    half that holds the truth taken, ``depths`` times: asserts the truth is inside every
    reduced box; the region sweeps of each contraction."""
    p, s = network(n, q, degree=10.0 if q == 2 else 12.0, seed=seed)
    p, setup = _setup(p, region_points=size)
    opts = setup.options
    plan = setup.plan
    if q == 3:  # (too dense a cover to pay, use_regions says: sound all the same)
        assert plan.regions is None
        plan.regions = regions(p.measured, size)
        plan.region_plans = [make_plan(size, q, axes_per_sweep=opts.axes(size),
                                       pivots=opts.pivot_count(size)) for _ in plan.regions]
    assert plan.regions is not None and len(plan.regions) > 1 and setup.root is not None
    truth = s / setup.scale
    box, settled, runs = Box(*setup.root), None, []
    for depth in range(depths):
        c = contract(plan, box.lower, box.upper, stall=opts.stall, max_sweeps=max_sweeps,
                     floor=setup.floor, cycle_stall=opts.cycle_stall, focus=box.split,
                     settled=settled)
        assert not c.empty, f"depth {depth}: the box holding the truth emptied"
        assert inside(truth, c.lower, c.upper, RTOL), f"depth {depth}: truth cut"
        assert c.settled is not None and c.region_sweeps > 0
        runs.append(c.region_sweeps)
        settled = c.settled
        halves = split(Box(c.lower, c.upper, box.path), setup.widths)
        box = next(h for h in halves if inside(truth, h.lower, h.upper, RTOL))
    return runs


def test_region_contraction_keeps_the_truth_down_its_branch(kernel):
    runs = _down_the_branch(2, 110, 2, size=30, depths=4, max_sweeps=60)
    # a half re-reduces the regions its bisection and their neighbours touch, not all of them
    assert min(runs[1:]) < runs[0]


def test_region_contraction_keeps_the_truth_down_its_branch_in_3d():
    """(The compiled kernel, where it is built: numpy's is bitwise the same,
    tests/bounds/test_sweep_kernel.py, and takes a minute here.)"""
    runs = _down_the_branch(3, 56, 1, size=20, depths=3, max_sweeps=30)
    assert min(runs[1:]) < runs[0]


def test_normal_equations_rows_and_cuts_of_large_networks():
    rng = np.random.default_rng(7)
    n, q = 9, 2
    iu, ju = upper_pairs(n)
    g, r = rng.normal(size=(len(iu), q)), rng.normal(size=len(iu))
    got = large_network.normal_equations(n, q, iu, ju, g, r)
    want = normal_equations(n, q, iu, ju, g, r)
    assert np.allclose(got[0], want[0], rtol=1e-13, atol=1e-13)
    assert np.allclose(got[1], want[1], rtol=1e-13, atol=1e-13)
    for _ in range(20):
        pts = rng.uniform(size=n) < 0.4
        rows = large_network._rows_of(n, pts)
        assert sorted(rows.tolist()) == np.flatnonzero(pts[iu] | pts[ju]).tolist()
    # the step of some points alone: that of the whole system with the others held
    moving = np.zeros(n, dtype=bool)
    moving[[1, 4, 5]] = True
    rows = large_network._rows_of(n, moving)
    step = large_network._moving_step(n, q, iu[rows], ju[rows], g[rows], r[rows], moving)
    assert step is not None
    N, b = want
    free = np.repeat(moving, q)
    Nf = N[np.ix_(free, free)]
    lam = 1e-9 * np.trace(Nf) / len(Nf) + np.finfo(float).tiny
    assert np.allclose(step.ravel(), np.linalg.solve(Nf + lam * np.eye(len(Nf)), -b[free]))
    # a cut between two configurations: the halves cover the box, each holds one of them
    X = rng.uniform(size=(n, q))
    Y = X.copy()
    Y[3] += 0.3
    S, T = squared_distances(X), squared_distances(Y)
    lower, upper = np.minimum(S, T) * 0.9, np.maximum(S, T) * 1.1
    at = _between(X, Y, (3, 7))
    assert min(S[3, 7], T[3, 7]) < at < max(S[3, 7], T[3, 7])
    left, right = split(Box(lower, upper, (1,)), 1.0, (3, 7), at=at)
    assert left.path == (1, 0) and right.path == (1, 1) and left.split == (3, 7)
    assert left.upper[3, 7] == right.lower[3, 7] == at == left.upper[7, 3]
    held_by = [[inside(Z, h.lower, h.upper, 0.0) for h in (left, right)] for Z in (S, T)]
    assert held_by in ([[True, False], [False, True]], [[False, True], [True, False]])


def test_first_order_widths_of_some_pairs_are_the_svds():
    p, _ = network(120, seed=3)
    p, setup = _setup(p)
    assert large_network.large(p.n) and setup.measured is not None and setup.root is not None
    X = np.sqrt(1.0 / setup.scale) * np.asarray(p.truth)  # a configuration of the box
    widths = setup.root[1] - setup.root[0]
    W = local.first_order_widths(X, setup.measured, widths)
    assert W is not None
    iu = np.triu_indices(p.n, 1)
    pick = np.random.default_rng(0).choice(len(iu[0]), 60, replace=False)
    pairs = np.stack([iu[0][pick], iu[1][pick]], axis=1)
    got = local.first_order_widths(X, setup.measured, widths, pairs=pairs)
    assert got is not None
    a, b = W[pairs[:, 0], pairs[:, 1]], got[pairs[:, 0], pairs[:, 1]]
    assert np.allclose(a, b, rtol=1e-9, atol=0.0)
    assert got[0, 0] == 0.0 and np.count_nonzero(got) == 2 * len(pairs)
    # a flex (a point measured to one other only): no widths, as the SVD's rank test says
    flex = setup.measured.copy()
    k = int(np.argmax(flex.sum(axis=1)))
    flex[k] = flex[:, k] = False
    flex[k, (k + 1) % p.n] = flex[(k + 1) % p.n, k] = True
    assert local.first_order_widths(X, flex, widths) is None
    assert local.first_order_widths(X, flex, widths, pairs=pairs) is None


@pytest.mark.parametrize("n,seed", [(130, 4), (160, 2)])
def test_whole_solves_of_large_networks_keep_the_truth(n, seed):
    """Above large_network.LARGE_POINTS (the large local test, region contraction, the settled
    regions and the configurations carried to a box's halves): the truth is in a solution
    box, or a pending one where the budget stopped the search."""
    p, s = network(n, seed=seed)
    r = solve(p, save_tree=True, time_limit=120, certify=False)
    assert r.components is None and r.status in ("complete", "incomplete")
    assert held(r, s) is not None, f"truth lost ({r.status}): {lost(r, s)}"


def test_a_large_networks_search_keeps_the_truth_down_two_boxes():
    """(The compiled kernel, where it is built: under numpy's, bitwise the same, the search
    takes 40 s; the numpy region contraction and smoothing are checked above.)"""
    p, s = network(104, seed=5)
    r = solve(p, save_tree=True, max_boxes=2, certify=False)
    assert held(r, s) is not None, f"truth lost ({r.status}): {lost(r, s)}"


def test_the_size_limit_of_a_region_by_region_reduction(monkeypatch):
    p, _ = network(130, seed=4)
    options = Options.from_problem(p)
    cover = limits.region_plan(p, options)
    assert cover is not None and len(cover) > 1
    assert limits.region_plan(p, Options.from_problem(p, tolerance=0.1)) is None
    exact, _ = network(130, seed=4, noise=0.0)
    assert limits.region_plan(exact, Options.from_problem(exact)) is None
    # above the whole-box limit a network reduced by regions is taken, up to its own limits
    monkeypatch.setattr(limits, "MAX_POINTS", 100)
    limits.check_size(p)
    with pytest.raises(ProblemSizeError, match=r"130 points in 2-D: at most 100 points in any"):
        limits.check_size(exact)  # (the whole box: the old limits)
    monkeypatch.setattr(limits, "MAX_REGION_POINTS", 120)
    with pytest.raises(ProblemSizeError, match="at most 120 points reduced region by region"):
        limits.check_size(p)
    monkeypatch.setattr(limits, "MAX_REGION_POINTS", 2000)
    monkeypatch.setattr(limits, "MAX_MEMORY", limits.memory_estimate(130, 2) - 1)
    with pytest.raises(ProblemSizeError, match=r"region by region it needs about .* of memory"):
        limits.check_size(p)


def test_the_memory_estimate_grows_with_the_representation():
    est = limits.memory_estimate
    assert est(1000, 2) < 2 * 2 ** 30 < est(2000, 2)  # 2-D 1000 points: within 2 GB
    assert est(500, 2) < 2 ** 30
    assert est(200, 2, signed=True) > 10 * est(200, 2)  # the signs' masks of every leaf
    assert est(200, 2, compiled=False) > 10 * est(200, 2)  # numpy's batch of 400 axes
    # a region's batch, not the whole box's
    assert est(500, 2, regions=[np.arange(50)], compiled=False) < 2 * est(500, 2)
    assert est(200, 2, signed=True) <= limits.MAX_MEMORY
