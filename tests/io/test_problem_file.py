"""The problem-file loader and writer: every field, every rule, round trips."""

from __future__ import annotations

import hashlib
import math
import os

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import locsolve.io
from cases import CASES, Case
from conftest import PROBLEMS
from locsolve import errors
from locsolve.anchors import conflicts
from locsolve.io import dump_problem, load_problem, loads_problem, problems_equal, write_problem
from locsolve.problem import Bearing, Direction, Orientation, Problem, check_problem

HEAD = "locsolve: 1\ndimension: 2\npoints: [A, B, C, D]\n"


# --- rules ----------------------------------------------------------------------------------


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_every_rule_raises_its_error_at_the_marked_place(case: Case) -> None:
    text, line, column = case.expand()
    with pytest.raises(case.error) as info:
        loads_problem(text, "bad.yaml")
    err = info.value
    assert (err.path, err.line, err.column, err.field) == ("bad.yaml", line, column, case.field)
    assert str(err) == f"bad.yaml:{line}:{column}: {case.field}: {err.message}"
    assert "\n" not in str(err)


def test_cases_cover_every_error_class() -> None:
    """Each ProblemError subclass (but the file-access ones, see test_cli) has a case."""
    file_level = {errors.FileAccessError, errors.MissingFileError, errors.NotAFileError,
                  errors.UnreadableFileError, errors.BinaryFileError}
    classes = {c for c in vars(errors).values() if isinstance(c, type)
               and issubclass(c, errors.ProblemError) and c is not errors.ProblemError}
    covered = {case.error for case in CASES}
    assert classes - file_level - covered == set()


def test_yaml_syntax_error_reports_yamls_own_position() -> None:
    for case in CASES:
        if case.error is errors.YamlSyntaxError and "\x07" not in case.text:
            text, _, _ = case.expand()
            with pytest.raises(yaml.MarkedYAMLError) as yaml_info:
                yaml.compose(text, Loader=yaml.SafeLoader)
            mark = yaml_info.value.problem_mark
            with pytest.raises(errors.YamlSyntaxError) as ours:
                loads_problem(text, "x.yaml")
            assert (ours.value.line, ours.value.column) == (mark.line + 1, mark.column + 1)


def test_error_without_location_is_still_one_line() -> None:
    err = errors.UnknownKeyError("unknown key", path="f.yaml", field="foo")
    assert str(err) == "f.yaml: foo: unknown key"
    assert str(errors.LocsolveError("boom")) == "<input>: boom"
    assert isinstance(err, errors.ProblemError) and isinstance(err, errors.LocsolveError)


# --- fields ---------------------------------------------------------------------------------


def test_distance_forms_become_squared_bounds() -> None:
    p = loads_problem(HEAD + """\
distances:
  - {pair: [A, B], squared: [57.99, 58.01]}
  - {pair: [A, C], range: [6.402, 6.404]}
  - {pair: [A, D], value: 7.28}
  - {pair: [B, C], value: 7.21, tolerance: 0.02}
  - {pair: [B, D], value: 7.28, error: 3%}
  - {pair: [C, D], value: 0.01, tolerance: 0.5}
""")
    a, b, c, d = range(4)
    expected = {
        (a, b): (57.99, 58.01),
        (a, c): (6.402**2, 6.404**2),
        (a, d): (7.28**2, 7.28**2),
        (b, c): ((7.21 - 0.02) ** 2, (7.21 + 0.02) ** 2),
        (b, d): ((7.28 * 0.97) ** 2, (7.28 * 1.03) ** 2),
        (c, d): (0.0, 0.51**2),
    }
    for (i, k), (lo, hi) in expected.items():
        assert p.lower[i, k] == p.lower[k, i] == pytest.approx(lo, rel=1e-15)
        assert p.upper[i, k] == p.upper[k, i] == pytest.approx(hi, rel=1e-15)
    assert p.measured.sum() == 12 and not p.measured.diagonal().any()
    assert p.lower.dtype == np.float64 and not p.upper.diagonal().any()


