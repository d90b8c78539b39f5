"""Anchors are data (issue 23): their pairs are measured, the format takes an anchor's sigma and
a range's sigma, a measured pair that the anchors contradict is refused, and an anchored
network is rigid, connected and solved in the anchors' frame."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from locsolve import errors
from locsolve.anchors import SLACK, conflicts, fold, frame_fixed, trilaterate
from locsolve.cli import main
from locsolve.describe import describe
from locsolve.io import dump_problem, loads_problem, problems_equal
from locsolve.problem import Problem

TEXT = """\
locsolve: 1
dimension: 2
points: [A, B, C, X]
unknown_max: 20
sigma_factor: 2
distances:
  - {pair: [A, X], range: [2.0, 2.4], sigma: 0.1}
  - {pair: [B, X], range: [2.0, 2.4]}
  - {pair: [C, X], range: [2.5, 3.1]}
anchors:
  A: [0.0, 0.0]
  B: {at: [3.0, 0.0], sigma: 0.05}
  C: [0.0, 4.0]
"""


def test_anchor_pairs_are_measured_with_their_distance():
    p = loads_problem(TEXT)
    a, b, c, x = (p.index(s) for s in "ABCX")
    assert p.measured[a, c] and p.measured[a, b] and p.measured[b, c]
    # two exact anchors: their squared distance, within the relative slack
    assert p.lower[a, c] == pytest.approx(16.0 * (1 - SLACK), rel=1e-15)
    assert p.upper[a, c] == pytest.approx(16.0 * (1 + SLACK), rel=1e-15)
    # B has sigma 0.05 and the file's factor is 2: reach 0.1
    assert math.sqrt(p.lower[a, b]) == pytest.approx(2.9)
    assert math.sqrt(p.upper[a, b]) == pytest.approx(3.1)
    assert math.sqrt(p.upper[b, c]) == pytest.approx(5.1)
    assert p.anchor_sigma == {b: 0.05} and p.sigma_factor == 2.0
    assert p.sigma[a, x] == 0.1 and np.isnan(p.sigma[b, x])
    among = np.ones((4, 4), dtype=bool)
    among[x, :] = among[:, x] = False
    np.fill_diagonal(among, False)
    assert np.array_equal(p.anchor_pairs, among)


def test_an_anchored_file_round_trips_without_the_folded_pairs():
    p = loads_problem(TEXT)
    text = dump_problem(p)
    assert "[A, C]" not in text and "sigma_factor: 2.0" in text and "sigma: 0.05" in text
    q = loads_problem(text)
    assert problems_equal(p, q)
    assert dump_problem(q) == text


def test_a_problem_built_in_code_folds_the_same_as_its_file():
    p = loads_problem(TEXT)
    raw = Problem(labels=p.labels, dimension=2, lower=np.zeros((4, 4)), upper=np.zeros((4, 4)),
                  measured=np.zeros((4, 4), dtype=bool), unknown_max=20.0,
                  anchors=p.anchors, anchor_sigma=p.anchor_sigma, sigma_factor=2.0)
    x = p.index("X")
    for k in range(3):
        raw.lower[k, x] = raw.lower[x, k] = p.lower[k, x]
        raw.upper[k, x] = raw.upper[x, k] = p.upper[k, x]
        raw.measured[k, x] = raw.measured[x, k] = True
    raw.upper[~raw.measured & ~np.eye(4, dtype=bool)] = 400.0
    f = fold(raw)
    assert fold(f) is f  # idempotent
    assert np.array_equal(f.measured, p.measured)
    assert np.allclose(f.lower, p.lower, rtol=1e-15) and np.allclose(f.upper, p.upper, rtol=1e-15)


def test_a_measured_pair_the_anchors_contradict_is_refused_at_the_anchor():
    bad = TEXT.replace("  - {pair: [A, X], range: [2.0, 2.4], sigma: 0.1}",
                       "  - {pair: [A, X], range: [2.0, 2.4], sigma: 0.1}\n"
                       "  - {pair: [A, C], range: [5.0, 5.5]}")
    with pytest.raises(errors.ProblemError) as info:
        loads_problem(bad, "bad.yaml")
    text = str(info.value)
    assert text.startswith("bad.yaml:") and "anchors.C" in text and "A-C" in text
    assert "[4, 4] apart" in text
    # and through the command line: one line, exit 2
    res = CliRunner().invoke(main, ["validate", "-"], input=bad)
    assert res.exit_code == 2 and "Traceback" not in res.output
    # a range that holds the anchors' distance is replaced by it (the positions decide)
    good = bad.replace("[5.0, 5.5]", "[3.9, 4.1]")
    p = loads_problem(good)
    a, c = p.index("A"), p.index("C")
    assert p.upper[a, c] == pytest.approx(16.0, rel=2e-9) and not conflicts(p)


def test_the_frame_is_fixed_by_dimension_plus_one_anchors_in_general_position():
    p = loads_problem(TEXT)
    assert frame_fixed(p)
    line = loads_problem(TEXT.replace("C: [0.0, 4.0]", "C: [6.0, 0.0]")
                         .replace("range: [2.5, 3.1]", "range: [3.5, 4.1]"))
    assert not frame_fixed(line)
    s = describe(p)
    assert s["anchors_fix_frame"] and s["anchor_pairs"] == 3 and s["graph"]["connected"]


def test_trilaterate_places_each_point_from_the_anchors():
    rng = np.random.default_rng(4)
    Y = rng.uniform(0, 10, (4, 2))
    X = rng.uniform(0, 10, (6, 2))
    P = np.vstack([Y, X])
    D2 = ((P[:, None] - P[None]) ** 2).sum(-1)
    n = len(P)
    p = Problem(labels=tuple(f"P{i}" for i in range(n)), dimension=2, lower=D2.copy(),
                upper=D2.copy(), measured=~np.eye(n, dtype=bool), unknown_max=30.0,
                anchors={i: Y[i] for i in range(4)})
    T = trilaterate(p, D2, D2)
    assert np.allclose(T, P, atol=1e-8)


def anchored_network(seed: int, q: int, n: int = 14, anchors: int | None = None):
    """A random network (generate.network) whose first ``anchors`` points are anchors at their
    truth, folded."""
    from locsolve import generate

    p = generate.network(n, q, radius=0.7 if q == 2 else 0.9, noise_distance=0.01, seed=seed)
    k = anchors or q + 1
    p.anchors = {i: p.truth[i].copy() for i in range(k)}
    return fold(p)


@pytest.mark.parametrize("q", [2, 3])
def test_anchored_networks_are_solved_in_the_anchors_frame(q):
    import locsolve

    found = 0
    for seed in range(3):
        p = anchored_network(seed, q)
        r = locsolve.solve(p, time_limit=60)
        for s in r.solutions:
            for i, at in p.anchors.items():
                assert np.allclose(s.coordinates[i], at, atol=1e-6)
        if r.status == "complete" and r.solutions:
            found += 1
            # the truth is in some solution's box
            d2 = ((p.truth[:, None] - p.truth[None]) ** 2).sum(-1)
            assert any((s.lower <= d2 * (1 + 1e-9) + 1e-12).all()
                       and (d2 <= s.upper * (1 + 1e-9) + 1e-12).all() for s in r.solutions)
    assert found >= 2


def test_exact_distances_between_anchors_beside_ranges_are_certified_feasible():
    """Issue 23, item 5: a tag among 8 fixed anchors, the 28 anchor distances given as exact
    values beside +-3 sigma ranges to the tag: each snapshot is certified feasible (the exact
    pairs are the anchors' own: met with the anchors in place), not refused for a singular
    Jacobian; the tag's estimate is near its truth."""
    import locsolve
    from locsolve.io import loads_problem

    rng = np.random.default_rng(23)
    A = np.array([[0, 0, 0], [8, 0, 0], [8, 6, 0], [0, 6, 0], [0, 0, 3], [8, 0, 3], [8, 6, 3],
                  [0, 6, 3]], dtype=float)
    names = [f"A{i + 1}" for i in range(8)]
    for _snapshot in range(5):
        tag = rng.uniform([1, 1, 0.5], [7, 5, 2.5])
        lines = ["locsolve: 1", "dimension: 3", f"points: [{', '.join(names)}, T]",
                 "distances:"]
        for i in range(8):
            for k in range(i + 1, 8):
                lines.append(f"  - {{pair: [{names[i]}, {names[k]}], "
                             f"value: {float(np.linalg.norm(A[i] - A[k]))!r}}}")
        for i in range(8):
            d = float(np.linalg.norm(A[i] - tag) + np.clip(rng.normal(0, 0.05), -0.15, 0.15))
            lines.append(f"  - {{pair: [{names[i]}, T], value: {d!r}, tolerance: 0.15, "
                         "sigma: 0.05}")
        lines.append("anchors:")
        lines += [f"  {names[i]}: {[float(x) for x in A[i]]}" for i in range(8)]
        p = loads_problem("\n".join(lines) + "\n")
        r = locsolve.solve(p)
        assert r.status == "complete" and len(r.solutions) == 1
        s = r.solutions[0]
        assert s.certified == "feasible", s.certified_reason
        assert np.linalg.norm(s.estimate[8] - tag) < 0.2
        assert np.allclose(s.estimate[:8], A, atol=1e-9)
        assert np.linalg.norm(s.estimate[8] - tag) <= s.radius[8]
