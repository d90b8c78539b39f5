"""mds: MDS-MAP (paper 000, Sec. 5.1): Floyd-Warshall completion and classical MDS."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve import generate
from locsolve.evaluate import in_range, rmse
from locsolve.methods import mds, run
from locsolve.problem import Problem


def floyd_warshall_loops(d):
    d = [list(row) for row in np.asarray(d, dtype=float)]
    n = len(d)
    for j in range(n):
        for i in range(n):
            for k in range(n):
                if d[i][j] + d[j][k] < d[i][k]:
                    d[i][k] = d[i][j] + d[j][k]
    return np.array(d)


@settings(derandomize=True, max_examples=80, deadline=None)
@given(n=st.integers(1, 9), density=st.floats(0.0, 1.0), seed=st.integers(0, 2**32 - 1))
def test_vectorized_floyd_warshall_matches_loops(n, density, seed):
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.1, 5.0, size=(n, n))
    w = np.triu(w, 1)
    w = w + w.T
    missing = np.triu(rng.uniform(size=(n, n)) > density, 1)
    w[missing | missing.T] = np.inf
    np.fill_diagonal(w, 0.0)
    np.testing.assert_array_equal(mds.floyd_warshall(w), floyd_warshall_loops(w))


def test_classical_mds_matches_explicit_double_centering():
    rng = np.random.default_rng(3)
    x = rng.normal(size=(7, 3))
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + 0.05 * np.abs(rng.normal(size=(7, 7)))
    d = (d + d.T) / 2
    np.fill_diagonal(d, 0)
    j = np.eye(7) - np.ones((7, 7)) / 7
    b = -0.5 * j @ (d**2) @ j
    values, vectors = np.linalg.eigh(b)
    top = vectors[:, -3:] * np.sqrt(values[-3:])
    ours, eigenvalues = mds.classical_mds(d, 3)
    np.testing.assert_allclose(ours @ ours.T, top @ top.T, atol=1e-10)
    np.testing.assert_allclose(eigenvalues, np.sort(values)[::-1], atol=1e-10)


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_noiseless_recovery_any_dimension(dim):
    problem = generate.network(8, dim, seed=dim)
    result = mds.estimate(problem)
    assert result.status == "ok" and result.frame == "relative"
    assert result.coordinates[0].shape == (8, dim)
    assert rmse(result.coordinates, problem.truth, result.frame) < 1e-9


def test_shortest_paths_complete_unmeasured_pairs():
    # a path graph on a line (1-D): shortest paths are exact, so MDS-MAP recovers the points
    x = np.array([[0.0], [1.0], [3.0], [3.5]])
    s = ((x[:, None] - x[None]) ** 2).sum(-1)
    measured = np.zeros((4, 4), bool)
    for a, b in [(0, 1), (1, 2), (2, 3)]:
        measured[a, b] = measured[b, a] = True
    lower = np.where(measured, s, 0.0)
    upper = np.where(measured, s, 100.0)
    np.fill_diagonal(upper, 0)
    problem = Problem(tuple("abcd"), 1, lower, upper, measured, 10.0, truth=x)
    result = mds.estimate(problem)
    assert result.info["completed_pairs"] == 3
    assert rmse(result.coordinates, x, "relative") < 1e-9


def test_disconnected_measurement_graph_fails_cleanly():
    problem = generate.network(6, 2, radius=0.05, seed=0)
    result = run("mds", problem)
    assert result.status == "failed" and "connected" in result.reason


def test_random_sample_is_seeded_and_inside_the_ranges():
    problem = generate.network(6, 2, noise_distance=0.05, seed=1)
    a = mds.estimate(problem, sample="random", rng=np.random.default_rng(7)).coordinates[0]
    b = mds.estimate(problem, sample="random", rng=np.random.default_rng(7)).coordinates[0]
    c = mds.estimate(problem, sample="random", rng=np.random.default_rng(8)).coordinates[0]
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    from locsolve.methods.base import distance_values

    values = distance_values(problem, sample="random", rng=np.random.default_rng(9))
    i, k = np.nonzero(np.triu(problem.measured, 1))
    assert np.all(values[i, k] ** 2 >= problem.lower[i, k] - 1e-12)
    assert np.all(values[i, k] ** 2 <= problem.upper[i, k] + 1e-12)
    np.testing.assert_array_equal(values, values.T)


def robots6() -> Problem:
    """Paper 000, Fig. 9, D1: six robots, squared ranges, unknown pairs [0, 100^2]."""
    ranges = {
        (1, 2): (57.99, 58.01), (1, 3): (52.99, 53.01), (2, 3): (40.99, 41.01),
        (2, 4): (52.99, 53.01), (2, 5): (51.99, 52.01), (2, 6): (52.99, 53.01),
        (3, 4): (57.99, 58.01), (4, 6): (49.99, 50.01), (5, 6): (36.99, 37.01),
    }
    n = 6
    lower = np.zeros((n, n))
    upper = np.full((n, n), 100.0**2)
    np.fill_diagonal(upper, 0.0)
    measured = np.zeros((n, n), bool)
    for (a, b), (lo, hi) in ranges.items():
        i, k = a - 1, b - 1
        lower[i, k] = lower[k, i] = lo
        upper[i, k] = upper[k, i] = hi
        measured[i, k] = measured[k, i] = True
    return Problem(tuple(f"R{j}" for j in range(1, 7)), 2, lower, upper, measured, 100.0, name="robots6")


def test_robots6_mds_never_lands_inside_all_ranges():
    # paper 000: none of 100 MDS runs returned a configuration inside all measured ranges
    problem = robots6()
    inside = []
    for seed in range(100):
        result = mds.estimate(problem, sample="random", rng=np.random.default_rng(seed))
        assert result.status == "ok"
        inside.append(in_range(result.coordinates[0], problem))
    assert all(f < 1.0 for f in inside)
    # and not by a hair: the ranges are +-0.01 in squared distance, and in these 100 runs
    # not one of the nine is met; require that most are missed every time
    assert max(inside) < 0.5
