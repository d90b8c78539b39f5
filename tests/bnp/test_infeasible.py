"""An infeasible problem says which constraint emptied the box: the smoothing triangle, or the
projection combination (axes) and the pair and pivot of Algorithm 1 on its line."""

from __future__ import annotations

import pytest

from conftest import PROBLEMS
from locsolve.bnp import Status, solve
from locsolve.io import load_problem, loads_problem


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


def test_the_search_keeps_the_reason_as_data_and_its_words_are_str_of_it():
    """Issue 26, item 4: the axes, the pair and the pivot are fields; the result's words
    and points are those of the fields."""
    from locsolve.bnp.box import Box
    from locsolve.bnp.prepare import prepare
    from locsolve.bnp.search import Budget, search
    from locsolve.options import Options

    p = load_problem(PROBLEMS / "infeasible-planar-k4.yaml")
    setup = prepare(p, Options())
    assert setup.root is not None  # smoothing sees nothing here
    why = search(setup, [Box(*setup.root)], Budget.of(setup)).infeasible
    assert why is not None and why.by == "projection" and why.root and not why.signed
    assert why.axes == (((0,), (1,)),)  # P1-P2
    assert why.pair == ((2,), (3,)) and why.pivot == (0, 1)  # P3-P4, through P1=P2
    r = solve(p)
    assert str(why) == r.infeasible_reason and why.points == r.infeasible_points == (0, 1, 2, 3)


_LAB = ("A", "B", "C", "D", "E")


@pytest.mark.parametrize("fields, words, points", [
    ({"by": "smoothing", "pair": ((0,), (2,)), "pivot": (1,)},
     "the range of A-C emptied through B during reduction", (0, 1, 2)),
    ({"root": True}, "projection range reduction emptied the root box", ()),
    ({"axes": (((3,), (1,)),)}, "projection along D-B empties the box", (1, 3)),
    ({"axes": (((0,), (1,)),), "pair": ((2,), (3,)), "pivot": (0, 1)},
     "projection along A-B puts the points on a line where the range of C-D fits neither "
     "|d(C,A=B) - d(A=B,D)| nor d(C,A=B) + d(A=B,D) (pivot A=B)", (0, 1, 2, 3)),
    ({"root": True, "axes": (((0,), (1,)), ((0, 1), (2,))), "pair": ((0, 1, 2), (3,)),
      "pivot": (4,), "signed": True},
     "projection range reduction emptied the root box: projection along A-B, then A=B-C puts "
     "the points on a line where the range of A=B=C-D fits the one its orientation sign allows "
     "(pivot E)", (0, 1, 2, 3, 4)),
    ({"by": "angles"}, "the angles emptied the root box: no configuration within the ranges "
     "meets them all (locsolve info lists them)", ()),
    ({"by": "turns"}, "the signed angles emptied the root box: no configuration within the "
     "ranges turns their triangles as they say (nor all the other way)", ()),
])
def test_the_words_of_each_kind_of_reason(fields, words, points):
    """The words the result files and the console have always shown, from the fields."""
    from locsolve.bounds.explain import Reason

    why = Reason(_LAB, **fields)
    assert str(why) == words and why.points == points
