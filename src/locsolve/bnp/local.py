"""The local solution test (README: solution criterion).

A box of the search whose ranges are wider than their solution widths is still one solution
box when it holds a configuration X that meets every range of the box and the box lies within
``local_factor`` times the first-order width of the solution region at X, pair by pair.

Why: the reduction's fixpoint around one isolated solution of a sparse network (3-D above all)
is several times wider than the tolerance on near pairs, so bisection cut one solution into
hundreds of boxes.  The first-order width is the spread of each squared distance over the
linear image of the measured ranges: with R the rigidity matrix at X, pair p moves by
``c_p . dm`` for measurement changes dm, c_p = r_p R^+, so it spans sum_k |c_pk| w_k.  Two
distinct configurations (a flip) are both inside such a box only when they differ by less
than ``local_factor`` times that spread on every pair.  Accepting a box as a solution cuts
nothing away: it only stops bisecting it.
"""

from __future__ import annotations

import numpy as np

from locsolve.embed import cholesky_embed, pull, refine, squared_distances
from locsolve.graph import edges, required_rank, rigidity_matrix

#: X counts as infinitesimally rigid when the smallest of its ``required_rank`` singular values
#: is at least this fraction of the largest (below it the first-order widths are meaningless)
RANK_RTOL = 1e-8


def first_order_widths(X: np.ndarray, measured: np.ndarray, widths: np.ndarray
                       ) -> np.ndarray | None:
    """(n, n) first-order width of each squared distance at the configuration X (n, q) for
    measured ranges of (n, n) ``widths``: sum_k |c_pk| widths_k with c_p = r_p R^+ (R the
    rigidity matrix of the measured pairs at X, r_p the row pair p would have).  None when X is
    not infinitesimally rigid (a flex has no finite width)."""
    n, q = X.shape
    pairs = edges(measured)
    m = len(pairs)
    need = required_rank(n, q)
    if m < need:
        return None
    R = rigidity_matrix(X, pairs)  # half the gradients: the factor 2 cancels in r_p R^+
    U, s, Vt = np.linalg.svd(R, full_matrices=False)
    if s[need - 1] <= RANK_RTOL * s[0]:
        return None
    # R^+ on the rank-``need`` part (the trivial motions drop out), as (n, q, m)
    Rp = ((Vt[:need].T / s[:need]) @ U[:, :need].T).reshape(n, q, m)
    w = widths[pairs[:, 0], pairs[:, 1]]
    W = np.empty((n, n))
    for i in range(n):  # a row of pairs at a time: (n, q, m) in memory, not (n, n, q, m)
        C = np.einsum("jd,jdm->jm", X[i] - X, Rp[i][None] - Rp)
        W[i] = np.abs(C) @ w
    np.fill_diagonal(W, 0.0)
    return W


def feasible_point(lower: np.ndarray, upper: np.ndarray, q: int, measured: np.ndarray
                   ) -> np.ndarray | None:
    """A configuration whose squared distances are all inside the box ``[lower, upper]``, or
    None when none was found: the Cholesky embedding of the box's midpoint fitted to the
    midpoints of the measured pairs (Gauss-Newton; the other pairs' ranges are wide enough
    that this usually meets them too: 1 s at 200 points, where fitting every pair to its
    midpoint missed thousands of ranges), then pulled into the box where it still misses."""
    mid = 0.5 * (lower + upper)
    X, _ = cholesky_embed(mid, q)
    X = refine(X, mid, measured.astype(np.float64))
    iu = np.triu_indices(len(X), 1)

    def inside(X):
        s = squared_distances(X)[iu]
        return bool(((s >= lower[iu]) & (s <= upper[iu])).all())

    if inside(X):
        return X
    X = pull(X, lower, upper, margin=0.1)
    return X if inside(X) else None


def one_solution(lower: np.ndarray, upper: np.ndarray, *, q: int, measured: np.ndarray,
                 data_widths: np.ndarray, widths, factor: float) -> np.ndarray | None:
    """The configuration X by which the box ``[lower, upper]`` passes the local solution test
    (module docstring), or None when it does not: ``data_widths`` are the measured ranges'
    widths, ``widths`` the solution widths (one, or (n, n)), all in the same units.  Tried only
    on boxes within 2 ``factor`` of their widths (wider ones would rarely pass, and each try
    costs a fit and an SVD)."""
    n = len(lower)
    iu = np.triu_indices(n, 1)
    ext = (upper - lower)[iu]
    w = widths[iu] if isinstance(widths, np.ndarray) else widths
    if not (ext <= 2.0 * factor * w).all():
        return None
    X = feasible_point(lower, upper, q, measured)
    if X is None:
        return None
    W = first_order_widths(X, measured, data_widths)
    if W is None or not (ext <= np.maximum(w, factor * W[iu])).all():
        return None
    return X
