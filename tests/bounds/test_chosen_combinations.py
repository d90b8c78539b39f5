"""Chosen combinations (``pivots``: sweeps.choose): Algorithm 1 at a few pivots per leaf,
chosen by what they contribute, and in 3-D only the second-level axes through them.

Soundness with known truth (seeded random networks, 2-D and 3-D, exact and interval data,
n up to 40 with exact data, where the reduced ranges reach many internal units), the compiled
kernel against numpy bit for bit, and what the choice is (rows sorted, the pivots the points
tightest to both axis ends).
"""

from __future__ import annotations

import numpy as np
import pytest

from locsolve.bnp import solve
from locsolve.bounds import kernel
from locsolve.bounds.contract import choose, make_plan, sweep, sweep_numpy
from locsolve.bounds.projection import axes_of
from locsolve.bounds.smoothing import smooth
from locsolve.embed import orientation_sign, squared_distances
from locsolve.generate import network
from locsolve.problem import Orientation

try:
    from locsolve.bounds import _sweep
except ImportError:
    _sweep = None


def inside(s, lo, hi, rtol=1e-9):
    slack = rtol * (1.0 + np.abs(s))
    return bool(np.all(lo <= s + slack) and np.all(s <= hi + slack))


def truth_of(p):
    return squared_distances(np.asarray(p.truth))


def root(p):
    scale = float(p.upper[p.measured].max())
    lo, hi, conflict = smooth(p.lower / scale, p.upper / scale)
    assert conflict is None
    return scale, lo, hi


@pytest.mark.parametrize("q,n,noise", [(2, 30, 0.0), (2, 40, 0.0), (2, 24, 2e-3),
                                       (3, 14, 0.0), (3, 12, 2e-3)])
def test_truth_survives_chosen_sweeps(q, n, noise):
    """Six sweeps of chosen combinations from each smoothed root keep the truth inside (with
    signs from the truth for the oriented draws), and they reduce: the total width falls."""
    reduced = 0
    for seed in range(3):
        radius = {2: 0.45, 3: 0.7}[q]
        p = network(n, q, radius=radius, noise_distance=noise, orient_fraction=0.0, seed=seed)
        s = truth_of(p)
        scale, lo, hi = root(p)
        orientations = ()
        if seed == 1:  # a few true signs
            rng = np.random.default_rng(seed)
            X = np.asarray(p.truth)
            ors = []
            for _ in range(4):
                pts = [int(x) for x in rng.permutation(n)[: q + 2]]
                ors.append(Orientation(tuple(pts[:q]), (pts[q], pts[q + 1]),
                                       orientation_sign(X, pts[:q], pts[q:])))
            orientations = tuple(ors)
        plan = make_plan(n, q, orientations, axes_per_sweep=2 * n, pivots=4, seed=seed)
        assert plan.pivots == 4
        width = (hi - lo).sum()
        for step in range(6):
            lo, hi, empty = sweep(plan, lo, hi, part=step)
            assert not empty, (seed, step)
            assert inside(s / scale, lo, hi), f"sweep {step} cut the truth (seed {seed})"
            lo, hi, conflict = smooth(lo, hi)
            assert conflict is None
        reduced += (hi - lo).sum() < 0.9 * width
    assert reduced >= 2, reduced


def test_solve_with_chosen_combinations_keeps_the_truth():
    """Whole solves of 16-point networks (2-D, interval data) with the chosen combinations:
    the truth is inside a solution box."""
    for seed in range(2):
        p = network(16, 2, radius=0.6, noise_distance=1e-3, seed=seed)
        s = truth_of(p)
        r = solve(p, max_boxes=60, save_tree=True, components="off")
        assert r.parameters["pivots"] == "auto"
        held = [inside(s, x.lower, x.upper, 1e-7) for x in r.solutions]
        held += [inside(s, t.lower, t.upper, 1e-7) for t in r.tree if t.kind == "pending"]
        assert any(held), seed


@pytest.mark.parametrize("q", [2, 3])
def test_compiled_chosen_sweep_is_bitwise_numpy(q, monkeypatch):
    assert _sweep is not None, "locsolve.bounds._sweep was not built"
    emptied = 0
    for seed in range(6):
        n = {2: 18, 3: 10}[q]
        p = network(n, q, radius=0.6, noise_distance=[0.0, 1e-3, 2e-2][seed % 3], seed=seed)
        _scale, lo, hi = root(p)
        plan = make_plan(n, q, axes_per_sweep=n, pivots=2 + seed % 3, seed=seed)
        rng = np.random.default_rng(seed)
        for step in range(5):
            monkeypatch.setattr(kernel, "compiled", _sweep)
            got = sweep(plan, lo, hi, part=step)
            want = sweep_numpy(plan, lo, hi, part=step)
            for g, w in zip(got[:2], want[:2]):
                assert ((g == w) | (np.isnan(g) & np.isnan(w))).all(), (seed, step)
            assert got[2] == want[2]
            if want[2]:
                break
            lo, hi = want[0], want[1]
        u, v = rng.random(lo.shape), rng.random(lo.shape)
        u, v = np.triu(u, 1) + np.triu(u, 1).T, np.triu(v, 1) + np.triu(v, 1).T
        a, b = lo + (hi - lo) * np.minimum(u, v), lo + (hi - lo) * np.maximum(u, v)
        got, want = sweep(plan, a, b, part=7), sweep_numpy(plan, a, b, part=7)
        assert got[2] == want[2]
        emptied += want[2]
        for g, w in zip(got[:2], want[:2]):
            assert ((g == w) | (np.isnan(g) & np.isnan(w))).all(), seed
    assert emptied >= 1


