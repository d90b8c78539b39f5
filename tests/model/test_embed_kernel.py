"""The compiled normal equations of ``embed.refine`` (locsolve._embed) against the numpy
code: bit for bit over random coordinates, weights and targets (q 1..3, non-finite
residuals), random and singular systems, and every ``embed_box`` / ``refine`` call of the
prism2d and octahedral solves.  Every draw is seeded."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, kernel_harness, same
from locsolve import embed, solve
from locsolve.io import load_problem

_embed, built, test_kernel_is_built = kernel_harness("locsolve._embed", embed)
needs_kernel = pytest.mark.usefixtures("built")


def numpy_system(X, iu, ju, w, t):
    diff = X[iu] - X[ju]
    r = w * (np.einsum("ij,ij->i", diff, diff) - t)
    if not np.isfinite(r).all():
        return None
    H, b = embed.normal_equations(X.shape[0], X.shape[1], iu, ju, 2.0 * diff * w[:, None], r)
    return H, -b


def kernel_system(X, iu, ju, w, t):
    n, q = X.shape
    H, nb = np.empty((n * q, n * q)), np.empty(n * q)
    ok = _embed.normal(np.ascontiguousarray(X), iu.astype(np.int64), ju.astype(np.int64), w, t,
                       H, nb, embed.ORDER or 0)
    return (H, nb) if ok else None


def test_einsum_order_found():
    """The probe recognises how einsum sums three squares here (else 3-D runs numpy)."""
    assert embed.einsum_order() in (0, 1)


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
def test_normal_random(q):
    rng = np.random.default_rng(100 + q)
    for trial in range(300):
        n = int(rng.integers(2, 12))
        X = rng.normal(size=(n, q)) * 10.0 ** rng.integers(-3, 4, size=(n, q))
        if trial % 7 == 0:
            X = np.round(X)  # exact values and ties
        iu, ju = embed.upper_pairs(n)
        keep = rng.random(len(iu)) < 0.8 if trial % 3 == 0 else np.ones(len(iu), bool)
        iu, ju = iu[keep], ju[keep]
        w = rng.random(len(iu)) + 0.1
        t = rng.random(len(iu)) * 10.0
        if trial % 11 == 0 and len(t):
            t[int(rng.integers(len(t)))] = [np.nan, np.inf, -np.inf][trial % 3]
        want, got = numpy_system(X, iu, ju, w, t), kernel_system(X, iu, ju, w, t)
        assert (want is None) == (got is None)
        if want is not None:
            assert same(got[0], want[0]) and same(got[1], want[1])


@needs_kernel
def test_normal_checks():
    X = np.zeros((3, 2))
    iu, ju = (a.astype(np.int64) for a in embed.upper_pairs(3))
    w = t = np.ones(3)
    with pytest.raises(ValueError):
        _embed.normal(X, iu, ju, w, t, np.empty((5, 5)), np.empty(6), 0)
    with pytest.raises(ValueError):
        _embed.normal(X, iu + 3, ju, w, t, np.empty((6, 6)), np.empty(6), 0)
    with pytest.raises(TypeError):
        _embed.normal(X, iu.astype(np.int32), ju, w, t, np.empty((6, 6)), np.empty(6), 0)


def corpus_calls():
    """Every embed_box and refine call of the prism2d and octahedral solves."""
    calls = []
    original_box, original_refine = embed.embed_box, embed.refine

    def embed_box(*args, **kw):
        calls.append((original_box, args, kw))
        return original_box(*args, **kw)

    def refine(*args, **kw):
        calls.append((original_refine, args, kw))
        return original_refine(*args, **kw)

    mp = pytest.MonkeyPatch()
    import locsolve.bnp.finish as finish
    import locsolve.bnp.local as local
    import locsolve.certify.certificate as certificate
    try:
        mp.setattr(finish, "embed_box", embed_box)
        mp.setattr(certificate, "embed_box", embed_box)
        mp.setattr(local, "refine", refine)
        for name in ("prism2d", "octahedral"):
            solve(load_problem(ROOT / "problems" / f"{name}.yaml"))
    finally:
        mp.undo()
    return calls


def test_corpus_calls(monkeypatch):
    """The solves' calls give the same bits with the kernel and with numpy's code."""
    calls = corpus_calls()
    assert sum(f is embed.embed_box for f, _, _ in calls) >= 18
    got = [f(*args, **kw) for f, args, kw in calls]
    monkeypatch.setattr(embed, "compiled", None)
    want = [f(*args, **kw) for f, args, kw in calls]
    for g, w in zip(got, want):
        if isinstance(w, tuple):
            assert same(g[0], w[0]) and same(g[1], w[1])
        else:
            assert same(g, w)


def reference_cholesky(s, q):
    """cholesky_embed as it was written first (np.diag copy, np.argmax, np.outer)."""
    n = s.shape[0]
    G = embed.gram(s)
    X = np.zeros((n, q))
    smallest = np.inf
    for c in range(q):
        if G.size == 0:
            break
        d = np.diag(G).copy()
        p = int(np.argmax(d))
        smallest = min(smallest, float(d[p]))
        if d[p] <= 0.0:
            break
        col = G[:, p] / np.sqrt(d[p])
        X[1:, c] = col
        G = G - np.outer(col, col)
    return X, smallest


def test_cholesky_embed_random():
    """The lean cholesky_embed is bitwise its first form (embeddable, not embeddable, exact
    ties, NaN)."""
    rng = np.random.default_rng(23)
    for trial in range(500):
        n, q = int(rng.integers(1, 10)), int(rng.integers(1, 4))
        Y = rng.normal(size=(n, int(rng.integers(1, 5))))
        if trial % 4 == 0:
            Y = np.round(Y)
        d = Y[:, None, :] - Y[None, :, :]
        s = np.einsum("ijk,ijk->ij", d, d)
        if trial % 3 == 0:
            s = s + rng.normal(size=s.shape) * 0.5
        if trial % 29 == 0 and n > 1:
            s[0, 1] = s[1, 0] = np.nan
        X, low = embed.cholesky_embed(s, q)
        X0, low0 = reference_cholesky(s, q)
        assert same(X, X0) and same(low, low0)
