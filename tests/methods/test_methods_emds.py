"""emds: edge-kernel MDS (paper 002, eqs. 4-6) over every measured edge."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve import generate
from locsolve.embed import orthogonal_procrustes
from locsolve.evaluate import rmse
from locsolve.methods import cdm, emds
from locsolve.methods.base import distance_values
from locsolve.methods.edges import edge_vectors


def edge_kernel_loops(lengths, angles):
    """Eq. 4 entry by entry: (K_E)_ij = d_i d_j cos(phi_ij), phi_ij the inner angle (2-D)."""
    e = len(lengths)
    k = np.zeros((e, e))
    for i in range(e):
        for j in range(e):
            k[i, j] = lengths[i] * lengths[j] * np.cos(angles[i] - angles[j])
    return k


@settings(derandomize=True, max_examples=40, deadline=None)
@given(e=st.integers(2, 12), seed=st.integers(0, 2**32 - 1))
def test_kernel_factor_reproduces_the_loop_built_edge_kernel(e, seed):
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.1, 2.0, e)
    angles = rng.uniform(-np.pi, np.pi, e)
    vectors = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    factor = emds.kernel_factor(vectors)
    # eq. 5: K = d d^T o Omega has rank 2, so the rank-2 factor of eq. 6 reproduces it
    np.testing.assert_allclose(factor @ factor.T, edge_kernel_loops(lengths, angles), atol=1e-10)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("radius", [None, 0.9])
def test_noiseless_recovery(dim, radius):
    problem = generate.network(8, dim, radius=radius, directions=True, seed=5)
    result = emds.estimate(problem)
    assert result.status == "ok" and result.frame == "common"
    assert rmse(result.coordinates, problem.truth, "common") < 1e-9


@pytest.mark.parametrize("dim", [2, 3])
def test_star_recovery_noiseless_and_different_from_all_edges_with_noise(dim):
    problem = generate.network(6, dim, directions=True, seed=3)
    star = emds.estimate(problem, recover="star")
    assert rmse(star.coordinates, problem.truth, "common") < 1e-9
    noisy = generate.redraw(problem, noise_distance=0.05, noise_angle=0.1, rng=np.random.default_rng(1))
    a = emds.estimate(noisy).coordinates[0]
    b = emds.estimate(noisy, recover="star").coordinates[0]
    assert np.abs(a - b).max() > 1e-3


def test_star_recovery_fails_when_a_point_is_not_adjacent_to_the_reference():
    problem = generate.network(8, 2, radius=0.5, directions=True, seed=5)
    assert not problem.measured[0, 1:].all()
    assert emds.estimate(problem, recover="star").status == "failed"


def test_one_direction_per_edge_makes_emds_the_cdm_solution():
    # Omega = U U^T is exactly rank q, so eq. 6 returns the measured vectors up to an
    # orthogonal transform, which the Procrustes step removes
    problem = generate.network(7, 2, radius=0.8, directions=True, noise_distance=0.05, noise_angle=0.2,
                               seed=9)
    a = emds.estimate(problem).coordinates[0]
    b = cdm.estimate(problem).coordinates[0]
    np.testing.assert_allclose(a, b, atol=1e-10)
    edges = edge_vectors(problem, distance_values(problem))
    factor = emds.kernel_factor(edges.vectors)
    q = orthogonal_procrustes(factor, edges.vectors)
    np.testing.assert_allclose(q @ q.T, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(factor @ q, edges.vectors, atol=1e-10)


def test_not_applicable_without_directions():
    assert emds.estimate(generate.network(5, 3, seed=0)).status == "not_applicable"
