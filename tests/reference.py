"""Plain-loop reference versions of the vectorized bnp kernels (slow, obviously correct)."""

from __future__ import annotations

import math

import numpy as np

# The kernels' rounding constants, imported in this one place (a move to a numerics module is a
# one-line change here).
from locsolve.bounds.interval import REL
from locsolve.bounds.projection import ATOL, MIN_AXIS, OPERAND_REL, SLACK

#: the margin with which projection.py compares bounds for emptiness (a literal there)
GAP = 1e-9


def smooth_loop(lower, upper):
    """Triangle bound smoothing, scalar Floyd-Warshall in distance space, to a fixpoint."""
    n = len(lower)
    lo = [[math.sqrt(max(lower[i][k], 0.0)) for k in range(n)] for i in range(n)]
    hi = [[math.sqrt(max(upper[i][k], 0.0)) for k in range(n)] for i in range(n)]
    changed = True
    while changed:
        changed = False
        for j in range(n):
            for i in range(n):
                for k in range(n):
                    u = hi[i][j] + hi[j][k]
                    if u < hi[i][k]:
                        hi[i][k], changed = u, True
                    lw = max(lo[i][j] - hi[j][k], lo[j][k] - hi[i][j])
                    if lw > lo[i][k]:
                        lo[i][k], changed = lw, True
    return np.array(lo) ** 2, np.array(hi) ** 2


def path_tolerances_loop(lower, upper, measured, tolerance, factor):
    """bnp.prepare.path_tolerances with plain loops: the shortest paths of distance widths are
    :func:`smooth_loop`'s upper bounds of a box whose measured pairs are as long as their
    widths (and the others unbounded); then the rule, pair by pair."""
    n = len(lower)
    width2 = [[0.0 if i == k else ((math.sqrt(upper[i][k]) - math.sqrt(lower[i][k])) ** 2
                                   if measured[i][k] else math.inf) for k in range(n)]
              for i in range(n)]
    _, path2 = smooth_loop(np.zeros((n, n)), width2)
    out = np.full((n, n), tolerance)
    for i in range(n):
        for k in range(n):
            near = measured[i][k] or any(measured[i][j] and measured[j][k] for j in range(n))
            if i != k and not near and math.isfinite(path2[i][k]):
                path = math.sqrt(path2[i][k])
                out[i, k] = max(tolerance, factor * 2.0 * math.sqrt(upper[i][k]) * path)
    return out


def reduce_line_loop(lower, upper, signs=()):
    """Algorithm 1 of paper 000 as printed (scalar), in distance space.

    ``signs``: (pivot j, i, k, sigma) tuples.
    """
    n = len(lower)
    lo = [[math.sqrt(max(lower[i][k], 0.0)) for k in range(n)] for i in range(n)]
    hi = [[math.sqrt(max(upper[i][k], 0.0)) for k in range(n)] for i in range(n)]
    sigma = {}
    for j, i, k, s in signs:
        sigma[(j, i, k)] = sigma[(j, k, i)] = s
    empty = False
    for j in range(n):
        for i in range(n):
            for k in range(n):
                if i == k:
                    continue
                s = sigma.get((j, i, k), 0)
                cands = []
                if s <= 0:  # |d_ij - d_jk|
                    a = max(lo[i][j] - hi[j][k], lo[j][k] - hi[i][j], 0.0)
                    b = max(hi[i][j] - lo[j][k], hi[j][k] - lo[i][j])
                    cands.append((a, b))
                if s >= 0:  # d_ij + d_jk
                    cands.append((lo[i][j] + lo[j][k], hi[i][j] + hi[j][k]))
                kept = []
                for a, b in cands:
                    a, b = max(a - 1e-9, lo[i][k]), min(b + 1e-9, hi[i][k])
                    if a <= b:
                        kept.append((a, b))
                if not kept:
                    empty = True
                    continue
                lo[i][k] = min(a for a, _ in kept)
                hi[i][k] = max(b for _, b in kept)
    return np.array(lo) ** 2, np.array(hi) ** 2, empty


