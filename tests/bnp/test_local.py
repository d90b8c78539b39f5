"""The local solution test (bnp/local.py): the first-order widths against a plain-loop
reference and against finite differences of a refit framework, and the test itself: a box that
holds two flips of one point is refused, a box within the factor of one configuration's widths
is accepted, a flex has no widths; whole solves keep distinct solutions apart and the truth
inside a solution box."""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
from test_path_tolerance import feasible_network, flipped_point

from graph_reference import aligned_gap, branch_realizations, brute_force_flips, pebble_components
from locsolve.bnp import local, prepare, solve
from locsolve.bnp.local import apart, feasible_point, first_order_widths, mirrors, one_solution
from locsolve.embed import kabsch, pull, refine, squared_distances
from locsolve.flips import find_flips
from locsolve.generate import framework, network
from locsolve.io.hdf5 import read_result, write_result
from reference import first_order_widths_loop


@pytest.mark.parametrize("q,n,seed", [(2, 8, 0), (2, 12, 1), (3, 9, 2), (3, 12, 3)])
def test_first_order_widths_match_the_loop(q, n, seed):
    rng = np.random.default_rng(seed)
    p = framework(n, q, seed=seed)
    X = p.truth + 0.01 * rng.standard_normal(p.truth.shape)  # not only the grid
    widths = np.where(p.measured, rng.uniform(0.001, 0.01, (n, n)), 0.0)
    widths = np.triu(widths, 1) + np.triu(widths, 1).T
    W = first_order_widths(X, p.measured, widths)
    ref = first_order_widths_loop(X, p.measured, widths)
    np.testing.assert_allclose(W, ref, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("q,seed", [(2, 4), (3, 5)])
def test_first_order_widths_are_the_derivative_of_a_refit(q, seed):
    """For a minimally rigid framework each squared distance is a function of the measured
    ones: moving measurement k by eps moves pair p by about c_pk eps, and W with a unit width
    on k alone is |c_pk|."""
    p = framework(9, q, seed=seed)
    X = p.truth.astype(float)
    S = squared_distances(X)
    iu, ju = np.nonzero(np.triu(p.measured, 1))
    eps = 1e-6
    for k in range(0, len(iu), 3):
        unit = np.zeros_like(S)
        unit[iu[k], ju[k]] = unit[ju[k], iu[k]] = 1.0
        W = first_order_widths(X, p.measured, unit)
        target = S + eps * unit
        Y = refine(X, target, p.measured.astype(float), iterations=30)
        assert np.abs(squared_distances(Y) - target)[p.measured].max() < 1e-12
        moved = np.abs(squared_distances(Y) - S) / eps
        np.testing.assert_allclose(moved, W, rtol=1e-3, atol=1e-4)


def test_a_flex_has_no_first_order_widths():
    X = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    measured = np.zeros((4, 4), dtype=bool)
    for i in range(4):  # a 4-cycle: it flexes
        measured[i, (i + 1) % 4] = measured[(i + 1) % 4, i] = True
    assert first_order_widths(X, measured, 0.01 * measured) is None


def _two_flips(h):
    """The flip test's network (a point X measured to two points only), its two configurations
    (X and its mirror image through the line of those points) and the problem."""
    p, i, k = flipped_point(h)
    A = p.truth
    B = A.copy()
    x, a, b = A[-1], A[i], A[k]
    u = (b - a) / np.linalg.norm(b - a)
    foot = a + ((x - a) @ u) * u
    B[-1] = 2.0 * foot - x
    return p, A, B


def _around(p, S, W, spread):
    """The box of the measured ranges and, on the other pairs, S +- spread x W."""
    lower = np.where(p.measured, p.lower, np.maximum(S - spread * W, 0.0))
    upper = np.where(p.measured, p.upper, S + spread * W)
    np.fill_diagonal(lower, 0.0)
    np.fill_diagonal(upper, 0.0)
    return lower, upper


def test_a_box_that_holds_two_flips_is_refused_and_one_configuration_is_accepted():
    p, A, B = _two_flips(0.75)
    iu = np.triu_indices(p.n, 1)
    SA, SB = squared_distances(A), squared_distances(B)
    assert np.all((SB[p.measured] >= p.lower[p.measured]) & (SB[p.measured] <= p.upper[p.measured]))
    data = np.where(p.measured, p.upper - p.lower, 0.0)
    tol = 25.0 * data.max()
    kw = dict(q=2, measured=p.measured, data_lower=p.lower, data_upper=p.upper, widths=tol,
              factor=8.0)
    WA = first_order_widths(A, p.measured, data)
    WB = first_order_widths(B, p.measured, data)
    # one configuration, within 0.8 of the factor of its first-order widths: accepted
    lower, upper = _around(p, SA, WA, 3.2)
    assert (upper - lower)[iu].max() > tol  # wider than the tolerance: the test is asked
    X, passed, _ = one_solution(lower, upper, **kw)
    assert passed
    S = squared_distances(X)[iu]
    assert np.all((S >= lower[iu]) & (S <= upper[iu]))  # the point it returns is in the box
    assert not one_solution(lower, upper, **dict(kw, factor=4.0))[1]  # too small a factor
    # both configurations, each with its own spread: a box that holds the two flips
    la, ua = _around(p, SA, WA, 1.0)
    lb, ub = _around(p, SB, WB, 1.0)
    lower, upper = np.minimum(la, lb), np.maximum(ua, ub)
    X, passed, _ = one_solution(lower, upper, **kw)
    assert not passed and X is not None  # a configuration found, the box refused
    # what refuses it is the factor or the probes, not the search for a first configuration:
    # with a huge factor and no probe it passes; the pair probe alone and the mirror alone
    # (X is measured to two points: its mirror image meets its ranges exactly) refuse it
    huge = dict(kw, factor=1e6)
    assert one_solution(lower, upper, **dict(huge, probes=0, mirror=False))[1]
    assert not one_solution(lower, upper, **dict(huge, mirror=False))[1]
    assert not one_solution(lower, upper, **dict(huge, probes=0))[1]


def test_mirrors_meet_the_measured_ranges_of_their_point():
    p, A, B = _two_flips(1.0)
    (Y,) = list(mirrors(A, p.measured))  # the only point measured to exactly two
    np.testing.assert_allclose(Y, B, atol=1e-12)
    SA, SY = squared_distances(A), squared_distances(Y)
    np.testing.assert_allclose(SY[p.measured], SA[p.measured], rtol=1e-12)


def test_a_budget_stops_the_test():
    p, A, _ = _two_flips(1.0)
    data = np.where(p.measured, p.upper - p.lower, 0.0)
    lower, upper = _around(p, squared_distances(A), first_order_widths(A, p.measured, data), 3.2)
    calls = []

    def stop():
        calls.append(1)
        return True

    assert one_solution(lower, upper, q=2, measured=p.measured, data_lower=p.lower,
                        data_upper=p.upper, widths=25.0 * data.max(), factor=8.0,
                        stop=stop)[1] is False
    assert calls


def test_feasible_point_finds_none_in_an_empty_box():
    p = framework(8, 2, seed=1)
    S = squared_distances(p.truth.astype(float))
    lower, upper = S * 1.2 + 0.1, S * 1.2 + 0.2  # every pair too long: no configuration
    np.fill_diagonal(lower, 0.0)
    np.fill_diagonal(upper, 0.0)
    assert feasible_point(lower, upper, 2, p.measured) is None


def test_apart_tells_a_flip_from_one_region():
    p, A, B = _two_flips(1.0)
    assert apart(A, B, p.measured, p.lower, p.upper)
    mirror = A * np.array([-1.0, 1.0]) + 3.0  # congruent (a reflection and a shift): the same
    assert not apart(A, mirror, p.measured, p.lower, p.upper)
    # a configuration nearby that also meets the ranges: the same region
    rng = np.random.default_rng(0)
    C = pull(A + 2e-4 * rng.standard_normal(A.shape), p.lower, p.upper)
    S = squared_distances(C)
    assert np.all((S[p.measured] >= p.lower[p.measured]) & (S[p.measured] <= p.upper[p.measured]))
    assert not apart(A, C, p.measured, p.lower, p.upper)


def _network_202():
    return network(30, 2, radius=0.380999060763646, noise_distance=1e-3, seed=202)


#: the configurations of generated 2-D 30, seed 202, counted without the solver
#: (test_the_2d_30_network_has_four_configurations_by_trilateration)
REGIONS_202 = 4


def test_the_2d_30_network_has_four_configurations_by_trilateration():
    """The count the two tests below hold the solver to, not taken from the solver:
    trilateration over every branch with each partial configuration pulled into its ranges
    (tests/graph_reference.py) finds the same four configurations for every merge distance
    from 0.05 to 0.2 (at 0.02 a region shows as points up to 0.04 apart), the truth among
    them, no two within 0.3 of each other."""
    p = _network_202()
    counts = {}
    for merge in (0.05, 0.2):
        configs = branch_realizations(p.lower, p.upper, p.measured, 2, merge=merge)
        counts[merge] = len(configs)
    assert counts == {0.05: REGIONS_202, 0.2: REGIONS_202}
    assert min(aligned_gap(a, b) for a, b in itertools.combinations(configs, 2)) > 0.3
    assert min(aligned_gap(np.asarray(p.truth), x) for x in configs) < 0.05


def test_the_probe_keeps_two_flips_within_the_factor_apart(monkeypatch):
    """Generated 2-D network of 30 points (study_local's seed 202): point P16 has two positions
    whose box spans only 7.9 first-order widths, within the factor 8; the probe for a second
    configuration at the ends of the widest pair finds the other (their midpoint misses a
    measured range by 22 widths).  Without the probe the two are one solution box.

    The network has four regions (test_no_path_joins_regions_an_unflattenable_triangle_keeps_
    apart), all four reported (issue 22: the fourth, in a box narrower than its widths, now
    has a configuration, the flips' twin check's, and so a region key; it was reported as 3,
    a known undercount by one), with the local test or without it; the two wide ones are
    regions that may hold more, the two narrow ones proven single at the tolerance."""
    p = _network_202()
    r = solve(p, time_limit=60)
    assert str(r.status) == "complete" and len(r.solutions) == REGIONS_202
    assert all(s.certified == "feasible" for s in r.solutions)
    assert sorted(s.proof for s in r.solutions) == ["", "", "narrow", "narrow"]
    off = solve(p, time_limit=60, local=False)
    assert len(off.solutions) == REGIONS_202
    monkeypatch.setattr(prepare, "one_solution",
                        functools.partial(local.one_solution, probes=0, mirror=False))
    assert len(solve(p, time_limit=60).solutions) == 1  # the control: the probe is what splits


@pytest.mark.parametrize("h", [2.0, 1.0, 0.75])
def test_the_local_test_keeps_a_flip_apart(h, monkeypatch):
    """At h = 0.75 the root box holding both flips spans 7.75 first-order widths, within the
    factor: the probe is what keeps the two apart (the control)."""
    p, _, _ = _two_flips(h)
    on, off = solve(p, time_limit=60), solve(p, time_limit=60, local=False)
    assert len(on.solutions) == len(off.solutions) == 2
    assert all(s.certified == "feasible" for s in on.solutions)
    if h == 0.75:
        monkeypatch.setattr(prepare, "one_solution",
                            functools.partial(local.one_solution, probes=0, mirror=False))
        assert len(solve(p, time_limit=60).solutions) == 1


def test_exact_pairs_switch_the_test_off():
    """A configuration cannot be pulled onto an exact range: one exact pair among interval
    ones switches the test off (it would be tried on every box and never pass)."""
    from locsolve.bnp.prepare import prepare as setup_of
    from locsolve.options import Options

    p = network(20, 3, radius=0.6386960907306721, noise_distance=1e-3, seed=0)
    assert setup_of(p, Options.from_problem(p)).measured is not None
    i, k = np.argwhere(np.triu(p.measured, 1))[0]
    p.lower[i, k] = p.lower[k, i] = p.upper[i, k]
    assert setup_of(p, Options.from_problem(p)).measured is None


def test_a_sparse_3d_network_is_two_solutions_in_a_few_boxes(tmp_path):
    """bench_scale's 3-D 20 network: its one solution's fixpoint box spans about 5 first-order
    widths, a box holding it and a second configuration (a flip of P18 and its neighbours, 0.7
    apart) about 13; without the test the search bisected one solution into thousands of boxes
    (incomplete after 600 s).

    The count is not the solver's: trilateration over every branch, each partial configuration
    pulled into its ranges (tests/graph_reference.py, no locsolve), finds two configurations
    0.70 apart, one the truth, the same two for any merge distance from 0.05 to 0.3 (below
    0.05 a region shows as two points 0.013 apart); each lies in its own solution box.  "A few
    boxes": every solution box is one the local test accepted, and the search without the test
    has not finished within ten times the boxes this one took."""
    p = network(20, 3, radius=0.6386960907306721, noise_distance=1e-3, seed=0)
    found = {merge: branch_realizations(p.lower, p.upper, p.measured, 3, merge=merge)
             for merge in (0.05, 0.3)}
    configs = found[0.3]
    assert len(found[0.05]) == len(configs) == 2
    gap = min(aligned_gap(a, b) for a, b in itertools.combinations(configs, 2))
    assert gap > 2 * 0.3  # apart by more than twice any merge distance tried
    assert min(aligned_gap(np.asarray(p.truth), x) for x in configs) < 0.05  # the truth
    r = solve(p, time_limit=120)
    assert str(r.status) == "complete"
    assert len(r.solutions) == len(configs)
    for x in configs:  # each configuration in exactly one box, the two in different boxes
        S = squared_distances(x)
        holds = [bool(np.all((S >= s.lower - 1e-9) & (S <= s.upper + 1e-9))) for s in r.solutions]
        assert sum(holds) == 1, holds
    st = r.stats
    assert st.boxes_total == st.boxes_solution + st.boxes_empty + st.boxes_internal
    assert st.boxes_total == 2 * st.boxes_internal + 1  # each internal box bisected in two
    assert st.boxes_local == st.boxes_solution == len(configs)
    plain = solve(p, max_boxes=10 * st.boxes_total, local=False)
    assert str(plain.status) == "incomplete" and len(plain.solutions) < len(configs)
    assert all(s.certified == "feasible" and s.residual == 0.0 for s in r.solutions)
    a, b = (np.asarray(s.coordinates) for s in r.solutions)
    R, t = kabsch(a, b)
    assert np.linalg.norm(a @ R + t - b, axis=1).max() > 0.3  # two configurations, not one
    back = read_result(write_result(r, tmp_path / "r.h5"))
    assert back.stats.boxes_local == r.stats.boxes_local


@pytest.mark.parametrize("q,n,radius,seed", [(2, 50, 0.3, 1), (3, 20, 0.64, 1), (3, 30, 0.6, 2)])
def test_the_truth_is_in_a_solution_box(q, n, radius, seed):
    p, d2 = feasible_network(n, q, radius, seed=seed)
    r = solve(p, time_limit=60, save_tree=True)
    boxes = [t for t in r.tree if t.kind in ("solution", "pending")]
    slack = 1e-9 * (1 + d2)
    assert any(((d2 >= t.lower - slack) & (d2 <= t.upper + slack)).all() for t in boxes)


def test_a_stopped_search_has_visited_the_half_that_holds_a_configuration(monkeypatch):
    """bench_scale's 3-D 30 network: the left half of the root's first bisection holds no
    configuration (the search spends minutes emptying it); the local test's configuration is
    in the right half, which is visited first, so a search stopped after 10 boxes already has
    its solution box, and the truth in it.  The control: left first, no solution."""
    from locsolve.bnp import search as search_module

    p = network(30, 3, radius=0.554727197172293, noise_distance=1e-3, seed=1)
    r = solve(p, max_boxes=10, save_tree=True)
    assert str(r.status) == "incomplete" and len(r.solutions) == 1
    d2 = squared_distances(p.truth)
    s = r.solutions[0]
    assert np.all((d2 >= s.lower - 1e-9) & (d2 <= s.upper + 1e-9))
    monkeypatch.setattr(search_module, "_holds", lambda box, point: False)
    assert len(solve(p, max_boxes=10).solutions) == 0


def _folded_starts(q, n, radius, seeds):
    """Generated networks whose truth is inside the smoothed ranges, each with one point of
    q + 1 to q + 4 neighbours mirrored through the line (plane) of q of them drawn at random
    (seeded), where a pull alone does not get back into the ranges:
    ``(lower, upper, measured, start)``."""
    from locsolve.bounds.smoothing import smooth
    from locsolve.embed import reflect, residual

    for seed in seeds:
        p = network(n, q, radius=radius, noise_distance=1e-3, seed=seed)
        lower, upper, conflict = smooth(p.lower, p.upper)
        if conflict is not None or residual(p.truth, lower, upper) > 0:
            continue
        degree = p.measured.sum(axis=1)
        rng = np.random.default_rng(seed)
        for i in np.flatnonzero((degree >= q + 1) & (degree <= q + 4)):
            face = list(rng.choice(np.flatnonzero(p.measured[i]), q, replace=False))
            Y = reflect(p.truth, face, [i])
            if residual(pull(Y, lower, upper, margin=0.1), lower, upper) > 0:
                yield lower, upper, p.measured, Y


@pytest.mark.parametrize("q,n,radius,least", [(2, 40, 0.3, 20), (3, 30, 0.6, 6)])
def test_a_fold_is_placed_again(q, n, radius, least, monkeypatch):
    """A point mirrored to the wrong side of its neighbours is a local minimum of the pull
    (bench 2-D 200 at 10 neighbours: the root's embedding had 4 points folded, so the local
    test never found a configuration); placing the points of missed ranges again finds one
    from most such starts (measured: 23 of 29 in 2-D, 8 of 8 in 3-D).  The control: without
    the repair, from few (3 of 29, 1 of 8)."""
    from locsolve.embed import residual

    cases = list(_folded_starts(q, n, radius, range(12)))
    assert len(cases) >= least

    def found():
        hits = 0
        for lower, upper, measured, Y in cases:
            X = feasible_point(lower, upper, q, measured, start=Y)
            assert X is None or residual(X, lower, upper) == 0.0
            hits += X is not None
        return hits

    assert found() >= 0.7 * len(cases)
    monkeypatch.setattr(local, "REPAIRS", 0)
    assert found() <= 0.2 * len(cases)


def test_the_search_bisects_the_pair_the_local_test_names(monkeypatch):
    """A box the local test refuses naming a pair is split on that pair, not on its widest
    range (the control: the same box without a pair is split elsewhere)."""
    from locsolve.bnp import search as search_module

    p, _, _ = _two_flips(1.0)  # its root holds both flips: not a solution box
    made = []
    plain = search_module.split

    def spy(box, widths=None, pair=None, at=None):
        halves = plain(box, widths, pair, at=at)
        made.append(halves[0].split)
        return halves

    monkeypatch.setattr(search_module, "split", spy)
    named = (3, p.n - 1)
    monkeypatch.setattr(prepare, "one_solution", lambda *a, **k: (None, False, named))
    solve(p, max_boxes=1)
    assert made == [named]
    made.clear()
    monkeypatch.setattr(prepare, "one_solution", lambda *a, **k: (None, False, None))
    solve(p, max_boxes=1)
    assert made and made[0] != named


def test_a_refused_box_names_the_pair_to_bisect():
    """A box refused on its first-order widths names the pair furthest beyond its allowance,
    one refused by the pair probe the probed pair, whose bisection at its midpoint puts the
    two configurations in different halves; an accepted box names none."""
    from locsolve.bnp.box import Box, split

    p, A, B = _two_flips(0.75)
    iu = np.triu_indices(p.n, 1)
    SA, SB = squared_distances(A), squared_distances(B)
    data = np.where(p.measured, p.upper - p.lower, 0.0)
    tol = 25.0 * data.max()
    kw = dict(q=2, measured=p.measured, data_lower=p.lower, data_upper=p.upper, widths=tol)
    WA = first_order_widths(A, p.measured, data)
    lower, upper = _around(p, SA, WA, 3.2)
    X, passed, pair = one_solution(lower, upper, factor=8.0, **kw)
    assert passed and pair is None
    X, passed, pair = one_solution(lower, upper, factor=4.0, **kw)
    W = first_order_widths(X, p.measured, data)
    over = (upper - lower)[iu] / np.maximum(tol, 4.0 * W[iu])
    k = int(np.argmax(over))
    assert not passed and over[k] > 1.0 and pair == (iu[0][k], iu[1][k])
    # both flips in one box: the pair probe finds the second in the far quarter of its pair
    WB = first_order_widths(B, p.measured, data)
    la, ua = _around(p, SA, WA, 1.0)
    lb, ub = _around(p, SB, WB, 1.0)
    lower, upper = np.minimum(la, lb), np.maximum(ua, ub)
    X, passed, pair = one_solution(lower, upper, factor=1e6, mirror=False, **kw)
    assert not passed and pair is not None
    left, right = split(Box(lower, upper), tol, pair)
    assert left.split == right.split == pair
    i, j = pair
    halves = {bool(S[i, j] <= left.upper[i, j]) for S in (SA, SB)}
    assert halves == {True, False}  # the two flips are in different halves


def test_a_second_configuration_within_the_widths_refuses_nothing():
    """Two flips that differ by less than the solution width on every pair are one solution
    at that tolerance (a box of the widths may hold both) unless a proof parts them: the pair
    probe then refuses nothing, the mirror (proven) refuses; just below that width both
    refuse the box."""
    p, A, B = _two_flips(0.75)
    SA, SB = squared_distances(A), squared_distances(B)
    data = np.where(p.measured, p.upper - p.lower, 0.0)
    WA = first_order_widths(A, p.measured, data)
    WB = first_order_widths(B, p.measured, data)
    la, ua = _around(p, SA, WA, 1.0)
    lb, ub = _around(p, SB, WB, 1.0)
    lower, upper = np.minimum(la, lb), np.maximum(ua, ub)
    gap = float(np.abs(SA - SB).max())
    kw = dict(q=2, measured=p.measured, data_lower=p.lower, data_upper=p.upper, factor=1e6)
    (flip,) = find_flips(p.measured, 2)  # X, measured to two points only
    assert local.twins_apart(flip, lower, upper, p.measured)
    for probes, mirror in ((0, True), (2, False)):
        accepted = one_solution(lower, upper, **kw, widths=1.01 * gap, probes=probes,
                                mirror=mirror)[1]
        # the mirror is a flip whose twins are proven in different regions here (its
        # triangle and one beside it cannot flatten): refused within the widths too (issue
        # 22); the pair probe has no proof and goes by the widths
        assert accepted == (not mirror)
        assert not one_solution(lower, upper, **kw, widths=0.5 * gap, probes=probes,
                                mirror=mirror)[1]


def test_no_path_joins_regions_an_unflattenable_triangle_keeps_apart(monkeypatch):
    """Generated 2-D 30, seed 202: four configurations of the search (found with the
    continuation off), one per region key.  Triangle P17-P21-P23 (indices 16, 20, 22)
    cannot flatten in the root box (the shortest |20-22| allowed is 0.1431, the largest
    difference of their distances to 16 is 0.1417), so its orientation, relative to any
    other triangle that cannot flatten, is the same all along any path in the box; it differs
    between configurations, and so does point 15's flip: four regions, and no path is found
    between any two (an earlier version, which ended its path where its sweep ended, joined
    three of these pairs)."""
    from locsolve.bnp.box import Box
    from locsolve.bnp.local import joined
    from locsolve.bnp.prepare import prepare as setup_of
    from locsolve.bnp.search import Budget, search
    from locsolve.options import Options

    p = _network_202()
    S = setup_of(p, Options.from_problem(p))
    with monkeypatch.context() as m:
        m.setattr(local, "joined", lambda *a, **k: False)
        rec = search(S, [Box(*S.root)], Budget(10000))
    # the solution boxes' configurations (the local test's, and for boxes within their
    # widths the flips' twin check's: bnp/search.py), one per region key
    lo, hi = S.root
    tri = local.unflattenable(lo, hi, S.measured)
    by_key = {}
    for b in rec.solutions:
        if b.point is not None:
            by_key.setdefault(local.region_key(b.point, tri), b.point)
    points = list(by_key.values())
    assert len(points) == REGIONS_202
    for a in range(len(points)):
        for b in range(a + 1, len(points)):
            assert not joined(points[a], points[b], lo, hi, S.measured)


def test_a_segment_inside_the_box_matches_dense_sampling():
    """The closed form of the smallest squared distance along a segment against 2001
    sampled points of it: a segment that stays inside passes, one whose middle leaves a
    range (a point passing close to another) fails."""
    from locsolve.bnp.local import _segment_inside

    rng = np.random.default_rng(7)
    for _trial in range(40):
        A = rng.uniform(0, 1, (6, 2))
        B = A + rng.normal(0, 0.3, (6, 2))
        t = np.linspace(0.0, 1.0, 2001)[:, None, None]
        path = A[None] + t * (B - A)[None]
        S = np.array([squared_distances(P) for P in path])
        # between samples the exact minimum is lower by up to (1/2000)^2 |e|^2 / 4
        lower = S.min(axis=0) - 1e-6
        upper = S.max(axis=0) + 1e-6
        np.fill_diagonal(lower, 0.0)
        np.fill_diagonal(upper, 0.0)
        assert _segment_inside(A, B, lower, upper)
        # a lower bound between the ends' values and the dip: the ends are in, the middle not
        ends = np.minimum(squared_distances(A), squared_distances(B))
        dip = ends - S.min(axis=0)
        i, k = np.unravel_index(int(np.argmax(np.triu(dip, 1))), dip.shape)
        if dip[i, k] > 1e-4:
            cut = lower.copy()
            cut[i, k] = cut[k, i] = S.min(axis=0)[i, k] + 0.5 * dip[i, k]
            assert not _segment_inside(A, B, cut, upper)


def test_a_probe_joined_by_a_path_refuses_nothing(monkeypatch):
    """bench_scale's flexible 2-D 200 network at 6 neighbours, its 49-point component's
    reduced root: the pair probe's second configuration is apart from X by its midpoint, but
    a path shown inside the box joins the two, so the box passes (the search without the
    path covered the component with 361 touching solution boxes, 1.11 widths across, in 1174
    boxes over 400 s).  The control: without the path, refused.  The flips' own probes are
    left out here: the component has four flips whose twins are apart and not joined, so the
    whole search now separates up to 16 configurations there (issue 22; the whole solve no
    longer finishes in a test's time, see the issue's note)."""
    from locsolve.bnp import components
    from locsolve.bnp.box import Box
    from locsolve.bnp.prepare import prepare as setup_of
    from locsolve.bnp.search import Budget, search
    from locsolve.graph import rigid_components
    from locsolve.options import Options

    # the plain Gaussian noise this case was drawn with (generate truncates it now)
    p = network(200, 2, radius=0.1024304471844337, noise_distance=1e-3, seed=0,
                noise="untruncated")
    # the components and the flips, each against a solver-independent reference
    # (tests/graph_reference.py): the pebble game's rigid components, and the hinges of the
    # component found by removing every pair of its points
    comps = rigid_components(p.measured, 2)
    assert {frozenset(c) for c in comps} == set(pebble_components(p.measured))
    big = max(comps, key=len)
    assert len(big) == max(len(c) for c in pebble_components(p.measured)) == 49
    sub = components.subproblem(p, big, 0)
    S = setup_of(sub, Options.from_problem(sub))
    flips = brute_force_flips(sub.measured, 2)
    assert {(f.points, f.hinge) for f in S.flips} == flips and len(flips) == 4
    lo, hi = search(S, [Box(*S.root)], Budget(1)).reduced
    kw = dict(q=2, measured=S.measured, data_lower=S.root[0], data_upper=S.root[1],
              widths=S.widths, factor=S.options.local_factor, flips=[])
    calls = []
    real = local.joined

    def spy(*a, **k):
        calls.append(real(*a, **k))
        return calls[-1]

    monkeypatch.setattr(local, "joined", spy)
    assert local.one_solution(lo, hi, **kw)[1]
    assert calls == [True]
    monkeypatch.setattr(local, "joined", lambda *a, **k: False)
    assert not local.one_solution(lo, hi, **kw)[1]


def test_a_touching_group_is_split_by_its_proven_regions_in_any_order():
    """One touching group of four boxes, three with region keys (two equal): two solutions
    whatever order the boxes come in, the box without a key with the first key's solution
    (the review's case: per-pair refusals in sweep order gave 3 for 2 key classes)."""
    from itertools import permutations

    from locsolve.bnp.finish import split_by_key

    keys = {"A": b"x", "B": None, "C": b"y", "D": b"x"}
    for order in permutations("ABCD"):
        labels = split_by_key(np.zeros(4, dtype=np.intp), [keys[c] for c in order])
        assert len(set(labels)) == 2
        by = dict(zip(order, labels))
        assert by["A"] == by["D"] != by["C"]
        first = next(c for c in order if keys[c] is not None)
        assert by["B"] == by[first]
    # two touching groups keep their own labels; a group without keys is untouched
    labels = split_by_key(np.array([0, 0, 1, 1]), [b"x", b"y", None, None])
    assert list(labels) == [0, 1, 2, 2]


def test_separated_needs_a_triangle_that_cannot_flatten():
    """Two flips of a point measured to two others: the triangle of the point and its two
    neighbours flips, so another unflattenable triangle agrees in one and not the other:
    separated.  A congruent copy (reflected whole) is not; with ranges so wide that every
    triangle may flatten, nothing is proven."""
    from locsolve.bnp.local import separated
    from locsolve.bounds.smoothing import smooth

    p, A, B = _two_flips(1.0)
    lower, upper, _ = smooth(p.lower, p.upper)
    assert separated(A, B, lower, upper, p.measured)
    assert not separated(A, A * np.array([-1.0, 1.0]) + 2.0, lower, upper, p.measured)
    wide = np.zeros_like(upper)
    big = np.full_like(upper, 100.0)
    np.fill_diagonal(big, 0.0)
    assert not separated(A, B, wide, big, p.measured)
