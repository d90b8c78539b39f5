"""Angles in files and commands: the loader's errors for the angles section, write/read round
trips, what validate and info count (angles and those bearings give) and their rigidity
verdict, and bearings read from a column of a measurements table by convert."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cases import CASES, Case
from locsolve.angles import all_angles, from_bearings
from locsolve.cli import main
from locsolve.describe import describe
from locsolve.io import dump_problem, load_problem, loads_problem, problems_equal
from locsolve.io.table import table_problem
from locsolve.problem import Angle, Bearing, Problem, check_problem
from locsolve.run import flex_warning


def run(*args: str):
    return CliRunner().invoke(main, list(args))


def listing(folder: Path) -> list[tuple[str, int, float]]:
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime)
                  for p in folder.rglob("*"))


def write(path: Path, text: str) -> str:
    path.write_text(text, encoding="utf-8")
    return str(path)


# --- the loader: each broken rule of the angles section is one line, exit 2 ----------------------

ANGLE_CASES = [c for c in CASES if c.field.split(".")[0].split("[")[0] == "angles"]
#: case id -> what the error line says after the field
MESSAGES = {
    "angle-unknown-key": "unknown key; expected one of: at, between, range, value, tolerance",
    "angle-missing-between": "required key is missing",
    "angle-unknown-point": "unknown point 'K' (points are A, B, C, D)",
    "angle-at-in-between": "the angle at A is between two other points, got A",
    "angle-between-same-point": "a pair needs two different points, got B twice",
    "angle-between-one-point": "expected a pair [a, b] of point labels, got a list of 1",
    "angle-twice": "the angle at A between C and B is listed twice (first at line 7)",
    "angle-no-form": "give exactly one of range, value",
    "angle-two-forms": "give exactly one of range, value, got range and value",
    "angle-tolerance-with-range": "tolerance goes with value, not with range",
    "angle-empty-range": "empty range: lower end 1 is above upper end 0.5",
    "angle-range-text": "expected a number, got a string ('wide')",
    "angle-nan": "must be a finite number, got .nan",
    "angle-unsigned-above-180": "an unsigned angle lies in [0, 180] deg, got 200",
    "angle-unsigned-below-0": "an unsigned angle lies in [0, 3.14159] rad, got [-0.1, 0.1]",
    "angle-signed-in-3d": "signed angles are defined in dimension 2, not 3",
    "angle-signed-too-wide": "a signed angle lies in [-360, 360] deg and spans at most 360 deg, "
                             "got [-10, 355]",
    "angle-signed-past-360": "a signed angle lies in [-360, 360] deg and spans at most 360 deg, "
                             "got [355, 365]",
    "angle-signed-not-boolean": "expected true or false, got a string ('maybe')",
    "angle-unit": "expected one of rad, deg, got 'grad'",
    "angle-negative-tolerance": "must be >= 0, got -0.1",
    "angle-negative-sigma": "must be >= 0, got -0.1",
    "angles-not-a-list": "expected a list of entries, got a mapping",
}


def test_every_angle_case_has_its_message() -> None:
    assert {c.id for c in ANGLE_CASES} == set(MESSAGES)


@pytest.mark.parametrize("case", ANGLE_CASES, ids=[c.id for c in ANGLE_CASES])
def test_validate_reports_a_broken_angle_rule_in_one_line(tmp_path: Path, case: Case) -> None:
    text, line, column = case.expand()
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    before = listing(tmp_path)
    result = run("validate", str(path))
    assert result.exit_code == 2, result.output
    assert result.stdout == ""
    assert result.stderr.startswith(
        f"{path}:{line}:{column}: {case.field}: {MESSAGES[case.id]}"), result.stderr
    assert len(result.stderr.splitlines()) == 1 and "Traceback" not in result.stderr
    assert listing(tmp_path) == before


HEAD = "locsolve: 1\ndimension: 2\npoints: [A, B, C, D]\ndistances:\n  - {pair: [A, B], value: 3}\n"


def test_angle_forms_units_and_kinds() -> None:
    p = loads_problem(HEAD + """\
angles:
  - {at: A, between: [B, C], range: [0.41, 0.43], unit: rad}
  - {at: B, between: [C, D], value: 90, tolerance: 1, unit: deg, sigma: 0.5}
  - {at: C, between: [D, A], value: 179, tolerance: 2, unit: deg}
  - {at: D, between: [A, B], range: [-10, 350], signed: true, unit: deg}
  - {at: A, between: [C, D], value: 0.3}