def t_h_grid(sx, sy, sD, steps=25):
    """Ranges of t = (x^2 + D^2 - y^2) / (2D) and h^2 = x^2 - t^2 on a dense grid of the box
    (an inner approximation of the exact ranges: every grid value is attained)."""
    t_lo = h_lo = math.inf
    t_hi = h_hi = -math.inf
    for x2 in np.linspace(sx[0], sx[1], steps):
        for y2 in np.linspace(sy[0], sy[1], steps):
            for D in np.linspace(math.sqrt(sD[0]), math.sqrt(sD[1]), steps):
                t = (x2 + D * D - y2) / (2 * D)
                h = x2 - t * t
                t_lo, t_hi = min(t_lo, t), max(t_hi, t)
                h_lo, h_hi = min(h_lo, h), max(h_hi, h)
    return (t_lo, t_hi), (h_lo, h_hi)


def merge_loop(boxes, slack):
    """Group sizes of touching boxes, by comparing every pair (union-find)."""
    from collections import Counter

    k = len(boxes)
    parent = list(range(k))

    def find(x):
        while parent[x] != x:
            x = parent[x]
        return x

    for a in range(k):
        for b in range(a + 1, k):
            if np.all(boxes[a][0] <= boxes[b][1] + slack) and np.all(boxes[b][0] <= boxes[a][1] + slack):
                parent[find(a)] = find(b)
    return sorted(Counter(find(a) for a in range(k)).values())


# --- projection along an axis and back-projection (paper 000, Secs. 4.1 and 4.3) -------------
#
# Scalar versions of locsolve.bounds.projection.project / backproject: one box, one axis
# (a, b), one point i or one pair (i, j) at a time, written from the paper's equations (7-26,
# with eq. 20 read as in the method notes) rather than from the batched code.  They round
# outward exactly as the kernels do, with the kernels' own constants (imported above).
#
# Names, for a point i outside the axis: x^2 = s_ai, y^2 = s_bi, D = d_ab (all intervals),
# t_i = (x^2 + D^2 - y^2) / (2 D) (eq. 7), h_i^2 = x^2 - t_i^2 (eq. 8).


def _widen(lo, hi, atol=0.0):
    """[lo, hi] widened outward by REL relative plus ``atol`` (interval.widen)."""
    return lo - (REL * abs(lo) + atol), hi + (REL * abs(hi) + atol)


def _square(lo, hi):
    """Exact range of x^2 for x in [lo, hi]."""
    if lo <= 0.0 <= hi:
        return 0.0, max(lo * lo, hi * hi)
    return min(lo * lo, hi * hi), max(lo * lo, hi * hi)


def _cap(lo, hi, candidates):
    """HULL of [lo, hi] intersected with each candidate, HULL(x, empty) = x: (lo, hi, empty)."""
    parts = [(max(lo, c_lo), min(hi, c_hi)) for c_lo, c_hi in candidates]
    parts = [(p, q) for p, q in parts if p <= q]
    if not parts:
        return lo, hi, True
    return min(p for p, _ in parts), max(q for _, q in parts), False


def _cap_with_fallback(lo, hi, exact, loose):
    """:func:`_cap` with the exact candidates; where all of them miss, with the loose ones
    (the same widened by the rounding slack); empty only when the loose ones miss too."""
    out = _cap(lo, hi, exact)
    return out if not out[2] else _cap(lo, hi, loose)


def _abs_is_sqrt(lo, hi, r_lo, r_hi):
    """[lo, hi] intersected with +-sqrt([r_lo, r_hi]) (the value's absolute value is the
    square root of r), hull of the two parts; rounding slack as in :func:`_cap_with_fallback`,
    also in the square root's argument.  Returns (lo, hi, empty)."""
    w_lo, w_hi = math.sqrt(max(r_lo, 0.0)), math.sqrt(max(r_hi, 0.0))
    exact = [] if r_hi < 0.0 else [(w_lo, w_hi), (-w_hi, -w_lo)]
    ws_lo = math.sqrt(max(r_lo - SLACK, 0.0)) - SLACK
    ws_hi = math.sqrt(max(r_hi + SLACK, 0.0)) + SLACK
    lo, hi, empty = _cap_with_fallback(lo, hi, exact, [(ws_lo, ws_hi), (-ws_hi, -ws_lo)])
    return lo, hi, empty or r_hi < -SLACK


def _t(x2, y2, D):
    """Eq. 7: the coordinate on the axis of a point at squared distances x2, y2 from a, b."""
    return (x2 + D * D - y2) / (2.0 * D)


