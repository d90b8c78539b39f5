"""Bound smoothing checks for an emptied range once per pass and replays the pass pivot by
pivot when one emptied: the result (bounds and the conflict, with its triangle) is bitwise that
of checking after every pivot."""

from __future__ import annotations

import numpy as np

from locsolve.bounds.smoothing import Conflict, _square, smooth
from locsolve.numerics import SLACK, crossed


def smooth_checking_every_pivot(lower, upper, max_passes=8):
    lo = np.sqrt(np.maximum(lower, 0.0))
    hi = np.sqrt(np.maximum(upper, 0.0))
    n = lo.shape[0]
    for _ in range(max_passes):
        before_lo, before_hi = lo.copy(), hi.copy()
        for j in range(n):
            hi = np.minimum(hi, hi[:, j, None] + hi[None, j, :])
            lo = np.maximum(lo, lo[:, j, None] - hi[None, j, :])
            lo = np.maximum(lo, lo[None, j, :] - hi[:, j, None])
            at = crossed(lo, hi, SLACK * (1.0 + hi))
            if at.any():
                i, k = map(int, np.argwhere(at)[0])
                return _square(lo, hi, lower, upper) + (
                    Conflict((min(i, k), max(i, k)), j, float(lo[i, k] ** 2),
                             float(hi[i, k] ** 2)),)
        if np.array_equal(lo, before_lo) and np.array_equal(hi, before_hi):
            break
    return _square(lo, hi, lower, upper) + (None,)


def test_smoothing_is_bitwise_the_per_pivot_check():
    rng = np.random.default_rng(13)
    conflicts = 0
    for t in range(60):
        n = int(rng.integers(3, 25))
        X = rng.random((n, 2))
        d = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
        w = np.triu(rng.random((n, n)) * [0.01, 0.3, 1.0][t % 3], 1)
        w = w + w.T
        lo, hi = np.maximum(d - w, 0) ** 2, (d + w) ** 2
        unknown = np.triu(rng.random((n, n)) < 0.5, 1)
        unknown = unknown | unknown.T
        hi, lo = np.where(unknown, 4.0, hi), np.where(unknown, 0.0, lo)
        if t % 4 == 3:  # one range far from the truth: usually emptied
            lo[0, 1] = lo[1, 0] = (d[0, 1] + 0.5) ** 2
            hi[0, 1] = hi[1, 0] = 1.01 * lo[0, 1]
        np.fill_diagonal(lo, 0.0)
        np.fill_diagonal(hi, 0.0)
        got, want = smooth(lo, hi), smooth_checking_every_pivot(lo, hi)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1]), t
        assert got[2] == want[2], t
        conflicts += want[2] is not None
    assert conflicts >= 5