""")
    deg = math.pi / 180.0
    assert p.angles == (
        Angle(0, (1, 2), 0.41, 0.43),
        Angle(1, (2, 3), 89 * deg, 91 * deg, sigma=0.5 * deg),
        Angle(2, (3, 0), 177 * deg, math.pi),  # an unsigned angle is never past 180
        Angle(3, (0, 1), -10 * deg, 350 * deg, signed=True),
        Angle(0, (2, 3), 0.3, 0.3),
    )
    check_problem(p)


@pytest.mark.parametrize("ends", [(-359.9, 0.1), (-360, 0), (0, 360), (-180.3, 179.7)])
def test_a_signed_full_turn_in_degrees_stays_within_two_pi(ends) -> None:
    """Degrees to radians may round a 360-degree span past 2 pi: the loader keeps it a full
    turn, so the model's invariants hold and the writer takes it."""
    entry = f"range: [{ends[0]!r}, {ends[1]!r}], signed: true, unit: deg"
    p = loads_problem(HEAD + "angles:\n  - {at: A, between: [B, C], " + entry + "}\n")
    (a,) = p.angles
    assert -2 * math.pi <= a.lower and a.upper <= 2 * math.pi and a.upper - a.lower <= 2 * math.pi
    assert a.lower == pytest.approx(math.radians(ends[0]), abs=1e-14)
    check_problem(p)
    assert problems_equal(loads_problem(dump_problem(p)), p)


# --- round trips --------------------------------------------------------------------------------


def _random_problem(rng: np.random.Generator, dimension: int) -> Problem:
    n = int(rng.integers(3, 7))
    labels = tuple(f"P{i}" for i in range(n))
    measured = np.zeros((n, n), dtype=bool)
    for i in range(n - 1):  # a path, so that unknown_max is positive
        measured[i, i + 1] = measured[i + 1, i] = True
    d2 = rng.uniform(0.5, 4.0, (n, n))
    d2 = np.where(measured, (d2 + d2.T) / 2, 0.0)
    unknown_max = 10.0
    upper = np.where(measured, d2 * 1.1, unknown_max * unknown_max)
    np.fill_diagonal(upper, 0.0)
    seen: set = set()
    angles = []
    for _ in range(int(rng.integers(1, 6))):
        at, b0, b1 = (int(x) for x in rng.choice(n, 3, replace=False))
        if (at, frozenset((b0, b1))) in seen:
            continue
        seen.add((at, frozenset((b0, b1))))
        signed = dimension == 2 and bool(rng.integers(2))
        if signed and rng.integers(4) == 0:
            lo, hi = -math.pi, math.pi  # a full turn
        elif signed:
            width = float(rng.choice([0.0, rng.uniform(0, 2 * math.pi)]))
            lo = float(rng.uniform(-2 * math.pi, 2 * math.pi - width))
            hi = min(lo + width, 2 * math.pi)
        else:
            lo, hi = sorted(float(x) for x in rng.choice(
                [0.0, math.pi, *rng.uniform(0, math.pi, 2)], 2, replace=False))
        sigma = None if rng.integers(2) else float(rng.uniform(0, 0.1))
        angles.append(Angle(at=at, between=(b0, b1), lower=lo, upper=hi, signed=signed,
                            sigma=sigma))
    bearings = ()
    if dimension == 2:  # two bearings at P0: an angle the file does not hold
        bearings = (Bearing((0, 1), float(rng.uniform(-3, 3)), 0.01),
                    Bearing((0, 2), float(rng.uniform(-3, 3))))
    return Problem(labels=labels, dimension=dimension, lower=np.where(measured, d2 * 0.9, 0.0),
                   upper=upper, measured=measured, unknown_max=unknown_max,
                   angles=tuple(angles), bearings=bearings)


@pytest.mark.parametrize("seed", range(12))
def test_angles_round_trip_through_the_writer(seed: int) -> None:
    p = _random_problem(np.random.default_rng(seed), dimension=2 if seed % 3 else 3)
    check_problem(p)
    text = dump_problem(p)
    q = loads_problem(text, "round.yaml")
    assert problems_equal(p, q), text
    assert q.angles == p.angles  # bit for bit, and no angle the bearings give is written
    assert dump_problem(q) == text
    assert "angles:" in text and "unit: rad" in text
    changed = loads_problem(text)
    changed.angles = p.angles[:-1] + (Angle(p.angles[-1].at, p.angles[-1].between,
                                            p.angles[-1].lower, p.angles[-1].upper,
                                            p.angles[-1].signed, 0.123),)
    assert not problems_equal(p, changed)


