"""An interval Newton (Krawczyk) contractor on the distance equations: the quadratic endgame.

Near an isolated regular solution projection contracts only linearly (about 0.95 per sweep
on the octahedral manipulator).  Here the box of squared distances is turned into a box of
Cartesian coordinates with the gauge fixed, and the Krawczyk operator (Moore 1979; Neumaier
1990, Sec. 5.2) contracts that box quadratically; the squared distances of what is left are
intersected with the box.

Gauge: point ``a`` at the origin, ``b`` on the +x axis, ``c`` in the upper half-plane (2-D) or
in the xy-plane with y > 0, and ``d`` at z > 0 (3-D).  Every configuration whose squared
distances lie in the box has exactly one such representative (rotations and reflections keep
distances), and its coordinates lie in the box :func:`coordinate_box` derives from the
projections of Porta et al. 2016 (Sec. 4.1): ``x_i = t_i`` along the axis ``ab``, ``|y_i| = h_i``
and the side of ``y_i`` read from the projected distance to ``c``.  So intersecting with what the
operator proves never loses a configuration of the box.

Krawczyk: for any real matrix ``M`` (k x P), every zero ``x`` in ``X`` of ``F(x) = s(x) - S``
(one row per pair, ``S`` the pair's range) lies in
``K = c - M F(c) + (I - M S) (X - c)``, with ``S`` an enclosure of the slopes of ``F`` between
``c`` and the points of ``X``: ``F`` is quadratic, so its slope between ``c`` and ``x`` is exactly
its Jacobian at ``(x + c) / 2``, and ``S`` is the interval Jacobian over ``(X + c) / 2``, half
as wide as the Jacobian over ``X`` (the mean-value form).  ``M`` is the weighted least-squares
inverse at the midpoint, each pair weighted by 1 / width^2 (the wide ranges of unmeasured pairs
then hardly enter ``M F(c)``; with 1 / width they did, and the step contracted only linearly
near a solution of exact data), so over-determined systems use every pair.  All interval
products are midpoint-radius with the rounding error of each dot product added (Rump 1999), so
the enclosure is rigorous.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from locsolve.bounds import kernel
from locsolve.bounds.interval import abs_mul, mid_rad, mul_real_interval, square_iv, widen
from locsolve.bounds.projection import axis_ends, others_of, project
from locsolve.compiled import load
from locsolve.numerics import ATOL, MIN_AXIS, REL, SLACK, U, crossed

#: the compiled signed axis of :func:`_last_axis` (``_embed.c``), or None (not built, or
#: ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve._embed", "signed_axis")


@dataclass
class NewtonStep:
    lower: np.ndarray
    upper: np.ndarray
    empty: bool
    #: the Krawczyk image lay inside the coordinate box: one zero of the weighted system there
    inside: bool
    #: Krawczyk iterations done
    steps: int


def _axis_index(m: int, a: int | np.integer, b: int | np.integer) -> int:
    aa, bb = axis_ends(m)
    return int(np.flatnonzero((aa == min(a, b)) & (bb == max(a, b)))[0])


def project_axis(lo, hi, a: int, b: int):
    """``projection.project`` of one box along its one axis (a, b), a < b:
    ``(child_lo, child_hi, (t_lo, t_hi), (D_lo, D_hi))``, the child (m-1) x (m-1) (point 0 the
    merged a = b, then the other points in order), the other points' t_i and the axis length.
    The compiled kernel's ``project`` where it is built (bitwise the same, without numpy's
    overhead on one small box: ``tests/bounds/test_sweep_order.py``), else numpy's."""
    m = lo.shape[0]
    if kernel.compiled is not None:
        clo, chi = np.empty((m - 1, m - 1)), np.empty((m - 1, m - 1))
        t = np.empty((2, m - 2))
        _, _, Dl, Dh = kernel.compiled.project(
            np.ascontiguousarray(lo, dtype=np.float64), np.ascontiguousarray(hi, dtype=np.float64),
            int(a), int(b), kernel.CONSTANTS, clo, chi, t)
        return clo, chi, (t[0], t[1]), (Dl, Dh)
    c1, c2, info = project(lo[None], hi[None], sel=np.array([_axis_index(m, a, b)]))
    return (c1[0], c2[0], (info.T[0][0, 0], info.T[1][0, 0]),
            (float(info.D[0][0, 0]), float(info.D[1][0, 0])))