def test_unknown_pairs_get_zero_to_unknown_max_squared() -> None:
    p = loads_problem(HEAD + "unknown_max: 100\ndistances:\n  - {pair: [A, B], value: 3}\n")
    assert p.unknown_max == 100.0
    assert p.upper[2, 3] == p.upper[3, 2] == 10000.0 and p.lower[2, 3] == 0.0
    assert p.measured_pairs() == [(0, 1)]


def test_unknown_max_defaults_to_sum_of_measured_upper_distances() -> None:
    p = loads_problem(HEAD + "distances:\n  - {pair: [A, B], range: [2, 3]}\n"
                      "  - {pair: [C, D], squared: [1, 16]}\n")
    assert p.unknown_max == 3.0 + 4.0
    assert p.upper[0, 2] == 49.0


def test_unknown_max_may_be_omitted_when_every_pair_is_measured() -> None:
    p = loads_problem("locsolve: 1\ndimension: 1\npoints: [A, B]\n"
                      "distances: [{pair: [A, B], value: 0}]\n")
    assert p.unknown_max == 0.0 and p.measured[0, 1]
    assert loads_problem("locsolve: 1\ndimension: 2\npoints: [A]\n").unknown_max == 0.0


def test_squared_matrix_forms() -> None:
    text = """locsolve: 1
dimension: 2
points: [A, B, C]
unknown_max: 10
squared_matrix:
  lower: [[0, 1, 0], [1, 0, null], [0, null, 0]]
  upper: [[0, 2, 100], [2, 0, null], [100, null, 0]]
"""
    p = loads_problem(text)
    assert p.measured_pairs() == [(0, 1)]
    assert (p.lower[0, 1], p.upper[0, 1]) == (1.0, 2.0)
    assert p.upper[0, 2] == p.upper[1, 2] == 100.0
    nested = text.replace("squared_matrix:", "distances:\n  squared_matrix:").replace(
        "\n  lower", "\n    lower").replace("\n  upper", "\n    upper")
    assert problems_equal(loads_problem(nested), p)
    # without unknown_max, [0, 100] is a measured range and null entries are the unknown ones
    p2 = loads_problem(text.replace("unknown_max: 10\n", ""))
    assert p2.measured_pairs() == [(0, 1), (0, 2)]
    assert p2.unknown_max == math.sqrt(2) + 10.0


def test_orientations_signs_in_words_and_numbers() -> None:
    p = loads_problem(HEAD + """\
distances: [{pair: [A, B], value: 3}]
orientations:
  - {face: [A, B], apexes: [C, D], sign: opposite}
  - {face: [A, C], apexes: [B, D], sign: +1}
  - {face: [A, D], apexes: [B, C], sign: same}
  - {face: [B, C], apexes: [A, D], sign: -1}
  - {face: [B, D], apexes: [A, C], sign: free}
  - {face: [C, D], apexes: [A, B], sign: 0}
""")
    assert [o.sign for o in p.orientations] == [1, 1, -1, -1, 0, 0]
    assert p.orientations[0] == Orientation(face=(0, 1), apexes=(2, 3), sign=1)
    q = loads_problem(HEAD + "distances: [{pair: [A, B], value: 3}]\n"
                      "orientations: [{face: [D, C], apexes: [B, A], sign: '+1'}]\n")
    assert q.orientations == (Orientation(face=(3, 2), apexes=(1, 0), sign=1),)


