"""Per-pair solution widths for interval data (bnp/prepare.py: path_tolerances).

An unmeasured pair far along the measured ones gets a width that grows with the uncertainty
of the ranges on its shortest path, so one solution's region of a sparse network is one box.
Checked against a plain-loop reference, for what must not change (exact data, measured pairs,
an explicit tolerance, the split choice with one width), and on whole solves (the truth stays
inside a solution box; the widths reach the result file).
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from locsolve._threads import VARIABLES
from locsolve.bnp import solve
from locsolve.bnp.box import Box, is_solution, split
from locsolve.bnp.finish import touching_groups
from locsolve.bnp.prepare import path_tolerances, prepare
from locsolve.generate import network
from locsolve.graph import is_connected, rigidity
from locsolve.io.hdf5 import read_result, write_result
from locsolve.options import Options
from locsolve.report import summary
from reference import path_tolerances_loop


def smoothed(p):
    s = prepare(p, Options.from_problem(p))
    return s, s.smoothed


@pytest.mark.parametrize("seed", range(6))
def test_path_tolerances_match_a_plain_loop_reference(seed):
    rng = np.random.default_rng(seed)
    q = 2 + seed % 2
    p = network(int(rng.integers(8, 16)), q, radius=0.6, noise_distance=[1e-3, 1e-2][seed % 2],
                seed=seed)
    s, (lo, hi) = smoothed(p)
    factor = float(rng.uniform(1.0, 40.0))
    got = path_tolerances(lo, hi, p.measured, s.tolerance, factor)
    want = path_tolerances_loop(lo, hi, p.measured, s.tolerance, factor)
    if got is None:
        assert (want <= s.tolerance).all()
    else:
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)
        assert (got >= s.tolerance).all()
        # measured pairs and pairs with a common measured neighbour keep the tolerance
        m = p.measured.astype(int)
        assert (got[p.measured | (m @ m > 0)] == s.tolerance).all()


def test_exact_data_and_an_explicit_tolerance_keep_one_width():
    exact = network(30, 2, radius=0.4, noise_distance=0.0, seed=1)
    assert prepare(exact, Options.from_problem(exact)).tolerances is None
    noisy = network(30, 2, radius=0.4, noise_distance=1e-3, seed=1)
    assert prepare(noisy, Options.from_problem(noisy)).tolerances is not None
    fixed = Options.from_problem(noisy, tolerance=1e-3)
    s = prepare(noisy, fixed)
    assert s.tolerances is None and s.widths == s.tol


def test_split_and_criterion_with_one_width_are_unchanged():
    """An (n, n) array holding one width chooses the same range and criterion as the scalar."""
    rng = np.random.default_rng(3)
    for _ in range(20):
        n = 7
        lo = rng.uniform(0, 1, (n, n))
        lo = np.triu(lo, 1) + np.triu(lo, 1).T
        hi = lo + np.triu(rng.uniform(0, 0.5, (n, n)), 1) + np.triu(rng.uniform(0, 0.5, (n, n)), 1).T
        box = Box(lo, hi)
        tol = float(rng.uniform(0.05, 0.6))
        a = split(box)
        b = split(box, np.full((n, n), tol))
        assert a[0].split == b[0].split
        assert (a[0].upper == b[0].upper).all() and (a[1].lower == b[1].lower).all()
        assert is_solution(lo, hi, tol) == is_solution(lo, hi, np.full((n, n), tol))
    # per-pair widths: a range within its own (wide) width is not split first
    lo, hi = np.zeros((3, 3)), np.zeros((3, 3))
    hi[0, 1] = hi[1, 0] = 1.0  # width 1 in distance
    hi[0, 2] = hi[2, 0] = 0.25  # width 0.5 in distance
    widths = np.full((3, 3), 0.1)
    widths[0, 1] = widths[1, 0] = 10.0
    assert split(Box(lo, hi))[0].split == (0, 1)
    assert split(Box(lo, hi), widths)[0].split == (0, 2)
    assert not is_solution(lo, hi, widths)
    hi[0, 2] = hi[2, 0] = 0.05
    assert is_solution(lo, hi, widths)


def feasible_network(n, q, radius, seed):
    """A connected, rigid noisy network whose truth meets every input range."""
    for s in range(seed, seed + 50):
        p = network(n, q, radius=radius, noise_distance=1e-3, seed=s)
        t = p.truth
        d2 = ((t[:, None, :] - t[None, :, :]) ** 2).sum(-1)
        inside = ((d2 >= p.lower) & (d2 <= p.upper)) | ~p.measured
        if (inside.all() and is_connected(p.measured) and rigidity(p.measured, q).rigid):
            return p, d2
    raise AssertionError("no network")


@pytest.mark.parametrize("q,n,radius", [(2, 50, 0.3), (3, 20, 0.64)])
def test_sparse_network_region_is_one_solution_holding_the_truth(q, n, radius, tmp_path):
    p, d2 = feasible_network(n, q, radius, seed=1)
    # the widths' own criterion (the local solution test, test_local.py, accepts wider boxes)
    r = solve(p, time_limit=60, save_tree=True, local=False)
    assert str(r.status) == "complete"
    assert r.tolerances is not None and r.tolerances.max() > r.tolerance
    boxes = [t for t in r.tree if t.kind == "solution"]
    slack = 1e-9 * (1 + d2)
    assert any(((d2 >= t.lower - slack) & (d2 <= t.upper + slack)).all() for t in boxes), \
        "the truth is in no solution box"
    # every solution box is within its per-pair widths (the criterion that stopped it), and
    # some far pair is wider than the one tolerance would have allowed
    for t in boxes:
        assert ((t.upper - t.lower) <= r.tolerances * (1 + 1e-12)).all()
    assert any(((t.upper - t.lower) > r.tolerance).any() for t in boxes)
    assert summary(r)["tolerance_max"] == pytest.approx(float(r.tolerances.max()))
    out = write_result(r, tmp_path / "r.h5")
    back = read_result(out)
    np.testing.assert_array_equal(back.tolerances, r.tolerances)
    assert summary(back)["tolerance_max"] == summary(r)["tolerance_max"]


def test_touching_groups_with_one_width_array_matches_the_scalar():
    rng = np.random.default_rng(5)
    n = 5
    boxes = []
    for _ in range(30):
        lo = np.triu(rng.uniform(0, 1, (n, n)), 1)
        lo = lo + lo.T
        boxes.append(Box(lo, lo + 0.05 + np.zeros((n, n))))
    for slack in (1e-9, 0.02, 0.2):
        want = touching_groups(boxes, slack)
        got = touching_groups(boxes, np.full((n, n), slack))
        assert (want == got).all()
    # a wide slack on one pair only joins boxes that touch on every other pair
    a = Box(np.zeros((n, n)), np.full((n, n), 0.1))
    lo_b = np.full((n, n), 0.1)
    lo_b[0, 1] = lo_b[1, 0] = 0.5
    b = Box(lo_b, lo_b + 0.1)
    widths = np.zeros((n, n))
    assert len(set(touching_groups([a, b], widths))) == 2
    widths[0, 1] = widths[1, 0] = 0.45
    assert len(set(touching_groups([a, b], widths))) == 1


def test_import_locsolve_leaves_numpy_and_blas_threads_to_the_cli():
    """``import locsolve`` does not import numpy, so the command line can set one BLAS thread
    first; a user's own choice of any of the variables stands."""
    code = ("import os, sys, locsolve; assert 'numpy' not in sys.modules; "
            "import locsolve.cli; assert 'numpy' in sys.modules; "
            "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['MKL_NUM_THREADS'], "
            "os.environ['OMP_NUM_THREADS'], 'Problem' in dir(locsolve))")
    env = {k: v for k, v in os.environ.items() if k not in VARIABLES}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["1", "1", "1", "True"]
    env["OMP_NUM_THREADS"] = "4"
    code = "import os, locsolve.cli; print(os.environ.get('OPENBLAS_NUM_THREADS'))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.stdout.split() == ["None"]


