"""Pinned flips (issue 22, item 3: beyond ``flip_limit`` twins, say how they combine).

The geometry the count rests on is checked on coordinates, independently of the solver: a
pin's flip turns it over and every other pinned flip keeps it, so exactly one of the 2^k
flip twins of the truth keeps every pin, and that one lies in a solution of the pinned
search.  The pin tests never call a configuration's side wrong (random boxes around known
configurations, apexes on the hyperplane among them).  A pinned solve and the enumerating
one agree (count x twins), and the count, JSON, HDF5 and ``show`` carry the twins.
"""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from click.testing import CliRunner
from test_flips import containing, hinged, own_reflection

from flip_cases import with_leaves
from locsolve.bnp import solve
from locsolve.bnp.pinning import sides as pinned_sides
from locsolve.bounds.pins import Pins
from locsolve.cli import main
from locsolve.flips import Flip, find_flips, pins
from locsolve.generate import network
from locsolve.io.hdf5 import read_result, write_result
from locsolve.io.problem_writer import write_problem
from locsolve.report import count_phrase, summary


def side(X: np.ndarray, hinge, moving: int, rest: int) -> float:
    """+1 where ``moving`` and ``rest`` are on one side of the hinge's hyperplane, -1 on
    opposite sides, 0 where one is on it (determinants of the coordinates)."""
    H = X[list(hinge)]
    E = (H[1:] - H[0]).T

    def det(v: int) -> float:
        return float(np.linalg.det(np.column_stack([E, X[v] - H[0]])))

    return float(np.sign(det(moving) * det(rest)))


def bench_20():
    """The 2-D network of 20 points of bench_scale and bench_flips (about 10 neighbours:
    ``bench_scale.radius_for(20, 2, 10.0)``, seed 0): two nested flips, 4 twins."""
    return network(20, 2, radius=0.5310108370867346, noise_distance=1e-3, seed=0)


CASES = [("bench-20", None), ("leaves-2d", (16, 3, 2, 3)), ("hinged-3d", (3, 2, 0.3, 5))]


def case(name):
    if name == "bench-20":
        p = bench_20()
    elif name == "hinged-3d":  # a cluster of 2 points on a hinge of 3 (test_flips.hinged)
        q, cluster, lift, seed = dict(CASES)[name]
        p, _, _ = hinged(q, cluster=cluster, lift=lift, seed=seed)
    else:
        core, leaves, dim, seed = dict(CASES)[name]
        p = with_leaves(core, leaves, dim, radius=0.55 if dim == 2 else 0.75, seed=seed)
    flips = find_flips(p.measured, p.dimension)
    assert flips, name
    return p, flips


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_each_pin_turns_with_its_flip_alone(name):
    """On the truth's coordinates: reflecting a pin's flip turns the pin over, reflecting any
    other pinned flip keeps it (the rule ``flips.pins`` chooses by)."""
    p, flips = case(name)
    found = pins(flips, p.measured)
    assert found is not None and len(found) == len(flips)
    X = p.truth
    for j, f in enumerate(flips):
        Y = own_reflection(X, f.hinge, f.points)
        for pin in found:
            before = side(X, pin.hinge, pin.moving, pin.rest)
            after = side(Y, pin.hinge, pin.moving, pin.rest)
            assert before != 0
            assert after == (-before if pin.flip == j else before), (name, j, pin)
        assert found[j].moving in f.points and found[j].rest not in f.points + f.hinge


def test_flips_that_move_each_others_hinges_have_no_pins():
    # the second flip moves point 1, a point of the first one's hinge, but not point 2
    flips = [Flip(points=(0,), hinge=(1, 2)), Flip(points=(1,), hinge=(0, 3))]
    assert pins(flips, np.ones((6, 6), dtype=bool)) is None