def test_directions_bearings_units_and_sigma() -> None:
    p = loads_problem(HEAD + """\
distances: [{pair: [A, B], value: 3}]
directions:
  - {pair: [A, B], angle: 1.3177, unit: rad, sigma: 0.01}
  - {pair: [B, A], angle: 90, unit: deg, sigma: 1}
bearings:
  - {pair: [A, B], angle: 0.42}
  - {pair: [B, A], angle: 180, unit: deg}
""")
    assert p.directions[0] == Direction(pair=(0, 1), angle=1.3177, sigma=0.01)
    assert p.directions[1].angle == pytest.approx(math.pi / 2)
    assert p.directions[1].sigma == pytest.approx(math.pi / 180)
    assert p.bearings == (Bearing(pair=(0, 1), angle=0.42), Bearing(pair=(1, 0), angle=math.pi))
    p3 = loads_problem("locsolve: 1\ndimension: 3\npoints: [A, B]\n"
                       "distances: [{pair: [A, B], value: 3}]\n"
                       "directions: [{pair: [A, B], azimuth: 45, elevation: -30, unit: deg}]\n")
    d = p3.directions[0]
    assert d.angle is None
    assert (d.azimuth, d.elevation) == pytest.approx((math.pi / 4, -math.pi / 6))


def test_anchors_truth_solver_expect_name() -> None:
    p = loads_problem(HEAD + """\
name: demo
description: a test
distances: [{pair: [A, B], value: 3}]
anchors:
  A: [0.0, 0.0]
  C: [1, 2]
truth:
  A: [0, 0]
  B: [3, 0]
solver: {tolerance: 1e-3, max_boxes: 1e5, time_limit: 60, projection: interval,
         orientation: false, seed: 7}
expect:
  status: complete
  solutions: 8
  max_empty_boxes: 0
  max_boxes: 100
  truth_in_solution: true
  rmse: {mds: 0.5, bnp: 0.01}
  methods: [bnp, mds]
""", "somewhere/file.yaml")
    assert p.name == "demo" and p.description == "a test" and p.path == "somewhere/file.yaml"
    assert set(p.anchors) == {0, 2} and np.array_equal(p.anchors[2], [1.0, 2.0])
    assert p.truth.shape == (4, 2)
    assert np.array_equal(p.truth[:2], [[0, 0], [3, 0]]) and np.isnan(p.truth[2:]).all()
    assert p.solver == {"tolerance": 1e-3, "max_boxes": 100000, "time_limit": 60.0,
                        "projection": "interval", "orientation": False, "seed": 7}
    assert type(p.solver["max_boxes"]) is int and type(p.solver["time_limit"]) is float
    assert p.expect == {"status": "complete", "solutions": 8, "max_empty_boxes": 0,
                        "max_boxes": 100, "truth_in_solution": True,
                        "rmse": {"mds": 0.5, "bnp": 0.01}, "methods": ["bnp", "mds"]}


def test_defaults_and_source_text(tmp_path) -> None:
    text = HEAD + "orientations:\ndistances: [{pair: [A, B], value: 3}]\n"
    path = tmp_path / "my-net.yaml"
    path.write_bytes(text.encode())
    p = load_problem(path)
    assert p.name == "my-net" and p.path == str(path)
    assert p.source_text.encode() == path.read_bytes()
    assert p.orientations == () and p.directions == () and p.truth is None and p.anchors == {}
    assert p.solver == {} and p.expect == {} and p.description == ""
    assert loads_problem(text).name == "problem" and loads_problem(text).path is None


def test_integer_labels_are_kept_as_written() -> None:
    p = loads_problem("locsolve: 1\ndimension: 2\npoints: [1, 2, '03']\n"
                      "distances: [{pair: [1, '2'], value: 3}, {pair: ['03', 2], value: 4}]\n")
    assert p.labels == ("1", "2", "03") and p.measured_pairs() == [(0, 1), (1, 2)]


# --- writer -----------------------------------------------------------------------------------


def _example() -> Problem:
    return loads_problem(HEAD + """\
description: |
  two lines
  of text
unknown_max: 50
distances:
  - {pair: [A, B], value: 3, error: 3%}
  - {pair: [C, B], squared: [5.0e-324, 1.0e-300]}
orientations: [{face: [B, A], apexes: [D, C], sign: free}]
directions: [{pair: [D, A], angle: -3.0, sigma: 0.1}]
bearings: [{pair: [A, D], angle: 0.1}]
anchors: {D: [1.0, -2.5]}
truth: {C: [0.1, 0.2]}
solver: {seed: 3}
expect: {rmse: {cdm: 1}, methods: [cdm]}
""", "example.yaml")