def t_h_monotone_loop(x2, y2, D):
    """Exact ranges of t (eq. 7) and h^2 (eq. 8) over the box x2 x y2 x D (Sec. 4.1).

    t: dt/dx^2 > 0 and dt/dy^2 < 0 (eqs. 9, 10) fix those two at the ends; in D, eq. 11 vanishes
    at t = D, where t = sqrt(x^2 - y^2) (eq. 12); there t has its minimum over D (t(D) =
    (c + D^2) / (2D) with c = x^2 - y^2 is convex), so only the minimum needs eq. 12.
    h^2: its partial derivatives (eqs. 13-15) vanish only where t = 0 or t = D, so the extremes
    are at the 8 corners or on those sets, where h^2 = y^2 - D^2 = x^2 (eq. 16) and
    h^2 = x^2 - D^2 = y^2 (eq. 17), each over its range on the set.
    """
    (xl, xh), (yl, yh), (Dl, Dh) = x2, y2, D
    t_hi = max(_t(xh, yl, Dl), _t(xh, yl, Dh))
    t_lo = min(_t(xl, yh, Dl), _t(xl, yh, Dh))
    c = xl - yh  # the smallest x^2 - y^2: where eq. 12's minimum over D can be
    if Dl * Dl <= c <= Dh * Dh:
        t_lo = min(t_lo, math.sqrt(c))
    corners = [x - _t(x, y, d) ** 2 for x in (xl, xh) for y in (yl, yh) for d in (Dl, Dh)]
    h_lo, h_hi = min(corners), max(corners)
    # eq. 17 (t = D): h^2 = x^2 - D^2, which must equal y^2
    e_lo, e_hi = max(yl, xl - Dh * Dh), min(yh, xh - Dl * Dl)
    if e_lo <= e_hi:
        h_lo, h_hi = min(h_lo, e_lo), max(h_hi, e_hi)
    # eq. 16 (t = 0): h^2 = x^2, with x^2 = y^2 - D^2
    f_lo, f_hi = max(xl, yl - Dh * Dh), min(xh, yh - Dl * Dl)
    if f_lo <= f_hi:
        h_lo, h_hi = min(h_lo, f_lo), max(h_hi, f_hi)
    return (t_lo, t_hi), (h_lo, h_hi)


def t_h_interval_loop(x2, y2, D):
    """Plain interval arithmetic on eqs. 7 and 8 (the ablation): D occurs twice."""
    (xl, xh), (yl, yh), (Dl, Dh) = x2, y2, D
    num = (xl + Dl * Dl - yh, xh + Dh * Dh - yl)
    q = [n / (2.0 * d) for n in num for d in (Dl, Dh)]
    t_lo, t_hi = min(q), max(q)
    t2_lo, t2_hi = _square(t_lo, t_hi)
    return (t_lo, t_hi), (xl - t2_hi, xh - t2_lo)


def axes_loop(m):
    """The axes (a, b), a < b, in the kernels' order, each with the other points in order."""
    return [((a, b), [i for i in range(m) if i not in (a, b)])
            for a in range(m) for b in range(a + 1, m)]


