"""The vectorized bnp kernels against their plain-loop references (tests/reference.py)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from locsolve.bounds.line import reduce_line
from locsolve.bounds.projection import _t_h_interval, _t_h_monotone
from locsolve.bounds.smoothing import smooth
from reference import reduce_line_loop, smooth_loop, t_h_grid

SETTINGS = settings(derandomize=True, max_examples=60, deadline=None)


def random_box(seed, n, q, unknown=0.4, width=0.1):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (n, q))
    s = ((X[:, None] - X[None]) ** 2).sum(-1)
    w = width * rng.random((n, n)) * (1 + s)
    w = np.triu(w, 1) + np.triu(w, 1).T
    lo, hi = np.maximum(s - w * rng.random(), 0), s + w * rng.random()
    unk = np.triu(rng.random((n, n)) < unknown, 1)
    unk = unk | unk.T
    lo[unk], hi[unk] = 0.0, 16.0
    np.fill_diagonal(lo, 0)
    np.fill_diagonal(hi, 0)
    return X, s, np.triu(lo, 1) + np.triu(lo, 1).T, np.triu(hi, 1) + np.triu(hi, 1).T


@SETTINGS
@given(seed=st.integers(0, 10**6), n=st.integers(3, 7), q=st.integers(1, 3))
def test_smoothing_matches_loop_reference(seed, n, q):
    _, s, lo, hi = random_box(seed, n, q)
    got_lo, got_hi, conflict = smooth(lo, hi)
    ref_lo, ref_hi = smooth_loop(lo, hi)
    assert conflict is None
    np.testing.assert_allclose(got_lo, ref_lo, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(got_hi, ref_hi, rtol=1e-9, atol=1e-12)
    # smoothed bounds obey the triangle inequality (in distance)
    du = np.sqrt(got_hi)
    assert (du[:, None, :] <= du[:, :, None] + du[None, :, :] + 1e-9).all()
    # and still hold the truth
    assert (got_lo <= s + 1e-9).all() and (s <= got_hi + 1e-9).all()


@SETTINGS
@given(seed=st.integers(0, 10**6), n=st.integers(3, 7))
def test_line_reduction_matches_algorithm_1(seed, n):
    rng = np.random.default_rng(seed)
    X, s, lo, hi = random_box(seed, n, 1, unknown=0.3, width=0.05)
    signs = []
    no_minus = np.zeros((1, n, n), bool)
    no_plus = np.zeros((1, n, n), bool)
    j = int(rng.integers(n))
    for _ in range(int(rng.integers(0, 3))):
        i, k = rng.choice([x for x in range(n) if x != j], 2, replace=False)
        sigma = 1 if (X[i, 0] - X[j, 0]) * (X[k, 0] - X[j, 0]) < 0 else -1
        signs.append((j, int(i), int(k), sigma))
        mask = no_minus if sigma > 0 else no_plus
        mask[0, i, k] = mask[0, k, i] = True
    got_lo, got_hi, empty = reduce_line(lo[None], hi[None], {j: (no_minus, no_plus)})
    ref_lo, ref_hi, ref_empty = reduce_line_loop(lo, hi, signs)
    assert not empty[0] and not ref_empty
    np.testing.assert_allclose(got_lo[0], ref_lo, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(got_hi[0], ref_hi, rtol=1e-8, atol=1e-8)
    assert (got_lo[0] <= s + 1e-9).all() and (s <= got_hi[0] + 1e-9).all()


@SETTINGS
@given(x=st.floats(0.05, 3), y=st.floats(0.05, 3), D=st.floats(0.2, 3),
       wx=st.floats(0, 1), wy=st.floats(0, 1), wD=st.floats(0, 0.5))
def test_projection_ranges_are_exact(x, y, D, wx, wy, wD):
    """Monotone t and h^2 ranges contain every value on a dense grid (sound) and exceed the
    grid's range by no more than the grid resolution (exact, Proposition 1); plain interval
    arithmetic contains them too."""
    sx, sy, sD = (x, x + wx), (y, y + wy), (D, D + wD)
    arr = lambda v: np.array([v])  # noqa: E731
    (t_lo, t_hi), (h_lo, h_hi) = _t_h_monotone((arr(sx[0]), arr(sx[1])), (arr(sy[0]), arr(sy[1])),
                                               arr(np.sqrt(sD[0])), arr(np.sqrt(sD[1])))
    (gt_lo, gt_hi), (gh_lo, gh_hi) = t_h_grid(sx, sy, sD)
    eps = 1e-9
    assert t_lo[0] <= gt_lo + eps and gt_hi <= t_hi[0] + eps
    assert h_lo[0] <= gh_lo + eps and gh_hi <= h_hi[0] + eps
    # grid spacing bounds how far the grid can be inside the exact range
    slack = 0.05 * (1 + wx + wy + wD) * (1 + 1 / D) ** 2
    assert gt_lo - t_lo[0] <= slack and t_hi[0] - gt_hi <= slack
    assert gh_lo - h_lo[0] <= slack * (1 + x + wx) and h_hi[0] - gh_hi <= slack * (1 + x + wx)
    (it_lo, it_hi), (ih_lo, ih_hi) = _t_h_interval((arr(sx[0]), arr(sx[1])), (arr(sy[0]), arr(sy[1])),
                                                   arr(np.sqrt(sD[0])), arr(np.sqrt(sD[1])))
    assert it_lo[0] <= t_lo[0] + eps and t_hi[0] <= it_hi[0] + eps
    assert ih_lo[0] <= h_lo[0] + eps and h_hi[0] <= ih_hi[0] + eps


@SETTINGS
@given(seed=st.integers(0, 10**6), k=st.integers(1, 40), spread=st.sampled_from([0.5, 2.0, 8.0]))
def test_merge_of_touching_boxes_matches_pairwise_reference(seed, k, spread):
    from locsolve.bnp.box import Box
    from locsolve.bnp.finish import touching_groups
    from reference import merge_loop

    rng = np.random.default_rng(seed)
    c = rng.random((k, 3, 3)) * spread
    w = rng.random((k, 3, 3)) * 0.4
    boxes = [(c[a], c[a] + w[a]) for a in range(k)]
    labels = touching_groups([Box(lo, hi) for lo, hi in boxes], 1e-9)
    assert sorted(np.bincount(labels).tolist()) == merge_loop(boxes, 1e-9)
    # labels are numbered in order of first appearance
    assert [int(x) for x in dict.fromkeys(labels.tolist())] == list(range(labels.max() + 1))