def test_dump_round_trips_every_field() -> None:
    p = _example()
    text = dump_problem(p)
    q = loads_problem(text)
    assert problems_equal(p, q)
    assert dump_problem(q) == text
    assert "unknown_max: 50.0" in text and "sign: free" in text


def test_problems_equal_notices_each_difference() -> None:
    p = _example()
    changes = {
        "labels": ("A", "B", "C", "E"), "dimension": 3, "name": "other", "description": "",
        "unknown_max": 51.0, "orientations": (), "directions": (), "bearings": (),
        "anchors": {}, "truth": None, "solver": {}, "expect": {},
    }
    for attr, value in changes.items():
        q = loads_problem(dump_problem(p))
        setattr(q, attr, value)
        assert not problems_equal(p, q), attr
    for attr in ("lower", "upper", "measured"):
        q = loads_problem(dump_problem(p))
        getattr(q, attr)[0, 1] = not getattr(q, attr)[0, 1] if attr == "measured" else 0.5
        assert not problems_equal(p, q), attr
    q = loads_problem(dump_problem(p))
    q.source_text, q.path = "other", "elsewhere"
    assert problems_equal(p, q)
    assert locsolve.io.problems_equal is problems_equal  # io.equal's, through the io façade


def test_dump_refuses_a_problem_no_file_can_hold() -> None:
    p = _example()
    p.upper[2, 3] = p.upper[3, 2] = 7.0  # unmeasured pair with a custom bound
    with pytest.raises(ValueError, match="unmeasured"):
        dump_problem(p)
    p = _example()
    p.lower[0, 1] = 1e9
    with pytest.raises(ValueError):
        check_problem(p)


def test_sha256_is_the_hash_of_the_file_bytes(tmp_path) -> None:
    path = tmp_path / "p.yaml"
    path.write_bytes((HEAD + "name: Café\nunknown_max: 5\n").replace("\n", "\r\n").encode("utf-8"))
    assert load_problem(path).sha256() == hashlib.sha256(path.read_bytes()).hexdigest()
    built = Problem(labels=("A",), dimension=1, lower=[[0.0]], upper=[[0.0]], measured=[[False]],
                    unknown_max=1.0)
    assert built.sha256() == hashlib.sha256(b"").hexdigest()


