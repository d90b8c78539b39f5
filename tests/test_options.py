"""One options definition: the problem file's solver: keys, the CLI's flags and the library
accept the same options, check them the same way, and every accepted one takes effect."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import pytest
from click.testing import CliRunner

from locsolve.bnp import solve
from locsolve.cli import main
from locsolve.errors import OptionError
from locsolve.io import loads_problem
from locsolve.options import SPECS, Options, check

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
TRIANGLE = ("locsolve: 1\ndimension: 2\npoints: [A, B, C]\ndistances:\n"
            "  - {pair: [A, B], value: 1}\n  - {pair: [B, C], value: 1}\n"
            "  - {pair: [A, C], value: 1}\n")

#: a valid value other than the default for each kind of option
OTHER = {"positive": 0.5, "fraction": 0.125, "count": 7, "nonnegative": 3, "flag": None,
         "axes": 5}


def _other(name):
    f = SPECS[name]
    kind = f.metadata["kind"]
    if kind == "flag":
        return not f.default
    if kind == "choice":
        return next(c for c in f.metadata["choices"] if c != f.default)
    return OTHER[kind]


@pytest.mark.parametrize("name", [n for n, f in SPECS.items() if f.metadata["file"]])
def test_every_solver_key_of_a_file_takes_effect(name):
    value = _other(name)
    text = TRIANGLE + f"solver:\n  {name}: {str(value).lower() if isinstance(value, bool) else value}\n"
    problem = loads_problem(text)
    options = Options.from_problem(problem)
    assert getattr(options, name) == value != SPECS[name].default
    # and a solve records it among its parameters
    r = solve(problem, max_boxes=5) if name != "max_boxes" else solve(problem)
    assert r.parameters[name] == (value if name != "max_boxes" else 7)


@pytest.mark.parametrize("name", [n for n, f in SPECS.items() if f.metadata["cli"]])
def test_every_cli_flag_reaches_the_solver(tmp_path, name):
    (tmp_path / "t.yaml").write_text(TRIANGLE, encoding="utf-8")
    value = _other(name)
    flag = "--" + name.replace("_", "-")
    if isinstance(value, bool):
        args = [flag if value else "--no-" + name.replace("_", "-")]
    else:
        args = [flag, str(value)]
    runner = CliRunner()
    res = runner.invoke(main, ["solve", str(tmp_path / "t.yaml"), "-o", str(tmp_path / "t.h5"),
                               "--json", str(tmp_path / "t.json"), "-q", *args])
    assert res.exit_code == 0, res.output
    from locsolve.io.hdf5 import read_result

    assert read_result(tmp_path / "t.h5").parameters[name] == value


@pytest.mark.parametrize("flag,value,message", [
    ("--tolerance", "nan", "--tolerance: must be a finite number, got nan"),
    ("--tolerance", "-1", "--tolerance: must be > 0, got -1.0"),
    ("--time-limit", "inf", "--time-limit: must be a finite number, got inf"),
    ("--max-boxes", "0", "--max-boxes: must be at least 1, got 0"),
    ("--max-boxes", "2.5", "--max-boxes: not a whole number: '2.5'"),
    ("--projection", "cubic", "--projection: must be one of monotone, interval, got 'cubic'"),
    ("--axes-per-sweep", "some", "--axes-per-sweep: not a whole number: 'some'"),
])
def test_a_bad_flag_is_one_line_naming_it_and_nothing_is_written(tmp_path, flag, value, message):
    (tmp_path / "t.yaml").write_text(TRIANGLE, encoding="utf-8")
    res = CliRunner().invoke(main, ["solve", str(tmp_path / "t.yaml"), "-o",
                                    str(tmp_path / "t.h5"), flag, value])
    assert res.exit_code == 2
    assert res.output.strip().splitlines() == [message]
    assert not (tmp_path / "t.h5").exists()


def test_the_library_checks_options_the_same_way():
    problem = loads_problem(TRIANGLE)
    with pytest.raises(OptionError, match=r"^tolerance: must be a finite number"):
        solve(problem, tolerance=float("nan"))
    with pytest.raises(OptionError, match="unknown solver option"):
        solve(problem, tolerence=1.0)
    assert check("stall", 0.5) == 0.5
    with pytest.raises(OptionError, match="< 1"):
        check("stall", 1.0)


def test_a_bad_solver_key_in_a_file_names_its_line():
    from locsolve.errors import ProblemError

    with pytest.raises(ProblemError, match=r":9:19: solver.axes_per_sweep: must be >= 1"):
        loads_problem(TRIANGLE + "solver:\n  axes_per_sweep: 0\n")
    with pytest.raises(ProblemError, match="solver.stall: must be < 1"):
        loads_problem(TRIANGLE + "solver:\n  stall: 1.5\n")


def test_parameters_record_every_option():
    r = solve(loads_problem(TRIANGLE))
    assert set(asdict(Options())) <= set(r.parameters)