@pytest.mark.parametrize("q", [2, 3])
def test_the_pin_tests_never_misread_a_side(q):
    """Random configurations of a pin's q + 2 points (some with an apex on the hinge's
    hyperplane), boxes around their squared distances: each test says the configuration's
    side or nothing (0); with an apex on the hyperplane always nothing."""
    rng = np.random.default_rng(40 + q)
    told = 0
    for trial in range(300):
        X = rng.uniform(-1.0, 1.0, (q + 2, q))
        flat = trial % 5 == 0
        if flat:  # the moving apex on the hyperplane of the hinge
            H = X[:q]
            Q, _ = np.linalg.qr((H[1:] - H[0]).T)
            v = X[q] - H[0]
            X[q] = H[0] + Q @ (Q.T @ v)
        s = ((X[:, None] - X[None]) ** 2).sum(-1)
        d = np.sqrt(s)
        w = rng.choice([0.0, 1e-4, 1e-2, 0.1]) * rng.random((q + 2, q + 2))
        w = np.triu(w, 1)
        w = w + w.T
        lo, hi = np.maximum(d - w, 0.0) ** 2, (d + w) ** 2
        truth = side(X, tuple(range(q)), q, q + 1)
        test = Pins(np.arange(q + 2)[None], q)
        for got in (test.sides(lo, hi)[0], pinned_sides(test, lo, hi)[0]):
            assert got in (0, truth) if not flat else got == 0, (trial, got, truth)
            told += got != 0
        assert not test(lo, hi).empty or truth < 0
    assert told > 100  # the tests decide most of the narrow boxes


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_a_pinned_solve_finds_the_one_twin_that_keeps_the_pins(name):
    p, flips = case(name)
    whole = solve(p, time_limit=120)
    pinned = solve(p, time_limit=120, flip_limit=1)
    assert str(whole.status) == str(pinned.status) == "complete"
    k = len(flips)
    assert len(pinned.pins) == k and all(pinned.pins_proven)
    assert pinned.twins == 2 ** k
    # every twin of the truth (our reflections); exactly one keeps every pin, in a solution
    keeping = []
    for choice in itertools.product((0, 1), repeat=k):
        C = p.truth
        for f, c in zip(flips, choice):
            if c:
                C = own_reflection(C, f.hinge, f.points)
        if all(side(C, x.hinge, x.moving, x.rest) > 0 for x in pinned.pins):
            keeping.append(C)
        assert containing(whole, C), (name, choice)  # the enumerating search holds it
    assert len(keeping) == 1
    assert containing(pinned, keeping[0])
    # the two searches agree: the enumeration's solutions are the pinned ones' twins
    assert len(whole.solutions) == len(pinned.solutions) * pinned.twins
    assert pinned.stats.boxes_total <= whole.stats.boxes_total


def test_many_flips_are_pinned_by_default_and_reported_as_a_product(tmp_path):
    """Nine points of two neighbours on a rigid core: 512 configurations.  The default
    flip_limit (256) pins them; the one solution stands for 512, proven apart."""
    p = with_leaves(22, 9, 2, radius=0.45, seed=1)
    assert len(find_flips(p.measured, 2)) == 9
    r = solve(p, time_limit=120)
    assert str(r.status) == "complete"
    assert len(r.pins) == 9 and all(r.pins_proven) and r.twins == 512
    C = p.truth
    for x in r.pins:  # the truth's twin that keeps every pin
        if side(C, x.hinge, x.moving, x.rest) < 0:
            f = r.ambiguities[x.flip]
            C = own_reflection(C, f.hinge, f.points)
    where = containing(r, C)
    assert where
    s = summary(r)
    assert s["twins_per_solution"] == 512
    assert [x["proven"] for x in s["pins"]] == [True] * 9
    phrase = count_phrase(s)
    assert f"{len(r.solutions) * 512} solutions" in phrase and "9 flips pinned" in phrase
    json.dumps(s)
    back = read_result(write_result(r, tmp_path / "r.h5"))
    assert back.pins == r.pins and back.pins_proven == r.pins_proven and back.twins == 512
    assert count_phrase(summary(back)) == phrase


def test_the_command_line_reports_pinned_flips(tmp_path):
    p = bench_20()
    src = tmp_path / "net.yaml"
    write_problem(p, src)
    out = tmp_path / "net.h5"
    summary_file = tmp_path / "net.json"
    res = CliRunner().invoke(main, ["solve", str(src), "-o", str(out), "--flip-limit", "1",
                                    "--json", str(summary_file)])
    assert res.exit_code == 0, res.output
    assert "pinned" in res.output
    s = json.loads(summary_file.read_text())
    assert s["twins_per_solution"] == 4 and len(s["pins"]) == 2
    assert count_phrase(s).startswith(f"{len(s['solutions']) * 4} solutions") or \
        count_phrase(s).startswith("at least")
    shown = CliRunner().invoke(main, ["show", str(out)])
    assert shown.exit_code == 0, shown.output
    assert "pinned" in shown.output and "4 flip twins each" in shown.output


def pinned_twin(X: np.ndarray, result) -> np.ndarray:
    """The twin of X that keeps every pin of ``result`` (our reflections, in pin order)."""
    for x in result.pins:
        if side(X, x.hinge, x.moving, x.rest) < 0:
            f = result.ambiguities[x.flip]
            X = own_reflection(X, f.hinge, f.points)
    return X


@pytest.mark.parametrize("dim,core,leaves,radius,seed",
                         [(2, 12, 3, 0.6, s) for s in (1, 2, 3)]
                         + [(3, 12, 2, 0.8, s) for s in (0, 1, 2)])
def test_the_pinned_search_keeps_the_truths_pinned_twin(kernel, dim, core, leaves, radius, seed):
    """Soundness with known truth, under both kernels: the twin of the truth that keeps
    every pin is in a solution box of the pinned search, and every pin is proven."""
    p = with_leaves(core, leaves, dim, radius=radius, seed=seed)
    k = len(find_flips(p.measured, dim))
    r = solve(p, flip_limit=1, time_limit=60)
    assert str(r.status) == "complete" and r.components is None
    assert len(r.pins) == k and r.twins == 2 ** k
    assert containing(r, pinned_twin(p.truth, r))
