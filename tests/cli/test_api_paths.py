"""Every public entry point takes a problem or the path of its file (locsolve.io.as_problem),
and gives the same answer either way."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import locsolve
from conftest import PROBLEMS, ROOT
from locsolve import compare, generate, methods, regress
from locsolve.describe import describe
from locsolve.errors import MissingFileError
from locsolve.evaluate import evaluate, in_range, orientation_ok
from locsolve.io import as_problem, as_problems, load_problem, problems_equal

ROBOTS6 = str(PROBLEMS / "robots6.yaml")
#: with truth, directions and orientation signs
SCENARIO = str(PROBLEMS / "ranges-directions-06.yaml")


def without_seconds(rows):
    """Rows without their times (regress rows also tell the solve's time in ``detail``)."""
    return [{k: v for k, v in (r if isinstance(r, dict) else r.as_dict()).items()
             if k not in ("seconds", "detail")} for r in rows]


@pytest.fixture(params=[str, Path], ids=["str", "Path"])
def path(request):
    return request.param(ROBOTS6)


def test_as_problem(path):
    problem = load_problem(ROBOTS6)
    assert as_problem(problem) is problem
    assert problems_equal(as_problem(path), problem)
    assert [p.name for p in as_problems(path)] == ["robots6"]
    assert [p.name for p in as_problems([path, problem])] == ["robots6", "robots6"]
    with pytest.raises(TypeError, match="a locsolve Problem or the path of a problem file, not int"):
        as_problem(6)
    with pytest.raises(MissingFileError):
        as_problem(ROOT / "no-such.yaml")


def test_solve(path):
    assert locsolve.solve(path, max_boxes=50).solutions[0].coordinates.shape == (6, 2)


def test_compare(path):
    by_problem = compare.compare([load_problem(ROBOTS6)], ["mds", "cdm"])
    assert without_seconds(compare.compare([path], ["mds", "cdm"])) == without_seconds(by_problem)
    assert without_seconds(compare.compare(path, "mds,cdm")) == without_seconds(by_problem)
    trials = dict(trials=2, seed=3)
    assert (without_seconds(compare.compare(SCENARIO, ["mds"], **trials))
            == without_seconds(compare.compare([load_problem(SCENARIO)], ["mds"], **trials)))
    compare.check_scenarios([SCENARIO])


def test_regress(tmp_path):
    rows = regress.run_regress([load_problem(ROBOTS6)])
    assert without_seconds(regress.run_regress(ROBOTS6)) == without_seconds(rows)
    assert without_seconds(regress.check_problem(ROBOTS6)) == without_seconds(rows)
    assert {r.result for r in rows} == {regress.PASS}


def test_methods_run_and_evaluate(path):
    problem = load_problem(ROBOTS6)
    a = methods.run("mds", path, rng=np.random.default_rng(0))
    b = methods.run("mds", problem, rng=np.random.default_rng(0))
    np.testing.assert_array_equal(a.coordinates[0], b.coordinates[0])
    assert evaluate(path, a) == evaluate(problem, a)
    assert in_range(a.coordinates[0], path) == in_range(a.coordinates[0], problem)
    assert orientation_ok(a.coordinates[0], path) == orientation_ok(a.coordinates[0], problem)


def test_generate_draw_and_redraw():
    kwargs = dict(noise_distance=0.01, noise_angle=0.02)
    a = generate.redraw(SCENARIO, rng=np.random.default_rng(1), **kwargs)
    b = generate.redraw(load_problem(SCENARIO), rng=np.random.default_rng(1), **kwargs)
    assert problems_equal(a, b)
    d = generate.draw(Path(SCENARIO), rng=np.random.default_rng(1), **kwargs)
    assert problems_equal(d.problem, b)


def test_describe(path):
    assert describe(path) == describe(load_problem(ROBOTS6))


@pytest.mark.parametrize("call, line", [
    (lambda: locsolve.solve(ROBOTS6, tolerance=float("nan")),
     "tolerance: must be a finite number, got nan"),
    (lambda: locsolve.solve(ROBOTS6, max_boxes=0), "max_boxes: must be at least 1, got 0"),
    (lambda: generate.network(nodes=10, dim=2, noise_distance=float("nan")),
     "noise_distance: must be a finite number, got nan"),
    (lambda: compare.compare([ROBOTS6], methods="mds,nope"), "methods: unknown method 'nope'"),
])
def test_an_option_error_from_python_names_the_parameter_not_the_flag(call, line):
    """Issue 24, item 10: the library's errors name its parameters; the command line (which
    prints OptionError.cli_line) names its flags (tests/cli/test_messages.py and the CLI tests)."""
    from locsolve.errors import OptionError

    with pytest.raises(OptionError) as caught:
        call()
    assert str(caught.value).startswith(line)
    assert "--" not in str(caught.value)
    name, rest = line.split(":", 1)
    assert caught.value.cli_line().startswith("--" + name.replace("_", "-") + ":" + rest)
