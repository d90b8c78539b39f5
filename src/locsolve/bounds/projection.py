"""Projection along an axis (a, b) and back-projection (Porta et al. 2016, Secs. 4.1 and 4.3).

Batched over boxes and over every axis of each box: ``project`` takes squared-distance boxes
``(B, m, m)`` and returns, for each of the ``A = m(m-1)/2`` axes, the box of the projections onto
the orthogonal complement, ``(B*A, m-1, m-1)``, where child point 0 is the merged pair a = b
and child points 1.. are the other points in their order.

Names, for a point i outside the axis (x = d_ai, y = d_bi, D = d_ab):
``t_i = (x^2 + D^2 - y^2) / (2 D)`` its coordinate on the axis (the paper's d-bar_{1,i}),
``h_i^2 = x^2 - t_i^2`` its squared distance to the axis (s-perp_{1,i}), and for two such points
``t_i - t_j = (s_ai - s_bi - s_aj + s_bj) / (2 D)`` and ``s'_ij = s_ij - (t_i - t_j)^2``.

Monotone mode evaluates t_i and h_i^2 exactly over the box: at its corners and on the sets
where a partial derivative vanishes (t = D, eq. 12 and 17; t = 0, eq. 16) — Proposition 1.
Interval mode (the ablation, ref. 21) uses plain interval arithmetic instead.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from locsolve.bounds.interval import fallback_hull, slack_sqrt_hull, square_iv, widen
from locsolve.numerics import ATOL, MIN_AXIS, OPERAND_REL, REL, SLACK, crossed


@cache
def axis_ends(m: int) -> tuple[np.ndarray, np.ndarray]:
    """The ends ``(a, b)`` (A,) of every axis of m points, a < b, in ``np.triu_indices`` order
    (read-only: shared by every caller): what a plan of many points needs without the
    (A, m-2) table of :func:`axes_of` (500 points: 124 750 x 498 indices, 0.5 GB, and 28 s
    and 1.5 GB of Python lists to build it)."""
    a, b = np.triu_indices(m, 1)
    a.flags.writeable = b.flags.writeable = False
    return a, b


def axis_count(m: int) -> int:
    """The number of axes of m points, C(m, 2)."""
    return m * (m - 1) // 2 if m >= 2 else 0


def others_of(m: int, a, b) -> np.ndarray:
    """(len(a), m-2) the points other than a < b of each axis, in order (the rows of
    :func:`axes_of`'s table for the axes asked only)."""
    a = np.asarray(a, dtype=np.intp).reshape(-1, 1)
    b = np.asarray(b, dtype=np.intp).reshape(-1, 1)
    j = np.arange(max(m - 2, 0), dtype=np.intp)[None, :]
    o = j + (j >= a)
    return o + (o >= b)


#: above this many points :func:`_axes` makes the rows of the selected axes only (not the
#: whole table of :func:`axes_of`, kept for every size asked)
TABLE_POINTS = 64


@cache
def axes_of(m: int):
    """All axes of m points: ``(a, b, others)`` with shapes (A,), (A,), (A, m-2)."""
    a, b = axis_ends(m)
    return a, b, others_of(m, a, b)


@dataclass
class Projected:
    """What back-projection needs to know about one batch of projections."""

    m: int
    sel: object  # which axes of axes_of(m) (None: all)
    valid: np.ndarray  # (B, A) axis long enough to project along
    D: tuple  # (B, A) axis length d_ab interval
    T: tuple  # (B, A, m-2) t_i interval
    delta: tuple  # (B, A, m-2, m-2) t_i - t_j interval
    empty: np.ndarray  # (B, A) the projection alone proved the box empty
    mode: str = "monotone"  # how back-projection evaluates eq. 22


def _axes(m, sel):
    if sel is not None and m > TABLE_POINTS:
        a, b = axis_ends(m)
        a, b = a[sel], b[sel]
        return a, b, others_of(m, a, b)
    a, b, others = axes_of(m)
    if sel is None:
        return a, b, others
    return a[sel], b[sel], others[sel]


def _gather(lo, hi, m, sel=None):
    a, b, others = _axes(m, sel)
    oi, oj = others[:, :, None], others[:, None, :]
    A = len(a)
    ai = (np.broadcast_to(a[:, None], others.shape), others)
    bi = (np.broadcast_to(b[:, None], others.shape), others)

    def g(x):
        return (x[:, a, b], x[:, ai[0], ai[1]], x[:, bi[0], bi[1]], x[:, oi, oj])

    return A, g(lo), g(hi)


def _div_pos(nlo, nhi, dlo, dhi):
    """[nlo, nhi] / [dlo, dhi] for 0 < dlo <= dhi."""
    lo = np.where(nlo >= 0, nlo / dhi, nlo / dlo)
    hi = np.where(nhi >= 0, nhi / dlo, nhi / dhi)
    return lo, hi


def _t_h_monotone(sx, sy, Dl, Dh):
    """Exact ranges of t and h^2 over x^2 in sx, y^2 in sy, D in [Dl, Dh] (Proposition 1)."""
    xl, xh = sx
    yl, yh = sy
    t_vals, h_vals = [], []
    for D in (Dl, Dh):
        for x2 in (xl, xh):
            for y2 in (yl, yh):
                t = (x2 + D * D - y2) / (2.0 * D)
                t_vals.append(t)
                h_vals.append(x2 - t * t)
    t_lo, t_hi = np.min(t_vals, axis=0), np.max(t_vals, axis=0)
    h_lo, h_hi = np.min(h_vals, axis=0), np.max(h_vals, axis=0)
    # t = D (P_iP_b orthogonal to the axis, eq. 12): there t = sqrt(x^2 - y^2) = D, h^2 = y^2
    c_lo = np.maximum(xl - yh, Dl * Dl)
    c_hi = np.minimum(xh - yl, Dh * Dh)
    on = c_lo <= c_hi
    t_lo = np.where(on, np.minimum(t_lo, np.sqrt(np.maximum(c_lo, 0.0))), t_lo)
    t_hi = np.where(on, np.maximum(t_hi, np.sqrt(np.maximum(c_hi, 0.0))), t_hi)
    # h^2 on t = D (eq. 17): h^2 = y^2 with y^2 = x^2 - D^2
    e_lo = np.maximum(yl, xl - Dh * Dh)
    e_hi = np.minimum(yh, xh - Dl * Dl)
    on = e_lo <= e_hi
    h_lo = np.where(on, np.minimum(h_lo, e_lo), h_lo)
    h_hi = np.where(on, np.maximum(h_hi, e_hi), h_hi)
    # h^2 on t = 0 (eq. 16): h^2 = x^2 with x^2 = y^2 - D^2
    f_lo = np.maximum(xl, yl - Dh * Dh)
    f_hi = np.minimum(xh, yh - Dl * Dl)
    on = f_lo <= f_hi
    h_lo = np.where(on, np.minimum(h_lo, f_lo), h_lo)
    h_hi = np.where(on, np.maximum(h_hi, f_hi), h_hi)
    return (t_lo, t_hi), (h_lo, h_hi)


def _t_h_interval(sx, sy, Dl, Dh):
    """Plain interval evaluation of eqs. 7 and 8 (overestimates: d_ab occurs twice)."""
    num_lo = sx[0] + Dl * Dl - sy[1]
    num_hi = sx[1] + Dh * Dh - sy[0]
    t_lo, t_hi = _div_pos(num_lo, num_hi, 2.0 * Dl, 2.0 * Dh)
    t2_lo, t2_hi = square_iv(t_lo, t_hi)
    return (t_lo, t_hi), (sx[0] - t2_hi, sx[1] - t2_lo)


def project(lo, hi, *, mode: str = "monotone", sel=None):
    """Project every box of the batch along each of its axes (or the axes ``sel`` indexes).

    Returns ``(child_lo, child_hi, info)`` with children of shape (B*A, m-1, m-1).
    """
    B, m, _ = lo.shape
    A, (sab_l, sai_l, sbi_l, sij_l), (sab_h, sai_h, sbi_h, sij_h) = _gather(lo, hi, m, sel)
    Dl = np.sqrt(np.maximum(sab_l, 0.0))
    Dh = np.sqrt(np.maximum(sab_h, 0.0))
    valid = Dl > MIN_AXIS
    Dl = np.maximum(Dl, MIN_AXIS)
    Dh = np.maximum(Dh, Dl)
    Dl3, Dh3 = Dl[..., None], Dh[..., None]
    kernel = _t_h_monotone if mode == "monotone" else _t_h_interval
    (t_lo, t_hi), (h_lo, h_hi) = kernel((sai_l, sai_h), (sbi_l, sbi_h), Dl3, Dh3)
    # rounding relative to the operands, not the result: h^2 = x^2 - t^2 cancels
    # t's error is that of its numerator over 2 d_ab; h^2 = x^2 - t^2 adds 2 |t| times it, which
    # grows as 1 / d_ab on short axes (exact data with close points was declared empty)
    mag = np.maximum(np.maximum(sai_h, sbi_h), Dh3 * Dh3)
    t_abs = np.maximum(np.abs(t_lo), np.abs(t_hi))
    t_lo, t_hi = widen(t_lo, t_hi, ATOL + OPERAND_REL * mag / Dl3)
    h_lo, h_hi = widen(h_lo, h_hi, ATOL + OPERAND_REL * mag * (1.0 + 4.0 * t_abs / Dl3))
    # where the configuration is realizable, |t| <= x and |t - D| <= y
    xh, yh = np.sqrt(np.maximum(sai_h, 0.0)), np.sqrt(np.maximum(sbi_h, 0.0))
    t_lo = np.maximum(t_lo, np.maximum(-xh, Dl3 - yh))
    t_hi = np.minimum(t_hi, np.minimum(xh, Dh3 + yh))
    h_lo = np.maximum(h_lo, 0.0)
    h_hi = np.minimum(h_hi, np.minimum(sai_h, sbi_h))
    empty = (crossed(t_lo, t_hi) | crossed(h_lo, h_hi)).any(axis=-1)
    h_hi = np.maximum(h_hi, h_lo)
    t_hi = np.maximum(t_hi, t_lo)

    # t_i - t_j for the other points
    dt_lo = t_lo[..., :, None] - t_hi[..., None, :]
    dt_hi = t_hi[..., :, None] - t_lo[..., None, :]
    if mode == "monotone":
        # each s occurs once in (s_ai - s_bi - s_aj + s_bj) / (2 d_ab): interval evaluation is exact
        n_lo = sai_l[..., :, None] - sbi_h[..., :, None] - sai_h[..., None, :] + sbi_l[..., None, :]
        n_hi = sai_h[..., :, None] - sbi_l[..., :, None] - sai_l[..., None, :] + sbi_h[..., None, :]
        q_lo, q_hi = _div_pos(n_lo, n_hi, 2.0 * Dl3[..., None], 2.0 * Dh3[..., None])
        # the numerator's four terms cancel: its rounding is that of the operands, over 2 d_ab
        pair_mag = np.maximum(mag[..., :, None], mag[..., None, :])
        q_lo, q_hi = widen(q_lo, q_hi, ATOL + 4.0 * OPERAND_REL * pair_mag / Dl3[..., None])
        dt_lo, dt_hi = np.maximum(dt_lo, q_lo), np.minimum(dt_hi, q_hi)
    d2_lo, d2_hi = square_iv(dt_lo, dt_hi)
    sp_lo, sp_hi = widen(sij_l - d2_hi, sij_h - d2_lo,
                         ATOL + OPERAND_REL * np.maximum(sij_h, d2_hi))
    empty |= (crossed(dt_lo, dt_hi) | crossed(0.0, sp_hi)).reshape(B, A, -1).any(axis=-1)
    sp_lo = np.maximum(sp_lo, 0.0)
    sp_hi = np.maximum(sp_hi, sp_lo)

    child_lo = np.zeros((B, A, m - 1, m - 1))
    child_hi = np.zeros((B, A, m - 1, m - 1))
    child_lo[..., 0, 1:] = h_lo
    child_lo[..., 1:, 0] = h_lo
    child_hi[..., 0, 1:] = h_hi
    child_hi[..., 1:, 0] = h_hi
    child_lo[..., 1:, 1:] = sp_lo
    child_hi[..., 1:, 1:] = sp_hi
    idx = np.arange(1, m - 1)
    child_lo[..., idx, idx] = 0.0
    child_hi[..., idx, idx] = 0.0
    info = Projected(m, sel, valid, (Dl, Dh), (t_lo, t_hi), (dt_lo, dt_hi), empty & valid, mode)
    return child_lo.reshape(B * A, m - 1, m - 1), child_hi.reshape(B * A, m - 1, m - 1), info


def _eq22(yl, yh, xl, xh, tl, th, Dl, Dh, mode="monotone"):
    """Ranges of s_ai = s_bi + 2 D t - D^2 and s_bi = s_ai - 2 D t + D^2 (eq. 22).

    Monotone in s and t (d/dt = +-2D, D > 0); in D the expression is a parabola with its
    vertex at D = t (eqs. 25, 26), so the extreme there is taken when t lies in [Dl, Dh].
    ``mode="interval"``: plain interval evaluation (D occurs twice), for the ablation.
    """
    if mode != "monotone":
        p_lo = 2.0 * np.minimum(Dl * tl, Dh * tl)  # 2 D t, D > 0
        p_hi = 2.0 * np.maximum(Dl * th, Dh * th)
        D2l, D2h = Dl * Dl, Dh * Dh
        x_lo, x_hi = yl + p_lo - D2h, yh + p_hi - D2l
        y_lo, y_hi = xl - p_hi + D2l, xh - p_lo + D2h
    else:
        Dc_hi = np.clip(th, Dl, Dh)
        x_lo = yl + np.minimum(2.0 * Dl * tl - Dl * Dl, 2.0 * Dh * tl - Dh * Dh)
        x_hi = yh + (2.0 * Dc_hi * th - Dc_hi * Dc_hi)
        y_lo = xl + (Dc_hi * Dc_hi - 2.0 * Dc_hi * th)
        y_hi = xh + np.maximum(Dl * Dl - 2.0 * Dl * tl, Dh * Dh - 2.0 * Dh * tl)
    # the terms may cancel: round outward relative to their size, not the result's
    mag = REL * (np.abs(xl) + np.abs(xh) + np.abs(yl) + np.abs(yh)
                 + 3.0 * Dh * (Dh + np.abs(tl) + np.abs(th))) + ATOL
    return (x_lo - mag, x_hi + mag), (y_lo - mag, y_hi + mag)


def backproject(lo, hi, info: Projected, child_lo, child_hi, child_empty):
    """Carry the reduced children back to their parents and intersect over the axes.

    ``lo, hi``: the parents (B, m, m); ``child_*``: (B*A, m-1, m-1) reduced children and
    ``child_empty`` (B*A,).  Returns ``(lo, hi, empty)`` for the parents.
    """
    B, m, _ = lo.shape
    a, b, others = _axes(m, info.sel)
    A = len(a)
    c_lo = child_lo.reshape(B, A, m - 1, m - 1)
    c_hi = child_hi.reshape(B, A, m - 1, m - 1)
    _, (_sab_l, sai_l, sbi_l, sij_l), (_sab_h, sai_h, sbi_h, sij_h) = _gather(lo, hi, m, info.sel)
    H_lo, H_hi = c_lo[..., 0, 1:], c_hi[..., 0, 1:]
    S_lo, S_hi = c_lo[..., 1:, 1:], c_hi[..., 1:, 1:]
    Dl, Dh = info.D
    t_lo, t_hi = info.T
    dt_lo, dt_hi = info.delta
    Dl3, Dh3 = Dl[..., None], Dh[..., None]

    # eq. 20: t_i = +-sqrt(s_ai - h_i^2) and t_i - d_ab = +-sqrt(s_bi - h_i^2)
    t_lo, t_hi, e1 = slack_sqrt_hull(t_lo, t_hi, sai_l - H_hi, sai_h - H_lo, SLACK)
    wb_lo = np.sqrt(np.maximum(sbi_l - H_hi, 0.0))
    wb_hi = np.sqrt(np.maximum(sbi_h - H_lo, 0.0))
    # loose versions for the emptiness decisions (see interval.fallback_hull)
    wbs_lo = np.sqrt(np.maximum(sbi_l - H_hi - SLACK, 0.0)) - SLACK
    wbs_hi = np.sqrt(np.maximum(sbi_h - H_lo + SLACK, 0.0)) + SLACK
    e2 = crossed(H_lo, sbi_h)
    t_lo, t_hi, e3 = fallback_hull(t_lo, t_hi,
                                   (Dl3 + wb_lo, Dh3 + wb_hi, Dl3 - wb_hi, Dh3 - wb_lo),
                                   (Dl3 + wbs_lo, Dh3 + wbs_hi, Dl3 - wbs_hi, Dh3 - wbs_lo))
    t_lo, t_hi = widen(t_lo, t_hi, ATOL)
    # |t_i - t_j| = sqrt(s_ij - s'_ij), then along the axis t_i = t_j + (t_i - t_j)
    dt_lo = np.maximum(dt_lo, t_lo[..., :, None] - t_hi[..., None, :])
    dt_hi = np.minimum(dt_hi, t_hi[..., :, None] - t_lo[..., None, :])
    dt_lo, dt_hi, e4 = slack_sqrt_hull(dt_lo, dt_hi, sij_l - S_hi, sij_h - S_lo, SLACK)
    dt_lo, dt_hi = widen(dt_lo, dt_hi, ATOL)
    t_lo = np.maximum(t_lo, (t_lo[..., None, :] + dt_lo).max(axis=-1))
    t_hi = np.minimum(t_hi, (t_hi[..., None, :] + dt_hi).min(axis=-1))
    t_lo, t_hi = widen(t_lo, t_hi, ATOL)
    e5 = crossed(t_lo, t_hi)
    t_hi = np.maximum(t_hi, t_lo)
    # the axis itself: d_ab = t_i -+ sqrt(s_bi - h_i^2) for every i
    if m > 2:
        D2_lo, D2_hi, e6 = fallback_hull(Dl3, Dh3,
                                         (t_lo + wb_lo, t_hi + wb_hi, t_lo - wb_hi, t_hi - wb_lo),
                                         (t_lo + wbs_lo, t_hi + wbs_hi, t_lo - wbs_hi,
                                          t_hi - wbs_lo))
        Dl = np.maximum(Dl, D2_lo.max(axis=-1))
        Dh = np.minimum(Dh, D2_hi.min(axis=-1))
        Dl3, Dh3 = Dl[..., None], Dh[..., None]
    else:
        e6 = np.zeros_like(e5)

    # back to squared distances (eqs. 21, 22)
    t2 = square_iv(t_lo, t_hi)
    u2 = square_iv(t_lo - Dh3, t_hi - Dl3)
    d2 = square_iv(dt_lo, dt_hi)
    ai_lo, ai_hi = widen(t2[0] + H_lo, t2[1] + H_hi, ATOL)
    bi_lo, bi_hi = widen(u2[0] + H_lo, u2[1] + H_hi, ATOL)
    ai_lo, ai_hi = np.maximum(ai_lo, sai_l), np.minimum(ai_hi, sai_h)
    bi_lo, bi_hi = np.maximum(bi_lo, sbi_l), np.minimum(bi_hi, sbi_h)
    # eq. 22 and its mirror: s_ai - s_bi = 2 d_ab t_i - s_ab, without h_i (t_i and h_i are
    # correlated: t^2 + h^2 alone overestimates when both are uncertain)
    for _ in range(2):
        (xl, xh), (yl, yh) = _eq22(bi_lo, bi_hi, ai_lo, ai_hi, t_lo, t_hi, Dl3, Dh3, info.mode)
        ai_lo, ai_hi = np.maximum(ai_lo, xl), np.minimum(ai_hi, xh)
        bi_lo, bi_hi = np.maximum(bi_lo, yl), np.minimum(bi_hi, yh)
    new = {
        "ab": widen(Dl * Dl, Dh * Dh, ATOL),
        "ai": (ai_lo, ai_hi),
        "bi": (bi_lo, bi_hi),
        "ij": widen(S_lo + d2[0], S_hi + d2[1], ATOL),
    }
    empty = child_empty.reshape(B, A) | (e1 | e2 | e3 | e5 | e6).any(axis=-1)
    empty |= e4.reshape(B, A, -1).any(axis=-1)
    empty |= crossed(Dl, Dh)

    return _into_parents(lo, hi, info, a, b, others, new, empty)


def _into_parents(lo, hi, info: Projected, a, b, others, new, empty):
    """The reduced ranges ``new`` ("ab", "ai", "bi", "ij") of each axis written into its copy
    of the parents (B, A, m, m), each copy intersected with them, and the copies intersected
    over the axes (each a necessary condition); an axis too short to project along tells
    nothing.  Returns ``(lo, hi, empty)`` for the parents."""
    B, m, _ = lo.shape
    A = len(a)
    out_lo = np.repeat(lo[:, None], A, axis=1)
    out_hi = np.repeat(hi[:, None], A, axis=1)
    rows = np.arange(A)
    oi, oj = others[:, :, None], others[:, None, :]
    aa = np.broadcast_to(a[:, None], others.shape)
    bb = np.broadcast_to(b[:, None], others.shape)
    r2 = np.broadcast_to(rows[:, None], others.shape)
    r3 = np.broadcast_to(rows[:, None, None], (A, m - 2, m - 2))
    for (x, y, r), key in (((a, b, rows), "ab"), ((aa, others, r2), "ai"),
                           ((bb, others, r2), "bi"), ((np.broadcast_to(oi, r3.shape),
                                                       np.broadcast_to(oj, r3.shape), r3), "ij")):
        nl, nh = new[key]
        cur_l, cur_h = out_lo[:, r, x, y], out_hi[:, r, x, y]
        out_lo[:, r, x, y] = np.maximum(cur_l, nl)
        out_hi[:, r, x, y] = np.minimum(cur_h, nh)
        out_lo[:, r, y, x] = out_lo[:, r, x, y]
        out_hi[:, r, y, x] = out_hi[:, r, x, y]
    empty |= crossed(out_lo, out_hi).reshape(B, A, -1).any(axis=-1)
    # an axis too short to project along, or an empty child of one, tells nothing
    use = info.valid
    out_lo = np.where(use[..., None, None], out_lo, lo[:, None])
    out_hi = np.where(use[..., None, None], out_hi, hi[:, None])
    empty = (empty | info.empty) & use
    res_lo = out_lo.max(axis=1)
    res_hi = out_hi.min(axis=1)
    empty = empty.any(axis=1) | crossed(res_lo, res_hi).reshape(B, -1).any(axis=-1)
    res_hi = np.maximum(res_hi, res_lo)
    return res_lo, res_hi, empty
