"""numerics.median: np.median bit for bit (seeded random arrays, odd and even sizes, ties,
infinities, NaN, empty)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from locsolve.numerics import median


@pytest.mark.parametrize("seed", range(4))
def test_median_is_numpys(seed):
    rng = np.random.default_rng(seed)
    for size in list(range(1, 12)) + [40, 41, 1000]:
        x = rng.lognormal(size=size) * 10.0 ** rng.integers(-8, 8)
        if size > 3:
            x[rng.integers(size)] = x[0]  # a tie
        if seed == 3 and size > 5:
            x[1] = np.inf
        got, want = median(x), float(np.median(x))
        assert got == want and isinstance(got, float)
    assert median(np.array([[3.0, 1.0], [2.0, 4.0]])) == float(np.median([[3.0, 1.0], [2.0, 4.0]]))
    assert np.isnan(median(np.array([1.0, np.nan, 2.0])))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert np.isnan(median(np.array([]))) and np.isnan(np.median(np.array([])))
