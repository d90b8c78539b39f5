"""Every ``expect:`` block in problems/, established without the solver.

Each test below recomputes the expectations of some files with the solver-independent
reference computations of ``tests/corpus_reference.py`` (trilateration over every branch,
sign enumeration on the line, multi-start Newton, the first-order RMSE prediction checked
here by Monte Carlo); ``scripts/make_corpus.py`` writes the expectations of the files it
generates with the same functions, and the last test runs it to check that it reproduces
those files byte for byte.
"""

from __future__ import annotations

import itertools
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from corpus_reference import (
    classical_mds,
    free_realizations,
    line_configurations,
    newton_realizations,
    predicted_rmse,
    rigidity_rank,
    rmse_bound,
    rpr_poses,
    sign_pattern,
    signs_hold,
    sphere_intersections,
    squared,
    trilaterate_all,
    truth_is_one_of,
    within_ranges,
)
from locsolve import generate
from locsolve.evaluate import evaluate
from locsolve.io import load_problem
from locsolve.methods import run

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
FILES = sorted(PROBLEMS.glob("*.yaml"))

#: file stem -> the test that establishes its expectations (filled by :func:`establishes`)
ESTABLISHED: dict[str, str] = {}


def establishes(*names: str):
    """Mark a test as the independent computation of the expectations of ``names``."""
    def mark(test):
        for name in names:
            assert name not in ESTABLISHED, name
            ESTABLISHED[name] = test.__name__
        return test
    return mark


def load(name: str):
    return load_problem(PROBLEMS / f"{name}.yaml")


def assert_certifiable(p, configs) -> None:
    """What ``expect: certified: all`` states, established without the solver: every
    configuration is regular (the rigidity matrix of the measured pairs has rank
    k = n q - q (q + 1) / 2, so each is isolated and a square subsystem has a regular Jacobian)
    and, for exact data, the system is square (as many measured pairs as k) or the data are
    met exactly (in rational arithmetic) by the configuration; for interval data, the
    configuration meets every measured range strictly (the box around it is not empty)."""
    from fractions import Fraction

    assert p.expect["certified"] == "all"
    n, q = p.n, p.dimension
    k = n * q - q * (q + 1) // 2
    iu, ju = np.nonzero(np.triu(p.measured, 1))
    exact = (p.lower == p.upper)[iu, ju]
    for x in configs:
        assert rigidity_rank(x, p.measured) == k
        s = squared(x)[iu, ju]
        if exact.all():
            exactly = all(sum((Fraction(float(a)) - Fraction(float(b))) ** 2
                              for a, b in zip(x[i], x[j])) == Fraction(float(p.lower[i, j]))
                          for i, j in zip(iu, ju))
            assert len(iu) == k or exactly
        else:
            assert not exact.any()
            assert ((p.lower[iu, ju] < s) & (s < p.upper[iu, ju])).all()


# --- the corpus as a whole -------------------------------------------------------------------


def test_corpus_has_at_least_15_problems_with_expectations():
    with_expect = [f for f in FILES if load_problem(f).expect]
    assert len(with_expect) >= 15, [f.name for f in with_expect]


def test_every_expectation_has_an_independent_test():
    names = {f.stem for f in FILES if load_problem(f).expect}
    assert names == set(ESTABLISHED), names ^ set(ESTABLISHED)


# --- paper 000, Sec. 5 -------------------------------------------------------------------------


@establishes("robots6", "robots6-free")
def test_robots6_by_trilateration():
    """Interval data: trilaterate at the range midpoints (R1R2R3, then R4 from R2 R3, R6 from
    R2 R4, R5 from R2 R6).  The eight mirror combinations are far apart compared with the
    ranges' widths (so each is its own connected piece of the solution set), and the three
    hinge signs leave one."""
    free, oriented = load("robots6-free"), load("robots6")
    configs = trilaterate_all(free, midpoints=True)
    assert len(configs) == free.expect["solutions"] == 8
    width = float((free.upper - free.lower)[free.measured].max())
    gaps = [np.abs(squared(a) - squared(b)).max() for a, b in itertools.combinations(configs, 2)]
    assert min(gaps) > 100 * width
    assert len(trilaterate_all(oriented, midpoints=True)) == oriented.expect["solutions"] == 1
    # the box statistics are the paper's own (Sec. 5.1: one box with the signs, 8 solutions
    # and no empty box without them)
    assert oriented.expect["max_boxes"] == 1 and oriented.expect["max_empty_boxes"] == 0
    assert free.expect["max_empty_boxes"] == 0
    assert_certifiable(free, configs)
    assert_certifiable(oriented, trilaterate_all(oriented, midpoints=True))


@establishes("octahedral", "octahedral-oriented")
def test_octahedral_by_newton():
    plain, oriented = load("octahedral"), load("octahedral-oriented")
    configs, _ = newton_realizations(plain, [0, 1, 2], starts=250, seed=0)
    assert len(configs) == plain.expect["solutions"] == 6
    kept = [x for x in configs if signs_hold(x, oriented.orientations)]
    assert len(kept) == oriented.expect["solutions"] == 2
    assert plain.expect["status"] == oriented.expect["status"] == "complete"
    assert_certifiable(plain, configs)
    assert_certifiable(oriented, kept)


