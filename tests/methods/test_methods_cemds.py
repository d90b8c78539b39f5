"""cemds: constrained E-MDS by lift-and-project (paper 002, eqs. 7-11)."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve import generate
from locsolve.evaluate import rmse
from locsolve.methods import cdm, cemds
from locsolve.methods.base import distance_values
from locsolve.methods.edges import EdgeVectors, edge_vectors, incidence
from locsolve.problem import Direction, Problem


def triangles_loops(n, tail, head):
    """Triangles of measured pairs by brute force over all triples."""
    pairs = {(min(t, h), max(t, h)) for t, h in zip(tail, head)}
    return [t for t in itertools.combinations(range(n), 3)
            if {(t[0], t[1]), (t[1], t[2]), (t[0], t[2])} <= pairs]


@settings(derandomize=True, max_examples=60, deadline=None)
@given(n=st.integers(3, 8), rows=st.integers(1, 30), seed=st.integers(0, 2**32 - 1))
def test_triangle_constraints_annihilate_every_configuration(n, rows, seed):
    rng = np.random.default_rng(seed)
    pairs = np.array([rng.choice(n, size=2, replace=False) for _ in range(rows)])
    tail, head = pairs[:, 0], pairs[:, 1]
    m = cemds.triangle_constraints(n, tail, head)
    b = incidence(n, tail, head)
    np.testing.assert_allclose(m @ b, 0.0, atol=0)
    unique = len({(min(t, h), max(t, h)) for t, h in zip(tail, head)})
    assert m.shape == (len(triangles_loops(n, tail, head)) + rows - unique, rows)
    # each row is a genuine constraint: +-1 entries on its three (or two) edge vectors
    assert set(np.abs(m).sum(axis=1).tolist()) <= {2.0, 3.0}


def test_complete_graph_triangles_span_the_cycle_space():
    n = 6
    i, k = np.nonzero(np.triu(np.ones((n, n)), 1))
    edges = EdgeVectors(n, i, k, np.zeros((len(i), 2)))
    m = cemds.triangle_constraints(n, i, k)
    assert m.shape[0] == 20 and np.linalg.matrix_rank(m) == 15 - 6 + 1  # M M^T is singular
    np.testing.assert_allclose(
        cemds.constraint_projector(edges, "triangles"), cemds.constraint_projector(edges, "cycles"),
        atol=1e-12
    )


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("radius", [None, 0.9])
def test_noiseless_recovery(dim, radius):
    problem = generate.network(8, dim, radius=radius, directions=True, seed=6)
    result = cemds.estimate(problem)
    assert result.status == "ok" and result.info["converged"]
    assert rmse(result.coordinates, problem.truth, "common") < 1e-9


@pytest.mark.parametrize("seed", range(5))
def test_converges_in_two_iterations_and_coincides_with_cdm(seed):
    # one direction per edge: K = V V^T is rank q, P K P = (P V)(P V)^T stays rank q, so the
    # second iteration changes nothing; P V is the least-squares fit of coordinate
    # differences (eq. 13 with W = 1), i.e. cdm, and the Procrustes step is the identity
    problem = generate.network(6, 2, directions=True, noise_distance=0.1, noise_angle=0.3, seed=seed)
    result = cemds.estimate(problem)
    assert result.info["converged"] and result.info["iterations"] == 2
    assert result.info["constraint_residual"] < 1e-12
    np.testing.assert_allclose(result.coordinates[0], cdm.estimate(problem).coordinates[0], atol=1e-10)


def test_left_projection_of_eq11_as_printed_differs_and_still_satisfies_constraints():
    problem = generate.network(6, 2, directions=True, noise_distance=0.1, noise_angle=0.3, seed=2)
    left = cemds.estimate(problem, projection="left", max_iterations=500, tolerance=1e-10)
    two = cemds.estimate(problem)
    assert left.info["converged"] and left.info["iterations"] > 2
    assert left.info["constraint_residual"] < 1e-6
    assert np.abs(left.coordinates[0] - two.coordinates[0]).max() > 1e-4


def square_with_diagonal_missing(noise):
    """Four points on a 4-cycle without chords: no triangle at all, one cycle."""
    x = np.array([[0.0, 0.0], [1.0, 0.1], [1.1, 1.0], [0.0, 0.9]])
    n = 4
    pairs = [(0, 1), (1, 2), (2, 3), (3, 0)]
    measured = np.zeros((n, n), bool)
    s = ((x[:, None] - x[None]) ** 2).sum(-1)
    directions = []
    for (a, b), e in zip(pairs, noise):
        measured[a, b] = measured[b, a] = True
        v = x[b] - x[a]
        directions.append(Direction(pair=(a, b), angle=float(np.arctan2(v[1], v[0]) + e)))
    lower = np.where(measured, s, 0.0)
    upper = np.where(measured, s, 9.0)
    np.fill_diagonal(upper, 0)
    return Problem(tuple("abcd"), 2, lower, upper, measured, 3.0, directions=tuple(directions), truth=x)


def test_without_triangles_nothing_is_projected_yet_the_points_are_cdm():
    # the final least-squares recovery B^+ V absorbs any projection P onto a superspace of
    # range(B): B^+ P = B^+.  So cemds equals cdm even when the triangles miss a cycle.
    problem = square_with_diagonal_missing([0.05, -0.1, 0.08, 0.02])
    edges = edge_vectors(problem, distance_values(problem))
    np.testing.assert_allclose(cemds.constraint_projector(edges, "triangles"), np.eye(4))
    assert np.linalg.matrix_rank(cemds.constraint_projector(edges, "cycles")) == 3
    direct = cdm.estimate(problem).coordinates[0]
    for constraints in ("triangles", "cycles"):
        result = cemds.estimate(problem, constraints=constraints)
        np.testing.assert_allclose(result.coordinates[0], direct, atol=1e-10)


@pytest.mark.parametrize("seed", [1, 3])
def test_coincides_with_cdm_on_sparse_graphs(seed):
    problem = generate.network(9, 2, radius=0.5, directions=True, noise_distance=0.05, noise_angle=0.2,
                               seed=seed)
    edges = edge_vectors(problem, distance_values(problem))
    # these graphs have a cycle that the triangles do not span
    rank = np.linalg.matrix_rank
    assert (rank(cemds.constraint_projector(edges, "triangles"))
            > rank(cemds.constraint_projector(edges, "cycles")))
    direct = cdm.estimate(problem)
    result = cemds.estimate(problem)
    assert direct.status == result.status == "ok"
    np.testing.assert_allclose(result.coordinates[0], direct.coordinates[0], atol=1e-10)


def test_not_applicable_without_directions():
    assert cemds.estimate(generate.network(5, 2, seed=0)).status == "not_applicable"
