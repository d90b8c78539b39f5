"""The corpus in problems/: every file valid, round-tripping, and equal to the paper's data."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve.io import dump_problem, load_problem, loads_problem, problems_equal

FILES = sorted(PROBLEMS.glob("*.yaml"))
UNKNOWN = (0.0, 10000.0)

#: paper 000, Fig. 9, matrix D1 (squared distance ranges), transcribed entry by entry
D1 = [
    [(0.00, 0.00), (57.99, 58.01), (52.99, 53.01), UNKNOWN, UNKNOWN, UNKNOWN],
    [(57.99, 58.01), (0.00, 0.00), (40.99, 41.01), (52.99, 53.01), (51.99, 52.01), (52.99, 53.01)],
    [(52.99, 53.01), (40.99, 41.01), (0.00, 0.00), (57.99, 58.01), UNKNOWN, UNKNOWN],
    [UNKNOWN, (52.99, 53.01), (57.99, 58.01), (0.00, 0.00), UNKNOWN, (49.99, 50.01)],
    [UNKNOWN, (51.99, 52.01), UNKNOWN, UNKNOWN, (0.00, 0.00), (36.99, 37.01)],
    [UNKNOWN, (52.99, 53.01), UNKNOWN, (49.99, 50.01), (36.99, 37.01), (0.00, 0.00)],
]


def test_corpus_is_there() -> None:
    assert {f.name for f in FILES} >= {"robots6.yaml", "robots6-free.yaml", "octahedral.yaml",
                                       "octahedral-oriented.yaml"}


@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_corpus_file_loads_round_trips_and_cites_its_source(path: Path) -> None:
    p = load_problem(path)
    assert p.name == path.stem
    assert re.search(r"paper 00\d", p.description) and re.search(r"Sec\. \d", p.description)
    q = loads_problem(dump_problem(p))
    assert problems_equal(p, q)
    assert np.array_equal(p.lower, p.lower.T) and np.array_equal(p.upper, p.upper.T)
    assert not p.lower.diagonal().any() and not p.upper.diagonal().any()


@pytest.mark.parametrize("name", ["robots6", "robots6-free"])
def test_robots6_is_d1_of_fig9(name: str) -> None:
    p = load_problem(PROBLEMS / f"{name}.yaml")
    d1 = np.array(D1)
    assert p.labels == ("R1", "R2", "R3", "R4", "R5", "R6") and p.dimension == 2
    assert p.unknown_max == 100.0
    assert np.array_equal(p.lower, d1[:, :, 0]) and np.array_equal(p.upper, d1[:, :, 1])
    assert np.array_equal(p.measured, (d1[:, :, 1] != 10000.0) & ~np.eye(6, dtype=bool))
    # the paper's reason for 100 m: larger than the sum of the measured distances
    assert np.sqrt(p.upper[np.triu(p.measured)]).sum() < p.unknown_max


def test_robots6_as_squared_matrix_is_the_same_problem() -> None:
    rows = lambda k: "[" + ", ".join(  # noqa: E731
        "[" + ", ".join(f"{entry[k]:.2f}" for entry in row) + "]" for row in D1) + "]"
    text = (f"locsolve: 1\nname: robots6-free\ndimension: 2\npoints: [R1, R2, R3, R4, R5, R6]\n"
            f"unknown_max: 100\nsquared_matrix:\n  lower: {rows(0)}\n  upper: {rows(1)}\n")
    matrix_form = loads_problem(text)
    listed = load_problem(PROBLEMS / "robots6-free.yaml")
    matrix_form.description, matrix_form.expect = listed.description, listed.expect
    assert problems_equal(matrix_form, listed)


def test_robots6_orientations_and_free_variant() -> None:
    p = load_problem(PROBLEMS / "robots6.yaml")
    idx = {label: i for i, label in enumerate(p.labels)}
    expected = [(("R2", "R3"), ("R1", "R4")), (("R2", "R4"), ("R3", "R6")),
                (("R2", "R6"), ("R4", "R5"))]
    assert [(o.face, o.apexes, o.sign) for o in p.orientations] == [
        (tuple(idx[x] for x in face), tuple(idx[x] for x in apexes), +1)
        for face, apexes in expected]
    free = load_problem(PROBLEMS / "robots6-free.yaml")
    assert free.orientations == ()
    free.orientations, free.name, free.description = p.orientations, p.name, p.description
    free.expect = p.expect
    assert problems_equal(free, p)


LEGS = {("P1", "P4"): 19.8, ("P2", "P4"): 18, ("P2", "P5"): 18, ("P3", "P5"): 17,
        ("P3", "P6"): 14.9, ("P1", "P6"): 17.8}
SIDES = {("P1", "P2"): 12, ("P1", "P3"): 12, ("P2", "P3"): 12,
         ("P4", "P5"): 6, ("P4", "P6"): 6, ("P5", "P6"): 6}
#: paper 000, Sec. 5.2: sigma_{a,b,c,i,k} = -1 for these (a, b, c; i, k)
SIGNS = [((1, 2, 4), (5, 6)), ((2, 4, 5), (1, 3)), ((2, 3, 5), (4, 6)),
         ((3, 5, 6), (1, 2)), ((1, 3, 6), (4, 5)), ((1, 4, 6), (2, 3))]


@pytest.mark.parametrize("name", ["octahedral", "octahedral-oriented"])
def test_octahedral_sec_5_2(name: str) -> None:
    p = load_problem(PROBLEMS / f"{name}.yaml")
    assert p.labels == tuple(f"P{i}" for i in range(1, 7)) and p.dimension == 3
    idx = {label: i for i, label in enumerate(p.labels)}
    exact = {**LEGS, **SIDES}
    assert len(p.measured_pairs()) == len(exact) == 12
    for (a, b), d in exact.items():
        i, k = idx[a], idx[b]
        assert p.measured[i, k] and p.lower[i, k] == p.upper[i, k] == float(d) * float(d)
    assert p.unknown_max == 100.0
    if name == "octahedral":
        assert p.orientations == ()
    else:
        assert [(o.face, o.apexes, o.sign) for o in p.orientations] == [
            (tuple(i - 1 for i in face), tuple(i - 1 for i in apexes), -1)
            for face, apexes in SIGNS]