def flipped_point(h: float):
    """A 30-point network and a point X measured to two nearby points only, ``h`` times their
    distance off the line through them: (the problem, the two points)."""
    from locsolve.problem import Problem

    base, _ = feasible_network(30, 2, 0.4, seed=1)
    n = base.n
    T = base.truth
    i, k = 0, int(np.argsort(((T - T[0]) ** 2).sum(1))[3])  # two nearby points
    mid, perp = (T[i] + T[k]) / 2, np.array([-(T[k] - T[i])[1], (T[k] - T[i])[0]])
    x = mid + h * perp
    lower = np.zeros((n + 1, n + 1))
    upper = np.zeros((n + 1, n + 1))
    measured = np.zeros((n + 1, n + 1), dtype=bool)
    lower[:n, :n], upper[:n, :n], measured[:n, :n] = base.lower, base.upper, base.measured
    square = base.unknown_max ** 2
    upper[n, :n] = upper[:n, n] = square
    for j in (i, k):
        d = float(np.linalg.norm(x - T[j]))
        lo, hi = (d - 3e-3) ** 2, (d + 3e-3) ** 2
        lower[n, j] = lower[j, n] = lo
        upper[n, j] = upper[j, n] = hi
        measured[n, j] = measured[j, n] = True
    p = Problem(labels=base.labels + ("X",), dimension=2, lower=lower, upper=upper,
                measured=measured, unknown_max=base.unknown_max,
                truth=np.vstack([T, x[None]]))
    return p, i, k


def test_a_flip_beyond_the_measured_pairs_stays_two_solutions():
    """A point measured to two points only has two mirror positions; they differ on its pairs
    to the neighbours' neighbours (near pairs, which keep the tolerance), so the per-pair widths
    must not merge them: two solutions, each certified feasible."""
    # well off the line through them: the mirror image is farther from X's neighbours'
    # neighbours than the (coarse) tolerance, so a uniform tolerance separates the two
    p, _, _ = flipped_point(2.0)
    n = p.n - 1
    s = prepare(p, Options.from_problem(p))
    assert s.tolerances is not None  # the widths do differ by pair here
    uniform = solve(p, time_limit=60, tolerance=s.tolerance)
    assert len(uniform.solutions) == 2  # the control: one width for every pair
    r = solve(p, time_limit=60)
    assert str(r.status) == "complete"
    assert len(r.solutions) == 2, [x.boxes for x in r.solutions]
    assert all(x.certified == "feasible" for x in r.solutions)
    # the two differ by the mirror image of X: on its pairs to the others
    a, b = r.solutions
    assert np.abs(0.5 * (a.lower + a.upper) - 0.5 * (b.lower + b.upper))[n].max() > 3 * r.tolerance
