"""cdm (paper 002, Algorithm 1): the weighted least-squares solution of eq. 13."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve import generate
from locsolve.evaluate import rmse
from locsolve.methods import cdm
from locsolve.methods.base import distance_values
from locsolve.methods.edges import cdm_points, edge_vectors
from locsolve.problem import Direction, Problem


def eq13_direct(n, tail, head, vectors):
    """Literal eq. 13: sum_m sum_n W_mn (s_m - s_n - S~_mn)^2 with S~ the average of repeats.

    Solved per axis as a weighted linear least-squares problem over ordered pairs (m, n)
    with W_mn > 0, with s_1 = 0 fixed.
    """
    q = vectors.shape[1]
    w = np.zeros((n, n))
    total = np.zeros((n, n, q))
    for t, h, v in zip(tail, head, vectors):
        # a row measures x_head - x_tail = S[head, tail]
        w[h, t] += 1
        w[t, h] += 1
        total[h, t] += v
        total[t, h] -= v
    rows, rhs, weights = [], [], []
    for m in range(n):
        for k in range(n):
            if w[m, k] > 0:
                row = np.zeros(n)
                row[m], row[k] = 1.0, -1.0
                rows.append(row)
                rhs.append(total[m, k] / w[m, k])
                weights.append(np.sqrt(w[m, k]))
    a = np.array(rows) * np.array(weights)[:, None]
    b = np.array(rhs) * np.array(weights)[:, None]
    s, *_ = np.linalg.lstsq(a[:, 1:], b, rcond=None)
    return np.vstack([np.zeros((1, q)), s])


def algorithm1_loops(n, tail, head, vectors):
    """Algorithm 1 step by step with plain loops (reference for the vectorized kernel)."""
    q = vectors.shape[1]
    out = np.zeros((n, q))
    for axis in range(q):
        w = np.zeros((n, n))
        s_sum = np.zeros((n, n))
        for t, h, v in zip(tail, head, vectors[:, axis]):
            w[h, t] += 1
            w[t, h] += 1
            s_sum[h, t] += v
            s_sum[t, h] -= v
        lam = np.array([1.0 / sum(w[m]) for m in range(n)])
        d = np.array([lam[m] * sum(s_sum[m, k] for k in range(n)) for m in range(n)])
        a = np.array([[(m == k) - lam[m] * w[m, k] for k in range(n)] for m in range(n)])
        out[1:, axis] = np.linalg.solve(a[1:, 1:], d[1:])
    return out


def random_rows(rng, n, q, extra):
    """A spanning tree (connected), plus ``extra`` random rows: missing pairs and repeats."""
    tail = [int(rng.integers(0, k)) for k in range(1, n)]
    head = list(range(1, n))
    for _ in range(extra):
        a, b = rng.choice(n, size=2, replace=False)
        tail.append(int(a))
        head.append(int(b))
    flip = rng.uniform(size=len(tail)) < 0.5
    tail, head = np.array(tail), np.array(head)
    tail, head = np.where(flip, head, tail), np.where(flip, tail, head)
    x = rng.uniform(size=(n, q))
    vectors = x[head] - x[tail] + 0.05 * rng.standard_normal((len(tail), q))
    return tail, head, vectors


@pytest.mark.parametrize("q", [2, 3])
@pytest.mark.parametrize("seed", range(5))
def test_cdm_equals_direct_least_squares_of_eq13(q, seed):
    rng = np.random.default_rng(seed)
    n = 7
    tail, head, vectors = random_rows(rng, n, q, extra=12)
    pairs = set(zip(np.minimum(tail, head).tolist(), np.maximum(tail, head).tolist()))
    assert len(pairs) < n * (n - 1) // 2, "some pairs must be missing"
    assert len(pairs) < len(tail), "some pairs must be repeated"
    np.testing.assert_allclose(cdm_points(n, tail, head, vectors), eq13_direct(n, tail, head, vectors),
                               atol=1e-10)


@settings(derandomize=True, max_examples=60, deadline=None)
@given(n=st.integers(2, 8), q=st.integers(1, 3), extra=st.integers(0, 15), seed=st.integers(0, 2**32 - 1))
def test_vectorized_algorithm1_matches_loops(n, q, extra, seed):
    tail, head, vectors = random_rows(np.random.default_rng(seed), n, q, extra)
    np.testing.assert_allclose(
        cdm_points(n, tail, head, vectors), algorithm1_loops(n, tail, head, vectors), atol=1e-10
    )


def test_estimate_through_problem_with_repeated_and_missing_directions():
    # directions both ways (repeats) on a radius graph (missing pairs), with noise
    problem = generate.network(8, 2, radius=0.7, directions="both", noise_distance=0.02, noise_angle=0.05,
                               seed=4)
    assert not problem.measured[~np.eye(8, dtype=bool)].all()
    result = cdm.estimate(problem)
    assert result.status == "ok" and result.frame == "common"
    edges = edge_vectors(problem, distance_values(problem))
    assert result.info["rows"] == len(edges.tail) == 2 * len(problem.measured_pairs())
    np.testing.assert_allclose(
        result.coordinates[0], eq13_direct(8, edges.tail, edges.head, edges.vectors), atol=1e-10
    )


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("radius", [None, 0.8])
def test_noiseless_recovery(dim, radius):
    problem = generate.network(9, dim, radius=radius, directions=True, seed=11)
    result = cdm.estimate(problem)
    assert result.status == "ok"
    assert rmse(result.coordinates, problem.truth, result.frame) < 1e-9


def test_three_d_uses_azimuth_and_elevation():
    x = np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0], [0, 0, 3]])
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    s = d**2
    directions = (
        Direction(pair=(0, 1), azimuth=0.0, elevation=0.0),
        Direction(pair=(0, 2), azimuth=np.pi / 2, elevation=0.0),
        Direction(pair=(0, 3), azimuth=1.234, elevation=np.pi / 2),
    )
    problem = Problem(("a", "b", "c", "d"), 3, s, s, np.ones((4, 4), bool), 10.0, directions=directions)
    result = cdm.estimate(problem)
    np.testing.assert_allclose(result.coordinates[0], x, atol=1e-12)


def test_not_applicable_without_directions_or_bearings():
    problem = generate.network(5, 2, seed=1)
    result = cdm.estimate(problem)
    assert result.status == "not_applicable" and result.coordinates == []
    assert "directions" in result.reason


def test_failed_when_directions_do_not_connect_the_points():
    problem = generate.network(5, 2, directions=True, seed=1)
    problem.directions = tuple(d for d in problem.directions if 4 not in d.pair)
    result = cdm.estimate(problem)
    assert result.status == "failed" and "connect" in result.reason


def test_raw_distances_override_the_midpoints():
    draw = generate.draw(
        generate.network(6, 2, directions=True, seed=2), noise_distance=0.3, noise_angle=0.0,
        rng=np.random.default_rng(5),
    )
    # large noise: some ranges are clipped at 0, so the midpoint is not the measured value
    mid = distance_values(draw.problem)
    off = np.isfinite(draw.distances) & ~np.isclose(mid, draw.distances)
    assert off.any()
    a = cdm.estimate(draw.problem).coordinates[0]
    b = cdm.estimate(draw.problem, distances=draw.distances).coordinates[0]
    assert not np.allclose(a, b)
    edges = edge_vectors(draw.problem, distance_values(draw.problem, distances=draw.distances))
    np.testing.assert_allclose(b, eq13_direct(6, edges.tail, edges.head, edges.vectors), atol=1e-10)
