"""The compiled choice of a certificate's square system (locsolve.certify._certify) against
the numpy one (locsolve.certify.system._select_rows).

The kernel runs the numpy code's floating-point operations in the same order (every sum in
order, as cumsum's), so the chosen rows must agree exactly: over random Jacobians (full
rank, rank deficient, duplicated and zero rows, exact ties, NaN and inf entries, every
``forced``), the Jacobians of random gauge systems, and every call of the certificates of
the corpus solves and of the shared framework.  Every draw is seeded.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PROBLEMS, ROOT, kernel_harness, same
from locsolve import solve
from locsolve.certify import system
from locsolve.certify.system import System, _select_rows, own_gauge
from locsolve.io import load_problem
from locsolve.numerics import TINY, U

_certify, built, test_kernel_is_built = kernel_harness("locsolve.certify._certify", system)
needs_kernel = pytest.mark.usefixtures("built")


def compiled_rows(J, forced, k):
    out = np.empty(max(k, 0), dtype=np.int64)
    got = _certify.select_rows(np.ascontiguousarray(J, dtype=np.float64), int(forced), int(k),
                               TINY, out)
    return out.astype(np.intp) if got == k else None


def agree(J, forced, k):
    want = _select_rows(J, forced, k)
    got = compiled_rows(J, forced, k)
    if want is None:
        return got is None
    return got is not None and np.array_equal(got, want)


def random_jacobian(rng):
    m, kc = int(rng.integers(1, 40)), int(rng.integers(1, 25))
    J = rng.normal(0.0, 1.0, (m, kc)) * 10.0 ** rng.integers(-3, 4)
    kind = rng.integers(6)
    if kind == 1 and kc > 1:  # rank deficient
        r = int(rng.integers(1, kc))
        J = rng.normal(0.0, 1.0, (m, r)) @ rng.normal(0.0, 1.0, (r, kc))
    elif kind == 2:  # duplicated and zero rows
        J[rng.random(m) < 0.3] = 0.0
        if m > 2:
            J[1] = J[0]
    elif kind == 3:  # exact ties: small integers
        J = rng.integers(-2, 3, (m, kc)).astype(float)
    elif kind == 4:  # NaN and inf
        J[rng.random((m, kc)) < 0.05] = np.nan
        J[rng.random((m, kc)) < 0.05] = np.inf
    elif kind == 5:  # sparse, as a distance Jacobian
        J[rng.random((m, kc)) < 0.7] = 0.0
    forced = int(rng.integers(0, m + 1))
    k = int(rng.integers(0, min(m, kc) + 2))
    return J, forced, k


@needs_kernel
def test_random_jacobians_agree():
    rng = np.random.default_rng(20240611)
    with np.errstate(all="ignore"):
        for t in range(3000):
            J, forced, k = random_jacobian(rng)
            assert agree(J, forced, k), f"draw {t}: {J.shape}, forced {forced}, k {k}"


@needs_kernel
def test_gauge_systems_agree():
    """Jacobians of every pair of random configurations in their own gauge (2-D, 3-D)."""
    rng = np.random.default_rng(7)
    for t in range(300):
        q = int(rng.integers(2, 4))
        n = int(rng.integers(q + 1, 11))
        X = rng.normal(0.0, 1.0, (n, q))
        if rng.random() < 0.3:
            X = np.round(X * 2) / 2  # ties
        got = own_gauge(X)
        if got is None:
            continue
        _, free = got
        iu, ju = np.triu_indices(n, 1)
        pairs = np.stack([iu, ju], axis=1)
        J = System(free, pairs, np.zeros(len(pairs))).jacobian(X[free])
        k = int(free.sum())
        for forced in (0, k, len(pairs), int(rng.integers(0, len(pairs) + 1))):
            assert agree(J, forced, k), f"draw {t}: n {n}, q {q}, forced {forced}"


def certificate_calls(problems, monkeypatch):
    calls = []
    inner = system._select_rows

    def spy(J, forced, k):
        calls.append((J.copy(), forced, k))
        return inner(J, forced, k)

    monkeypatch.setattr(system, "compiled", None)
    monkeypatch.setattr(system, "_select_rows", spy)
    for p in problems:
        solve(p)
    monkeypatch.undo()
    return calls


@needs_kernel
def test_corpus_certificates_agree(monkeypatch):
    """Every choice of the certificates of the corpus and of the shared framework."""
    paths = sorted(PROBLEMS.glob("*.yaml")) + sorted((ROOT.parent / "shared" / "bench").glob("*.yaml"))
    calls = certificate_calls([load_problem(p) for p in paths], monkeypatch)
    assert len(calls) > 20
    for J, forced, k in calls:
        assert agree(J, forced, k)


# --- the Krawczyk operator (System.krawczyk against System._krawczyk) ------------------------

def compiled_krawczyk(system_, z, M, lo, hi):
    k = system_.k
    klo, khi = np.empty(k), np.empty(k)
    norm = _certify.krawczyk(*[np.ascontiguousarray(a, dtype=np.float64)
                               for a in (z, M, lo, hi, system_.rhs)],
                             system_._ai_c, system_._aj_c, U, TINY, klo, khi)
    return (klo, khi), norm


def krawczyk_agrees(system_, z, M, lo, hi):
    (wlo, whi), wnorm = system_._krawczyk(z, M, lo, hi)
    (glo, ghi), gnorm = compiled_krawczyk(system_, z, M, lo, hi)
    return same(glo, wlo) and same(ghi, whi) and same(gnorm, wnorm)


def random_square_system(rng):
    """A random configuration in its own gauge, k of its pairs chosen, and (z, M, lo, hi)
    around it: tight, loose, degenerate (lo == hi), with NaN and inf now and then."""
    q = int(rng.integers(1, 4))
    n = int(rng.integers(q + 1, 9))
    X = rng.normal(0.0, 1.0, (n, q)) * 10.0 ** rng.integers(-2, 3)
    if rng.random() < 0.3:
        X = np.round(X * 2) / 2
    if q == 1:
        free = np.ones((n, 1), dtype=bool)
        free[0] = False
    else:
        got = own_gauge(X)
        if got is None:
            return None
        free = got[1]
    k = int(free.sum())
    iu, ju = np.triu_indices(n, 1)
    pairs = np.stack([iu, ju], axis=1)
    pick = rng.choice(len(pairs), size=k, replace=len(pairs) < k)
    pairs = pairs[pick]
    d = X[pairs[:, 0]] - X[pairs[:, 1]]
    rhs = (d * d).sum(axis=1) * (1.0 + rng.normal(0.0, 1e-6, k))
    s = System(free, pairs, rhs)
    z = X[free] + rng.normal(0.0, 1e-9, k)
    J = s.jacobian(z)
    kind = rng.integers(5)
    M = np.linalg.pinv(J) if kind != 1 else rng.normal(0.0, 1.0, (k, k))
    rho = np.abs(rng.normal(0.0, 10.0 ** rng.integers(-12, 0), k))
    if kind == 2:
        rho[:] = 0.0
    lo, hi = z - rho, z + rho
    if kind == 3:
        M[rng.random((k, k)) < 0.05] = np.nan
        lo[rng.random(k) < 0.1] = -np.inf
    return s, z, M, lo, hi


@needs_kernel
def test_random_krawczyk_agree():
    rng = np.random.default_rng(20240612)
    tried = 0
    with np.errstate(all="ignore"):
        for t in range(2000):
            drawn = random_square_system(rng)
            if drawn is None:
                continue
            tried += 1
            assert krawczyk_agrees(*drawn), f"draw {t}"
    assert tried > 1000


@needs_kernel
def test_corpus_krawczyk_agree(monkeypatch):
    """Every Krawczyk image of the certificates of the corpus and of the shared framework."""
    calls = []
    inner = System._krawczyk

    def spy(self, z, M, lo, hi):
        calls.append((self, z.copy(), M.copy(), lo.copy(), hi.copy()))
        return inner(self, z, M, lo, hi)

    monkeypatch.setattr(system, "compiled", None)
    monkeypatch.setattr(System, "_krawczyk", spy)
    paths = sorted(PROBLEMS.glob("*.yaml")) + sorted((ROOT.parent / "shared" / "bench").glob("*.yaml"))
    for p in paths:
        solve(load_problem(p))
    monkeypatch.undo()
    assert len(calls) > 20
    with np.errstate(all="ignore"):
        for args in calls:
            assert krawczyk_agrees(*args)
