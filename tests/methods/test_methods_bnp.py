"""bnp as a compared method: every solution, budgets, statuses, not applicable when flexible."""

from dataclasses import replace

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve import generate
from locsolve.evaluate import evaluate, in_range, orientation_ok, point_rmse
from locsolve.io import load_problem, loads_problem
from locsolve.methods import METHODS, bnp, run
from locsolve.options import Options
from locsolve.problem import Problem


def robots6() -> Problem:
    return load_problem(PROBLEMS / "robots6.yaml")


def test_registered_with_the_common_call_shape():
    assert METHODS["bnp"] is bnp
    result = run("bnp", robots6(), rng=np.random.default_rng(0))
    assert result.status == "ok" and result.frame == "solutions"
    assert result.info["seconds"] > 0


def test_robots6_one_solution_inside_every_range_and_sign():
    problem = robots6()
    result = run("bnp", problem)
    assert result.info["status"] == "complete"
    assert result.info["solutions"] == len(result.coordinates) == 1
    assert result.info["boxes"] >= 1
    x = result.coordinates[0]
    assert x.shape == (6, 2)
    assert in_range(x, problem) == 1.0
    assert orientation_ok(x, problem) == 1.0
    row = evaluate(problem, result)
    assert row["rmse"] is None  # robots6 has no truth
    assert row["solutions"] == 1 and row["in_range"] == 1.0


def test_every_solution_is_returned_and_rmse_takes_the_best_matching_one():
    # without its three signs robots6 has 8 solutions (paper 000, Sec. 5.1); the oriented
    # solution is one of them, so with it as truth the best-matching RMSE is (almost) 0
    oriented = run("bnp", robots6()).coordinates[0]
    free = replace(load_problem(PROBLEMS / "robots6-free.yaml"), truth=oriented)
    result = run("bnp", free)
    assert len(result.coordinates) == result.info["solutions"] == 8
    assert all(in_range(x, free) == 1.0 for x in result.coordinates)
    errors = sorted(point_rmse(x, oriented, "solutions") for x in result.coordinates)
    row = evaluate(free, result)
    assert row["rmse"] == pytest.approx(errors[0]) and row["rmse"] < 1e-4
    assert errors[1] > 1.0  # the other seven are distinct configurations


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_noiseless_recovery(dim):
    problem = generate.network(6, dim, seed=dim)
    row = evaluate(problem, run("bnp", problem))
    assert row["solutions"] == 1 and row["rmse"] < 1e-9 and row["in_range"] == 1.0


def test_default_budget_yields_to_the_file_and_the_caller():
    assert bnp.DEFAULTS == {"max_boxes": 20_000, "time_limit": 60.0}
    plain = robots6()
    assert bnp.options_for(plain, {}) == bnp.DEFAULTS
    assert bnp.options_for(plain, {"max_boxes": 7, "tolerance": None}) == {"max_boxes": 7, "time_limit": 60.0}
    text = (PROBLEMS / "robots6-free.yaml").read_text() + "solver: {max_boxes: 3}\n"
    limited = loads_problem(text, "limited.yaml")
    merged = bnp.options_for(limited, {})
    assert merged == {"time_limit": 60.0}
    assert Options.from_problem(limited, **merged).max_boxes == 3  # the file's budget
    assert Options.from_problem(limited, **bnp.options_for(limited, {"max_boxes": 50})).max_boxes == 50
    # and the solver really runs with them
    stopped = run("bnp", limited)
    assert stopped.status == "ok" and stopped.info["status"] == "incomplete"
    assert stopped.info["boxes"] == 3 and "budget" in stopped.info["stop_reason"]
    assert stopped.reason.startswith("incomplete: ")
    assert run("bnp", limited, max_boxes=1000).info["solutions"] == 8


def test_infeasible_ranges_are_an_answer_without_coordinates():
    text = (PROBLEMS / "robots6.yaml").read_text().replace(
        "{pair: [R2, R3], squared: [40.99, 41.01]}", "{pair: [R2, R3], squared: [900, 901]}")
    problem = loads_problem(text, "impossible.yaml")  # R2-R3 = 30 > R1-R2 + R1-R3
    result = run("bnp", problem)
    assert result.status == "ok" and result.coordinates == []
    assert result.info["status"] == "infeasible" and result.info["solutions"] == 0
    assert "infeasible" in result.reason
    assert evaluate(problem, result)["solutions"] == 0


def test_flexible_graph_is_not_applicable_unless_asked():
    # a connected four-bar: not rigid in 2-D, not split (12 points or fewer), so the solutions
    # form a continuum
    from locsolve.io import load_problem

    problem = load_problem(PROBLEMS / "fourbar-flex.yaml")
    result = run("bnp", problem)
    assert result.status == "not_applicable" and "not rigid" in result.reason
    assert result.info["required_rank"] > result.info["rigidity_rank"]
    assert result.info["seconds"] < 1.0
    forced = run("bnp", problem, rigid_only=False, max_boxes=30)
    assert forced.status == "ok" and forced.info["status"] == "incomplete"


def test_a_disconnected_graph_is_solved_and_scored_by_components():
    # a sparse random geometric graph of two parts no range joins: split by default
    problem = generate.network(8, 2, radius=0.35, seed=2)
    parts = run("bnp", problem, max_boxes=30)
    assert parts.status == "ok" and parts.info["status"] == "complete"
    assert parts.info["components"]
    # searched whole, the continuum runs to the budget
    forced = run("bnp", problem, rigid_only=False, max_boxes=30, components="off")
    assert forced.status == "ok" and forced.info["status"] == "incomplete"


def test_does_not_modify_the_problem():
    problem = generate.network(6, 2, orient_fraction=0.3, noise_distance=0.01, seed=5)
    lower, upper, signs = problem.lower.copy(), problem.upper.copy(), problem.orientations
    run("bnp", problem)
    np.testing.assert_array_equal(problem.lower, lower)
    np.testing.assert_array_equal(problem.upper, upper)
    assert problem.orientations == signs
