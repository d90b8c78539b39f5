"""Every ``expect:`` block in problems/, established without the solver, key by key.

Each test below recomputes the expectations of some files with the solver-independent
reference computations of ``tests/corpus_reference.py`` (trilateration over every branch,
sign enumeration on the line, multi-start Newton, the first-order RMSE prediction checked
here by Monte Carlo) and the figures the papers print (:data:`PAPER_000`); ``scripts/make_corpus.py``
writes the expectations of the files it generates with the same functions, and the last test
runs it to check that it reproduces those files byte for byte.

Check each key, not each file: a test registers the keys it derives (:func:`establishes`),
derives each one's value from its independent source and hands them to :func:`agree`, which
asserts that the file's ``expect:`` block is exactly those values (so changing, adding or
dropping a key in a file fails) and that they are the keys registered;
``test_every_expect_key_has_an_independent_check`` asserts, for every (file, key) of the
corpus, that one is registered.
"""

from __future__ import annotations

import itertools
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import PROBLEMS, ROOT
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

FILES = sorted(PROBLEMS.glob("*.yaml"))

#: (file stem, expect key) -> the test that compares that key of that file with an
#: independent source (filled by :func:`establishes`)
CHECKED: dict[tuple[str, str], str] = {}


def establishes(*names: str, keys):
    """Mark a test as the independent computation of the ``expect:`` keys ``keys`` (one tuple
    for every file of ``names``, or a dict name -> tuple) of the files ``names``; the test
    compares them all through :func:`agree`."""
    def mark(test):
        for name in names:
            for key in keys[name] if isinstance(keys, dict) else keys:
                assert (name, key) not in CHECKED, (name, key)
                CHECKED[(name, key)] = test.__name__
        return test
    return mark


def agree(p, derived: dict) -> None:
    """The file's ``expect:`` block is exactly ``derived`` (each value established
    independently by the calling test), and those are the keys registered for the file."""
    registered = {key for (name, key) in CHECKED if name == p.name}
    assert set(derived) == registered, (p.name, set(derived) ^ registered)
    for key, value in derived.items():
        assert key in p.expect and p.expect[key] == value, (p.name, key, p.expect.get(key), value)
    assert set(p.expect) == set(derived), (p.name, set(p.expect) ^ set(derived))


def load(name: str):
    return load_problem(PROBLEMS / f"{name}.yaml")


def required_rank(p) -> int:
    n, q = p.n, p.dimension
    return n * q - q * (q + 1) // 2


def certified(p, configs) -> str | None:
    """``"all"``, what ``expect: certified: all`` states, when it is established without the
    solver (else None): every configuration is regular (the rigidity matrix of the measured
    pairs has rank k = n q - q (q + 1) / 2, so each is isolated and a square subsystem has a
    regular Jacobian) and, for exact data, the system is square (as many measured pairs as k)
    or the data are met exactly (in rational arithmetic) by the configuration; for interval
    data, the configuration meets every measured range strictly (the box around it is not
    empty)."""
    from fractions import Fraction

    k = required_rank(p)
    iu, ju = np.nonzero(np.triu(p.measured, 1))
    exact = (p.lower == p.upper)[iu, ju]
    if not configs or (exact.any() and not exact.all()):
        return None
    for x in configs:
        if rigidity_rank(x, p.measured) != k:
            return None
        s = squared(x)[iu, ju]
        if exact.all():
            exactly = all(sum((Fraction(float(a)) - Fraction(float(b))) ** 2
                              for a, b in zip(x[i], x[j])) == Fraction(float(p.lower[i, j]))
                          for i, j in zip(iu, ju))
            if not (len(iu) == k or exactly):
                return None
        elif not ((p.lower[iu, ju] < s) & (s < p.upper[iu, ju])).all():
            return None
    return "all"


