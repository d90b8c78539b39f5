"""Connectivity and generic rigidity of measurement graphs."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import PROBLEMS
from locsolve.graph import (
    connected_components,
    edges,
    is_connected,
    is_generically_rigid,
    required_rank,
    rigidity,
    rigidity_matrix,
)
from locsolve.io import load_problem


def graph(n: int, pairs) -> np.ndarray:
    measured = np.zeros((n, n), dtype=bool)
    for i, k in pairs:
        measured[i, k] = measured[k, i] = True
    return measured


def complete(n: int) -> np.ndarray:
    return graph(n, combinations(range(n), 2))


def rigidity_matrix_loop(points, pairs):
    """Plain-loop reference of the rigidity matrix."""
    n, q = points.shape
    matrix = np.zeros((len(pairs), n * q))
    for row, (i, k) in enumerate(pairs):
        for c in range(q):
            matrix[row, i * q + c] = points[i, c] - points[k, c]
            matrix[row, k * q + c] = points[k, c] - points[i, c]
    return matrix


def test_rigidity_matrix_matches_loop_reference() -> None:
    rng = np.random.default_rng(1)
    for n, q in [(2, 1), (5, 2), (6, 3), (7, 4)]:
        points = rng.standard_normal((n, q))
        upper = np.triu(rng.random((n, n)) < 0.6, 1)
        pairs = edges(upper | upper.T)
        assert len(pairs) == upper.sum()
        assert np.array_equal(rigidity_matrix(points, pairs), rigidity_matrix_loop(points, pairs))


def test_rigidity_matrix_rows_are_half_gradients_of_squared_distances() -> None:
    rng = np.random.default_rng(2)
    points = rng.standard_normal((4, 2))
    pairs = np.array([[0, 1], [1, 3]])
    step = 1e-6 * rng.standard_normal(points.shape)
    s = lambda x: ((x[pairs[:, 0]] - x[pairs[:, 1]]) ** 2).sum(axis=1)  # noqa: E731
    change = s(points + step) - s(points)
    assert np.allclose(2 * rigidity_matrix(points, pairs) @ step.ravel(), change, atol=1e-11)


@pytest.mark.parametrize("n, q, expected", [(1, 2, 0), (2, 2, 1), (3, 2, 3), (4, 2, 5),
                                            (6, 2, 9), (3, 3, 3), (4, 3, 6), (6, 3, 12),
                                            (5, 1, 4), (2, 3, 1)])
def test_required_rank(n: int, q: int, expected: int) -> None:
    assert required_rank(n, q) == expected
    assert rigidity(complete(n), q).rank == expected  # complete graphs are rigid


def test_triangle_rigid_four_bar_flexible() -> None:
    triangle = graph(3, [(0, 1), (1, 2), (0, 2)])
    assert is_generically_rigid(triangle, 2) and is_generically_rigid(triangle, 3)
    four_bar = graph(4, [(0, 1), (1, 2), (2, 3), (3, 0)])
    r = rigidity(four_bar, 2)
    assert not r.rigid and (r.rank, r.required, r.flexes, r.redundant) == (4, 5, 1, 0)
    braced = graph(4, [(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)])
    assert is_generically_rigid(braced, 2)
    assert rigidity(complete(4), 2).redundant == 1
    assert is_generically_rigid(four_bar, 1)  # on a line any connected graph is rigid


def test_two_triangles_sharing_a_vertex_flex_in_the_plane() -> None:
    bowtie = graph(5, [(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (2, 4)])
    r = rigidity(bowtie, 2)
    assert is_connected(bowtie) and not r.rigid and r.flexes == 1


def test_small_and_disconnected_graphs() -> None:
    assert is_generically_rigid(graph(1, []), 2) and is_connected(graph(1, []))
    two = graph(2, [])
    assert not is_connected(two) and not is_generically_rigid(two, 2)
    assert is_generically_rigid(graph(2, [(0, 1)]), 3)
    assert connected_components(graph(6, [(0, 3), (3, 5), (1, 4)])) == [[0, 3, 5], [1, 4], [2]]
    assert not is_generically_rigid(graph(6, [(0, 1), (1, 2), (0, 2), (3, 4), (4, 5), (3, 5)]), 2)


def test_corpus_graphs() -> None:
    robots = load_problem(PROBLEMS / "robots6.yaml")
    r = rigidity(robots.measured, 2)
    assert is_connected(robots.measured)
    assert (r.rank, r.required, r.edges) == (9, 9, 9) and r.rigid  # minimally rigid (Laman)
    weaker = robots.measured.copy()
    weaker[1, 4] = weaker[4, 1] = False  # drop R2-R5: R5 hangs on R6 alone
    assert not is_generically_rigid(weaker, 2)
    octahedral = load_problem(PROBLEMS / "octahedral.yaml")
    r3 = rigidity(octahedral.measured, 3)
    assert (r3.rank, r3.required) == (12, 12) and r3.rigid
    assert is_generically_rigid(octahedral.measured, 2)  # over-braced in the plane
    assert not is_generically_rigid(robots.measured, 3)  # a planar minimally rigid graph flexes in 3-D


def test_rigidity_does_not_depend_on_the_seed() -> None:
    robots = load_problem(PROBLEMS / "robots6.yaml").measured
    four_bar = graph(4, [(0, 1), (1, 2), (2, 3), (3, 0)])
    assert {rigidity(robots, 2, seed=s).rank for s in range(5)} == {9}
    assert {rigidity(four_bar, 2, seed=s).rank for s in range(5)} == {4}


def laman_rigid(n: int, pairs: list[tuple[int, int]]) -> bool:
    """Laman: rigid in the plane iff some 2n - 3 pairs have at most 2k - 3 pairs on every
    k >= 2 of their points (brute force, small n only)."""
    if n == 1:
        return True
    need = 2 * n - 3
    for subset in combinations(pairs, need):
        if all(sum(1 for i, k in subset if i in part and k in part) <= 2 * len(part) - 3
               for size in range(2, n + 1) for part in map(set, combinations(range(n), size))):
            return True
    return False


def bfs_connected(n: int, pairs) -> bool:
    seen, todo = {0}, [0]
    while todo:
        i = todo.pop()
        for a, b in pairs:
            for u, v in ((a, b), (b, a)):
                if u == i and v not in seen:
                    seen.add(v)
                    todo.append(v)
    return len(seen) == n


@st.composite
def small_graphs(draw):
    n = draw(st.integers(1, 5))
    all_pairs = list(combinations(range(n), 2))
    pairs = draw(st.lists(st.sampled_from(all_pairs), unique=True)) if all_pairs else []
    return n, sorted(pairs)


@settings(derandomize=True, max_examples=120, deadline=None)
@given(small_graphs())
def test_rank_test_agrees_with_laman_and_connectivity(g) -> None:
    n, pairs = g
    measured = graph(n, pairs)
    assert is_generically_rigid(measured, 2) == laman_rigid(n, pairs)
    assert is_connected(measured) == bfs_connected(n, pairs)
    assert is_generically_rigid(measured, 1) == is_connected(measured)