def test_a_file_in_degrees_is_written_in_radians_and_reads_back_equal() -> None:
    p = loads_problem(HEAD + """\
bearings:
  - {pair: [A, B], angle: 10, unit: deg, sigma: 1}
  - {pair: [A, C], angle: 70, unit: deg}
angles:
  - {at: B, between: [C, D], value: 60, tolerance: 5, unit: deg, sigma: 2}
  - {at: D, between: [B, C], value: -30, tolerance: 5, unit: deg, signed: true}
""")
    text = dump_problem(p)
    assert "deg" not in text and text.count("at: ") == 2
    q = loads_problem(text)
    assert problems_equal(p, q) and from_bearings(q) == from_bearings(p)
    assert from_bearings(p)[0].signed and from_bearings(p)[0].between == (1, 2)


# --- validate and info: the counts and the rigidity verdict ---------------------------------

#: a rhombus of four ranges: one flex in 2-D
QUAD = """\
locsolve: 1
dimension: 2
points: [A, B, C, D]
distances:
  - {pair: [A, B], value: 1}
  - {pair: [B, C], value: 1}
  - {pair: [C, D], value: 1}
  - {pair: [A, D], value: 1}
"""
ONE_ANGLE = "angles:\n  - {at: A, between: [B, D], value: 90, tolerance: 0.5, unit: deg}\n"
#: two bearings at A and two at C (two angles) and an angle at B
BEARINGS = """\
bearings:
  - {pair: [A, B], angle: 0.1, sigma: 0.01}
  - {pair: [A, D], angle: 1.67, sigma: 0.01}
  - {pair: [C, B], angle: -1.5}
  - {pair: [C, D], angle: 3.0}
angles:
  - {at: B, between: [A, C], value: 90, unit: deg}
"""


def info_json(path: str, *args: str) -> dict:
    result = run("info", path, "--json", *args)
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_ranges_with_a_flex_are_rigid_with_an_angle(tmp_path: Path) -> None:
    flexible = write(tmp_path / "flex.yaml", QUAD)
    rigid = write(tmp_path / "rigid.yaml", QUAD + ONE_ANGLE)
    g = info_json(flexible)["graph"]
    assert (g["rigid"], g["flexes"], g["pairs_flexes"], g["rigidity_rank"]) == (False, 1, 1, 4)
    data = info_json(rigid)
    assert data["angles"] == {"total": 1, "listed": 1, "from_bearings": 0}
    g = data["graph"]
    assert (g["rigid"], g["flexes"], g["pairs_flexes"], g["rigidity_rank"]) == (True, 0, 1, 5)
    assert g["required_rank"] == 5 and g["redundant_pairs"] == 0
    table = run("info", rigid).stdout
    assert "angles        1\n" in table
    assert ("rigid         yes in 2-D (rigidity rank 5 of 5 with 1 angle; the measured pairs "
            "alone: 1 flex; generic, seed 0)") in table
    assert "angles        0\n" in run("info", flexible).stdout
    assert run("validate", rigid).stdout == (
        f"{rigid}: ok (dimension 2, 4 points, 4 measured pairs, 2 unknown, 1 angle)\n")
    # a skipped test says nothing of either
    g = info_json(rigid, "--no-rigidity")["graph"]
    assert g["rigid"] is g["flexes"] is g["pairs_flexes"] is None


def test_bearings_count_as_angles_and_make_the_ranges_rigid(tmp_path: Path) -> None:
    path = write(tmp_path / "bearings.yaml", QUAD + BEARINGS)
    assert run("validate", path).stdout == (
        f"{path}: ok (dimension 2, 4 points, 4 measured pairs, 2 unknown, 4 bearings, "
        "3 angles (2 from bearings))\n")
    data = info_json(path)
    assert data["bearings"] == 4
    assert data["angles"] == {"total": 3, "listed": 1, "from_bearings": 2}
    g = data["graph"]
    assert g["rigid"] and g["pairs_flexes"] == 1 and g["redundant_pairs"] == 4 + 3 - 5
    table = run("info", path).stdout
    assert "angles        3 (2 from bearings)\n" in table
    assert "with 3 angles; the measured pairs alone: 1 flex; 2 redundant (pairs and angles)" in table
    # bearings alone (no angles section) make it rigid too
    only = write(tmp_path / "only.yaml", QUAD + BEARINGS.split("angles:")[0])
    data = info_json(only)
    assert data["angles"] == {"total": 2, "listed": 0, "from_bearings": 2}
    assert data["graph"]["rigid"]


