"""orient: planar orientation localization from local bearings (paper 001, Sec. 4)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve import generate
from locsolve.angles import wrap
from locsolve.evaluate import rmse
from locsolve.methods import METHODS, bearings_to_directions, orient
from locsolve.methods.frames import (
    cycle_basis,
    distribute_cycle_errors,
    localize_orientations,
    relative_orientations,
    step_bound,
)
from locsolve.problem import Bearing, Problem


def bearing_problem(x, frames, pairs, noise, rng):
    """Bearings of both ends of each pair in the given node frames, with Gaussian noise."""
    n = len(x)
    bearings = []
    for a, b in pairs:
        for i, k in ((a, b), (b, a)):
            v = x[k] - x[i]
            angle = np.arctan2(v[1], v[0]) - frames[i] + noise * rng.standard_normal()
            bearings.append(Bearing(pair=(i, k), angle=float(wrap(angle))))
    s = ((x[:, None] - x[None]) ** 2).sum(-1)
    measured = np.zeros((n, n), bool)
    for a, b in pairs:
        measured[a, b] = measured[b, a] = True
    lower = np.where(measured, s, 0.0)
    upper = np.where(measured, s, 100.0)
    np.fill_diagonal(upper, 0)
    return Problem(tuple(f"n{j}" for j in range(n)), 2, lower, upper, measured, 10.0,
                   bearings=tuple(bearings), truth=x)


def complete(n):
    return [(a, b) for a in range(n) for b in range(a + 1, n)]


def test_eq8_gives_the_relative_orientation_of_every_edge():
    rng = np.random.default_rng(0)
    x, frames = rng.uniform(size=(6, 2)), rng.uniform(-np.pi, np.pi, 6)
    rel = relative_orientations(bearing_problem(x, frames, complete(6), 0.0, rng))
    assert np.all(rel.tail < rel.head) and len(rel.tail) == 15
    np.testing.assert_allclose(wrap(rel.y - (frames[rel.head] - frames[rel.tail]) + 1.0) - 1.0, 0.0,
                               atol=1e-12)


@settings(derandomize=True, max_examples=50, deadline=None)
@given(n=st.integers(2, 9), density=st.floats(0.2, 1.0), seed=st.integers(0, 2**32 - 1))
def test_cycle_basis_matches_graph_theory(n, density, seed):
    rng = np.random.default_rng(seed)
    pairs = [p for p in complete(n) if rng.uniform() < density]
    if not pairs:
        pairs = [(0, 1)]
    tail, head = np.array(pairs).T
    basis = cycle_basis(n, tail, head, root=int(tail[0]))
    reached = basis.reached
    inside = reached[tail] & reached[head]
    # Theorem 5 on the root's component: m - n + 1 independent cycles
    assert basis.cycles.shape[0] == inside.sum() - reached.sum() + 1
    if basis.cycles.shape[0]:
        assert np.linalg.matrix_rank(basis.cycles) == basis.cycles.shape[0]
        assert set(np.unique(basis.cycles)) <= {-1.0, 0.0, 1.0}
    # any node potentials: edge differences have zero cycle sums, and the tree paths give back
    # the potentials relative to the root (plain loop over nodes)
    theta = rng.normal(size=n)
    psi = theta[head] - theta[tail]
    np.testing.assert_allclose(basis.cycles @ psi, 0.0, atol=1e-12)
    for node in range(n):
        if reached[node]:
            assert abs(basis.path[node] @ psi - (theta[node] - theta[basis.root])) < 1e-12


def noisy_complete(n, sigma, seed):
    rng = np.random.default_rng(seed)
    x, frames = rng.uniform(size=(n, 2)), rng.uniform(-np.pi, np.pi, n)
    problem = bearing_problem(x, frames, complete(n), sigma, rng)
    rel = relative_orientations(problem)
    basis = cycle_basis(n, rel.tail, rel.head, root=0)
    return problem, rel, basis, frames


@pytest.mark.parametrize("fraction", [0.05, 0.5, 0.9, 0.999])
def test_converges_for_steps_inside_the_bound(fraction):
    _, rel, basis, _ = noisy_complete(8, 0.05, seed=1)
    kappa = fraction * step_bound(basis.cycles)
    psi, info = distribute_cycle_errors(rel.y, basis.cycles, step=kappa, max_iterations=100_000,
                                        finish="iterate")
    assert info["converged"] and info["cycle_error"] <= 1e-12 and info["iterations"] > 0
    assert np.abs(wrap(basis.cycles @ psi)).max() <= 1e-12
    # the default jumps to the limit of the same iteration once no proj can wrap any more
    limit, record = distribute_cycle_errors(rel.y, basis.cycles, step=kappa)
    assert record["converged"] and record["cycle_error"] < 1e-12
    assert record["predicted_iterations"] > 0
    np.testing.assert_allclose(limit, psi, atol=1e-10)


@pytest.mark.parametrize("seed", range(4))
def test_limit_finish_after_wrapping_matches_the_iteration(seed):
    # large noise: cycle errors start beyond pi, so explicit steps come first
    _, rel, basis, _ = noisy_complete(8, 1.2, seed=seed)
    assert np.linalg.norm(wrap(basis.cycles @ rel.y)) > np.pi
    kappa = 0.9 * step_bound(basis.cycles)
    psi, info = distribute_cycle_errors(rel.y, basis.cycles, step=kappa, finish="iterate",
                                        max_iterations=100_000)
    limit, record = distribute_cycle_errors(rel.y, basis.cycles, step=kappa)
    assert info["converged"] and record["converged"] and record["iterations"] >= 1
    np.testing.assert_allclose(limit, psi, atol=1e-9)


def test_does_not_converge_beyond_the_linear_stability_limit():
    # above 2 / lambda_max the linear part expands the top cycle-error mode: the proof's bound
    # 2 / (1 + lambda_max) sits below that limit, and beyond the limit nothing settles
    _, rel, basis, _ = noisy_complete(8, 0.05, seed=1)
    lam = np.linalg.eigvalsh(basis.cycles @ basis.cycles.T)[-1]
    assert step_bound(basis.cycles) < 2 / lam
    for finish in ("iterate", "limit"):
        _, info = distribute_cycle_errors(rel.y, basis.cycles, step=1.2 * 2 / lam, max_iterations=2000,
                                          finish=finish)
        assert not info["converged"] and info["cycle_error"] > 1e-3


def test_limit_is_the_least_squares_projection():
    # from psi(0) = y the updates stay in the row space of C_f: in the linear regime the limit
    # is y - C^T (C C^T)^-1 wrap(C y), the least-squares estimate of eq. 15
    _, rel, basis, _ = noisy_complete(9, 0.05, seed=2)
    c = basis.cycles
    psi, info = distribute_cycle_errors(rel.y, c, step=0.9 * step_bound(c), finish="iterate")
    expected = rel.y - c.T @ np.linalg.solve(c @ c.T, wrap(c @ rel.y))
    assert info["converged"]
    np.testing.assert_allclose(psi, expected, atol=1e-10)


def test_mse_reduction_approaches_eq16_on_complete_graphs():
    # eq. 16: least squares keeps (m - r) / m = (n - 1) / m = 2 / n of the measurement MSE.
    # Tolerance: over T trials the pooled ratio A / (A + B) with A ~ sigma_y^2 chi2_{T(n-1)}
    # and B ~ sigma_y^2 chi2_{T(m-n+1)} independent has (delta method) standard deviation
    # sqrt(2 (n-1)(m-n+1) / m^3 / T); n = 10, T = 300: 0.0049.  0.02 is four of them, and the
    # nonlinearity (wrapping) is negligible at sigma = 0.02 rad per bearing.
    n, trials, sigma = 10, 300, 0.02
    m = n * (n - 1) // 2
    error_sum = measurement_sum = 0.0
    for seed in range(trials):
        _, rel, basis, frames = noisy_complete(n, sigma, seed=100 + seed)
        truth = frames[rel.head] - frames[rel.tail]
        psi, info = distribute_cycle_errors(rel.y, basis.cycles, step=0.9 * step_bound(basis.cycles))
        assert info["converged"]
        error_sum += np.sum(wrap(psi - truth) ** 2)
        measurement_sum += np.sum(wrap(rel.y - truth) ** 2)
    ratio = error_sum / measurement_sum
    sd = np.sqrt(2 * (n - 1) * (m - n + 1) / m**3 / trials)
    assert abs(sd - 0.0049) < 1e-4
    assert abs(ratio - 2 / n) < 0.02, ratio
    # measurement noise on y is that of two bearings
    assert abs(measurement_sum / (trials * m) - 2 * sigma**2) < 0.1 * 2 * sigma**2


def test_orientations_and_directions_noiseless():
    rng = np.random.default_rng(4)
    x, frames = rng.uniform(size=(7, 2)), rng.uniform(-np.pi, np.pi, 7)
    pairs = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6), (0, 2), (2, 5), (1, 6)]
    problem = bearing_problem(x, frames, pairs, 0.0, rng)
    result = localize_orientations(problem, reference=0)
    np.testing.assert_allclose(wrap(result.theta - (frames - frames[0]) + 1.0) - 1.0, 0.0, atol=1e-12)
    with_directions = bearings_to_directions(problem, reference=0)
    assert len(with_directions.directions) == len(problem.bearings)
    assert with_directions.bearings == problem.bearings and problem.directions == ()
    for d in with_directions.directions:
        v = x[d.pair[1]] - x[d.pair[0]]
        # the reference node's frame: the common frame rotated by frames[0]
        assert abs(wrap(d.angle - (np.arctan2(v[1], v[0]) - frames[0]) + 1.0) - 1.0) < 1e-12


def test_orient_estimate_noiseless_and_relative():
    problem = generate.network(8, 2, radius=0.8, bearings=True, seed=3)
    result = orient.estimate(problem)
    assert result.status == "ok" and result.frame == "relative"
    assert result.info["converged"] and "cdm" in result.info["coordinates_from"]
    assert rmse(result.coordinates, problem.truth, "relative") < 1e-9


@pytest.mark.parametrize("name", ["cdm", "emds", "cemds"])
def test_direction_methods_use_bearings_when_there_are_no_directions(name):
    problem = generate.network(7, 2, radius=0.9, bearings=True, seed=8)
    assert problem.directions == () and problem.bearings
    result = METHODS[name].estimate(problem)
    assert result.status == "ok" and result.frame == "relative"
    assert result.info["directions_from"] == "bearings"
    assert rmse(result.coordinates, problem.truth, "relative") < 1e-9


def test_cycle_distribution_improves_node_orientations_over_tree_integration():
    # integrating raw y along the tree (no iteration) accumulates the noise of a path;
    # distributing the cycle errors first averages it over all 45 edges
    raw = improved = 0.0
    for seed in range(20):
        problem, _rel, _, frames = noisy_complete(10, 0.05, seed=300 + seed)
        truth = frames - frames[0]
        tree = localize_orientations(problem, reference=0, max_iterations=0, finish="iterate")
        full = localize_orientations(problem, reference=0)
        assert full.info["converged"] and full.info["cycles"] == 36 and tree.info["iterations"] == 0
        raw += np.sum(wrap(tree.theta - truth) ** 2)
        improved += np.sum(wrap(full.theta - truth) ** 2)
    assert improved < 0.5 * raw


def test_not_applicable_without_bearings_or_in_3d():
    assert orient.estimate(generate.network(5, 2, directions=True, seed=0)).status == "not_applicable"
    three = generate.network(5, 3, directions=True, seed=0)
    three.bearings = (Bearing(pair=(0, 1), angle=0.1), Bearing(pair=(1, 0), angle=0.2))
    assert orient.estimate(three).status == "not_applicable"


def test_one_sided_bearings_give_no_orientation():
    problem = generate.network(4, 2, bearings=True, seed=0)
    problem.bearings = tuple(b for b in problem.bearings if b.pair[0] < b.pair[1])
    result = orient.estimate(problem)
    assert result.status == "failed"


@pytest.mark.parametrize("name", ["cdm", "emds", "cemds"])
def test_automatic_bearings_path_equals_bearings_to_directions(name):
    problem = generate.network(8, 2, radius=0.8, bearings=True, noise_distance=0.03, noise_angle=0.1, seed=5)
    automatic = METHODS[name].estimate(problem)
    converted = bearings_to_directions(problem)
    assert len(converted.directions) == len(problem.bearings)
    explicit = METHODS[name].estimate(converted)
    assert automatic.frame == "relative" and explicit.frame == "common"  # the caller converted
    np.testing.assert_allclose(automatic.coordinates[0], explicit.coordinates[0], atol=1e-12)
    np.testing.assert_allclose(orient.estimate(problem).coordinates[0],
                               METHODS["cdm"].estimate(converted).coordinates[0], atol=1e-12)
