"""The compiled signed axis of ``bounds.newton.coordinate_box`` (locsolve._embed.signed_axis)
and its lean helpers (``_longest``, ``_others``) against the numpy code, bit for bit: random
ranges (ties, zeros, NaN, inf), random boxes, and every coordinate_box call of the prism2d and
octahedral solves.  coordinate_box is an enclosure the solver relies on: its outputs must be
exactly the numpy code's.  Every draw is seeded."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT, kernel_harness, same
from locsolve import solve
from locsolve.bounds import newton
from locsolve.bounds.interval import widen
from locsolve.bounds.projection import others_of
from locsolve.io import load_problem
from locsolve.numerics import ATOL, REL, SLACK

_embed, built, test_kernel_is_built = kernel_harness("locsolve._embed", newton)
needs_kernel = pytest.mark.usefixtures("built")


def numpy_axis(a_lo, a_hi, s_lo, s_hi, r):
    with np.errstate(all="ignore"):  # inf - inf of the non-finite draws
        return _numpy_axis(a_lo, a_hi, s_lo, s_hi, r)


def _numpy_axis(a_lo, a_hi, s_lo, s_hi, r):
    same_, opposite = newton.y_sides(a_lo, a_hi, a_lo[r], a_hi[r], s_lo, s_hi)
    same_[r], opposite[r] = True, False
    return widen(*newton.signed_y(a_lo, a_hi, same_, opposite), ATOL)


@needs_kernel
def test_signed_axis_random():
    rng = np.random.default_rng(31)
    for trial in range(2000):
        m = int(rng.integers(1, 10))
        a_lo = rng.random(m) * 10.0 ** int(rng.integers(-8, 3))
        a_hi = a_lo + rng.random(m) * [0.0, 1e-9, 1.0][trial % 3]
        s_lo = (rng.random(m) * 4.0) * a_hi.max() ** 2
        s_hi = s_lo + rng.random(m) * [0.0, 1e-9, 1.0][(trial // 3) % 3]
        if trial % 5 == 0:
            a_lo[rng.random(m) < 0.3] = 0.0
        if trial % 17 == 0:
            for x in (a_lo, a_hi, s_lo, s_hi):
                x[rng.random(m) < 0.2] = [np.nan, np.inf][trial % 2]
        if trial % 4 == 0:  # exactly on the side tests' edges
            s_hi = (a_lo - a_hi[0]) ** 2 - SLACK
        r = int(rng.integers(m))
        y_lo, y_hi = np.empty(m), np.empty(m)
        _embed.signed_axis(a_lo, a_hi, s_lo, s_hi, r, SLACK, REL, ATOL, y_lo, y_hi)
        w_lo, w_hi = numpy_axis(a_lo, a_hi, s_lo, s_hi, r)
        assert same(y_lo, w_lo) and same(y_hi, w_hi)


@needs_kernel
def test_signed_axis_checks():
    x = np.zeros(3)
    with pytest.raises(ValueError):
        _embed.signed_axis(x, x, x, x, 3, SLACK, REL, ATOL, np.empty(3), np.empty(3))
    with pytest.raises(ValueError):
        _embed.signed_axis(x, x, x, np.zeros(2), 0, SLACK, REL, ATOL, np.empty(3), np.empty(3))


def test_longest_and_others():
    rng = np.random.default_rng(5)
    for trial in range(2000):
        n = int(rng.integers(1, 9))
        lo = rng.normal(size=(n, n))
        if trial % 3 == 0:
            lo = np.round(lo)  # ties, zeros
        if trial % 5 == 0:
            lo = -np.abs(lo)  # no positive pair
        if trial % 7 == 0:
            lo[rng.random((n, n)) < 0.2] = np.nan
        a, b = np.unravel_index(int(np.argmax(np.triu(lo, 1))), lo.shape)
        assert newton._longest(lo) == (int(a), int(b))
        assert newton._longest(np.asfortranarray(lo)) == (int(a), int(b))
    for m in range(2, 9):
        for a in range(m):
            for b in range(a + 1, m):
                assert np.array_equal(newton._others(m, a, b), others_of(m, [a], [b])[0])


def same_box(got, want):
    if want is None:
        return got is None
    return (got is not None and all(same(g, w) for g, w in zip(got[:2], want[:2]))
            and np.array_equal(got[2], want[2]) and got[3] == want[3])


def random_boxes(rng, count):
    for trial in range(count):
        q = 2 + trial % 2
        n = int(rng.integers(q + 1, 9))
        X = rng.normal(size=(n, q))
        if trial % 4 == 0:
            X[:, -1] *= 1e-9  # nearly flat: the signs open
        d = X[:, None, :] - X[None, :, :]
        S = np.einsum("ijk,ijk->ij", d, d)
        w = rng.random((n, n)) * [0.0, 1e-6, 0.3][trial % 3]
        w = w + w.T
        yield np.maximum(S - w, 0.0), S + w, q


def test_coordinate_box_random(monkeypatch):
    rng = np.random.default_rng(9)
    boxes = list(random_boxes(rng, 600))
    got = [newton.coordinate_box(lo, hi, q) for lo, hi, q in boxes]
    monkeypatch.setattr(newton, "compiled", None)
    want = [newton.coordinate_box(lo, hi, q) for lo, hi, q in boxes]
    assert sum(w is not None for w in want) > 300
    assert all(same_box(g, w) for g, w in zip(got, want))


def test_coordinate_box_corpus(monkeypatch):
    """Every coordinate_box call of the prism2d and octahedral solves, kernel and numpy."""
    calls = []
    original = newton.coordinate_box

    def record(lo, hi, q):
        calls.append((lo.copy(), hi.copy(), q))
        return original(lo, hi, q)

    import locsolve.bnp.finish as finish
    import locsolve.certify.system as system
    with monkeypatch.context() as mp:
        for module in (newton, finish, system):
            mp.setattr(module, "coordinate_box", record)
        for name in ("prism2d", "octahedral"):
            solve(load_problem(ROOT / "problems" / f"{name}.yaml"))
    assert len(calls) >= 40
    got = [newton.coordinate_box(*c) for c in calls]
    monkeypatch.setattr(newton, "compiled", None)
    want = [newton.coordinate_box(*c) for c in calls]
    assert all(same_box(g, w) for g, w in zip(got, want))
