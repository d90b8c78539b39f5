"""An infeasible problem says which constraint emptied the box: the smoothing triangle, or the
projection combination (axes) and the pair and pivot of Algorithm 1 on its line."""

from __future__ import annotations

from pathlib import Path

from locsolve.bnp import Status, solve
from locsolve.io import load_problem, loads_problem

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"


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