def test_bearings_already_given_as_an_angle_are_left_to_it(tmp_path: Path) -> None:
    path = write(tmp_path / "given.yaml", QUAD + BEARINGS.split("  - {pair: [C, B]")[0]
                 + "angles:\n  - {at: A, between: [D, B], range: [1.5, 1.6], signed: true}\n")
    p = load_problem(path)
    assert from_bearings(p) == () and len(all_angles(p)) == 1
    assert info_json(path)["angles"] == {"total": 1, "listed": 1, "from_bearings": 0}
    assert run("validate", path).stdout.endswith("2 bearings, 1 angle)\n")


def test_describe_counts_the_angles_the_search_counts() -> None:
    p = loads_problem(QUAD + BEARINGS)
    d = describe(p)
    assert d["angles"]["total"] == len(all_angles(p)) == 3
    assert d["graph"]["rigid"]
    # one point measured to one other only: a flex that no angle takes away
    flexible = describe(loads_problem(QUAD.replace("[A, B, C, D]", "[A, B, C, D, E]")
                                      + "  - {pair: [D, E], value: 1}\n" + ONE_ANGLE))
    assert not flexible["graph"]["rigid"] and flexible["graph"]["flexes"] == 1
    assert flexible["graph"]["pairs_flexes"] == 2


def test_the_solve_warning_counts_angles(tmp_path: Path) -> None:
    flexible = loads_problem(QUAD, "flex.yaml")
    assert "flex.yaml: the measured pairs are not rigid in 2-D (rigidity rank 4 of 5)" in (
        flex_warning(flexible) or "")
    assert flex_warning(loads_problem(QUAD + ONE_ANGLE)) is None
    assert flex_warning(loads_problem(QUAD + BEARINGS)) is None
    dangling = loads_problem(QUAD.replace("[A, B, C, D]", "[A, B, C, D, E]")
                             + "  - {pair: [D, E], value: 1}\n" + ONE_ANGLE, "dangling.yaml")
    assert "dangling.yaml: the measured pairs and angles are not rigid in 2-D" in (
        flex_warning(dangling) or "")


# --- convert: a bearing column --------------------------------------------------------------

TABLE = """\
a,b,distance,sigma,bearing,bearing_sigma,unit
A,B,3,0.01,0.5,0.01,
B,A,3,0.01,200,1,deg
A,C,4,0.01,2.0,,rad
B,C,5,0.01,,,
"""


def test_a_bearing_column_becomes_the_problems_bearings(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "m.csv", TABLE)
    res = run("convert", "m.csv", "--dimension", "2", "-o", "p.yaml")
    assert res.exit_code == 0, res.output
    assert res.stdout == ("wrote p.yaml (dimension 2, 3 points, 3 measured pairs, 0 unknown, "
                          "3 bearings, 1 angle (1 from bearings))\n")
    assert run("validate", "p.yaml").exit_code == 0
    p = load_problem("p.yaml")
    assert p.labels == ("A", "B", "C")
    b_a = p.bearings[1]
    assert p.bearings[0] == Bearing((0, 1), 0.5, 0.01) and p.bearings[2] == Bearing((0, 2), 2.0)
    assert b_a.pair == (1, 0)
    assert b_a.angle == pytest.approx(math.radians(200), rel=1e-15)
    assert b_a.sigma == pytest.approx(math.radians(1), rel=1e-15)
    assert problems_equal(p, table_problem("m.csv", dimension=2))
    # the two bearings at A: the signed angle from B to C, within 3 (the default K) sigmas
    (a,) = from_bearings(p)
    assert (a.at, a.between, a.signed) == (0, (1, 2), True)
    assert (a.lower, a.upper) == pytest.approx((1.5 - 0.03, 1.5 + 0.03), rel=1e-14)


def test_bearing_unit_option_and_k(tmp_path: Path) -> None:
    src = write(tmp_path / "m.tsv", "a\tb\tdistance\tbearing\tbearing_sigma\n"
                "A\tB\t1\t90\t1\nA\tC\t1\t180\t\nB\tC\t1.4\t\t\n")
    p = table_problem(src, dimension=2, bearing_unit="deg", sigma=2.0)
    assert [b.angle for b in p.bearings] == pytest.approx([math.pi / 2, math.pi], rel=1e-15)
    assert p.bearings[0].sigma == pytest.approx(math.radians(1)) and p.bearings[1].sigma is None
    assert p.sigma_factor == 2.0  # --sigma with a bearing_sigma column only
    (a,) = from_bearings(p)
    assert a.upper - a.lower == pytest.approx(2 * 2.0 * math.radians(1))
    # radians by default; a table without bearings has none
    assert table_problem(src, dimension=2).bearings[0].angle == 90.0
    plain = write(tmp_path / "plain.csv", "a,b,distance\nA,B,1\n")
    assert table_problem(plain, dimension=2).bearings == ()


