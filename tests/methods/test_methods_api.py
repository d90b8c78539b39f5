"""One call shape for every method; missing inputs are reported, never raised."""

import numpy as np
import pytest

from locsolve import generate
from locsolve.evaluate import evaluate
from locsolve.methods import run
from locsolve.methods.base import Estimate
from locsolve.problem import Problem

NAMES = ["mds", "emds", "cemds", "cdm", "orient"]


def problems():
    yield "distances only 2-D", generate.network(6, 2, seed=1)
    yield "distances only 3-D", generate.network(6, 3, seed=1)
    yield "directions 2-D", generate.network(6, 2, directions=True, seed=1)
    yield "directions 3-D", generate.network(6, 3, directions=True, seed=1)
    yield "bearings 2-D", generate.network(6, 2, bearings=True, seed=1)
    yield "sparse radius", generate.network(6, 2, radius=0.3, directions=True, bearings=True, seed=1)
    yield "4-D", generate.network(6, 4, seed=1)
    s = np.zeros((3, 3))
    yield "nothing measured", Problem(("a", "b", "c"), 2, s, s + 4.0 - 4.0 * np.eye(3),
                                      np.zeros((3, 3), bool), 2.0)


EXPECTED = {
    # name -> the problems on which the method applies (status "ok")
    "mds": {"distances only 2-D", "distances only 3-D", "directions 2-D", "directions 3-D", "bearings 2-D",
            "4-D"},
    "emds": {"directions 2-D", "directions 3-D", "bearings 2-D"},
    "cemds": {"directions 2-D", "directions 3-D", "bearings 2-D"},
    "cdm": {"directions 2-D", "directions 3-D", "bearings 2-D"},
    "orient": {"bearings 2-D"},
}


@pytest.mark.parametrize("name", NAMES)
def test_status_on_every_kind_of_problem(name):
    for label, problem in problems():
        result = run(name, problem, rng=np.random.default_rng(0))
        assert isinstance(result, Estimate)
        assert result.info["seconds"] >= 0
        if label in EXPECTED[name]:
            assert result.status == "ok", (label, result.reason)
            assert (len(result.coordinates) == 1
                    and result.coordinates[0].shape == (problem.n, problem.dimension))
        else:
            assert result.status in ("not_applicable", "failed"), label
            assert result.coordinates == [] and result.reason
            row = evaluate(problem, result)
            assert row["rmse"] is None and row["solutions"] == 0


def test_frames_follow_the_information_used():
    directions = generate.network(6, 2, directions=True, seed=2)
    bearings = generate.network(6, 2, bearings=True, seed=2)
    assert run("mds", directions).frame == "relative"
    for name in ("emds", "cemds", "cdm"):
        assert run(name, directions).frame == "common"
        assert run(name, bearings).frame == "relative"
    assert run("orient", bearings).frame == "relative"


def test_unknown_method_and_bad_estimate_are_rejected():
    with pytest.raises(ValueError, match="unknown method"):
        run("nope", generate.network(3, 2))
    with pytest.raises(ValueError):
        Estimate([], "sideways")
    with pytest.raises(ValueError):
        Estimate([], "common", status="fine")


def test_methods_do_not_modify_the_problem():
    problem = generate.network(6, 2, bearings=True, noise_distance=0.01, seed=3)
    lower, upper, bearings = problem.lower.copy(), problem.upper.copy(), problem.bearings
    for name in NAMES:
        run(name, problem)
    np.testing.assert_array_equal(problem.lower, lower)
    np.testing.assert_array_equal(problem.upper, upper)
    assert problem.bearings == bearings and problem.directions == ()