def status(p, configs, *, none_exist: bool = False, boxes_needed: float | None = None) -> str:
    """The status a search must end with, from the independent facts: ``infeasible`` when
    there is no configuration (``none_exist``: the caller's proof, and none was found);
    ``complete`` when finitely many were found and each is rigid (the rigidity matrix of the
    measured pairs has full rank k = n q - q (q + 1) / 2 there: an isolated point of the
    solution set, which a search isolates in a box and ends); ``incomplete`` when one flexes
    (rank below k) and covering its curve needs more boxes (``boxes_needed``) than the file's
    budget; otherwise ``undetermined`` (no file may claim that)."""
    if none_exist:
        assert not configs
        return "infeasible"
    ranks = [rigidity_rank(x, p.measured) for x in configs]
    if configs and min(ranks) == required_rank(p):
        return "complete"
    budget = (p.solver or {}).get("max_boxes")
    if configs and min(ranks) < required_rank(p) and boxes_needed is not None \
            and budget is not None and boxes_needed > budget:
        return "incomplete"
    return "undetermined"


def binary_tree(boxes: int, solution: int, empty: int, internal: int) -> bool:
    """Box counts of a finished bisection (branch and prune) search: every box a leaf
    (solution or empty) or an internal node split in two."""
    return boxes == solution + empty + internal and boxes == 2 * internal + 1


#: the box counts paper 000 (Porta, Rull, Thomas, Sensors 16(7):1096, 2016) reports for its
#: experiments, as ``(file, figure): (value, where, the words)``; the expect blocks hold these
#: as the bounds (``max_boxes``, ``max_empty_boxes``) the solver must not exceed, with no
#: tolerance: the paper's own solver reached them, so a solver that needs more is worse than
#: the paper's, the regression these keys are there to catch.  Robots, Sec. 5.1: with the three
#: signs, the search ends on D3 of Fig. 9, the reduced initial box ("applying the method
#: introduced in this paper, matrix D3 is obtained"), i.e. one box, the solution; without
#: them, eight solutions "without generating any empty box".  Octahedral manipulator, Sec. 5.2:
#: 23 boxes, 6 solutions, 6 empty, 11 internal.
PAPER_000 = {
    ("robots6", "boxes"): (1, "Sec. 5.1, Fig. 9 (D3)",
                           "applying the method introduced in this paper, matrix \\mathbf{D}_3 is obtained"),
    ("robots6-free", "empty"): (0, "Sec. 5.1",
                                "isolates these eight solutions without generating any empty box"),
    ("octahedral", "boxes"): (23, "Sec. 5.2", "isolated after processing 23 boxes"),
    ("octahedral", "solution"): (6, "Sec. 5.2", "six are solutions"),
    ("octahedral", "empty"): (6, "Sec. 5.2", "six are empty boxes"),
    ("octahedral", "internal"): (11, "Sec. 5.2", "11 boxes are internal nodes of the search tree"),
}


def paper(name: str, figure: str) -> int:
    return PAPER_000[(name, figure)][0]


# --- the corpus as a whole -------------------------------------------------------------------


def test_corpus_has_at_least_15_problems_with_expectations():
    with_expect = [f for f in FILES if load_problem(f).expect]
    assert len(with_expect) >= 15, [f.name for f in with_expect]


EXPECT_KEYS = [(f.stem, key) for f in FILES for key in (load_problem(f).expect or {})]


@pytest.mark.parametrize("name,key", EXPECT_KEYS, ids=[f"{n}:{k}" for n, k in EXPECT_KEYS])
def test_every_expect_key_has_an_independent_check(name, key):
    """Each key of each expect block has a test that derives its value independently of the
    solver and compares it (:func:`agree`)."""
    assert (name, key) in CHECKED, f"{name}.yaml: expect.{key} has no independent check"
    assert callable(globals()[CHECKED[(name, key)]])


def test_every_registered_check_is_of_a_key_in_the_corpus():
    assert set(CHECKED) == set(EXPECT_KEYS), set(CHECKED) ^ set(EXPECT_KEYS)
    assert len(EXPECT_KEYS) >= 60  # 21 files, every key of each


def test_the_paper_figures_add_up():
    """The octahedral counts of Sec. 5.2 are those of a bisection tree (23 = 6 + 6 + 11 and
    23 = 2 x 11 + 1); robots6's one box is its one solution, no empty box; eight solutions
    with no empty box take 7 bisections (the counts a finished search must have)."""
    assert binary_tree(paper("octahedral", "boxes"), paper("octahedral", "solution"),
                       paper("octahedral", "empty"), paper("octahedral", "internal"))
    assert binary_tree(paper("robots6", "boxes"), 1, 0, 0)
    assert binary_tree(15, 8, paper("robots6-free", "empty"), 7)


