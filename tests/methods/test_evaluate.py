"""Metrics shared by compare and regress."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve import embed, generate
from locsolve import evaluate as ev
from locsolve.methods.base import Estimate
from locsolve.problem import Orientation, Problem


def rotation(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def test_relative_alignment_undoes_rotation_reflection_translation():
    rng = np.random.default_rng(0)
    truth = rng.uniform(size=(6, 2))
    moved = truth @ rotation(0.7).T @ np.diag([1.0, -1.0]) + [3.0, -2.0]
    np.testing.assert_allclose(ev.align(moved, truth, "relative"), truth, atol=1e-12)
    assert ev.rmse(moved, truth, "relative") < 1e-12
    assert ev.rmse(moved, truth, "solutions") < 1e-12
    # a common-frame estimate may only be translated
    assert ev.rmse(moved, truth, "common") > 0.1
    shifted = truth + [5.0, 1.0]
    assert ev.rmse(shifted, truth, "common") < 1e-12


def test_relative_alignment_3d_with_reflection():
    rng = np.random.default_rng(1)
    truth = rng.uniform(size=(7, 3))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) > 0:
        q[:, 0] *= -1
    assert ev.rmse(truth @ q + 1.0, truth, "relative") < 1e-12


def test_rmse_value_and_best_of_several_sets():
    truth = np.zeros((4, 2))
    off = np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]])  # centroid 0: translation cannot help
    assert ev.rmse(off, truth, "common") == pytest.approx(1.0)
    assert ev.rmse([off, 0.5 * off, 2 * off], truth, "common") == pytest.approx(0.5)
    with pytest.raises(ValueError):
        ev.rmse([], truth, "common")


def test_alignment_uses_only_rows_with_truth():
    truth = np.array([[0.0, 0], [1, 0], [0, 1], [np.nan, np.nan]])
    estimate = np.array([[2.0, 2], [3, 2], [2, 3], [100, 100]])
    assert ev.rmse(estimate, truth, "common") < 1e-12


def square_problem(lo, hi, orientations=()):
    x = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1]])
    measured = np.ones((4, 4), bool)
    np.fill_diagonal(measured, False)
    measured[0, 2] = measured[2, 0] = False
    s = ((x[:, None] - x[None]) ** 2).sum(-1)
    lower = np.where(measured, s * lo, 0.0)
    upper = np.where(measured, s * hi, 4.0)
    np.fill_diagonal(upper, 0)
    return x, Problem(tuple("abcd"), 2, lower, upper, measured, 2.0, orientations=orientations, truth=x)


def test_in_range_counts_measured_pairs_in_squared_distance():
    x, problem = square_problem(1.0, 1.0)
    assert ev.in_range(x, problem) == 1.0  # zero-width ranges hit exactly
    assert ev.in_range(x * (1 + 1e-11), problem) == 1.0  # inside the 1e-9 relative slack
    assert ev.in_range(x * (1 + 1e-6), problem) == 0.0
    y = x.copy()
    y[3] = [0.0, 1.5]  # pairs 0-3 and 2-3 change, 1-3 changes: 3 of 5 measured pairs broken
    assert ev.in_range(y, problem) == pytest.approx(2 / 5)


def test_orientation_signs_follow_paper_000_convention():
    x, _ = square_problem(1.0, 1.0)
    # face {0, 1} (the x axis): 2 and 3 lie on the same side; mirror 3 to get opposite sides
    same = Orientation(face=(0, 1), apexes=(2, 3), sign=-1)
    opposite = Orientation(face=(0, 1), apexes=(2, 3), sign=+1)
    free = Orientation(face=(0, 1), apexes=(2, 3), sign=0)
    _, problem = square_problem(1.0, 1.0, (same, free))
    assert ev.orientation_ok(x, problem) == 1.0
    _, problem = square_problem(1.0, 1.0, (opposite,))
    assert ev.orientation_ok(x, problem) == 0.0
    mirrored = x.copy()
    mirrored[3] = [0.0, -1.0]
    assert ev.orientation_ok(mirrored, problem) == 1.0
    on_face = x.copy()
    on_face[3] = [2.0, 0.0]
    assert ev.orientation_ok(on_face, problem) == 0.0
    _, problem = square_problem(1.0, 1.0, (free,))
    assert ev.orientation_ok(x, problem) is None


def test_orientation_determinants_3d():
    x = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 2], [0, 0, -1]])
    d = embed.orientation_determinants(x, np.array([[0, 1, 2], [0, 1, 2]]), np.array([3, 4]))
    np.testing.assert_allclose(d, [2.0, -1.0])


def test_evaluate_row_for_ok_and_not_applicable():
    problem = generate.network(6, 2, orient_fraction=0.3, seed=3)
    exact = Estimate([problem.truth @ rotation(1.0).T], "relative")
    row = ev.evaluate(problem, exact)
    assert set(row) >= {"rmse", "in_range", "orientation_ok", "solutions"}
    assert row["rmse"] < 1e-12 and row["in_range"] == 1.0 and row["solutions"] == 1
    assert row["orientation_ok"] == 1.0  # a rotation keeps every sign
    # signs are relative sides, so a mirror image keeps them all
    assert ev.orientation_ok(problem.truth * [1.0, -1.0], problem) == 1.0
    broken = problem.truth.copy()
    broken[0] = 2.0 * broken.mean(axis=0) - broken[0]  # point 0 reflected through the centroid
    assert ev.orientation_ok(broken, problem) < 1.0 and ev.in_range(broken, problem) < 1.0
    both = Estimate([broken, problem.truth], "solutions")
    row = ev.evaluate(problem, both)
    # rmse from the best-matching set; ranges and signs from the worst (every set must satisfy)
    assert row["solutions"] == 2 and row["rmse"] < 1e-12
    assert row["orientation_ok"] == ev.orientation_ok(broken, problem)
    assert row["in_range"] == ev.in_range(broken, problem)
    na = Estimate.not_applicable("common", "no directions")
    assert ev.evaluate(problem, na) == {
        "rmse": None, "in_range": None, "orientation_ok": None, "solutions": 0, "status": "not_applicable"
    }
    problem.truth = None
    assert ev.evaluate(problem, exact)["rmse"] is None


def in_range_loops(x, problem):
    hits = total = 0
    for i in range(problem.n):
        for k in range(i + 1, problem.n):
            if problem.measured[i, k]:
                s = sum((x[i, a] - x[k, a]) ** 2 for a in range(x.shape[1]))
                slack = 1e-9 * max(problem.upper[i, k], 1.0)
                total += 1
                hits += problem.lower[i, k] - slack <= s <= problem.upper[i, k] + slack
    return hits / total


def orientation_ok_loops(x, problem):
    hits = total = 0
    for o in problem.orientations:
        if o.sign == 0:
            continue
        base = x[o.face[0]]
        dets = []
        for apex in o.apexes:
            columns = [x[f] - base for f in o.face[1:]] + [x[apex] - base]
            dets.append(np.linalg.det(np.array(columns)))
        total += 1
        product = np.sign(dets[0]) * np.sign(dets[1])
        hits += (product == -o.sign) and dets[0] != 0
    return hits / total


@settings(derandomize=True, max_examples=40, deadline=None)
@given(dim=st.integers(2, 3), n=st.integers(5, 9), seed=st.integers(0, 2**32 - 1))
def test_vectorized_metrics_match_loops(dim, n, seed):
    rng = np.random.default_rng(seed)
    problem = generate.network(n, dim, radius=0.8, orient_fraction=0.3, noise_distance=0.02,
                               seed=int(seed % 1000))
    x = problem.truth + 0.05 * rng.standard_normal(problem.truth.shape)
    if problem.measured.any():
        assert ev.in_range(x, problem) == pytest.approx(in_range_loops(x, problem))
    if problem.orientations:
        assert ev.orientation_ok(x, problem) == pytest.approx(orientation_ok_loops(x, problem))
