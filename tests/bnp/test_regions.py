"""Region sweeps for large sparse networks (graph.regions, sweeps._region_sweep).

Each sweep reduces overlapping sub-boxes that hold every near pair; checked: the hop counts
against a plain breadth-first search, the cover, the truth kept through region sweeps (exact
and interval data, compiled kernel and numpy bit for bit), and whole solves.
"""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from test_chosen_combinations import inside, root, truth_of
from test_large_soundness import containing_truth

from locsolve.bnp import solve
from locsolve.bnp.prepare import prepare
from locsolve.bounds import kernel
from locsolve.bounds.contract import make_plan, sweep
from locsolve.generate import network
from locsolve.graph import hops, regions
from locsolve.options import Options


def hops_loop(measured):
    n = len(measured)
    out = np.full((n, n), n, dtype=np.int64)
    for s in range(n):
        out[s, s] = 0
        queue = deque([s])
        while queue:
            i = queue.popleft()
            for k in range(n):
                if measured[i][k] and out[s, k] == n:
                    out[s, k] = out[s, i] + 1
                    queue.append(k)
    return out


@pytest.mark.parametrize("seed", range(4))
def test_hops_and_the_cover_of_near_pairs(seed):
    q = 2 + seed % 2
    p = network(70 + 10 * seed, q, radius=0.25 if q == 2 else 0.4, seed=seed)
    h = hops(p.measured)
    assert (h == hops_loop(p.measured)).all()
    size = 30 + 5 * seed
    regs = regions(p.measured, size)
    covered = np.zeros_like(p.measured)
    for r in regs:
        assert len(r) == size and (np.diff(r) > 0).all()
        covered[np.ix_(r, r)] = True
    near = (h == 1) | (h == 2)
    assert covered[near].all()
    assert regions(p.measured, p.n)[0].tolist() == list(range(p.n))


def plan_with_regions(p):
    """The plan of ``p`` with regions of 30 points (use_regions gives them to interval data
    only; the sweeps are sound for any data, so exact data is swept with them here too)."""
    opts = Options.from_problem(p, regions_above=40, region_points=30, tolerance=1.0)
    plan = prepare(p, opts).plan
    assert plan.regions is None  # an explicit tolerance: no path widths, no regions
    plan.regions = regions(p.measured, 30)
    plan.region_plans = [make_plan(30, p.dimension, axes_per_sweep=opts.axes(30),
                                   pivots=opts.pivot_count(30)) for _ in plan.regions]
    assert len(plan.regions) > 1
    return plan


@pytest.mark.parametrize("q,noise", [(2, 0.0), (2, 1e-3), (3, 0.0)])
def test_region_sweeps_keep_the_truth_and_numpy_matches(q, noise, monkeypatch):
    n = 60 if q == 2 else 45
    p = network(n, q, radius=0.3 if q == 2 else 0.5, noise_distance=noise, seed=2)
    plan = plan_with_regions(p)
    s = truth_of(p)
    p = containing_truth(p, s)
    scale, lo, hi = root(p)
    a, b = lo.copy(), hi.copy()
    compiled = kernel.compiled
    for part in range(3):
        monkeypatch.setattr(kernel, "compiled", compiled)
        got = sweep(plan, a, b, part)
        monkeypatch.setattr(kernel, "compiled", None)
        want = sweep(plan, a, b, part)
        for g, w in zip(got[:2], want[:2]):
            assert ((g == w) | (np.isnan(g) & np.isnan(w))).all(), part
        assert got[2] == want[2] and not want[2]
        assert (want[0] >= a).all() and (want[1] <= b).all()
        assert (want[1] - want[0] < b - a).any(), "a region sweep reduced nothing"
        a, b = want[0], want[1]
        assert inside(s / scale, a, b, 1e-12), f"region sweep {part} cut the truth"


def test_whole_solve_with_regions_holds_the_truth_and_signs_switch_them_off():
    p = network(80, 2, radius=0.23, noise_distance=1e-3, seed=4)
    s = truth_of(p)
    p = containing_truth(p, s)
    options = dict(regions_above=40, region_points=40)
    assert prepare(p, Options.from_problem(p, **options)).plan.regions is not None
    # a few boxes (the whole solve takes about 30 s): the truth in a solution or pending box
    r = solve(p, save_tree=True, max_boxes=4, certify=False, **options)
    boxes = [t for t in r.tree if t.kind in ("solution", "pending")]
    assert boxes and any(inside(s, t.lower, t.upper, 1e-9) for t in boxes), "truth lost"
    signed = network(80, 2, radius=0.23, noise_distance=1e-3, orient_fraction=1e-4, seed=4)
    assert signed.orientations
    assert prepare(signed, Options.from_problem(signed, **options)).plan.regions is None


def test_regions_only_where_far_pairs_have_path_widths_and_they_pay():
    """Exact data (one width: a pair in no region would stay wider than it), a dense network
    (too many regions to pay), regions too small to hold a pair: no regions, and the exact
    70-point network still solves completely."""
    exact = network(70, 2, radius=0.25, noise_distance=0.0, seed=1)
    options = dict(regions_above=40, region_points=30)
    assert prepare(exact, Options.from_problem(exact, **options)).plan.regions is None
    r = solve(exact, time_limit=60, certify=False, **options)
    assert str(r.status) == "complete" and r.solutions
    noisy = network(80, 2, radius=0.23, noise_distance=1e-3, seed=4)
    assert prepare(noisy, Options.from_problem(noisy, regions_above=40,
                                               region_points=40)).plan.regions is not None
    dense = network(100, 2, radius=0.5, noise_distance=1e-3, seed=1)
    assert prepare(dense, Options.from_problem(dense)).tolerances is not None
    assert prepare(dense, Options.from_problem(dense)).plan.regions is None
    assert regions(dense.measured, 50, limit=3) is None
    for size in (1, 3):
        plan = prepare(noisy, Options.from_problem(noisy, regions_above=40,
                                                   region_points=size)).plan
        assert plan.regions is None
    assert regions(noisy.measured, 1) is None
    two = regions(noisy.measured, 2)  # pairs only: still a cover, and it ends
    assert all(len(r) == 2 for r in two)
