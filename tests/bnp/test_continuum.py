"""The flex verdict rests on evidence: many touching boxes, a group wider than a few
tolerances, or measured pairs that are not rigid; a few fragments of an isolated solution are
not a continuum."""

from __future__ import annotations

from conftest import PROBLEMS
from locsolve import generate
from locsolve.bnp import Status, solve
from locsolve.io import load_problem


def test_fragments_of_isolated_solutions_are_not_a_flex():
    # the ablation (plain intervals, no Newton endgame) cuts one of the six assembly modes into
    # 3 touching boxes (1.3 tolerances wide)
    r = solve(load_problem(PROBLEMS / "octahedral.yaml"), projection="interval", newton=False)
    assert r.status == Status.COMPLETE and len(r.solutions) == 6
    assert max(s.boxes for s in r.solutions) >= 2  # there are fragments ...
    assert not r.looks_continuous and r.continuum is None  # ... and they are not a flex


def test_rigid_frameworks_with_isolated_solutions_are_not_a_flex():
    for name in ("rpr3-gosselin", "network-10b", "network-12b", "octahedral-oriented"):
        for mode in ("monotone", "interval"):
            r = solve(load_problem(PROBLEMS / f"{name}.yaml"), projection=mode)
            assert r.status == Status.COMPLETE and not r.looks_continuous, (name, mode)


def test_a_stopped_search_of_a_rigid_problem_is_not_a_flex_for_its_box_count():
    # octahedral stopped early: several solution boxes found, no continuum among them
    r = solve(load_problem(PROBLEMS / "octahedral.yaml"), max_boxes=18)
    assert r.status == Status.INCOMPLETE and not r.looks_continuous


def test_a_flex_is_named_a_flex():
    r = solve(load_problem(PROBLEMS / "fourbar-flex.yaml"))
    assert r.looks_continuous and r.continuum.startswith("a flex: the measured pairs are not rigid")
    p = generate.network(7, 2, radius=0.45, noise_distance=0.003, seed=3)  # not rigid
    r = solve(p, max_boxes=200, tolerance=1e-3)
    assert r.looks_continuous and r.continuum.startswith("a flex")


def test_a_region_wider_than_the_tolerance_is_a_continuum():
    # rigid, but a tolerance far below the noise: the solution set is a region of many boxes
    p = generate.network(7, 2, radius=0.9, noise_distance=0.003, seed=0)
    r = solve(p, max_boxes=300, tolerance=1e-4)
    assert r.looks_continuous and r.continuum.startswith("a region:")


def _trilateration_chain(n: int, seed: int = 0):
    """n planar points, each measured (exactly) to the two before it: minimally rigid, with
    2^(n-3) isolated solutions in distance space (each new point on either side)."""
    import numpy as np

    from locsolve.problem import Problem

    rng = np.random.default_rng(seed)
    X = rng.random((n, 2)) * 10
    s = ((X[:, None] - X[None]) ** 2).sum(-1)
    measured = np.zeros((n, n), dtype=bool)
    for k in range(1, n):
        for j in (k - 1, k - 2):
            if j >= 0:
                measured[j, k] = measured[k, j] = True
    big = float(np.sqrt(s.max())) * 4
    lower = np.where(measured, s, 0.0)
    upper = np.where(measured, s, big ** 2)
    np.fill_diagonal(upper, 0.0)
    return Problem(tuple(f"P{i}" for i in range(n)), 2, lower, upper, measured, big)


def test_a_stopped_search_with_many_isolated_solutions_is_not_a_flex():
    p = _trilateration_chain(8)  # 32 isolated solutions
    r = solve(p, max_boxes=60)
    assert r.status == Status.INCOMPLETE and r.stats.boxes_solution >= 16
    assert max(s.boxes for s in r.solutions) < 3  # isolated boxes, no chains
    assert not r.looks_continuous
