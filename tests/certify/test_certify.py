"""Certificates (certify/certificate.py): what each solution box is proved to hold, checked without it.

Every certified configuration is checked independently: plain float64 squared distances
against the ranges (for ``feasible``: inside every range of the problem and of the box; for
``unique``: within the reported radius of the exact values) and the orientation signs from
``numpy.linalg.det``.  Adversarial boxes (two configurations in one box, a singular pose,
over-determined data that are not consistent, an empty box, a box whose only configuration has
the wrong sign) must say ``no``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve import generate
from locsolve.bnp import solve
from locsolve.certify import FEASIBLE, NO, UNIQUE, certify
from locsolve.embed import squared_distances
from locsolve.io import load_problem
from locsolve.problem import Orientation, Problem


def sq(X):
    """Plain float64 squared distances."""
    X = np.asarray(X, dtype=np.float64)
    return ((X[:, None, :] - X[None, :, :]) ** 2).sum(axis=-1)


def det_sides(X, face, apexes):
    X = np.asarray(X, dtype=np.float64)
    out = []
    for apex in apexes:
        cols = [X[f] - X[face[0]] for f in face[1:]] + [X[apex] - X[face[0]]]
        out.append(float(np.linalg.det(np.array(cols).T)))
    return out


def signs_hold(X, orientations) -> bool:
    for o in orientations:
        if o.sign == 0:
            continue
        d1, d2 = det_sides(X, o.face, o.apexes)
        if d1 == 0 or d2 == 0 or (-1 if (d1 > 0) == (d2 > 0) else 1) != o.sign:
            return False
    return True


def check_feasible(problem, lower, upper, X, orientations) -> None:
    """The configuration meets every range of the problem and of the box, and the signs."""
    s = sq(X)
    off = ~np.eye(problem.n, dtype=bool)
    assert ((problem.lower <= s) & (s <= problem.upper))[off].all()
    assert ((lower <= s) & (s <= upper))[off].all()
    assert signs_hold(X, orientations)


def check_unique(problem, X, radius, orientations) -> None:
    """Within ``radius`` of a configuration meeting every exact distance: each distance is
    within 2 sqrt(q) radius of its value (plus the rounding of this check)."""
    q = problem.dimension
    d = np.sqrt(sq(X))
    slack = 2 * math.sqrt(q) * radius + 1e-12 * max(1.0, float(d.max()))
    exact = problem.measured & (problem.lower == problem.upper)
    assert (np.abs(d - np.sqrt(problem.lower))[exact] <= slack).all()
    assert radius < 1e-8 * max(1.0, float(d.max()))
    assert signs_hold(X, orientations)


def check_mixed(problem, lower, upper, X, radius, orientations) -> None:
    """Mixed data: the exact distances within the radius, every other range (of the problem
    and of the box) met by the coordinates themselves."""
    q = problem.dimension
    s = sq(X)
    exact = problem.measured & (problem.lower == problem.upper)
    slack = 2 * math.sqrt(q) * radius + 1e-12 * max(1.0, float(np.sqrt(s).max()))
    assert (np.abs(np.sqrt(s) - np.sqrt(problem.lower))[exact] <= slack).all()
    rest = ~exact & ~np.eye(problem.n, dtype=bool)
    assert ((problem.lower <= s) & (s <= problem.upper) & (lower <= s) & (s <= upper))[rest].all()
    assert signs_hold(X, orientations)


def check_solution(problem, sol, orientations) -> None:
    exact = problem.measured & (problem.lower == problem.upper)
    if sol.certified == FEASIBLE and exact.any():
        check_mixed(problem, sol.lower, sol.upper, sol.coordinates, sol.certified_radius,
                    orientations)
    elif sol.certified == FEASIBLE:
        check_feasible(problem, sol.lower, sol.upper, sol.coordinates, orientations)
        assert sol.residual == 0.0 and sol.certified_radius == 0.0
    elif sol.certified == UNIQUE:
        check_unique(problem, sol.coordinates, sol.certified_radius, orientations)
    else:
        assert sol.certified == NO and sol.certified_reason


# --- the paper's examples and the corpus --------------------------------------------------------


def test_octahedral_gives_six_unique_poses():
    p = load_problem(PROBLEMS / "octahedral.yaml")
    r = solve(p)
    assert len(r.solutions) == 6
    assert [s.certified for s in r.solutions] == [UNIQUE] * 6
    for s in r.solutions:
        check_solution(p, s, ())
    # six different configurations: distinct distance matrices
    mats = [sq(s.coordinates) for s in r.solutions]
    assert min(np.abs(a - b).max() for i, a in enumerate(mats) for b in mats[i + 1:]) > 1e-3


@pytest.mark.parametrize("name,count", [("robots6-free", 8), ("robots6", 1)])
def test_robots_are_feasible_with_residual_zero(name, count):
    p = load_problem(PROBLEMS / f"{name}.yaml")
    r = solve(p)
    assert len(r.solutions) == count
    assert [s.certified for s in r.solutions] == [FEASIBLE] * count
    for s in r.solutions:
        assert s.residual == 0.0
        check_solution(p, s, p.orientations)


EXACT = [f for f in sorted(PROBLEMS.glob("*.yaml"))
         if (lambda p: p.measured.any() and (p.lower == p.upper)[p.measured].all())(load_problem(f))]
#: over-determined exact data (the truth on a grid of 1/1024 m: every stored squared distance
#: exact): a solution with rational coordinates is proved by an exact rational witness, one
#: whose coordinates need square roots (a point placed from two others at an irrational
#: height) by exact arithmetic in a field of square roots (certify/algebraic.py)
OVERDETERMINED = {"network-08", "network-10", "network-10b", "network-12", "network-12b"}


@pytest.mark.parametrize("path", EXACT, ids=[f.stem for f in EXACT])
def test_corpus_exact_data(path):
    p = load_problem(path)
    r = solve(p)
    for s in r.solutions:
        check_solution(p, s, p.orientations)
    if r.status != "complete" or r.looks_continuous:  # the flex, the infeasible ones
        assert all(s.certified == NO for s in r.solutions)
        assert all("not an isolated solution" in s.certified_reason for s in r.solutions)
        return
    kinds = {s.certified for s in r.solutions}
    assert kinds == {UNIQUE}, [s.certified_reason for s in r.solutions]
    if p.name in OVERDETERMINED:
        # the truth (rational) is one of them; the others include irrational ones
        truth = squared_distances(p.truth)
        holds = [s for s in r.solutions
                 if np.all(s.lower <= truth + 1e-9) and np.all(truth <= s.upper + 1e-9)]
        assert [s.certified for s in holds] == [UNIQUE]


def test_corpus_expectations_of_certificates_hold():
    """Every file whose expect block says ``certified`` gets it (regress checks the same)."""
    from locsolve.regress import check_problem

    names = []
    for f in sorted(PROBLEMS.glob("*.yaml")):
        p = load_problem(f)
        if "certified" in (p.expect or {}):
            names.append(p.name)
            rows = [r for r in check_problem(p, str(f)) if r.check == "certified"]
            assert [r.result for r in rows] == ["pass"], rows
    assert len(names) >= 7


# --- random boxes around a true configuration ----------------------------------------------------


def _henneberg(rng, n, q):
    """A minimally rigid graph: the first q + 1 points all joined, then each next point
    joined to q random earlier ones (n q - q (q + 1) / 2 pairs)."""
    pairs = [(i, j) for i in range(q + 1) for j in range(i + 1, q + 1)]
    for j in range(q + 1, n):
        for i in sorted(rng.choice(j, size=q, replace=False).tolist()):
            pairs.append((i, j))
    return pairs


def _problem(rng, X, pairs, *, width, orientations=()):
    """Ranges s +- width * scale on ``pairs`` (exact when width = 0); the rest unknown."""
    n, q = X.shape
    S = sq(X)
    scale = float(S.max())
    U = 3.0 * math.sqrt(scale)
    measured = np.zeros((n, n), dtype=bool)
    lower, upper = np.zeros((n, n)), np.full((n, n), U * U)
    np.fill_diagonal(upper, 0.0)
    for i, j in pairs:
        w_lo, w_hi = (rng.uniform(0.2, 1.0, 2) * width * scale) if width else (0.0, 0.0)
        measured[i, j] = measured[j, i] = True
        lower[i, j] = lower[j, i] = max(S[i, j] - w_lo, 0.0)
        upper[i, j] = upper[j, i] = S[i, j] + w_hi
    return Problem(tuple(f"P{i}" for i in range(n)), q, lower, upper, measured, U,
                   orientations=tuple(orientations))


def _box(rng, problem, X, delta):
    """A box around the truth: unknown pairs s +- delta * scale, measured pairs their range
    (narrowed towards the truth for interval data)."""
    S = sq(X)
    scale = float(S.max())
    lo = np.maximum(S - rng.uniform(0.3, 1.0, S.shape) * delta * scale, 0.0)
    hi = S + rng.uniform(0.3, 1.0, S.shape) * delta * scale
    lo, hi = np.triu(lo, 1) + np.triu(lo, 1).T, np.triu(hi, 1) + np.triu(hi, 1).T
    lo = np.maximum(lo, problem.lower)
    hi = np.minimum(hi, problem.upper)
    return lo, hi


def _signs(rng, X, count):
    n, q = X.shape
    out = []
    for _ in range(count):
        pts = rng.choice(n, size=q + 2, replace=False)
        face, apexes = tuple(sorted(pts[:q].tolist())), tuple(sorted(pts[q:].tolist()))
        d1, d2 = det_sides(X, face, apexes)
        if min(abs(d1), abs(d2)) > 1e-3:
            out.append(Orientation(face, apexes, -1 if (d1 > 0) == (d2 > 0) else 1))
    return out


@pytest.mark.parametrize("q", [1, 2, 3])
def test_random_exact_boxes(q):
    """Square exact systems around a random truth: every certificate checks out, the unique
    configuration is the truth (the box holds it), and most boxes are certified."""
    rng = np.random.default_rng(10 + q)
    unique = 0
    trials = 60
    for trial in range(trials):
        n = int(rng.integers(q + 2, 9 if q < 3 else 8))
        X = rng.random((n, q))
        orientations = _signs(rng, X, 2) if n >= q + 2 else []
        p = _problem(rng, X, _henneberg(rng, n, q), width=0.0, orientations=orientations)
        lo, hi = _box(rng, p, X, 10 ** rng.uniform(-10, -7))
        c = certify(p, lo, hi, X + rng.normal(size=X.shape) * 1e-9, orientations=orientations)
        if c.kind == UNIQUE:
            unique += 1
            check_unique(p, c.coordinates, c.radius, orientations)
            assert np.abs(sq(c.coordinates) - sq(X)).max() < 1e-8, trial
        else:
            assert c.kind == NO and c.reason, trial
    assert unique >= 0.95 * trials


@pytest.mark.parametrize("q", [1, 2, 3])
def test_random_interval_boxes(q):
    rng = np.random.default_rng(20 + q)
    feasible = 0
    trials = 60
    for trial in range(trials):
        n = int(rng.integers(q + 2, 10))
        X = rng.random((n, q))
        orientations = _signs(rng, X, 3) if n >= q + 2 else []
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.7]
        pairs = sorted(set(pairs) | set(_henneberg(rng, n, q)))
        p = _problem(rng, X, pairs, width=10 ** rng.uniform(-5, -2), orientations=orientations)
        lo, hi = _box(rng, p, X, 10 ** rng.uniform(-5, -2))
        start = X + rng.normal(size=X.shape) * 1e-3
        c = certify(p, lo, hi, start, orientations=orientations)
        if c.kind == FEASIBLE:
            feasible += 1
            check_feasible(p, lo, hi, c.coordinates, orientations)
            assert c.radius == 0.0
        else:
            assert c.kind == NO and c.reason, trial
    assert feasible >= 0.95 * trials


@pytest.mark.parametrize("q", [1, 2, 3])
def test_random_mixed_boxes(q):
    """A third of a minimally rigid graph's pairs exact, the rest ranges: feasible by the
    Krawczyk test on the exact pairs plus pairs held at values inside their ranges."""
    rng = np.random.default_rng(30 + q)
    feasible = 0
    trials = 30
    for _trial in range(trials):
        n = int(rng.integers(q + 2, 9))
        X = rng.random((n, q))
        orientations = _signs(rng, X, 2) if n >= q + 2 else []
        pairs = _henneberg(rng, n, q)
        p = _problem(rng, X, pairs, width=1e-3, orientations=orientations)
        S = sq(X)
        for i, j in pairs[:max(1, len(pairs) // 3)]:
            p.lower[i, j] = p.lower[j, i] = p.upper[i, j] = p.upper[j, i] = S[i, j]
        lo, hi = _box(rng, p, X, 1e-4)
        c = certify(p, lo, hi, X + rng.normal(size=X.shape) * 1e-6, orientations=orientations)
        assert c.kind in (FEASIBLE, NO), c  # never unique: the ranges allow a region
        if c.kind == FEASIBLE:
            feasible += 1
            check_mixed(p, lo, hi, c.coordinates, c.radius, orientations)
    assert feasible >= 0.9 * trials


def test_over_determined_exact_data_say_at_most_one_unless_exactly_consistent():
    rng = np.random.default_rng(5)
    for trial in range(20):
        X = rng.random((6, 2))
        pairs = [(i, j) for i in range(6) for j in range(i + 1, 6)]
        p = _problem(rng, X, pairs, width=0.0)
        # an inconsistency far below the solver's slack, far above the rounding
        p.lower[0, 5] = p.upper[0, 5] = p.lower[5, 0] = p.upper[5, 0] = p.lower[0, 5] * (1 + 1e-11)
        lo, hi = _box(rng, p, X, 1e-8)
        c = certify(p, lo, hi, X)
        assert c.kind == NO and c.reason.startswith("at most one"), (trial, c.reason)
    # integer coordinates whose gauge frame (the farthest pair on the x-axis) is the integer
    # frame: the squared distances are exactly consistent and an exact witness is found
    for q in (1, 2):
        X = rng.integers(1, 20, size=(6, q)).astype(float)
        X[0], X[1] = 0.0, 0.0
        X[1, 0] = 40.0  # the farthest pair, along the x-axis
        p = _problem(rng, X, [(i, j) for i in range(6) for j in range(i + 1, 6)], width=0.0)
        lo, hi = _box(rng, p, X, 1e-9)
        c = certify(p, lo, hi, X + 1e-7)
        assert c.kind == UNIQUE and c.radius == 0.0, c
        assert np.array_equal(sq(c.coordinates)[p.measured], p.lower[p.measured])


# --- where the test must say no ---------------------------------------------------------------


def _near_line(h):
    """A, B, C a triangle, D from A and B at height h above the line AB: D and its mirror
    (height -h) are both configurations (C fixes the reflection), 2 h apart."""
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8], [0.3, h]])
    pairs = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)]
    return X, pairs


@pytest.mark.parametrize("h", [1e-9, 1e-7, 0.0])
def test_a_box_holding_two_near_mirror_poses_is_not_unique(h):
    rng = np.random.default_rng(1)
    X, pairs = _near_line(h)
    p = _problem(rng, X, pairs, width=0.0)
    mirror = X.copy()
    mirror[3, 1] = -h
    # the box holds both poses (and, for h = 0, the one singular pose)
    S, T = sq(X), sq(mirror)
    lo, hi = np.minimum(S, T) - 1e-9, np.maximum(S, T) + 1e-9
    lo, hi = np.maximum(np.maximum(lo, 0.0), p.lower), np.minimum(hi, p.upper)
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    c = certify(p, lo, hi, X)
    assert c.kind == NO, c
    assert "singular" in c.reason or "more than one" in c.reason or "Krawczyk" in c.reason


def test_the_near_singular_poses_solved_are_never_falsely_unique():
    for h in (1e-9, 1e-6, 1e-3):
        rng = np.random.default_rng(2)
        X, pairs = _near_line(h)
        p = _problem(rng, X, pairs, width=0.0)
        r = solve(p)
        for s in r.solutions:
            check_solution(p, s, ())
            if s.certified == UNIQUE:  # then the box must not hold the mirror pose
                mirror = s.coordinates.copy()
                a, b, d = s.coordinates[0], s.coordinates[1], s.coordinates[3]
                e = (b - a) / np.linalg.norm(b - a)
                foot = a + ((d - a) @ e) * e
                mirror[3] = 2 * foot - d
                T = sq(mirror)
                inside = ((s.lower - 1e-15 <= T) & (T <= s.upper + 1e-15)).all()
                assert not inside, h


def test_an_empty_interval_box_is_not_feasible():
    """Planar K4 with every distance 1 +- 1 %: no configuration in the plane."""
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8], [0.5, 0.3]])
    n = 4
    lower = np.full((n, n), 0.99 ** 2)
    upper = np.full((n, n), 1.01 ** 2)
    np.fill_diagonal(lower, 0.0)
    np.fill_diagonal(upper, 0.0)
    p = Problem(tuple("ABCD"), 2, lower, upper, ~np.eye(n, dtype=bool), 3.0)
    c = certify(p, lower, upper, X)
    assert c.kind == NO and "no configuration found" in c.reason


def test_a_box_whose_configuration_has_the_wrong_sign_is_not_certified():
    rng = np.random.default_rng(4)
    X = np.array([[0.0, 0.0], [1.0, 0.0], [0.4, 0.7], [0.6, -0.5]])
    pairs = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)]
    true_sign = Orientation((0, 1), (2, 3), 1)  # C and D on opposite sides of AB
    wrong = Orientation((0, 1), (2, 3), -1)
    for width in (0.0, 1e-3):
        p = _problem(rng, X, pairs, width=width, orientations=(wrong,))
        lo, hi = _box(rng, p, X, 1e-6)
        assert certify(p, lo, hi, X, orientations=(wrong,)).kind == NO
        assert certify(p, lo, hi, X, orientations=(true_sign,)).kind in (UNIQUE, FEASIBLE)


# --- solves of generated networks -----------------------------------------------------------------


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_generated_problems_solved_and_checked(dim):
    """Seeded random networks, exact and interval, solved: every isolated solution certified,
    every certificate checked independently."""
    certified = total = 0
    for seed in range(12):
        n = 5 + seed % 4
        noise = 0.0 if seed % 2 else 0.01
        p = generate.network(n, dim, radius=None if dim == 1 else 0.9, noise_distance=noise,
                             orient_fraction=0.05 if dim > 1 else 0.0, seed=seed)
        if noise == 0.0:  # exact data: a square subsystem only (the Henneberg graph)
            rng = np.random.default_rng(seed)
            X = p.truth
            p = _problem(rng, X, _henneberg(rng, n, dim), width=0.0,
                         orientations=p.orientations)
        r = solve(p, max_boxes=2000, time_limit=20)
        for s in r.solutions:
            check_solution(p, s, p.orientations)
            if not r.looks_continuous:
                total += 1
                certified += s.certified != NO
    assert total and certified == total


def test_a_box_that_misses_the_configuration_is_not_unique():
    """The box's range of an unmeasured pair just misses the one configuration that the exact
    pairs allow near it: the box holds no configuration, whatever the Krawczyk test says."""
    rng = np.random.default_rng(8)
    for q in (2, 3):
        X = rng.random((6, q))
        p = _problem(rng, X, _henneberg(rng, 6, q), width=0.0)
        lo, hi = _box(rng, p, X, 1e-8)
        free = np.argwhere(np.triu(~p.measured, 1))[0]
        i, j = free
        s = sq(X)[i, j]
        lo[i, j] = lo[j, i] = s + 1e-10 * s
        hi[i, j] = hi[j, i] = s + 1e-8 * s
        c = certify(p, lo, hi, X)
        assert c.kind == NO and "not shown inside the box" in c.reason, c.reason


def test_existence_needs_a_zero_and_encloses_it():
    """The Krawczyk existence test on a triangle: with consistent squared distances the
    enclosure holds the zero; with BC longer than AB + AC there is none, and no box is
    proved."""
    from locsolve.certify.system import System, existence

    free = np.array([[False, False], [True, False], [True, True]])
    pairs = np.array([[0, 1], [0, 2], [1, 2]])
    truth = np.array([1.0, 0.3, 0.8])  # b_x, c_x, c_y
    rhs = np.array([1.0, 0.3 ** 2 + 0.8 ** 2, 0.7 ** 2 + 0.8 ** 2])
    system = System(free, pairs, rhs)
    z = system.newton(truth + 1e-6)
    found = existence(system, z, np.linalg.inv(system.jacobian(z)))
    assert found is not None
    (klo, khi) = found[1]
    assert ((klo <= truth) & (truth <= khi)).all() and (khi - klo).max() < 1e-12
    bad = System(free, pairs, np.array([1.0, 1.0, 9.0]))
    z = truth.copy()
    assert existence(bad, z, np.linalg.inv(bad.jacobian(z))) is None


def test_many_orientation_signs_still_give_a_witness():
    """Random sign choices by the hundred (generate's orient_fraction): the solution box
    holds configurations with other signs, and the witness must hold every required one."""
    certified = total = 0
    for seed in range(3):
        p = generate.network(12, 2, radius=0.6, noise_distance=0.01, orient_fraction=0.02,
                             seed=seed)
        assert len(p.orientations) > 50
        r = solve(p, max_boxes=2000, time_limit=20)
        for s in r.solutions:
            check_solution(p, s, p.orientations)
            if not r.looks_continuous:
                total += 1
                certified += s.certified == FEASIBLE
    assert total >= 2 and certified == total


def test_aligning_to_anchors_carries_the_radius_through_the_rotation():
    """A per-coordinate radius r grows under a rotation by up to the largest column sum of
    |R| (sqrt 2 at 45 degrees): a configuration Z within r of X in every coordinate, moved
    by the same rotation as X, is within the aligned radius of the aligned X (before: r plus
    rounding only)."""
    from locsolve.certify.motion import align
    from locsolve.embed import kabsch

    rng = np.random.default_rng(5)
    X = rng.random((5, 2))
    th = math.pi / 4
    R0 = np.array([[math.cos(th), math.sin(th)], [-math.sin(th), math.cos(th)]])
    A = X @ R0 + 5.0
    for anchors in ({0: A[0], 1: A[1], 2: A[2]}, {3: A[3]}):
        r = 1e-6
        W, radius = align(X, anchors, r)
        idx = sorted(anchors)
        if len(idx) > 1:
            R, t = kabsch(X[idx], np.array([anchors[i] for i in idx]))
        else:
            R, t = np.eye(2), A[3] - X[3]
        # the worst Z: each coordinate r off, with the signs of a column of R
        for col in range(2):
            Z = X + r * np.sign(R[:, col])[None, :]
            moved = Z @ R + t
            assert np.abs(moved - W).max() <= radius
        assert radius >= r * np.abs(R).sum(axis=0).max()
        assert radius < 1.5 * r * np.abs(R).sum(axis=0).max() + 1e-12