# --- hand-written files --------------------------------------------------------------------------


@establishes("line5", "line5-oriented")
def test_line_by_sign_enumeration():
    for name, count in (("line5", 4), ("line5-oriented", 2)):
        p = load(name)
        configs = line_configurations(p)
        assert len(configs) == count == p.expect["solutions"], name
        assert len(trilaterate_all(p)) == count  # a second, different enumeration
        assert truth_is_one_of(p, configs) and p.expect["truth_in_solution"] is True
        assert p.expect["status"] == "complete"
        assert_certifiable(p, configs)
    # without the chord A-C the three links flip freely: 2^3 (the chord is what cuts 8 to 4)
    p = load("line5")
    a, c = p.index("A"), p.index("C")
    p.measured[a, c] = p.measured[c, a] = False
    p.lower[a, c] = p.lower[c, a] = 0.0
    p.upper[a, c] = p.upper[c, a] = p.unknown_max**2
    assert len(line_configurations(p)) == 8


@establishes("rpr3-gosselin")
def test_rpr3_by_newton():
    p = load("rpr3-gosselin")
    configs, _ = newton_realizations(p, [0, 1, 2], starts=300, seed=1)
    assert len(configs) == p.expect["solutions"] == 8
    assert_certifiable(p, configs)
    # the literature's count: 6 assembly modes for the platform as built, 2 for its mirror
    mid = 0.5 * (p.lower + p.upper)
    base = classical_mds(mid[:3, :3], 2)
    sides = np.sqrt(mid)
    b12, b13, b23 = sides[3, 4], sides[3, 5], sides[4, 5]
    cos_b1 = (b12**2 + b13**2 - b23**2) / (2 * b12 * b13)
    assert math.acos(cos_b1) == pytest.approx(0.882, abs=1e-6)  # the angle of the example
    legs = [sides[0, 3], sides[1, 4], sides[2, 5]]
    counts = []
    for mirror in (1.0, -1.0):
        platform = np.array([[0, 0], [b12, 0], [b13 * cos_b1, mirror * b13 * math.sqrt(1 - cos_b1**2)]])
        counts.append(len(rpr_poses(base, platform, legs, starts=300, seed=2)))
    assert counts == [6, 2]
    assert sum(counts) == p.expect["solutions"]


@establishes("fourbar-flex")
def test_fourbar_flex_cannot_finish():
    p = load("fourbar-flex")
    a, b, c, d = (p.index(x) for x in "ABCD")
    length = np.sqrt(0.5 * (p.lower + p.upper))
    # sweep the crank angle, close the loop by circle intersection
    s_bc, configs = [], []
    xa, xb = np.zeros(2), np.array([length[a, b], 0.0])
    for theta in np.linspace(0, 2 * np.pi, 3601):
        xc = xa + length[a, c] * np.array([np.cos(theta), np.sin(theta)])
        meet = sphere_intersections(np.array([xc, xb]), np.array([length[c, d], length[b, d]]) ** 2, 1e-12)
        assert meet, theta  # Grashof crank-rocker: the loop closes at every crank angle
        s_bc.append(float(((xb - xc) ** 2).sum()))
        x = np.zeros((4, 2))
        x[[a, b, c, d]] = [xa, xb, xc, meet[0]]
        configs.append(x)
    assert all(within_ranges(x, p, 1e-9) for x in configs)
    assert min(s_bc) == pytest.approx(6.25) and max(s_bc) == pytest.approx(30.25)
    # one degree of freedom: the rigidity matrix has rank 4 < 2n - 3 = 5 at a configuration
    assert rigidity_rank(configs[600], p.measured) == 4
    needed = (max(s_bc) - min(s_bc)) / p.solver["tolerance"]
    assert needed > 10 * p.solver["max_boxes"]
    assert p.expect == {"status": "incomplete", "max_boxes": p.solver["max_boxes"]}


@establishes("infeasible-triangle")
def test_infeasible_triangle():
    p = load("infeasible-triangle")
    d_lo, d_hi = np.sqrt(p.lower), np.sqrt(p.upper)
    violated = [(i, j, k) for i, j, k in itertools.permutations(range(3))
                if d_lo[i, k] > d_hi[i, j] + d_hi[j, k]]
    assert violated
    assert p.expect == {"status": "infeasible", "solutions": 0, "max_boxes": 1}


@establishes("infeasible-planar-k4")
def test_infeasible_planar_k4():
    p = load("infeasible-planar-k4")
    s = 0.5 * (p.lower + p.upper)
    cm = np.ones((5, 5))
    cm[0, 0] = 0.0
    cm[1:, 1:] = s
    volume2 = np.linalg.det(cm) / 288.0
    assert volume2 == pytest.approx(1 / 72)  # a solid tetrahedron: not coplanar
    d = np.sqrt(s)
    assert all(d[i, k] <= d[i, j] + d[j, k] for i, j, k in itertools.permutations(range(4), 3))
    configs, best = newton_realizations(p, [0, 1], starts=40, seed=3)
    assert configs == [] and best > 0.01  # and no planar least-squares solution fits
    assert p.expect == {"status": "infeasible", "solutions": 0}