def test_write_problem_is_atomic_and_verified(tmp_path, monkeypatch) -> None:
    target = tmp_path / "out.yaml"
    write_problem(_example(), target)
    assert problems_equal(load_problem(target), _example())
    assert sorted(os.listdir(tmp_path)) == ["out.yaml"]
    before = target.read_bytes()

    def broken_replace(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    changed = _example()
    changed.name = "changed"
    with pytest.raises(errors.OutputError, match="out.yaml: cannot write: disk full"):
        write_problem(changed, target)
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == ["out.yaml"]
    monkeypatch.undo()
    bad = _example()
    bad.lower[0, 1] = bad.lower[1, 0] = -1.0
    with pytest.raises(ValueError):
        write_problem(bad, tmp_path / "never.yaml")
    assert sorted(os.listdir(tmp_path)) == ["out.yaml"]


# --- property: random problems round-trip ------------------------------------------------------

LABELS = ["R1", "P2", "yes", "null", "1", "0x10", "a b", "[x]", "#c", "Ω", "-", "3.5", "on", "~"]


@st.composite
def problems(draw) -> Problem:
    q = draw(st.integers(1, 3))
    labels = tuple(draw(st.lists(st.sampled_from(LABELS), min_size=1, max_size=6, unique=True)))
    n = len(labels)
    finite = st.floats(0, 1e6, allow_nan=False, allow_infinity=False)
    lower, upper = np.zeros((n, n)), np.zeros((n, n))
    measured = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for k in range(i + 1, n):
            if draw(st.booleans()):
                a, b = sorted((draw(finite), draw(finite)))
                lower[i, k], upper[i, k] = a, b
                lower[k, i], upper[k, i] = a, b
                measured[i, k] = measured[k, i] = True
    unknown_max = draw(st.floats(0.5, 1e3))
    unknown = ~measured & ~np.eye(n, dtype=bool)
    upper[unknown] = unknown_max * unknown_max
    orientations = []
    if n >= q + 2:
        for _ in range(draw(st.integers(0, 3))):
            perm = draw(st.permutations(range(n)))
            o = Orientation(face=tuple(perm[:q]), apexes=(perm[q], perm[q + 1]),
                            sign=draw(st.sampled_from([-1, 0, 1])))
            if all((set(o.face), set(o.apexes)) != (set(x.face), set(x.apexes))
                   for x in orientations):
                orientations.append(o)
    angle = st.floats(-10, 10, allow_nan=False)
    sigma = st.none() | st.floats(0, 1)
    pairs = [(i, k) for i in range(n) for k in range(n) if i != k]
    chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=3)) if pairs else []
    directions: tuple[Direction, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    if q == 2:
        directions = tuple(Direction(pair=p, angle=draw(angle), sigma=draw(sigma)) for p in chosen)
        bearings = tuple(Bearing(pair=p, angle=draw(angle), sigma=draw(sigma)) for p in chosen)
    elif q == 3:
        directions = tuple(Direction(pair=p, azimuth=draw(angle), elevation=draw(angle),
                                     sigma=draw(sigma)) for p in chosen)
    coordinate = st.floats(-1e3, 1e3, allow_nan=False)
    anchors = {i: np.array([draw(coordinate) for _ in range(q)])
               for i in draw(st.sets(st.integers(0, n - 1)))}
    anchor_sigma = {i: draw(st.floats(0, 1)) for i in anchors if draw(st.booleans())}
    sd = None
    if draw(st.booleans()) and measured.any():
        sd = np.where(measured, draw(st.floats(0, 1)), np.nan)
    sigma_factor = draw(st.sampled_from([3.0, 1.0, 2.5]))
    # a measured pair between anchors must meet their distance (else the file is refused)
    probe = Problem(labels=labels, dimension=q, lower=lower, upper=upper, measured=measured,
                    unknown_max=unknown_max, anchors=anchors, anchor_sigma=anchor_sigma,
                    sigma_factor=sigma_factor)
    for i, k, _, _ in conflicts(probe):
        measured[i, k] = measured[k, i] = False
        lower[i, k] = lower[k, i] = 0.0
        upper[i, k] = upper[k, i] = unknown_max * unknown_max
        if sd is not None:
            sd[i, k] = sd[k, i] = np.nan
    if sd is not None and np.isnan(sd).all():
        sd = None
    truth = None
    if draw(st.booleans()):
        truth = np.full((n, q), np.nan)
        for i in draw(st.sets(st.integers(0, n - 1))):
            truth[i] = [draw(coordinate) for _ in range(q)]
    solver = draw(st.fixed_dictionaries({}, optional={
        "tolerance": st.floats(1e-9, 1.0), "max_boxes": st.integers(1, 10**9),
        "time_limit": st.floats(0.1, 1e4), "projection": st.sampled_from(["monotone", "interval"]),
        "orientation": st.booleans(), "seed": st.integers(0, 2**32)}))
    expect = draw(st.fixed_dictionaries({}, optional={
        "status": st.sampled_from(["complete", "incomplete", "infeasible"]),
        "solutions": st.integers(0, 100), "max_empty_boxes": st.integers(0, 100),
        "max_boxes": st.integers(1, 1000), "truth_in_solution": st.booleans(),
        "rmse": st.dictionaries(st.sampled_from(["mds", "emds", "bnp"]), st.floats(0, 10)),
        "methods": st.lists(st.sampled_from(["mds", "cdm", "bnp"]), unique=True)}))
    return Problem(labels=labels, dimension=q, lower=lower, upper=upper, measured=measured,
                   unknown_max=unknown_max,
                   name=draw(st.sampled_from(["p", "yes", "a: b", "x\ny"])),
                   description=draw(st.text(max_size=30)),
                   orientations=tuple(orientations), directions=directions, bearings=bearings,
                   anchors=anchors, truth=truth, solver=solver, expect=expect,
                   anchor_sigma=anchor_sigma, sigma=sd, sigma_factor=sigma_factor)


@settings(derandomize=True, max_examples=150, deadline=None)
@given(problems())
def test_random_problems_round_trip(p: Problem) -> None:
    text = dump_problem(p)
    q = loads_problem(text)
    assert problems_equal(p, q), text
    assert dump_problem(q) == text


# --- property: any damage to a valid file is reported as one marked line, never a crash --------

CORPUS_TEXTS = [(path.read_text(encoding="utf-8")) for path in
                sorted((PROBLEMS).glob("*.yaml"))]
JUNK = st.sampled_from(list("[]{}:,-'\"&*!|>%#.\n \t0123456789eR") + ["null", "~", ".nan", "yes",
                                                                   "---", "- ", "  ", "\x00"])


@settings(derandomize=True, max_examples=300, deadline=None)
@given(st.sampled_from(CORPUS_TEXTS), st.lists(st.tuples(st.floats(0, 1), st.integers(0, 3), JUNK),
                                               min_size=1, max_size=4))
def test_damaged_files_fail_cleanly(text: str, edits) -> None:
    for where, cut, junk in edits:
        at = int(where * len(text))
        text = text[:at] + junk + text[at + cut:]
    try:
        loads_problem(text, "damaged.yaml")
    except errors.ProblemError as err:
        assert "\n" not in str(err) and err.path == "damaged.yaml"
        assert err.line is not None and err.line >= 1 and err.column >= 1
        assert str(err).startswith(f"damaged.yaml:{err.line}:{err.column}: ")


@pytest.mark.parametrize("seed", range(2))
def test_numbers_read_as_pyyaml_reads_them(seed):
    # io.nodes reads a plain YAML float with Python's float(), PyYAML's constructor where that
    # fails (.inf, .nan, sexagesimal 1:30, odd underscores): the same numbers either way
    import math
    import random

    import yaml

    from locsolve.io.nodes import Reader

    rnd = random.Random(seed)
    texts = ["1.5", "-0.0", "+.5", "1.", "1_000.25", "._5", "1_.5", "1__2.0", "1.5e+3",
             "-2.5E-7", ".inf", "-.Inf", ".NaN", "190:20:30.15", "-1:30.5", "685.230_15e+03",
             "12", "012", "0x1A", "1e-3"]
    texts += [f"{rnd.choice(['', '-', '+'])}{rnd.randint(0, 10 ** rnd.randint(0, 12))}."
              f"{rnd.randint(0, 10 ** rnd.randint(0, 17))}"
              + rnd.choice(["", f"e{rnd.choice('+-')}{rnd.randint(0, 320)}"]) for _ in range(300)]
    from locsolve.errors import WrongTypeError

    reader = Reader("<test>")
    for text in texts:
        node = yaml.compose(f"x: {text}", Loader=yaml.SafeLoader).value[0][1]
        want = yaml.safe_load(f"x: {text}")["x"]
        try:
            want = float(want)  # an int, a float, or a string Python reads (1e-3)
        except ValueError:  # a string (._5 is no YAML 1.1 float): refused
            with pytest.raises(WrongTypeError):
                reader._float(node, "x")
            continue
        got = reader._float(node, "x")
        assert (math.isnan(got) and math.isnan(want)) or (
            got == want and math.copysign(1, got) == math.copysign(1, want)), text