def test_choose_takes_the_points_tightest_to_both_ends():
    n = 8
    lo = np.full((n, n), 1.0)
    hi = np.full((n, n), 5.0)
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    # points 5 and 2 are tight to 0 and 1; point 6 to 0 only
    for i, w in ((5, 0.01), (2, 0.02), (6, 0.0)):
        for e in (0, 1):
            hi[e, i] = hi[i, e] = 1.0 + (w if (i != 6 or e == 0) else 4.0)
    plan = make_plan(n, 2, pivots=3)
    axes, piv = choose(plan, lo, hi)
    a, b, _ = axes_of(n)
    assert np.array_equal(axes, np.arange(len(a)))  # no axes_per_sweep: every axis
    row = piv[0]  # axis (0, 1): child index of point i is i - 1
    assert (a[0], b[0]) == (0, 1)
    assert row.tolist() == [1, 4]  # points 2 and 5, sorted
    assert (np.diff(piv, axis=1) >= 0).all()


def test_plans_of_small_problems_are_unchanged():
    """The corpus sizes (up to auto_axes_above points) keep every pivot and combination."""
    from locsolve.options import Options

    o = Options()
    assert o.pivot_count(12) is None and o.pivot_count(13) == o.auto_pivots
    assert make_plan(12, 3).pivots is None


@pytest.mark.parametrize("q", [2, 3])
def test_focus_sweep_is_sound_and_bitwise_numpy(q, monkeypatch):
    """The first sweep of a bisected box takes the axes through the ends of the bisected range
    (sweeps.focus_axes): the truth stays inside, with and without chosen pivots, and the
    compiled kernel gives numpy's result bit for bit."""
    from locsolve.bounds.contract import focus_axes

    assert _sweep is not None, "locsolve.bounds._sweep was not built"
    for seed in range(3):
        n = {2: 20, 3: 14}[q]
        p = network(n, q, radius={2: 0.5, 3: 0.7}[q], noise_distance=[0.0, 1e-3, 0.0][seed],
                    seed=seed)
        s = truth_of(p)
        scale, lo, hi = root(p)
        rng = np.random.default_rng(seed)
        for pivots in ((3, None) if q == 2 else (3,)):
            plan = make_plan(n, q, axes_per_sweep=2 * n, pivots=pivots, seed=seed)
            a, b = lo.copy(), hi.copy()
            for step in range(4):
                i, k = (int(x) for x in rng.choice(n, 2, replace=False))
                axes = focus_axes(n, (i, k))
                assert len(axes) == 2 * n - 3 and (np.diff(axes) > 0).all()
                monkeypatch.setattr(kernel, "compiled", _sweep)
                got = sweep(plan, a, b, axes=axes)
                want = sweep_numpy(plan, a, b, axes=axes)
                for g, w in zip(got[:2], want[:2]):
                    assert ((g == w) | (np.isnan(g) & np.isnan(w))).all(), (seed, step)
                assert got[2] == want[2] and not want[2]
                a, b = want[0], want[1]
                assert inside(s / scale, a, b), f"focus sweep {step} cut the truth ({seed})"


@pytest.mark.parametrize("q,n", [(2, 30), (3, 16)])
def test_cycle_stall_keeps_the_truth_and_ends_reductions_early(q, n):
    """Whole solves (exact data, sparse networks that branch) with the cycle rule and the
    focus sweep: the truth is in a solution or pending box, and a stricter cycle rule sweeps
    less per box."""
    p = network(n, q, radius={2: 0.3, 3: 0.6}[q], noise_distance=0.0, seed=4)
    s = truth_of(p)
    runs = {}
    for cs in (0.01, 0.999):
        r = solve(p, max_boxes=25, save_tree=True, components="off", cycle_stall=cs,
                  certify=False)
        held = [inside(s, x.lower, x.upper, 1e-7) for x in r.solutions]
        held += [inside(s, t.lower, t.upper, 1e-7) for t in r.tree if t.kind == "pending"]
        assert any(held), cs
        runs[cs] = r.stats.reductions / max(r.stats.boxes_total, 1)
    assert runs[0.999] < runs[0.01]
