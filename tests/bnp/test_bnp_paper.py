"""The experiments of paper 000, Sec. 5, as expectations (tolerances justified inline)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.embed import orientation_sign, squared_distances
from locsolve.io import load_problem

# Fig. 9 of paper 000 as printed (squared distances), for comparison only
D2 = {(0, 3): (0.11, 221.94), (0, 4): (0.16, 219.89), (0, 5): (0.11, 221.94),
      (2, 4): (0.65, 185.39), (2, 5): (0.77, 187.27), (3, 4): (0.97, 173.06)}
D3 = {(0, 3): (180.94, 181.07), (0, 4): (169.80, 170.20), (0, 5): (220.93, 221.07),
      (2, 4): (184.95, 185.05), (2, 5): (147.94, 148.06), (3, 4): (136.94, 137.06)}


def load(name):
    return load_problem(PROBLEMS / f"{name}.yaml")


def test_smoothing_gives_d2():
    """The exact closure gives 221.93/219.88 where the paper prints 221.94/219.89: the
    paper rounds up (outward); 0.02 covers that rounding."""
    r = solve(load("robots6"))
    lo, hi = r.smoothed
    for (i, k), (a, b) in D2.items():
        assert abs(lo[i, k] - a) <= 0.02 and abs(hi[i, k] - b) <= 0.02, (i, k, lo[i, k], hi[i, k])
    # e.g. s14 <= (sqrt(58.01) + sqrt(53.01))^2 exactly
    assert hi[0, 3] == pytest.approx((58.01**0.5 + 53.01**0.5) ** 2, rel=1e-9)


def test_robots6_one_solution_and_d3():
    r = solve(load("robots6"))
    assert r.status == "complete" and len(r.solutions) == 1
    assert r.stats.boxes_total == 1  # the reduced root box is the solution (paper: D3)
    lo, hi = r.reduced
    ratios = {}
    for (i, k), (a, b) in D3.items():
        # every D3 range overlaps ours, and ours is no more than twice as wide or half
        assert lo[i, k] <= b and a <= hi[i, k], (i, k)
        ratios[(i, k)] = (hi[i, k] - lo[i, k]) / (b - a)
    print("width ratio ours / paper D3:",
          {f"s{i+1}{k+1}": round(float(v), 3) for (i, k), v in ratios.items()})
    assert all(0.5 <= v <= 2.0 for v in ratios.values()), ratios
    sol = r.solutions[0]
    assert sol.residual == 0.0
    assert sol.signs == (1, 1, 1)


def test_robots6_free_eight_solutions_no_empty_box():
    r = solve(load("robots6-free"))
    assert r.status == "complete"
    assert len(r.solutions) == 8
    assert r.stats.boxes_empty == 0
    # the eight are the 2^3 flips of the hinges at R2R3, R2R4, R2R6: distinct sign patterns
    faces = [((1, 2), (0, 3)), ((1, 3), (2, 5)), ((1, 5), (3, 4))]
    patterns = {tuple(orientation_sign(s.coordinates, f, a) for f, a in faces) for s in r.solutions}
    assert len(patterns) == 8
    assert all(s.residual == 0.0 for s in r.solutions)


def octahedral_poses(seed=0, starts=300):
    """Independent Cartesian check: the platform poses, by multi-start Gauss-Newton on the
    nine distance equations with the base fixed; one pose per distance matrix (a pose and its
    mirror image in the base plane have the same distances)."""
    rng = np.random.default_rng(seed)
    base = np.array([[0, 0, 0], [12, 0, 0], [6, 6 * 3**0.5, 0]], float)
    eqs = [(0, 3, 19.8), (1, 3, 18), (1, 4, 18), (2, 4, 17), (2, 5, 14.9), (0, 5, 17.8),
           (3, 4, 6), (3, 5, 6), (4, 5, 6)]
    found = []
    for _ in range(starts):
        P = np.vstack([base, rng.uniform(-20, 20, (3, 3))])
        for _ in range(60):
            r = np.array([((P[i] - P[k]) ** 2).sum() - d * d for i, k, d in eqs])
            J = np.zeros((9, 9))
            for row, (i, k, _) in enumerate(eqs):
                for pt, sgn in ((i, 1), (k, -1)):
                    if pt >= 3:
                        J[row, 3 * (pt - 3): 3 * (pt - 3) + 3] = 2 * sgn * (P[i] - P[k])
            step = np.linalg.lstsq(J, -r, rcond=None)[0]
            P[3:] += step.reshape(3, 3)
            if np.abs(step).max() < 1e-13:
                break
        r = np.array([((P[i] - P[k]) ** 2).sum() - d * d for i, k, d in eqs])
        if np.abs(r).max() < 1e-9:
            s = squared_distances(P)
            key = (s[0, 4], s[1, 5], s[2, 3])
            if not any(np.allclose(key, f[0], atol=1e-6) for f in found):
                found.append((key, P))
    return found


def test_octahedral_six_solutions():
    r = solve(load("octahedral"))
    assert r.status == "complete"
    assert len(r.solutions) == 6
    st = r.stats
    print("octahedral boxes: total", st.boxes_total, "solution", st.boxes_solution,
          "empty", st.boxes_empty, "internal", st.boxes_internal)
    assert st.boxes_total == st.boxes_solution + st.boxes_empty + st.boxes_internal
    # the paper: 23 boxes (6 solution, 6 empty, 11 internal)
    assert st.boxes_total <= BOX_BOUND
    assert (st.boxes_solution, st.boxes_empty, st.boxes_internal) == (6, 6, 11)
    poses = octahedral_poses()
    assert len(poses) == 6
    for key, _ in poses:
        hits = [s for s in r.solutions
                if np.allclose(key, (s.lower[0, 4], s.lower[1, 5], s.lower[2, 3]), atol=1e-4)]
        assert len(hits) == 1, key
    assert all(s.residual < 1e-8 for s in r.solutions)


#: the paper: 23 boxes (6 solution, 6 empty, 11 internal); we get exactly those counts
BOX_BOUND = 23


def test_octahedral_oriented_two_modes_satisfy_the_printed_signs():
    """The paper reports one solution; the independent Cartesian poses show that two of
    the six assembly modes satisfy the six signs as printed (all -1)."""
    p = load("octahedral-oriented")
    poses = octahedral_poses()
    good = [key for key, P in poses
            if all(orientation_sign(P, o.face, o.apexes) == o.sign for o in p.orientations)]
    assert len(good) == 2
    r = solve(p)
    assert r.status == "complete"
    assert len(r.solutions) == len(good)
    for s in r.solutions:
        assert s.signs == tuple(o.sign for o in p.orientations)
        assert any(np.allclose(k, (s.lower[0, 4], s.lower[1, 5], s.lower[2, 3]), atol=1e-4)
                   for k in good)
    # the signs prune: fewer boxes than without them (paper: 7; we need 19, see issue 3's note)
    assert r.stats.boxes_total < solve(load("octahedral")).stats.boxes_total