BAD = [  # table, --dimension, expected start of the error line (FILE is m.csv)
    ("a,b,distance,bearing\nA,B,1,0.5\n", "3",
     "m.csv:1:14: header: column 'bearing': bearings (angles of arrival) are defined in "
     "dimension 2, not 3"),
    ("a,b,lower,upper,Bearing\nA,B,1,2,\n", "1",
     "m.csv:1:17: header: column 'Bearing': bearings (angles of arrival) are defined in "
     "dimension 2, not 1"),
    ("a,b,distance,bearing\nA,B,1,north\n", "2", "m.csv:2:7: bearing: not a number: 'north'"),
    ("a,b,distance,bearing\nA,B,1,nan\n", "2", "m.csv:2:7: bearing: must be finite, got nan"),
    ("a,b,distance,bearing\nA,B,1,-inf\n", "2", "m.csv:2:7: bearing: must be finite, got -inf"),
    ("a,b,distance,bearing,unit\nA,B,1,0.5,grad\n", "2",
     "m.csv:2:11: unit: expected rad or deg, got 'grad'"),
    ("a,b,distance,bearing,bearing_sigma\nA,B,1,0.5,-0.1\n", "2",
     "m.csv:2:11: bearing_sigma: must be >= 0, got -0.1"),
    ("a,b,distance,bearing,bearing_sigma\nA,B,1,0.5,x\n", "2",
     "m.csv:2:11: bearing_sigma: not a number: 'x'"),
    ("a,b,distance,bearing,bearing_sigma\nA,B,1,,0.1\n", "2",
     "m.csv:2:8: bearing_sigma: a bearing_sigma needs a bearing in the same row"),
    ("a,b,distance,bearing\nA,B,1,0.5\nB,C,1,0.5\nA,B,1,0.6\n", "2",
     "m.csv:4:7: bearing: bearing A->B given twice (first on line 2)"),
    ("a,b,distance,unit\nA,B,1,deg\n", "2",
     "m.csv:1:14: header: column 'unit' goes with a bearing column"),
    ("a,b,distance,bearing_sigma\nA,B,1,0.1\n", "2",
     "m.csv:1:14: header: column 'bearing_sigma' goes with a bearing column"),
    ("a,b,bearing\nA,B,0.5\n", "2",
     "m.csv:1:1: header: the columns are a, b, distance[, sigma] or a, b, lower, upper, and "
     "optionally bearing[, bearing_sigma, unit] (got a, b, bearing)"),
    ("a,b,distance,bearings\nA,B,1,0.5\n", "2", "m.csv:1:14: header: unknown column 'bearings'"),
]


@pytest.mark.parametrize("table,dimension,expected", BAD)
def test_a_bad_bearing_is_one_error_and_nothing_is_written(tmp_path: Path, monkeypatch, table,
                                                           dimension, expected) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "m.csv", table)
    res = run("convert", "m.csv", "--dimension", dimension, "-o", "p.yaml")
    assert res.exit_code == 2
    assert res.stdout == "" and len(res.stderr.splitlines()) == 1, res.output
    assert res.stderr.startswith(expected), res.stderr
    assert not (tmp_path / "p.yaml").exists()


@pytest.mark.parametrize("table,args,expected", [
    ("a,b,distance\nA,B,1\n", ["--bearing-unit", "deg"],
     "--bearing-unit: the table has no bearing column\n"),
    ("a,b,distance,bearing\nA,B,1,0.5\n", ["--sigma", "2"],
     "--sigma: the table has no sigma column nor a bearing_sigma column\n"),
])
def test_bearing_options_need_their_columns(tmp_path: Path, monkeypatch, table, args,
                                            expected) -> None:
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "m.csv", table)
    res = run("convert", "m.csv", "--dimension", "2", *args, "-o", "p.yaml")
    assert res.exit_code == 2 and res.stderr == expected, res.output
    assert not (tmp_path / "p.yaml").exists()


def test_convert_help_shows_a_bearing_example() -> None:
    res = run("convert", "--help")
    assert res.exit_code == 0
    assert "--bearing-unit" in res.stdout and "a,b,distance,sigma,bearing,bearing_sigma" in res.stdout
