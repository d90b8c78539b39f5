"""The solver-independent graph references of tests/graph_reference.py: first on graphs whose
answer is known by hand, then against locsolve's own graph code (locsolve.graph's rank test,
locsolve.flips' cut-vertex search), which they are there to check."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from conftest import PROBLEMS
from graph_reference import (
    aligned_gap,
    branch_realizations,
    brute_force_flips,
    pebble_components,
    reflect_through,
    squared,
)
from locsolve.flips import find_flips
from locsolve.generate import network
from locsolve.graph import is_connected, rigid_components
from locsolve.io import load_problem


def graph(n, pairs):
    m = np.zeros((n, n), dtype=bool)
    for i, k in pairs:
        m[i, k] = m[k, i] = True
    return m


def test_pebble_game_on_graphs_known_by_hand():
    k4 = list(itertools.combinations(range(4), 2))
    # K4 in the plane: rigid (one redundant pair), one component
    assert pebble_components(graph(4, k4)) == [frozenset(range(4))]
    # a 4-cycle flexes: every bar is its own component
    cycle = [(0, 1), (1, 2), (2, 3), (0, 3)]
    assert sorted(map(sorted, pebble_components(graph(4, cycle)))) == sorted(map(sorted, cycle))
    # two triangles sharing a point: two components sharing it
    bowtie = [(0, 1), (0, 2), (1, 2), (2, 3), (2, 4), (3, 4)]
    assert set(pebble_components(graph(5, bowtie))) == {frozenset({0, 1, 2}), frozenset({2, 3, 4})}
    # K(3,3) is minimally rigid in the plane (2n - 3 = 9 pairs, Laman)
    k33 = [(i, j) for i in range(3) for j in range(3, 6)]
    assert pebble_components(graph(6, k33)) == [frozenset(range(6))]
    # two triangles joined by three disjoint bars: rigid; by two: each triangle its own
    prism = [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5), (3, 5), (0, 3), (1, 4), (2, 5)]
    assert pebble_components(graph(6, prism)) == [frozenset(range(6))]
    loose = set(pebble_components(graph(6, prism[:-1])))
    assert loose == {frozenset({0, 1, 2}), frozenset({3, 4, 5}), frozenset({0, 3}), frozenset({1, 4})}


@pytest.mark.parametrize("radius", [0.12, 0.15, 0.2])
def test_rigid_components_agree_with_the_pebble_game(radius):
    """locsolve.graph.rigid_components (rank of the rigidity matrix at a random realization)
    against the pebble game (Laman's count) on seeded random planar networks, which have
    components of every size from a lone bar to the whole."""
    sizes = set()
    for seed in range(6):
        p = network(50, 2, radius=radius, noise_distance=1e-3, seed=seed)
        pebbles = pebble_components(p.measured)
        assert {frozenset(c) for c in rigid_components(p.measured, 2)} == set(pebbles), seed
        sizes |= {len(c) for c in pebbles}
    assert min(sizes) <= 3 and max(sizes) >= 10  # not a trivial agreement


def test_brute_force_flips_on_graphs_known_by_hand():
    # a triangle and a point measured to two of its corners: the point flips through them
    kite = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)]
    assert brute_force_flips(graph(4, kite), 2) == {((3,), (0, 1))}
    # K4 has no cut pair
    assert brute_force_flips(graph(4, list(itertools.combinations(range(4), 2))), 2) == set()
    # in 1-D a hinge is one point: a point measured to one other reflects about it (line5's
    # links), and one measured to two is fixed
    chain = [(0, 1), (1, 2), (0, 2), (2, 3)]
    assert brute_force_flips(graph(4, chain), 1) == {((3,), (2,))}
    assert brute_force_flips(graph(4, [*chain, (1, 3)]), 1) == set()
    # two triangles sharing a bar: either one could move; the one without the lowest point does
    diamond = [(0, 1), (0, 2), (1, 2), (1, 3), (2, 3)]
    assert brute_force_flips(graph(4, diamond), 2) == {((3,), (1, 2))}


@pytest.mark.parametrize("q,n,radius,seeds", [(2, 25, 0.3, 30), (3, 16, 0.55, 10)])
def test_find_flips_agrees_with_the_brute_force(q, n, radius, seeds):
    """locsolve.flips.find_flips against removing every q-set of points; and each flip is one:
    its moving side reflected through the hinge keeps every measured distance of the truth,
    and changes some other."""
    total = 0
    for seed in range(seeds):
        p = network(n, q, radius=radius, noise_distance=1e-3, seed=seed)
        if not is_connected(p.measured):
            continue
        expected = brute_force_flips(p.measured, q)
        assert {(f.points, f.hinge) for f in find_flips(p.measured, q)} == expected, seed
        T = np.asarray(p.truth)
        for moving, hinge in expected:
            moved = np.abs(squared(reflect_through(T, moving, hinge)) - squared(T))
            assert moved[p.measured].max() < 1e-12 and moved.max() > 1e-6
        total += len(expected)
    assert total >= 30  # enough flips to compare


def test_branch_realizations_count_the_paper_robots():
    """robots6-free: paper 000, Sec. 5.1, "the problem has 8 solutions", the 2^3 flips of the
    triangles on R2R3, R2R4, R2R6; far apart compared with the merge distance."""
    p = load_problem(PROBLEMS / "robots6-free.yaml")
    configs = branch_realizations(p.lower, p.upper, p.measured, 2, merge=0.1)
    assert len(configs) == 8
    assert min(aligned_gap(a, b) for a, b in itertools.combinations(configs, 2)) > 10 * 0.1
    for x in configs:  # every one strictly inside every measured range
        s = squared(x)
        assert ((p.lower < s) & (s < p.upper))[p.measured].all()
