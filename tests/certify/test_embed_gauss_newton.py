"""The one Gauss-Newton of locsolve/embed.py (issue 26): its normal equations against the dense
Jacobian, the damped step, ``refine``'s stopping tolerance, and the certificate's pull
(locsolve/certify/witness.py) built on the same range rows and step."""

from __future__ import annotations

import numpy as np
import pytest

from locsolve.certify.witness import pull as witness_pull
from locsolve.embed import (
    damped_step,
    hyperplane,
    normal_equations,
    range_normal,
    range_targets,
    refine,
    reflect,
    squared_distances,
    upper_pairs,
)
from locsolve.numerics import U


def _box(rng, n, q, spread=0.05):
    X = rng.normal(size=(n, q)) * 3
    S = squared_distances(X)
    lo = S * (1 - spread * rng.random((n, n)))
    hi = S * (1 + spread * rng.random((n, n)))
    return X, np.minimum(lo, lo.T), np.maximum(hi, hi.T)


@pytest.mark.parametrize("q", [1, 2, 3])
def test_normal_equations_are_those_of_the_dense_jacobian(q):
    rng = np.random.default_rng(q)
    n = 7
    iu, ju = upper_pairs(n)
    g, r = rng.normal(size=(len(iu), q)), rng.normal(size=len(iu))
    J = np.zeros((len(iu), n, q))
    J[np.arange(len(iu)), iu] = g
    J[np.arange(len(iu)), ju] = -g
    J = J.reshape(len(iu), n * q)
    N, b = normal_equations(n, q, iu, ju, g, r)
    assert np.allclose(N, J.T @ J, rtol=1e-13, atol=1e-12)
    assert np.allclose(b, J.T @ r, rtol=1e-13, atol=1e-12)


def test_range_residuals_vanish_inside_the_targets():
    """Inside its target a pair's residual is 0 (its row stays in N and holds it there)."""
    rng = np.random.default_rng(5)
    X, lo, hi = _box(rng, 6, 2)
    iu, ju = upper_pairs(6)
    L, H = lo[iu, ju], hi[iu, ju]
    targets = range_targets(L, H, 0.0)
    d = X[iu] - X[ju]
    s = np.einsum("pk,pk->p", d, d)
    N, b = range_normal(X, iu, ju, d, s, targets)
    assert np.array_equal(b, np.zeros_like(b)) and np.trace(N) > 0


def test_refine_stops_at_its_default_tolerance_unless_asked():
    rng = np.random.default_rng(7)
    X = rng.normal(size=(6, 2))
    S = squared_distances(X)
    X0 = X + 1e-3 * rng.normal(size=X.shape)
    w = np.ones((6, 6))
    default = refine(X0, S, w, damped=True)
    assert np.array_equal(default, refine(X0, S, w, damped=True, rtol=1e-15))
    tight = refine(X0, S, w, damped=True, rtol=4 * U)
    assert np.allclose(squared_distances(tight), S, atol=1e-12)


@pytest.mark.parametrize("q", [2, 3])
def test_the_witness_pull_steps_on_embeds_rows(q):
    """Without signs, angles or fixed points one step of the certificate's pull is
    ``damped_step(range_normal(...))``."""
    rng = np.random.default_rng(40 + q)
    X, lo, hi = _box(rng, 8, q)
    X0 = X + 0.2 * rng.normal(size=X.shape)
    iu, ju = upper_pairs(8)
    d = X0[iu] - X0[ju]
    s = np.einsum("pk,pk->p", d, d)
    step = damped_step(*range_normal(X0, iu, ju, d, s, range_targets(lo[iu, ju], hi[iu, ju], 0.05)))
    assert step is not None
    assert np.array_equal(witness_pull(X0, lo, hi, margin=0.05, iterations=1),
                          X0 + step.reshape(X0.shape))


def test_witness_pull_holds_fixed_points():
    rng = np.random.default_rng(9)
    X, lo, hi = _box(rng, 8, 2)
    X0 = X + 0.1 * rng.normal(size=X.shape)
    fixed = np.zeros(8, dtype=bool)
    fixed[[0, 3]] = True
    Y = witness_pull(X0, lo, hi, margin=0.05, fixed=fixed)
    assert np.array_equal(Y[fixed], X0[fixed])
    iu, ju = upper_pairs(8)
    keep = ~(fixed[iu] & fixed[ju])
    s = squared_distances(Y)[iu, ju][keep]
    assert ((s > lo[iu, ju][keep]) & (s < hi[iu, ju][keep])).all()


@pytest.mark.parametrize("q", [1, 2, 3])
def test_hyperplane_and_reflect(q):
    rng = np.random.default_rng(60 + q)
    X = rng.normal(size=(q + 2, q))
    face = tuple(range(q))
    f1, normal = hyperplane(X, face)
    assert np.isclose(np.linalg.norm(normal), 1.0)
    assert np.allclose([(X[f] - f1) @ normal for f in face], 0.0, atol=1e-12)
    Y = reflect(X, face, [q, q + 1])
    assert np.allclose(squared_distances(Y)[np.ix_(face, [q, q + 1])],
                       squared_distances(X)[np.ix_(face, [q, q + 1])])
    assert np.allclose((Y[q] - f1) @ normal, -((X[q] - f1) @ normal))