def project_loop(lo, hi, mode="monotone", sel=None):
    """Projection of each box ``(B, m, m)`` along each axis (or the axes ``sel`` indexes).

    Returns ``(child_lo, child_hi, info)``: children (B*A, m-1, m-1), child point 0 the merged
    a = b and 1.. the other points; ``info`` a :class:`locsolve.bounds.projection.Projected`.
    """
    from locsolve.bounds.projection import Projected

    B, m, _ = lo.shape
    axes = axes_loop(m)
    if sel is not None:
        axes = [axes[k] for k in sel]
    A, k = len(axes), m - 2
    child_lo, child_hi = np.zeros((B, A, m - 1, m - 1)), np.zeros((B, A, m - 1, m - 1))
    valid, empty = np.zeros((B, A), bool), np.zeros((B, A), bool)
    D_lo, D_hi = np.zeros((B, A)), np.zeros((B, A))
    T_lo, T_hi = np.zeros((B, A, k)), np.zeros((B, A, k))
    dT_lo, dT_hi = np.zeros((B, A, k, k)), np.zeros((B, A, k, k))
    th = t_h_monotone_loop if mode == "monotone" else t_h_interval_loop
    for box in range(B):
        L, U = lo[box].tolist(), hi[box].tolist()
        for ax, ((a, b), others) in enumerate(axes):
            Dl, Dh = math.sqrt(max(L[a][b], 0.0)), math.sqrt(max(U[a][b], 0.0))
            valid[box, ax] = Dl > MIN_AXIS  # a shorter axis makes t unbounded
            Dl = max(Dl, MIN_AXIS)
            Dh = max(Dh, Dl)
            bad = False
            t, h, mags = [], [], []
            for i in others:
                x2, y2 = (L[a][i], U[a][i]), (L[b][i], U[b][i])
                (t_lo, t_hi), (h_lo, h_hi) = th(x2, y2, (Dl, Dh))
                # outward rounding relative to the operands (x^2 - t^2 cancels)
                # (h^2 = x^2 - t^2 also carries 2 |t| times t's error, which grows as 1 / D)
                mag = max(x2[1], y2[1], Dh * Dh)
                t_abs = max(abs(t_lo), abs(t_hi))
                t_lo, t_hi = _widen(t_lo, t_hi, ATOL + OPERAND_REL * mag / Dl)
                h_lo, h_hi = _widen(h_lo, h_hi, ATOL + OPERAND_REL * mag * (1.0 + 4.0 * t_abs / Dl))
                mags.append(mag)
                # a realizable point: |t| <= x, |t - D| <= y, 0 <= h^2 <= min(x^2, y^2)
                x, y = math.sqrt(max(x2[1], 0.0)), math.sqrt(max(y2[1], 0.0))
                t_lo, t_hi = max(t_lo, -x, Dl - y), min(t_hi, x, Dh + y)
                h_lo, h_hi = max(h_lo, 0.0), min(h_hi, x2[1], y2[1])
                bad |= t_lo > t_hi + GAP or h_lo > h_hi + GAP
                t.append((t_lo, max(t_hi, t_lo)))
                h.append((h_lo, max(h_hi, h_lo)))
            for p, i in enumerate(others):
                for r, j in enumerate(others):
                    # t_i - t_j, and s'_ij = s_ij - (t_i - t_j)^2
                    d_lo, d_hi = t[p][0] - t[r][1], t[p][1] - t[r][0]
                    if mode == "monotone":
                        # (s_ai - s_bi - s_aj + s_bj) / (2 D): each variable once, so exact
                        n_lo = L[a][i] - U[b][i] - U[a][j] + L[b][j]
                        n_hi = U[a][i] - L[b][i] - L[a][j] + U[b][j]
                        q = [n / (2.0 * d) for n in (n_lo, n_hi) for d in (Dl, Dh)]
                        # the four terms cancel: rounding of the operands, over 2 D
                        q_lo, q_hi = _widen(min(q), max(q),
                                            ATOL + 4.0 * OPERAND_REL * max(mags[p], mags[r]) / Dl)
                        d_lo, d_hi = max(d_lo, q_lo), min(d_hi, q_hi)
                    d2_lo, d2_hi = _square(d_lo, d_hi)
                    s_lo, s_hi = _widen(L[i][j] - d2_hi, U[i][j] - d2_lo,
                                        ATOL + OPERAND_REL * max(U[i][j], d2_hi))
                    bad |= d_lo > d_hi + GAP or s_hi < -GAP
                    s_lo = max(s_lo, 0.0)
                    dT_lo[box, ax, p, r], dT_hi[box, ax, p, r] = d_lo, d_hi
                    if p != r:
                        child_lo[box, ax, p + 1, r + 1] = s_lo
                        child_hi[box, ax, p + 1, r + 1] = max(s_hi, s_lo)
            for p in range(k):
                child_lo[box, ax, 0, p + 1] = child_lo[box, ax, p + 1, 0] = h[p][0]
                child_hi[box, ax, 0, p + 1] = child_hi[box, ax, p + 1, 0] = h[p][1]
                T_lo[box, ax, p], T_hi[box, ax, p] = t[p]
            D_lo[box, ax], D_hi[box, ax] = Dl, Dh
            empty[box, ax] = bad and valid[box, ax]
    info = Projected(m, sel, valid, (D_lo, D_hi), (T_lo, T_hi), (dT_lo, dT_hi), empty, mode)
    return child_lo.reshape(B * A, m - 1, m - 1), child_hi.reshape(B * A, m - 1, m - 1), info


