"""Krawczyk's uniqueness step (certify/system.py ``uniqueness``, called by certify/exact.py) as
the one thing that stands between a box of exact data holding two configurations and a false
``unique`` (issue 26, item 3).

The boxes: a point measured to the q points of a hyperplane (a line in 2-D, a plane in 3-D) at
height h above it, the rest of the framework fixing the reflection, so the point's mirror image
through that hyperplane is a second configuration meeting every exact distance; the box is the
hull of the two distance matrices.  That it holds two configurations is checked here in plain
float64, without the certificate.  Existence (Krawczyk on a small box around the embedding) and
the box test of the proved configuration both pass on such a box: only uniqueness refuses it,
and with ``uniqueness`` replaced by ``lambda *a, **k: True`` the same box comes out ``unique``.
The control: the box around one of the two alone is ``unique`` with the real check.
"""

from __future__ import annotations

import numpy as np
import pytest

import locsolve.certify.exact as exact
from locsolve.certify import NO, UNIQUE, certify
from locsolve.certify.system import System, existence, uniqueness
from locsolve.problem import Problem

#: rounding slack of the boxes around a distance matrix (the values are O(1))
SLACK = 1e-9


def sq(X):
    X = np.asarray(X, dtype=np.float64)
    return ((X[:, None, :] - X[None, :, :]) ** 2).sum(axis=-1)


def hinged(q: int, h: float):
    """(X, mirror, pairs): the last point at height h over the hyperplane of the first q
    points, measured to them; the others a rigid frame (a triangle, a tetrahedron) that the
    reflection does not move.  Minimally rigid: n q - q (q + 1) / 2 pairs, a square system."""
    if q == 2:
        X = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8], [0.3, h]])
        pairs = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3)]
    else:
        X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.4, 0.9, 0.0], [0.5, 0.3, 0.8],
                      [0.3, 0.2, h]])
        pairs = [(0, 1), (0, 2), (1, 2), (0, 3), (1, 3), (2, 3), (0, 4), (1, 4), (2, 4)]
    mirror = X.copy()
    mirror[-1, -1] = -h
    return X, mirror, pairs


def exact_problem(X, pairs) -> Problem:
    n, q = X.shape
    S = sq(X)
    measured = np.zeros((n, n), dtype=bool)
    for i, k in pairs:
        measured[i, k] = measured[k, i] = True
    top = 3.0 * float(np.sqrt(S.max()))
    lower = np.where(measured, S, 0.0)
    upper = np.where(measured, S, top * top)
    np.fill_diagonal(upper, 0.0)
    return Problem(tuple(f"P{i}" for i in range(n)), q, lower, upper, measured, top)


def box(problem, *matrices):
    """The hull of the distance matrices, SLACK wider, within the problem's ranges."""
    lo = np.maximum(np.min(matrices, axis=0) - SLACK, problem.lower)
    hi = np.minimum(np.max(matrices, axis=0) + SLACK, problem.upper)
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    return lo, hi


@pytest.mark.parametrize("q", [2, 3])
@pytest.mark.parametrize("h", [1e-5, 1e-3, 1e-2])
def test_only_uniqueness_refuses_a_box_holding_two_configurations(q, h, monkeypatch):
    X, mirror, pairs = hinged(q, h)
    p = exact_problem(X, pairs)
    S, T = sq(X), sq(mirror)
    # the box holds two configurations (plain float64, no certificate): both meet every exact
    # distance, both lie in the box, and they are not congruent (a pair differs by ~4 h y_C)
    for M in (S, T):
        assert np.abs(M - p.lower)[p.measured].max() <= 1e-15
    lo, hi = box(p, S, T)
    assert all(((lo <= M) & (M <= hi)).all() for M in (S, T))
    assert np.abs(S - T).max() > 1.0 * h
    c = certify(p, lo, hi, X)
    assert c.kind == NO
    assert c.reason.startswith("more than one configuration may lie in the box"), c.reason
    # the control: the box of one of them alone is proved unique by the same check
    assert certify(p, *box(p, S), X).kind == UNIQUE
    assert certify(p, *box(p, T), mirror).kind == UNIQUE
    # without the uniqueness step nothing else stops it: the two-configuration box is "unique"
    monkeypatch.setattr(exact, "uniqueness", lambda *a, **k: True)
    assert certify(p, lo, hi, X).kind == UNIQUE


@pytest.mark.parametrize("h", [1e-5, 1e-2])
def test_uniqueness_fails_where_existence_holds_twice(h):
    """The square system of the 2-D case in its gauge (A at 0, B on the x axis: z = b_x, c_x,
    c_y, d_x, d_y): existence is proved around each of the two zeros (d_y = +h and -h), each
    enclosure holding its zero and not the other; uniqueness holds on each existence box and
    fails on a box holding both."""
    X, mirror, pairs = hinged(2, h)
    free = np.array([[False, False], [True, False], [True, True], [True, True]])
    pairs = np.array(pairs)
    system = System(free, pairs, sq(X)[pairs[:, 0], pairs[:, 1]])
    zeros = [X[free], mirror[free]]
    for z in zeros:
        assert np.abs(system.residual(z)).max() <= 1e-15
    proofs = []
    for z, other in zip(zeros, zeros[::-1]):
        M = np.linalg.inv(system.jacobian(z))
        found = existence(system, z, M)
        assert found is not None
        (ylo, yhi), (klo, khi) = found
        assert ((klo <= z) & (z <= khi)).all() and not ((klo <= other) & (other <= khi)).all()
        assert uniqueness(system, z, M, ylo, yhi)
        proofs.append((z, M))
    lo = np.minimum(*zeros) - 1e-3 * h
    hi = np.maximum(*zeros) + 1e-3 * h
    for z, M in proofs:
        assert not uniqueness(system, z, M, lo, hi)
