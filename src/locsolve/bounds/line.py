"""1-D range reduction with orientation signs (Porta et al. 2016, Algorithm 1).

On a line, d_ik is either |d_ij - d_jk| or d_ij + d_jk.  Each candidate is intersected with the
current range and the hull of what is left is kept (tighter than the triangle inequality, which
keeps everything in between).  At the pivot j where a face collapsed to a point, sigma = -1
(same side) keeps only |d_ij - d_jk| and sigma = +1 (opposite sides) only d_ij + d_jk.
"""

from __future__ import annotations

import numpy as np

from locsolve.bounds.interval import slack_hull, widen
from locsolve.numerics import ATOL


def reduce_line(lo, hi, signs=None, pivots=None):
    """Reduce a batch of 1-D boxes of squared distances ``(B, m, m)``.

    ``signs`` maps a pivot j (a point a face collapsed to) to two (B, m, m) masks
    ``(no_minus, no_plus)`` marking the apex pairs whose sign there excludes |d_ij - d_jk|
    (sigma = +1) or d_ij + d_jk (sigma = -1).  ``pivots``: (B, m) mask of the pivots each box
    uses (None: every point); a pivot with a sign in a box is used there too.  Any subset of
    pivots is sound.  Returns ``(lo, hi, empty)``.
    """
    B, m, _ = lo.shape
    dl = np.sqrt(np.maximum(lo, 0.0))
    dh = np.sqrt(np.maximum(hi, 0.0))
    empty = np.zeros(B, dtype=bool)
    for j in range(m):
        if pivots is not None:
            use = pivots[:, j].copy()
            if signs and j in signs:
                xm, xp = signs[j]
                use |= xm.reshape(B, -1).any(axis=-1) | xp.reshape(B, -1).any(axis=-1)
            if not use.any():
                continue
            idx = np.flatnonzero(use)
            sub = {j: (signs[j][0][idx], signs[j][1][idx])} if signs and j in signs else None
            nl, nh, e = _pivot(dl[idx], dh[idx], j, sub)
            empty[idx] |= e
            dl[idx], dh[idx] = nl, nh
            continue
        dl, dh, e = _pivot(dl, dh, j, signs)
        empty |= e
    out_lo, out_hi = widen(dl * dl, dh * dh, ATOL)
    return np.maximum(np.maximum(out_lo, 0.0), lo), np.minimum(out_hi, hi), empty


def _pivot(dl, dh, j, signs):
    """Algorithm 1 at pivot j for every pair of every box: ``(dl, dh, empty)``."""
    B = dl.shape[0]
    lij, hij = dl[:, :, j, None], dh[:, :, j, None]  # d_ij as column i
    ljk, hjk = dl[:, None, j, :], dh[:, None, j, :]  # d_jk as row k
    # |d_ij - d_jk| and d_ij + d_jk
    m_lo = np.maximum(np.maximum(lij - hjk, ljk - hij), 0.0)
    m_hi = np.maximum(hij - ljk, hjk - lij)
    p_lo, p_hi = lij + ljk, hij + hjk
    m_lo, m_hi = widen(m_lo, m_hi, ATOL)
    p_lo, p_hi = widen(p_lo, p_hi, ATOL)
    if signs and j in signs:
        # an excluded candidate becomes the empty interval [inf, -inf]
        xm, xp = signs[j]
        m_lo = np.where(xm, np.inf, m_lo)
        m_hi = np.where(xm, -np.inf, m_hi)
        p_lo = np.where(xp, np.inf, p_lo)
        p_hi = np.where(xp, -np.inf, p_hi)
    # the candidates are rounded outward, so intersecting with them as they are is sound;
    # the rounding slack only decides emptiness (exact data is never declared empty) and
    # serves where a candidate misses the range by less than it (degenerate data)
    nl, nh, e = slack_hull(dl, dh, m_lo, m_hi, p_lo, p_hi)
    empty = e.reshape(B, -1).any(axis=-1)
    dl, dh = np.maximum(dl, np.where(e, dl, nl)), np.minimum(dh, np.where(e, dh, nh))
    dh = np.maximum(dh, dl)
    return dl, dh, empty