def eq22_loop(s_bi, s_ai, t, D, mode="monotone"):
    """Eq. 22 for the range of s_ai = s_bi + 2 D t - D^2, and its mirror for
    s_bi = s_ai - 2 D t + D^2, over s in its range, t in t and D in D.

    Monotone: f(D, t) = 2 D t - D^2 grows with t (eq. 24, D > 0); in D it is a parabola with its
    vertex at D = t (eqs. 25, 26), so its maximum is at D = t clipped to D and its minimum at an
    end.  Interval: 2 D t and D^2 as separate interval terms.  Both rounded outward by REL of
    the terms' size (they cancel) plus ATOL.
    """
    (yl, yh), (xl, xh), (tl, th), (Dl, Dh) = s_bi, s_ai, t, D
    if mode == "monotone":
        f = lambda d, tt: 2.0 * d * tt - d * d  # noqa: E731
        Dc = min(max(th, Dl), Dh)
        f_lo, f_hi = min(f(Dl, tl), f(Dh, tl)), f(Dc, th)
        x_rng, y_rng = (yl + f_lo, yh + f_hi), (xl - f_hi, xh - f_lo)
    else:
        p = [d * tt for d in (Dl, Dh) for tt in (tl, th)]
        p_lo, p_hi = 2.0 * min(p), 2.0 * max(p)
        x_rng = (yl + p_lo - Dh * Dh, yh + p_hi - Dl * Dl)
        y_rng = (xl - p_hi + Dl * Dl, xh - p_lo + Dh * Dh)
    mag = REL * (abs(xl) + abs(xh) + abs(yl) + abs(yh) + 3.0 * Dh * (Dh + abs(tl) + abs(th))) + ATOL
    return (x_rng[0] - mag, x_rng[1] + mag), (y_rng[0] - mag, y_rng[1] + mag)