# --- generated files (scripts/make_corpus.py) --------------------------------------------------

GENERATED_COUNTS = ["trilateration3d", "trilateration3d-oriented", "network-08", "network-10",
                    "network-10b", "network-12", "network-12b"]


@establishes(*GENERATED_COUNTS)
@pytest.mark.parametrize("name", GENERATED_COUNTS)
def test_generated_by_trilateration(name):
    p = load(name)
    configs = trilaterate_all(p)
    assert len(configs) == p.expect["solutions"], name
    assert p.expect["status"] == "complete" and p.expect["truth_in_solution"] is True
    truth = np.asarray(p.truth)
    assert truth_is_one_of(p, configs)
    # the signs are the truth's
    assert sign_pattern(truth, p.orientations) == [o.sign for o in p.orientations]
    assert rigidity_rank(truth, p.measured) == p.dimension * p.n - p.dimension * (p.dimension + 1) // 2
    if name.startswith("network"):
        assert 8 <= p.n <= 12 and p.dimension == 2 and p.orientations
        assert 1 <= len(configs) <= 16
    elif name == "trilateration3d":
        assert p.dimension == 3 and not p.orientations
        assert len(configs) == 2 ** (p.n - 4)  # every mirror combination exists
    else:
        assert len(configs) == 1


@establishes("cyclohexane", "prism2d")
@pytest.mark.parametrize("name,most", [("cyclohexane", 8), ("prism2d", 12)])
def test_frameworks_by_free_multistart(name, most):
    """Multi-start Levenberg-Marquardt with every point free: all configurations (the most
    the graph has: cyclohexane 16 real embeddings, the planar prism 24, mirror images counted
    once here), the truth among them, each regular."""
    p = load(name)
    configs = free_realizations(p, starts=2000, seed=0)
    assert len(configs) == p.expect["solutions"] == most
    assert p.expect["status"] == "complete" and p.expect["truth_in_solution"] is True
    assert truth_is_one_of(p, configs)
    assert_certifiable(p, configs)


RANGE_DIRECTION = ["ranges-directions-06", "ranges-directions-10"]


def noise_of(problem) -> tuple[float, float]:
    """(sigma_d, sigma_alpha) read back from the file: ranges are value +- 3 sigma_d (in
    distance; pairs clipped at 0 left out) and every direction carries its sigma."""
    i, k = np.nonzero(np.triu(problem.measured, 1))
    lo, hi = np.sqrt(problem.lower[i, k]), np.sqrt(problem.upper[i, k])
    half = 0.5 * (hi - lo)[lo > 0]
    sigmas = {d.sigma for d in problem.directions}
    assert np.allclose(half, half[0], rtol=1e-9) and len(sigmas) == 1
    return float(half[0] / generate.RANGE_SIGMAS), float(sigmas.pop())


@establishes(*RANGE_DIRECTION)
@pytest.mark.parametrize("name", RANGE_DIRECTION)
def test_range_direction_bounds(name):
    """The bound is 2.5 x the predicted RMSE at the file's noise level; Monte Carlo over
    fresh noise (generate.redraw, seeded) confirms the prediction and that both methods stay
    under the bound in at least 99 % of draws; the file's own draw is under it too."""
    p = load(name)
    noise = noise_of(p)
    bound = rmse_bound(p, *noise)
    assert p.expect["rmse"] == {"cdm": bound, "cemds": bound}
    rng = np.random.default_rng(7)
    errors = {"cdm": [], "cemds": []}
    for _ in range(150):
        q = generate.redraw(p, noise_distance=noise[0], noise_angle=noise[1], rng=rng)
        for method in errors:
            errors[method].append(evaluate(q, run(method, q))["rmse"])
    predicted = predicted_rmse(p, *noise)
    assert np.mean(errors["cdm"]) == pytest.approx(predicted, rel=0.25)
    for method, values in errors.items():
        assert np.mean(np.array(values) >= bound) <= 0.01, method
        assert evaluate(p, run(method, p))["rmse"] < bound
    # a meaningful bound: far below the error of knowing nothing (all points at the centroid)
    truth = np.asarray(p.truth)
    assert bound < 0.2 * math.sqrt(np.mean(np.sum((truth - truth.mean(axis=0)) ** 2, axis=1)))


def test_generated_files_are_what_the_script_writes(tmp_path):
    """``scripts/make_corpus.py --check``, run as its docstring says: it rebuilds exactly the
    generated files and every one equals its file in problems/ byte for byte."""
    script = ROOT / "scripts" / "make_corpus.py"
    done = subprocess.run([sys.executable, str(script), "--check"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=600)
    report = dict(line.split(": ", 1) for line in done.stdout.splitlines())
    assert set(report) == {f"{n}.yaml" for n in GENERATED_COUNTS + RANGE_DIRECTION
                           + ["cyclohexane", "prism2d"]}, done.stdout
    assert set(report.values()) == {"unchanged"} and done.returncode == 0, done.stdout + done.stderr