# --- paper 000, Sec. 5 -------------------------------------------------------------------------


@establishes("robots6", "robots6-free",
             keys={"robots6": ("status", "solutions", "max_empty_boxes", "max_boxes", "certified"),
                   "robots6-free": ("status", "solutions", "max_empty_boxes", "certified")})
def test_robots6_by_trilateration():
    """Interval data: trilaterate at the range midpoints (R1R2R3, then R4 from R2 R3, R6 from
    R2 R4, R5 from R2 R6).  The eight mirror combinations are far apart compared with the
    ranges' widths (so each is its own connected piece of the solution set), each rigid, and
    the three hinge signs leave one: complete.  The box bounds are the paper's (Sec. 5.1)."""
    free, oriented = load("robots6-free"), load("robots6")
    configs = trilaterate_all(free, midpoints=True)
    assert len(configs) == 8
    width = float((free.upper - free.lower)[free.measured].max())
    gaps = [np.abs(squared(a) - squared(b)).max() for a, b in itertools.combinations(configs, 2)]
    assert min(gaps) > 100 * width
    kept = trilaterate_all(oriented, midpoints=True)
    agree(free, {"status": status(free, configs), "solutions": len(configs),
                 "max_empty_boxes": paper("robots6-free", "empty"),
                 "certified": certified(free, configs)})
    # one box, and it is the one solution: no empty box
    boxes = paper("robots6", "boxes")
    agree(oriented, {"status": status(oriented, kept), "solutions": len(kept),
                     "max_boxes": boxes, "max_empty_boxes": boxes - len(kept),
                     "certified": certified(oriented, kept)})


@establishes("octahedral", "octahedral-oriented",
             keys={"octahedral": ("status", "solutions", "max_boxes", "max_empty_boxes", "certified"),
                   "octahedral-oriented": ("status", "solutions", "certified")})
def test_octahedral_by_newton():
    """Multi-start Gauss-Newton on the Cartesian equations: six assembly modes, each rigid;
    two of them realize the six signs as printed.  The box bounds are the paper's (Sec. 5.2:
    23 boxes, 6 of them empty); the paper's 7 boxes with the signs are no bound here (it
    reports one solution where two realize the signs: issue 3's note)."""
    plain, oriented = load("octahedral"), load("octahedral-oriented")
    configs, _ = newton_realizations(plain, [0, 1, 2], starts=250, seed=0)
    assert len(configs) == 6 == paper("octahedral", "solution")  # the paper's six poses
    kept = [x for x in configs if signs_hold(x, oriented.orientations)]
    agree(plain, {"status": status(plain, configs), "solutions": len(configs),
                  "max_boxes": paper("octahedral", "boxes"),
                  "max_empty_boxes": paper("octahedral", "empty"),
                  "certified": certified(plain, configs)})
    agree(oriented, {"status": status(oriented, kept), "solutions": len(kept),
                     "certified": certified(oriented, kept)})


# --- hand-written files --------------------------------------------------------------------------


@establishes("line5", "line5-oriented", keys=("status", "solutions", "truth_in_solution", "certified"))
def test_line_by_sign_enumeration():
    for name, count in (("line5", 4), ("line5-oriented", 2)):
        p = load(name)
        configs = line_configurations(p)
        assert len(configs) == count, name
        assert len(trilaterate_all(p)) == count  # a second, different enumeration
        agree(p, {"status": status(p, configs), "solutions": len(configs),
                  "truth_in_solution": truth_is_one_of(p, configs),
                  "certified": certified(p, configs)})
    # without the chord A-C the three links flip freely: 2^3 (the chord is what cuts 8 to 4)
    p = load("line5")
    a, c = p.index("A"), p.index("C")
    p.measured[a, c] = p.measured[c, a] = False
    p.lower[a, c] = p.lower[c, a] = 0.0
    p.upper[a, c] = p.upper[c, a] = p.unknown_max**2
    assert len(line_configurations(p)) == 8


