"""One frame for two uses (issue 26): ``to_gauge(X, gauge)``, the reported solutions' frame
(locsolve/certify/gauge.py) with the roles given, is the frame of a certificate's square
system (locsolve/certify/exact.py, the gauge from the box or ``system.own_gauge``)."""

from __future__ import annotations

import numpy as np
import pytest

from locsolve.certify import roles, to_gauge
from locsolve.certify.system import own_gauge
from locsolve.embed import squared_distances


def _motion(rng, q):
    Q, _ = np.linalg.qr(rng.normal(size=(q, q)))
    return Q, rng.normal(size=q) * 3  # a rotation or a reflection, and a shift


@pytest.mark.parametrize("q", [1, 2, 3])
def test_given_roles_fix_the_gauge_exactly(q):
    rng = np.random.default_rng(10 + q)
    for _ in range(20):
        X = rng.normal(size=(7, q)) * 4
        got = own_gauge(X)
        assert got is not None
        gauge, free = got
        assert len(gauge) == q + 1
        Z = to_gauge(X, gauge)
        assert np.array_equal(Z[gauge[0]], np.zeros(q))
        for j, i in enumerate(gauge[1:], start=1):  # point j of the gauge: zero past axis j - 1
            assert np.all(Z[i, j:] == 0.0) and Z[i, j - 1] > 0
        assert np.array_equal(Z[~free], np.zeros(int((~free).sum())))  # the fixed coordinates
        assert np.allclose(squared_distances(Z), squared_distances(X), rtol=1e-12, atol=1e-10)
        # every rigid motion, reflections included, of X lands on the same coordinates
        R, t = _motion(rng, q)
        assert np.allclose(to_gauge(X @ R + t, gauge), Z, atol=1e-10)


@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_roles_to_gauge_picks_given_are_the_same_frame(q):
    rng = np.random.default_rng(20 + q)
    for _ in range(20):
        X = rng.normal(size=(6, q)) * 2
        assert np.array_equal(to_gauge(X, roles(X)), to_gauge(X))


def test_a_given_fourth_role_orients_z_in_3d():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(6, 3))
    a, b, c = roles(X)
    for d in (3, 4, 5):
        Z = to_gauge(X, (a, b, c, d))
        assert Z[d, 2] > 0
        assert np.allclose(np.abs(Z), np.abs(to_gauge(X)), atol=1e-12)  # z may be mirrored
