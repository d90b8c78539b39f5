"""Every assembly mode of random minimally rigid frameworks (2-D and 3-D, 6-8 points), counted
by bnp and by the solver-independent multi-start Levenberg-Marquardt of corpus_reference.py.

The frameworks come from ``locsolve.generate.framework`` (Henneberg steps with edge splits, so
trilateration cannot build them; exact data).  bnp's solutions are each certified ``unique``
(so their number is proved, given the search is complete and sound); the reference, a lower
bound, must find no configuration outside bnp's boxes and, on these seeds, the same number.
"""

from __future__ import annotations

import numpy as np
import pytest

import corpus_reference as ref
from locsolve.bnp import solve
from locsolve.embed import squared_distances
from locsolve.generate import framework, henneberg

CASES = [(2, 6, 0), (2, 7, 1), (2, 8, 1), (2, 8, 3), (3, 6, 2), (3, 7, 0), (3, 7, 4), (3, 8, 1)]


def _inside(s, solution, slack):
    return bool(np.all(solution.lower - slack <= s) and np.all(s <= solution.upper + slack))


@pytest.mark.parametrize("dim,size,seed", CASES, ids=[f"{d}d-{n}-seed{s}" for d, n, s in CASES])
def test_bnp_counts_every_assembly_mode(dim, size, seed):
    p = framework(size, dim, seed=seed)
    r = solve(p)
    assert r.status == "complete" and not r.looks_continuous
    assert [s.certified for s in r.solutions] == ["unique"] * len(r.solutions)
    scale = float(p.upper[p.measured].max())
    truth = squared_distances(p.truth)
    assert sum(_inside(truth, s, 1e-9 * scale) for s in r.solutions) == 1
    found = ref.free_realizations(p, starts=1000, seed=seed)
    for x in found:  # every independent realization lies in exactly one bnp solution
        s = squared_distances(x)
        assert sum(_inside(s, sol, 1e-7 * scale) for sol in r.solutions) == 1
    assert len(found) == len(r.solutions)
    # and the solutions are distinct configurations: no two boxes share a realization
    for a, sa in enumerate(r.solutions):
        for sb in r.solutions[a + 1:]:
            assert np.any(sa.upper < sb.lower) or np.any(sb.upper < sa.lower)


@pytest.mark.parametrize("dim", [2, 3])
def test_henneberg_graphs_are_minimally_rigid(dim):
    """dim n - C(dim+1, 2) pairs and full rank of the rigidity matrix at a random point."""
    rng = np.random.default_rng(dim)
    for n in range(dim + 1, 12):
        pairs = henneberg(n, dim, rng, splits=0.8)
        assert len(pairs) == dim * n - dim * (dim + 1) // 2
        x = rng.normal(size=(n, dim))
        R = np.zeros((len(pairs), n * dim))
        for row, (i, k) in enumerate(pairs):
            R[row, i * dim:(i + 1) * dim] = x[i] - x[k]
            R[row, k * dim:(k + 1) * dim] = x[k] - x[i]
        assert np.linalg.matrix_rank(R) == len(pairs)


def test_exact_frameworks_have_zero_width_ranges_holding_the_truth():
    for dim in (2, 3):
        p = framework(8, dim, seed=5)
        i, k = np.nonzero(np.triu(p.measured, 1))
        assert np.array_equal(p.lower[i, k], p.upper[i, k])
        assert np.array_equal(p.lower[i, k], ((p.truth[i] - p.truth[k]) ** 2).sum(axis=1))
        assert np.array_equal(p.lower[i, k], squared_distances(p.truth)[i, k])