def backproject_loop(lo, hi, info, child_lo, child_hi, child_empty):
    """Back-projection of reduced children to their parents, intersected over the axes.

    ``lo, hi`` (B, m, m) the parents, ``info`` what :func:`project_loop` (or the kernel)
    returned for them, ``child_*`` (B*A, m-1, m-1) the reduced children, ``child_empty`` (B*A,).
    Returns ``(lo, hi, empty)``; the bounds of an empty box are not meaningful.
    """
    B, m, _ = lo.shape
    axes = axes_loop(m)
    if info.sel is not None:
        axes = [axes[k] for k in info.sel]
    A = len(axes)
    res_lo, res_hi = lo.copy(), hi.copy()
    res_empty = np.zeros(B, bool)
    for box in range(B):
        for ax, ((a, b), others) in enumerate(axes):
            if not info.valid[box, ax]:
                continue  # an axis too short to project along tells nothing
            c = box * A + ax
            L, U = lo[box].tolist(), hi[box].tolist()
            CL, CU = child_lo[c].tolist(), child_hi[c].tolist()
            Dl, Dh = float(info.D[0][box, ax]), float(info.D[1][box, ax])
            bad = bool(child_empty[c]) or bool(info.empty[box, ax])
            H = [(CL[0][p + 1], CU[0][p + 1]) for p in range(len(others))]
            t, wb = [], []
            for p, i in enumerate(others):
                t_lo, t_hi = float(info.T[0][box, ax, p]), float(info.T[1][box, ax, p])
                # eq. 20 (method notes): t_i in HULL(+-sqrt(s_ai - h_i^2)) and
                # t_i - D in HULL(+-sqrt(s_bi - h_i^2))
                t_lo, t_hi, e = _abs_is_sqrt(t_lo, t_hi, L[a][i] - H[p][1], U[a][i] - H[p][0])
                bad |= e
                w = (math.sqrt(max(L[b][i] - H[p][1], 0.0)), math.sqrt(max(U[b][i] - H[p][0], 0.0)))
                ws = (math.sqrt(max(L[b][i] - H[p][1] - SLACK, 0.0)) - SLACK,
                      math.sqrt(max(U[b][i] - H[p][0] + SLACK, 0.0)) + SLACK)
                bad |= U[b][i] - H[p][0] < -SLACK
                t_lo, t_hi, e = _cap_with_fallback(
                    t_lo, t_hi, [(Dl + w[0], Dh + w[1]), (Dl - w[1], Dh - w[0])],
                    [(Dl + ws[0], Dh + ws[1]), (Dl - ws[1], Dh - ws[0])])
                bad |= e
                t.append(_widen(t_lo, t_hi, ATOL))
                wb.append((w, ws))
            k = len(others)
            dt = [[None] * k for _ in range(k)]
            for p, i in enumerate(others):
                for r, j in enumerate(others):
                    # |t_i - t_j| = sqrt(s_ij - s'_ij)
                    d_lo = max(float(info.delta[0][box, ax, p, r]), t[p][0] - t[r][1])
                    d_hi = min(float(info.delta[1][box, ax, p, r]), t[p][1] - t[r][0])
                    d_lo, d_hi, e = _abs_is_sqrt(d_lo, d_hi, L[i][j] - CU[p + 1][r + 1],
                                                 U[i][j] - CL[p + 1][r + 1])
                    bad |= e
                    dt[p][r] = _widen(d_lo, d_hi, ATOL)
            # along the axis: t_i = t_j + (t_i - t_j), for every j (from the t of before)
            new_t = []
            for p in range(k):
                t_lo = max([t[p][0]] + [t[r][0] + dt[p][r][0] for r in range(k)])
                t_hi = min([t[p][1]] + [t[r][1] + dt[p][r][1] for r in range(k)])
                t_lo, t_hi = _widen(t_lo, t_hi, ATOL)
                bad |= t_lo > t_hi + GAP
                new_t.append((t_lo, max(t_hi, t_lo)))
            t = new_t
            # the axis itself: D = t_i -+ sqrt(s_bi - h_i^2), for every i
            D_lo, D_hi = Dl, Dh
            for p in range(k):
                (w, ws), (tl, th) = wb[p], t[p]
                d_lo, d_hi, e = _cap_with_fallback(
                    Dl, Dh, [(tl + w[0], th + w[1]), (tl - w[1], th - w[0])],
                    [(tl + ws[0], th + ws[1]), (tl - ws[1], th - ws[0])])
                bad |= e
                D_lo, D_hi = max(D_lo, d_lo), min(D_hi, d_hi)
            Dl, Dh = D_lo, D_hi
            bad |= Dl > Dh + GAP
            # back to squared distances: eqs. 21 (and its mirror for b), 22 (and its mirror)
            new = {(a, b): _widen(Dl * Dl, Dh * Dh, ATOL)}
            for p, i in enumerate(others):
                t2, u2 = _square(*t[p]), _square(t[p][0] - Dh, t[p][1] - Dl)
                ai = _widen(t2[0] + H[p][0], t2[1] + H[p][1], ATOL)
                bi = _widen(u2[0] + H[p][0], u2[1] + H[p][1], ATOL)
                ai = (max(ai[0], L[a][i]), min(ai[1], U[a][i]))
                bi = (max(bi[0], L[b][i]), min(bi[1], U[b][i]))
                for _ in range(2):
                    x, y = eq22_loop(bi, ai, t[p], (Dl, Dh), info.mode)
                    ai = (max(ai[0], x[0]), min(ai[1], x[1]))
                    bi = (max(bi[0], y[0]), min(bi[1], y[1]))
                new[(a, i)], new[(b, i)] = ai, bi
                for r, j in enumerate(others):
                    if r != p:  # s_ij = s'_ij + (t_i - t_j)^2, from both (i, j) and (j, i)
                        d2 = _square(*dt[p][r])
                        s = _widen(CL[p + 1][r + 1] + d2[0], CU[p + 1][r + 1] + d2[1], ATOL)
                        old = new.get((min(i, j), max(i, j)), (-math.inf, math.inf))
                        new[(min(i, j), max(i, j))] = (max(old[0], s[0]), min(old[1], s[1]))
            for (i, j), (n_lo, n_hi) in new.items():
                v_lo, v_hi = max(L[i][j], n_lo), min(U[i][j], n_hi)
                bad |= v_lo > v_hi + GAP
                res_lo[box, i, j] = res_lo[box, j, i] = max(res_lo[box, i, j], v_lo)
                res_hi[box, i, j] = res_hi[box, j, i] = min(res_hi[box, i, j], v_hi)
            res_empty[box] |= bad
        res_empty[box] |= bool((res_lo[box] > res_hi[box] + GAP).any())
    return res_lo, np.maximum(res_hi, res_lo), res_empty


def first_order_widths_loop(X, measured, widths):
    """bnp.local.first_order_widths with plain loops: the rigidity matrix written out row by
    row, numpy's pseudo-inverse, then sum_k |r_p R^+ e_k| widths_k for every pair p."""
    n, q = X.shape
    pairs = [(i, k) for i in range(n) for k in range(i + 1, n) if measured[i][k]]

    def row(i, k):
        r = np.zeros(n * q)
        for d in range(q):
            r[i * q + d] = X[i][d] - X[k][d]
            r[k * q + d] = X[k][d] - X[i][d]
        return r

    R = np.array([row(i, k) for i, k in pairs])
    Rp = np.linalg.pinv(R, rcond=1e-10)
    W = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            if i == k:
                continue
            c = row(i, k) @ Rp
            W[i][k] = sum(abs(c[e]) * widths[a][b] for e, (a, b) in enumerate(pairs))
    return W
