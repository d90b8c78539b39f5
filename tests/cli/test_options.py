"""One options definition: the problem file's solver: keys, the CLI's flags and the library
accept the same options, check them the same way, and every accepted one takes effect."""

from __future__ import annotations

import math
from dataclasses import asdict

import pytest
from click.testing import CliRunner

from locsolve import errors
from locsolve.bnp import solve
from locsolve.cli import main
from locsolve.cli.common import solver_options
from locsolve.errors import OptionError
from locsolve.io import loads_problem
from locsolve.options import FINITE, KINDS, RANGE, RULES, SPECS, TYPE, Options, check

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
    ("--max-boxes", "2.5", "--max-boxes: must be a whole number, got '2.5'"),
    ("--projection", "cubic", "--projection: must be one of monotone, interval, got 'cubic'"),
    ("--axes-per-sweep", "some",
     "--axes-per-sweep: must be a whole number, all or auto, got 'some'"),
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

    with pytest.raises(ProblemError, match=r":9:19: solver.axes_per_sweep: must be at least 1, got 0$"):
        loads_problem(TRIANGLE + "solver:\n  axes_per_sweep: 0\n")
    with pytest.raises(ProblemError, match=r"solver.stall: must be > 0 and < 1, got 1.5$"):
        loads_problem(TRIANGLE + "solver:\n  stall: 1.5\n")


def test_parameters_record_every_option():
    r = solve(loads_problem(TRIANGLE))
    assert set(asdict(Options())) <= set(r.parameters)


# --- one rule per option, the same in the three layers (issue 26) ---------------------------

#: per kind, values each layer takes: (the library's value, a problem file's YAML, the command
#: line's text; for a flag the boolean click gives); a choice takes each of its choices
GOOD = {
    "positive": [(0.5, "0.5", "0.5"), (2, "2", "2"), (1e-3, "1e-3", "1e-3")],
    "fraction": [(0.125, "0.125", "0.125"), (0.999, "0.999", "0.999")],
    "count": [(7, "7", "7"), (1, "1", "1")],
    "nonnegative": [(0, "0", "0"), (3, "3", "3")],
    "axes": [(5, "5", "5"), (1, "1", "1"), ("all", "all", "all"), ("auto", "auto", "auto")],
    "flag": [(True, "true", True), (False, "false", False)],
    "choice": [],
}
#: per kind, values each layer refuses: the three forms, what is wrong, the rule's message
#: (a choice's: one of its choices)
BAD = {
    "positive": [("x", "x", "x", TYPE, "must be a number"),
                 (math.nan, ".nan", "nan", FINITE, "must be a finite number"),
                 (-math.inf, "-.inf", "-inf", FINITE, "must be a finite number"),
                 (0, "0", "0", RANGE, "must be > 0"), (-1.5, "-1.5", "-1.5", RANGE, "must be > 0")],
    "fraction": [(True, "true", "true", TYPE, "must be a number"),
                 (math.inf, ".inf", "inf", FINITE, "must be a finite number"),
                 (1, "1", "1", RANGE, "must be > 0 and < 1"),
                 (0.0, "0.0", "0.0", RANGE, "must be > 0 and < 1")],
    "count": [(2.5, "2.5", "2.5", TYPE, "must be a whole number"),
              ("many", "many", "many", TYPE, "must be a whole number"),
              (0, "0", "0", RANGE, "must be at least 1")],
    "nonnegative": [(0.5, "0.5", "0.5", TYPE, "must be a whole number"),
                    (-1, "-1", "-1", RANGE, "must be at least 0")],
    "axes": [("some", "some", "some", TYPE, "must be a whole number, all or auto"),
             (1.5, "1.5", "1.5", TYPE, "must be a whole number, all or auto"),
             (0, "0", "0", RANGE, "must be at least 1")],
    "flag": [(3, "3", "3", TYPE, "must be true or false"),
             ("maybe", "maybe", "maybe", TYPE, "must be true or false")],
    "choice": [("cubic", "cubic", "cubic", RANGE, None)],
}
#: the loader's error class for each way to break a rule
FILE_ERRORS = {TYPE: errors.WrongTypeError, FINITE: errors.NonFiniteError,
               RANGE: errors.InvalidValueError}


def _cases(table, name):
    rule = RULES[name]
    if rule.kind != "choice":
        return table[rule.kind]
    if table is GOOD:
        return [(c, c, c) for c in rule.words]
    return [(*case[:4], "must be one of " + ", ".join(rule.words)) for case in table["choice"]]


def _file(name, text):
    """The value a problem file's ``solver: {name: text}`` gives (its line 9)."""
    return loads_problem(TRIANGLE + f"solver:\n  {name}: {text}\n", "t.yaml").solver[name]


def test_the_tables_cover_every_kind_and_every_default_keeps_its_rule():
    assert set(GOOD) == set(BAD) == set(KINDS) == {rule.kind for rule in RULES.values()}
    assert set(RULES) == set(SPECS)
    for name, f in SPECS.items():
        assert check(name, f.default) == f.default
        assert RULES[name].optional == (f.default is None)


@pytest.mark.parametrize("name", list(RULES))
def test_the_three_layers_take_the_same_good_value(name):
    takes = {"whole": int, "number": float, "flag": bool, "choice": str}[RULES[name].takes]
    for value, yaml_text, flag_text in _cases(GOOD, name):
        taken = check(name, value)
        assert taken == value and type(taken) is (str if isinstance(value, str) else takes)
        if SPECS[name].metadata["file"]:
            from_file = _file(name, yaml_text)
            assert from_file == taken and type(from_file) is type(taken), yaml_text
        from_cli = solver_options({name: flag_text})[name]
        assert from_cli == taken and type(from_cli) is type(taken), flag_text


@pytest.mark.parametrize("name", list(RULES))
def test_the_three_layers_refuse_the_same_bad_value_with_the_same_message(tmp_path, name):
    flag = "--" + name.replace("_", "-")
    column = len(name) + 5  # "  name: value" on line 9
    for value, yaml_text, flag_text, problem, message in _cases(BAD, name):
        with pytest.raises(OptionError) as lib:
            check(name, value)
        assert str(lib.value).startswith(f"{name}: {message}, got "), str(lib.value)
        if SPECS[name].metadata["file"]:
            with pytest.raises(errors.ProblemError) as file:
                _file(name, yaml_text)
            assert type(file.value) is FILE_ERRORS[problem], str(file.value)
            assert str(file.value).startswith(
                f"t.yaml:9:{column}: solver.{name}: {message}, got "), str(file.value)
        with pytest.raises(OptionError) as cli:
            solver_options({name: flag_text})
        line = cli.value.cli_line()
        assert line.startswith(f"{flag}: {message}, got "), line
        if SPECS[name].metadata["cli"] and RULES[name].takes != "flag":
            # and the command prints that line, exit 2, before any work
            res = CliRunner().invoke(main, ["solve", str(tmp_path / "none.yaml"), "-o",
                                            str(tmp_path / "t.h5"), flag, flag_text])
            assert res.exit_code == 2 and res.output.strip().splitlines() == [line]