@lru_cache(maxsize=64)
def _upper(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(iu, ju, flat)``: ``np.triu_indices(n, 1)`` and their flat indices (read-only)."""
    iu, ju = np.triu_indices(n, 1)
    flat = iu * n + ju
    for x in (iu, ju, flat):
        x.flags.writeable = False
    return iu, ju, flat


def _longest(lo) -> tuple[int, int]:
    """``np.unravel_index(np.argmax(np.triu(lo, 1)), lo.shape)`` (the first largest lower bound
    of a pair, or the first NaN) read from the upper pairs alone; where no pair's bound is
    positive (triu's zeros then compete) the triu expression itself."""
    n = lo.shape[0]
    iu, ju, flat = _upper(n)
    vals = lo.ravel()[flat]
    if vals.size:
        k = int(np.argmax(vals))
        v = vals[k]
        if v > 0.0 or v != v:
            return int(iu[k]), int(ju[k])
    a, b = np.unravel_index(int(np.argmax(np.triu(lo, 1))), lo.shape)
    return int(a), int(b)


@lru_cache(maxsize=4096)
def _others(m: int, a: int, b: int) -> np.ndarray:
    """``others_of(m, [a], [b])[0]`` (a < b), made once per (m, a, b) (read-only)."""
    o = others_of(m, [a], [b])[0]
    o.flags.writeable = False
    return o


def y_sides(abs_lo, abs_hi, ref_lo, ref_hi, s_lo, s_hi):
    """Which signs of ``y`` (|y| in [abs_lo, abs_hi]) fit the projected squared distance
    ``s`` to the reference (at +[ref_lo, ref_hi]): (same side possible, opposite possible)."""
    same_lo, same_hi = square_iv(abs_lo - ref_hi, abs_hi - ref_lo)
    opp_lo, opp_hi = (abs_lo + ref_lo) ** 2, (abs_hi + ref_hi) ** 2
    same = ~(crossed(same_lo, s_hi) | crossed(s_lo, same_hi))
    opposite = ~(crossed(opp_lo, s_hi) | crossed(s_lo, opp_hi))
    return same, opposite


def signed_y(abs_lo, abs_hi, same, opposite):
    """y from |y| and its possible sides (both or neither: the whole symmetric range)."""
    lo = np.where(same & ~opposite, abs_lo, -abs_hi)
    hi = np.where(opposite & ~same, -abs_lo, abs_hi)
    return lo, hi


def coordinate_box(lo, hi, q: int):
    """A box (n, q) holding the gauge-fixed coordinates of every configuration of the
    squared-distance box ``lo, hi``: ``(Xlo, Xhi, free, gauge)`` with the mask of free
    coordinates and the gauge points ``(a, b, c[, d])`` (``None`` for a reference no point
    could take: its sign is then open); None when ``a, b`` cannot be chosen."""
    n = lo.shape[0]
    if q not in (2, 3) or n < q + 1:
        return None
    a, b = _longest(lo)
    if np.sqrt(max(lo[a, b], 0.0)) <= MIN_AXIS:
        return None
    Xlo, Xhi = np.zeros((n, q)), np.zeros((n, q))
    free = np.zeros((n, q), dtype=bool)
    # the plane (3-D) or line (2-D) orthogonal to ab
    child_lo, child_hi, T, (Dl, Dh) = project_axis(lo, hi, a, b)
    others = _others(n, min(a, b), max(a, b))
    Xlo[b, 0], Xhi[b, 0] = Dl, Dh
    free[b, 0] = True
    Xlo[others, 0], Xhi[others, 0] = T
    free[others, 0] = True
    if q == 2:
        c = _last_axis(child_lo, child_hi, others, Xlo, Xhi, free, axis=1)
        return Xlo, Xhi, free, (int(a), int(b), c)
    # 3-D: a second axis in the plane, from the merged point ab to the point farthest from ab
    H = child_lo[0, 1:]
    k = int(np.argmax(H)) + 1
    if np.sqrt(max(H[k - 1], 0.0)) <= MIN_AXIS:
        return None
    m1 = child_lo.shape[0]
    g1, g2, T2, D2 = project_axis(child_lo, child_hi, 0, k)
    others2 = _others(m1, 0, k)  # child indices, 1.. (0 is ab)
    c = others[k - 1]
    Xlo[c, 1], Xhi[c, 1] = D2
    free[c, 1] = True
    Xlo[others[others2 - 1], 1], Xhi[others[others2 - 1], 1] = T2
    free[others[others2 - 1], 1] = True
    d = _last_axis(g1, g2, others[others2 - 1], Xlo, Xhi, free, axis=2)
    return Xlo, Xhi, free, (int(a), int(b), int(c), d)


def _last_axis(line_lo, line_hi, points, Xlo, Xhi, free, *, axis: int) -> int | None:
    """The last coordinate: ``|x| = h`` (the distance to the projection axis), the reference
    point (largest ``h``) on the positive side, the others' sides read from the line.
    Returns the reference point (None when no point is surely off the axis)."""
    H_lo, H_hi = line_lo[0, 1:], line_hi[0, 1:]
    r = int(np.argmax(H_lo))
    a_lo, a_hi = np.sqrt(np.maximum(H_lo, 0.0)), np.sqrt(np.maximum(H_hi, 0.0))
    if np.sqrt(max(H_lo[r], 0.0)) <= MIN_AXIS:
        # no reference point off the axis: every sign is open
        Xlo[points, axis], Xhi[points, axis] = -a_hi, a_hi
        free[points, axis] = True
        return None
    if compiled is not None:
        # bitwise the numpy lines below (tests/bounds/test_newton_kernel.py)
        y_lo, y_hi = np.empty(len(a_lo)), np.empty(len(a_lo))
        compiled.signed_axis(a_lo, a_hi, np.ascontiguousarray(line_lo[1 + r, 1:]),
                             np.ascontiguousarray(line_hi[1 + r, 1:]), r, SLACK, REL, ATOL,
                             y_lo, y_hi)
        Xlo[points, axis], Xhi[points, axis] = y_lo, y_hi
    else:
        same, opposite = y_sides(a_lo, a_hi, a_lo[r], a_hi[r], line_lo[1 + r, 1:],
                                 line_hi[1 + r, 1:])
        same[r], opposite[r] = True, False  # the gauge: the reference point is on the + side
        y_lo, y_hi = signed_y(a_lo, a_hi, same, opposite)
        Xlo[points, axis], Xhi[points, axis] = widen(y_lo, y_hi, ATOL)
    free[points, axis] = True
    return int(points[r])


def _operator(Xlo, Xhi, q: int, iu, ju, S_lo, S_hi, w, cols):
    """The Krawczyk operator ``K = c - M F(c) + (I - M S) (X - c)`` over the coordinate box
    (its free coordinates ``cols``), with ``S`` the slopes of F between c and X (the Jacobian
    over ``(X + c) / 2``), enclosed with every rounding: ``(K_lo, K_hi)``, or None where the
    weighted midpoint system is singular."""
    n = Xlo.shape[0]
    k = len(cols)
    c = 0.5 * (Xlo + Xhi)
    # residuals F(c) = s(c) - S, enclosed (the q differences, squares and sum round by
    # at most (2 q + 2) u of s: 4 (q + 2) u is ample)
    d = c[iu] - c[ju]
    s_c = np.einsum("pk,pk->p", d, d)
    err = 4.0 * (q + 2) * U * s_c + np.finfo(float).tiny
    F_lo, F_hi = s_c - err - S_hi, s_c + err - S_lo
    Fc, Fr = mid_rad(F_lo, F_hi)
    # Jacobian rows: d s_ij / d x_i = 2 (x_i - x_j), d / d x_j = -2 (x_i - x_j)
    Jmid = np.zeros((len(iu), n, q))
    rows = np.arange(len(iu))
    Jmid[rows, iu] = 2.0 * d
    Jmid[rows, ju] = -2.0 * d
    A = Jmid.reshape(len(iu), n * q)[:, cols]
    N = A.T @ (w[:, None] * A)
    try:
        M = np.linalg.solve(N, A.T * w[None, :])  # (k, P): any real M is valid
    except np.linalg.LinAlgError:
        return None
    if not np.isfinite(M).all():
        return None
    # the slope of the quadratic F between c and any x of X is exactly the Jacobian at their
    # midpoint, s(x) - s(c) = J((x + c) / 2) (x - c): so J over Y = (X + c) / 2, half as wide
    # as X (Y's bounds one ulp outward: the sum rounds by half an ulp, the halving is exact
    # or, subnormal, rounds by half of the smallest one)
    Ylo = np.nextafter(0.5 * (Xlo + c), -np.inf)
    Yhi = np.nextafter(0.5 * (Xhi + c), np.inf)
    # 2 (Y_i - Y_j) per coordinate, as midpoint-radius (outward: a difference rounds by u of
    # its value, more than the radius covers)
    DX_lo = np.nextafter(Ylo[iu] - Yhi[ju], -np.inf)
    DX_hi = np.nextafter(Yhi[iu] - Ylo[ju], np.inf)
    Dc, Dr = mid_rad(2.0 * DX_lo, 2.0 * DX_hi)
    Jc = np.zeros((len(iu), n, q))
    Jr = np.zeros((len(iu), n, q))
    Jc[rows, iu], Jr[rows, iu] = Dc, Dr
    Jc[rows, ju], Jr[rows, ju] = -Dc, Dr
    Jc = Jc.reshape(len(iu), n * q)[:, cols]
    Jr = Jr.reshape(len(iu), n * q)[:, cols]
    # R = I - M S
    Rc, Rr = mul_real_interval(M, Jc, Jr)
    Rc = np.eye(k) - Rc
    Rr = (Rr + 4.0 * U * np.abs(Rc)) * (1.0 + 4.0 * U)
    # v = X - c on the free coordinates
    cf = c.ravel()[cols]
    vc, vr = mid_rad(Xlo.ravel()[cols] - cf, Xhi.ravel()[cols] - cf)
    # K = c - M F(c) + R v
    mf_c, mf_r = mul_real_interval(M, Fc, Fr)
    rv_c, rv_r = mul_real_interval(Rc, vc, vr)
    rv_r = rv_r + abs_mul(Rr, np.abs(vc) + vr)
    Kc = cf - mf_c + rv_c
    Kr = (mf_r + rv_r) * (1.0 + 8.0 * U) + 4.0 * U * (np.abs(cf) + np.abs(mf_c)
                                                      + np.abs(rv_c))
    K_lo, K_hi = widen(Kc - Kr, Kc + Kr)
    return K_lo, K_hi


def krawczyk(lo, hi, q: int, *, iterations: int = 4, weight_floor: float = 1e-12):
    """Contract the squared-distance box ``lo, hi`` (internal units) by Krawczyk steps on the
    gauge-fixed coordinates.  Returns a :class:`NewtonStep`, or None where Newton cannot apply
    (no gauge, singular midpoint Jacobian)."""
    box = coordinate_box(lo, hi, q)
    if box is None:
        return None
    Xlo, Xhi, free, _ = box
    n = lo.shape[0]
    iu, ju = np.triu_indices(n, 1)
    S_lo, S_hi = lo[iu, ju], hi[iu, ju]
    # weight each pair by its precision, 1 / width^2 (as the inverse variance of a
    # least-squares fit): the narrow (measured) ranges carry the system, and the wide ones of
    # unmeasured pairs add next to nothing to the radius of M F(c)
    w = 1.0 / (S_hi - S_lo + weight_floor) ** 2
    cols = np.flatnonzero(free.ravel())
    inside = False
    steps = 0
    for _ in range(iterations):
        K = _operator(Xlo, Xhi, q, iu, ju, S_lo, S_hi, w, cols)
        if K is None:
            return None
        K_lo, K_hi = K
        x_lo, x_hi = Xlo.ravel()[cols], Xhi.ravel()[cols]
        steps += 1
        if crossed(K_lo, x_hi).any() or crossed(x_lo, K_hi).any():
            return NewtonStep(lo, hi, True, False, steps)
        inside = bool(((K_lo > x_lo) & (K_hi < x_hi)).all())
        n_lo, n_hi = np.maximum(x_lo, K_lo), np.minimum(x_hi, K_hi)
        n_hi = np.maximum(n_hi, n_lo)
        shrink = float(((x_hi - x_lo) - (n_hi - n_lo)).max() / max((x_hi - x_lo).max(), 1e-300))
        flat_lo, flat_hi = Xlo.ravel().copy(), Xhi.ravel().copy()
        flat_lo[cols], flat_hi[cols] = n_lo, n_hi
        Xlo, Xhi = flat_lo.reshape(n, q), flat_hi.reshape(n, q)
        if shrink < 0.1:
            break
    # back to squared distances: sum over coordinates of (X_i - X_j)^2, rounded outward
    dlo, dhi = Xlo[iu] - Xhi[ju], Xhi[iu] - Xlo[ju]
    sq_lo, sq_hi = square_iv(dlo, dhi)
    s_lo, s_hi = sq_lo.sum(axis=1), sq_hi.sum(axis=1)
    s_lo, s_hi = widen(s_lo, s_hi, ATOL)
    out_lo, out_hi = lo.copy(), hi.copy()
    new_lo = np.maximum(S_lo, s_lo)
    new_hi = np.minimum(S_hi, s_hi)
    if crossed(new_lo, new_hi, SLACK).any():
        return NewtonStep(lo, hi, True, inside, steps)
    new_hi = np.maximum(new_hi, new_lo)
    out_lo[iu, ju] = out_lo[ju, iu] = new_lo
    out_hi[iu, ju] = out_hi[ju, iu] = new_hi
    return NewtonStep(out_lo, out_hi, False, inside, steps)