@establishes("rpr3-gosselin", keys=("status", "solutions", "certified"))
def test_rpr3_by_newton():
    p = load("rpr3-gosselin")
    configs, _ = newton_realizations(p, [0, 1, 2], starts=300, seed=1)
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
    assert sum(counts) == len(configs) == 8
    agree(p, {"status": status(p, configs), "solutions": len(configs),
              "certified": certified(p, configs)})


@establishes("fourbar-flex", keys=("status", "max_boxes"))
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
    # the bound on the boxes is the budget that stops the search
    agree(p, {"status": status(p, configs[::600], boxes_needed=needed),
              "max_boxes": p.solver["max_boxes"]})


@establishes("infeasible-triangle", keys=("status", "solutions", "max_boxes"))
def test_infeasible_triangle():
    """No triangle fits the ranges, so bound smoothing (paper 000, Sec. 4: the triangle
    inequalities, D1 to D2 of Fig. 9), which runs on the initial box before any bisection,
    empties it: the initial box is the only box a search counts."""
    p = load("infeasible-triangle")
    d_lo, d_hi = np.sqrt(p.lower), np.sqrt(p.upper)
    violated = [(i, j, k) for i, j, k in itertools.permutations(range(3))
                if d_lo[i, k] > d_hi[i, j] + d_hi[j, k]]
    assert violated
    agree(p, {"status": status(p, [], none_exist=bool(violated)), "solutions": 0,
              "max_boxes": 1 if violated else None})


@establishes("infeasible-planar-k4", keys=("status", "solutions"))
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
    agree(p, {"status": status(p, configs, none_exist=volume2 > 0), "solutions": len(configs)})


# --- generated files (scripts/make_corpus.py) --------------------------------------------------

GENERATED_COUNTS = ["trilateration3d", "trilateration3d-oriented", "network-08", "network-10",
                    "network-10b", "network-12", "network-12b"]


@establishes(*GENERATED_COUNTS, keys=("status", "solutions", "truth_in_solution"))
@pytest.mark.parametrize("name", GENERATED_COUNTS)
def test_generated_by_trilateration(name):
    p = load(name)
    configs = trilaterate_all(p)
    truth = np.asarray(p.truth)
    # the signs are the truth's
    assert sign_pattern(truth, p.orientations) == [o.sign for o in p.orientations]
    assert rigidity_rank(truth, p.measured) == required_rank(p)
    if name.startswith("network"):
        assert 8 <= p.n <= 12 and p.dimension == 2 and p.orientations
        assert 1 <= len(configs) <= 16
    elif name == "trilateration3d":
        assert p.dimension == 3 and not p.orientations
        assert len(configs) == 2 ** (p.n - 4)  # every mirror combination exists
    else:
        assert len(configs) == 1
    agree(p, {"status": status(p, configs), "solutions": len(configs),
              "truth_in_solution": truth_is_one_of(p, configs)})


@establishes("cyclohexane", "prism2d", keys=("status", "solutions", "truth_in_solution", "certified"))
@pytest.mark.parametrize("name,most", [("cyclohexane", 8), ("prism2d", 12)])
def test_frameworks_by_free_multistart(name, most):
    """Multi-start Levenberg-Marquardt with every point free: all configurations (the most
    the graph has: cyclohexane 16 real embeddings, the planar prism 24, mirror images counted
    once here), the truth among them, each regular."""
    p = load(name)
    configs = free_realizations(p, starts=2000, seed=0)
    assert len(configs) == most
    agree(p, {"status": status(p, configs), "solutions": len(configs),
              "truth_in_solution": truth_is_one_of(p, configs),
              "certified": certified(p, configs)})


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


@establishes(*RANGE_DIRECTION, keys=("rmse",))
@pytest.mark.parametrize("name", RANGE_DIRECTION)
def test_range_direction_bounds(name):
    """The bound is 2.5 x the predicted RMSE at the file's noise level; Monte Carlo over
    fresh noise (generate.redraw, seeded) confirms the prediction and that both methods stay
    under the bound in at least 99 % of draws; the file's own draw is under it too."""
    p = load(name)
    noise = noise_of(p)
    bound = rmse_bound(p, *noise)
    agree(p, {"rmse": {"cdm": bound, "cemds": bound}})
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
