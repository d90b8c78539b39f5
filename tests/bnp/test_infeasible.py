"""An infeasible problem says which constraint emptied the box: the smoothing triangle, or the
projection combination (axes) and the pair and pivot of Algorithm 1 on its line."""

from __future__ import annotations

from pathlib import Path

import pytest

from locsolve.bnp import Status, solve
from locsolve.io import load_problem, loads_problem

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def _simplex(dimension: int, points: int) -> str:
    labels = [f"P{i + 1}" for i in range(points)]
    pairs = "".join(f"  - {{pair: [{a}, {b}], value: 1}}\n"
                    for k, a in enumerate(labels) for b in labels[k + 1:])
    return (f"locsolve: 1\ndimension: {dimension}\npoints: [{', '.join(labels)}]\n"
            f"distances:\n{pairs}")


def test_planar_tetrahedron_names_the_axis_the_pair_and_the_pivot():
    r = solve(load_problem(PROBLEMS / "infeasible-planar-k4.yaml"))
    assert r.status == Status.INFEASIBLE
    why = r.infeasible_reason
    assert "projection along P1-P2" in why
    assert "the range of P3-P4 fits neither" in why and "(pivot P1=P2)" in why


def test_a_regular_four_simplex_in_space_names_two_axes():
    r = solve(loads_problem(_simplex(3, 5)))
    assert r.status == Status.INFEASIBLE
    why = r.infeasible_reason
    assert why.startswith("projection range reduction emptied the root box: projection along ")
    assert ", then " in why and "the range of" in why and "pivot" in why


def test_a_triangle_names_its_triangle():
    r = solve(load_problem(PROBLEMS / "infeasible-triangle.yaml"))
    assert r.status == Status.INFEASIBLE and "bound smoothing emptied the range of" in r.infeasible_reason


def _named_in_words(text: str, labels) -> set[str]:
    """The labels a reason's words name, read back out of them (what diagnose once did)."""
    import re

    words = set(re.split(r"[\s,()|=:;]+|-(?=\S)", text))
    return {lab for lab in labels if lab in words}


@pytest.mark.parametrize("name", ["infeasible-planar-k4", "infeasible-triangle"])
def test_an_infeasibility_reason_carries_the_points_it_names(name):
    """Issue 26, item 4: the reason is data (its points), not only prose to be parsed."""
    p = load_problem(PROBLEMS / f"{name}.yaml")
    r = solve(p)
    assert r.status == "infeasible" and r.infeasible_points
    named = {p.labels[i] for i in r.infeasible_points}
    assert named == _named_in_words(r.infeasible_reason, p.labels), (named, r.infeasible_reason)


def test_the_points_of_a_reason_survive_labels_the_words_cannot_part():
    """Labels with a hyphen ("tag-1") read back out of "tag-1-tag-2" are lost; the points
    carried as data are not."""
    from dataclasses import replace

    p = load_problem(PROBLEMS / "infeasible-planar-k4.yaml")
    q = replace(p, labels=tuple(f"tag-{i + 1}" for i in range(p.n)))
    r, plain = solve(q), solve(p)
    assert r.infeasible_points == plain.infeasible_points and r.infeasible_points
    assert not _named_in_words(r.infeasible_reason, q.labels)


def test_the_points_of_a_reason_are_kept_in_the_result_file(tmp_path):
    from locsolve.io.hdf5 import read_result, write_result

    r = solve(load_problem(PROBLEMS / "infeasible-planar-k4.yaml"))
    write_result(r, tmp_path / "k4.h5")
    back = read_result(tmp_path / "k4.h5")
    assert back.infeasible_points == r.infeasible_points and back.infeasible_points
