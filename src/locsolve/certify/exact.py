"""The certificate of data with exact pairs (:mod:`locsolve.certify.certificate`: ``unique``, or
``feasible`` for mixed data): the square system of ``k`` chosen pairs in a fixed gauge, its
zero proved by Krawczyk and, with ``k`` or more exact pairs, proved the only one in the box;
then the exact witnesses that show the other exact pairs hold (a dyadic rounding checked in
rational arithmetic, or a trilateration in a tower of square roots,
:mod:`locsolve.certify.algebraic`).
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np

from locsolve.bounds.interval import mid_rad, up
from locsolve.certify.algebraic import exact_values, planar_witness, spatial_witness
from locsolve.certify.checks import Checks, box_meets, point_meets
from locsolve.certify.gauge import to_gauge
from locsolve.certify.kinds import FEASIBLE, UNIQUE, Certificate, no
from locsolve.certify.system import System, existence, gauge_box, own_gauge, select_rows, uniqueness
from locsolve.certify.witness import MARGINS, pull
from locsolve.embed import refine, squared_distances
from locsolve.numerics import TINY, U

#: a selected square subsystem whose Jacobian is worse conditioned than this is "singular"
MAX_CONDITION = 1e12


def certify_exact(problem, lower, upper, coordinates, checks: Checks, exact, k) -> Certificate:
    """What is proved about the box ``lower, upper`` of ``problem`` whose pairs ``exact`` are
    exact (``checks``: the ranges a configuration of the box must meet, problem units), ``k``
    the number of gauge-fixed coordinates: ``unique`` (at least ``k`` exact pairs), mixed
    ``feasible`` (fewer), or ``no`` and why; coordinates in the embedding's frame."""
    n, q = problem.n, problem.dimension
    scale = _scale(checks, exact)
    if scale is None:
        return no("squared distances too small to be scaled exactly (subnormal numbers)")
    unit, length, scaled = scale
    n_exact = int(exact.sum())
    square = n_exact >= k
    frame = _frame(n, q, lower, upper, coordinates, checks, unit, square)
    if isinstance(frame, Certificate):
        return frame
    Xlo, Xhi, free, gauge = frame
    Z = _fitted(n, coordinates, length, gauge, scaled, exact, square)
    picked = _chosen_system(Z, free, scaled, exact, square, k)
    if isinstance(picked, Certificate):
        return picked
    system, chosen = picked
    proved = _proved_zero(system, Z[free])
    if isinstance(proved, Certificate):
        return proved
    z, M, (ylo, yhi), (klo, khi) = proved
    kind = UNIQUE if square else FEASIBLE
    if square:
        dlo, dhi = np.minimum(Xlo[free], ylo), np.maximum(Xhi[free], yhi)
        if not uniqueness(system, z, M, dlo, dhi):
            return no("more than one configuration may lie in the box: the Jacobian is not "
                      "provably regular over it (a near-singular pose, or nearby solutions)")
    skip = exact.copy()  # the exact pairs: the chosen hold at z*, the rest are judged below
    skip[chosen] = True
    Ylo, Yhi = system.full(klo), system.full(khi)
    fails = box_meets(Ylo, Yhi, scaled, skip=skip)
    if fails is not None:
        return no(f"the proved configuration is not shown inside the box ({fails}: its "
                  "enclosure reaches past the box's range or an orientation)")
    c, r = mid_rad(klo, khi)
    rest = exact.copy()
    rest[chosen] = False
    Zc = system.full(c)
    if rest.any():
        W, radius, why = _rest_witness(Zc * length, checks, n, q)
        if W is None:
            return no(_at_most_one(k, n_exact, int(rest.sum()), why))
        return Certificate(kind, "", W, radius)
    W = _exact_witness(Zc * length, checks)
    if W is not None:
        return Certificate(kind, "", W, 0.0)
    radius = float(up(np.max(r) * length)) if r.size else 0.0
    return Certificate(kind, "", Zc * length, radius)


def _scale(checks: Checks, exact):
    """``(unit, length, scaled)``: a power of 4 near the scale (``unit``, ``length`` its
    square root), so that values and coordinates convert exactly, and ``checks`` in that
    unit; None when they do not convert exactly (subnormal numbers)."""
    iu, ju = checks.iu, checks.ju
    top = float(np.max(checks.hi[exact])) if exact.any() else float(np.max(checks.hi))
    m = int(round(math.log(max(top, TINY), 4)))
    unit, length = 4.0 ** m, 2.0 ** m
    lo_s, hi_s = checks.lo / unit, checks.hi / unit
    if not (np.array_equal(lo_s * unit, checks.lo) and np.array_equal(hi_s * unit, checks.hi)):
        return None
    return unit, length, Checks(iu, ju, lo_s, hi_s, checks.signs, checks.angles)


def _frame(n, q, lower, upper, coordinates, checks: Checks, unit, square):
    """``(Xlo, Xhi, free, gauge)``: the gauge and its free coordinates, with (square or
    over-determined data) the coordinate box of the solution box in scaled units, which holds
    the one representative of each configuration of the box; mixed data: the gauge of the
    embedding, and None for the box.  A :class:`Certificate` ``no`` for a degenerate pose."""
    iu, ju = checks.iu, checks.ju
    if square:
        B_lo, B_hi = np.zeros((n, n)), np.zeros((n, n))
        B_lo[iu, ju] = B_lo[ju, iu] = np.minimum(lower[iu, ju], checks.lo) / unit
        B_hi[iu, ju] = B_hi[ju, iu] = np.maximum(upper[iu, ju], checks.hi) / unit
        box = gauge_box(B_lo, B_hi, q)
        if box is None:
            return no("the box does not fix a gauge (no two points surely apart, or every "
                      "point possibly on their line or plane): a degenerate pose")
        return box
    got = own_gauge(np.asarray(coordinates, dtype=float))
    if got is None:
        return no("a degenerate pose: the embedding is flat")
    gauge, free = got
    return None, None, free, gauge


def _fitted(n, coordinates, length, gauge, scaled: Checks, exact, square):
    """The embedding in the gauge (scaled units), fitted to the exact pairs (mixed data: first
    the other pairs pulled strictly inside their ranges)."""
    iu, ju, lo_s = scaled.iu, scaled.ju, scaled.lo
    Z = to_gauge(np.asarray(coordinates, dtype=float) / length, gauge)
    if not square:  # mixed data: first the other pairs strictly inside their ranges
        T_lo, T_hi = scaled.square(n)
        Z = pull(Z, T_lo, T_hi, margin=MARGINS[0], signs=scaled.signs, angles=scaled.angles)
    # then every exact pair fitted (the others held where they are, loosely)
    ex_i, ex_j = iu[exact], ju[exact]
    target = squared_distances(Z)
    target[ex_i, ex_j] = target[ex_j, ex_i] = lo_s[exact]
    weight = np.full((n, n), 0.0 if square else 1e-6)
    weight[ex_i, ex_j] = weight[ex_j, ex_i] = 1.0
    return to_gauge(refine(Z, target, weight, iterations=20, damped=True, rtol=4 * U), gauge)


def _chosen_system(Z, free, scaled: Checks, exact, square, k):
    """``(system, chosen)``: the square system of ``k`` pairs ``chosen`` (indices of the pairs
    of ``scaled``) whose Jacobian at ``Z`` is best conditioned, every exact pair first (square
    or over-determined data: exact pairs only; mixed: every exact pair, then others, fixed at
    their values at ``Z``); a :class:`Certificate` ``no`` when there is none."""
    iu, ju, lo_s, hi_s = scaled.iu, scaled.ju, scaled.lo, scaled.hi
    n_exact = int(exact.sum())
    z = Z[free]
    pairs_all = np.stack([iu, ju], axis=1)
    sys_all = System(free, pairs_all, lo_s)
    J = sys_all.jacobian(z)
    # square or over-determined: k exact pairs; mixed: every exact pair, then others
    order = (np.flatnonzero(exact) if square
             else np.concatenate([np.flatnonzero(exact), np.flatnonzero(~exact)]))
    rows = select_rows(J[order], n_exact, k)
    if rows is None:
        return no("singular Jacobian: the exact distances do not fix the configuration to "
                  "first order (a singular pose, or a flex)")
    chosen = order[rows]
    if not square and exact[chosen].sum() < n_exact:
        return no("singular Jacobian: the exact pairs are dependent at this pose")
    rhs = lo_s[chosen].copy()
    extra = ~exact[chosen]
    if extra.any():  # mixed data: the other chosen pairs fixed at their current values
        s_now = squared_distances(Z)[iu[chosen[extra]], ju[chosen[extra]]]
        inside = (s_now > lo_s[chosen[extra]]) & (s_now < hi_s[chosen[extra]])
        if not inside.all():
            return no("no configuration found in the box: the exact pairs could not be met "
                      "with the other pairs inside their ranges")
        rhs[extra] = s_now
    return System(free, pairs_all[chosen], rhs), chosen


def _proved_zero(system: System, z):
    """``(z, M, Y, K(Y))``: ``z`` refined by Newton, ``M`` the inverse of the Jacobian there,
    and a box ``Y`` (lo, hi) around ``z`` whose Krawczyk image lies inside it, so the system
    has a zero in ``K(Y)``; a :class:`Certificate` ``no`` when the Jacobian is singular or the
    test fails."""
    z = system.newton(z)
    Jz = system.jacobian(z)
    M = _well_conditioned_inverse(Jz)
    if M is None:  # near the bound, or beyond: the condition number itself decides
        cond = np.linalg.cond(Jz)
        if not np.isfinite(cond) or cond > MAX_CONDITION:
            return no(f"singular Jacobian: condition number {cond:.3g} at the solution (a "
                      "singular pose, or a flex)")
        M = np.linalg.inv(Jz)
    found = existence(system, z, M)
    if found is None:
        return no("the Krawczyk test failed around the embedding (an ill-conditioned "
                  f"Jacobian, condition number {np.linalg.cond(Jz):.3g}, or no solution "
                  "near it)")
    return z, M, found[0], found[1]


def _well_conditioned_inverse(J):
    """``inv(J)`` when ``J`` is plainly well conditioned, without its singular values:
    ``cond_2(J) <= ||J||_F ||J^-1||_F``, and a bound 100 times below
    :data:`MAX_CONDITION` leaves room for the rounding of the inverse and of the SVD
    (relative errors of about ``k u cond``), so ``np.linalg.cond(J)`` would pass too and
    the inverse is the one computed after it; None otherwise (the SVD decides)."""
    try:
        M = np.linalg.inv(J)
    except np.linalg.LinAlgError:
        return None
    bound = math.sqrt(float((J * J).sum())) * math.sqrt(float((M * M).sum()))
    return M if bound <= MAX_CONDITION / 100 else None  # NaN and inf: the SVD decides


def _rest_witness(X, checks: Checks, n, q):
    """``(W, radius, why)``: an exact witness near ``X`` (problem units) that meets every
    range and sign of ``checks``, the exact pairs outside the square system too: a dyadic
    rounding, else (2-D, 3-D) a trilateration in a tower of square roots; W None when none
    was found (``why``: what the square roots met, or "")."""
    W = _exact_witness(X, checks)
    radius = 0.0
    why = ""
    if W is None and q == 2:
        W, radius, why = planar_witness(X, checks, _frames(checks, n))
    if W is None and q == 3:
        W, radius, why = spatial_witness(X, checks, _triangles(checks, n))
    return W, radius, why


def _at_most_one(k: int, n_exact: int, n_rest: int, why: str) -> str:
    """The reason of an over-determined box proved to hold at most one configuration."""
    return (f"at most one configuration: {k} of the {n_exact} exact pairs have "
            "exactly one solution in the box, but floating point cannot prove that "
            f"the other {n_rest} hold exactly (no rational configuration "
            "meets them: its coordinates are irrational, or the data are not "
            "exactly consistent and have no configuration at all"
            + (f"; exact arithmetic with square roots: {why}" if why else "") + ")")


#: the largest integer N of a squared length N * 4**t whose sums of two squares are listed
MAX_SUM_OF_SQUARES = 1 << 40


def _two_squares(N: int) -> list[tuple[int, int]]:
    """Every (a, b) with a >= 0, b > 0 and a^2 + b^2 = N (N <= MAX_SUM_OF_SQUARES)."""
    a = np.arange(math.isqrt(N) + 1, dtype=np.int64)
    rest = N - a * a
    b = np.sqrt(rest.astype(np.float64)).astype(np.int64)
    for shift in (-1, 0, 1):  # the float root may be one off
        hit = (b + shift) ** 2 == rest
        b = np.where(hit, b + shift, b)
    ok = (b * b == rest) & (b > 0)
    return [(int(x), int(y)) for x, y in zip(a[ok], b[ok])]


def _frames(checks: Checks, n: int, starts_tried: int = 3) -> list:
    """Frames for :func:`locsolve.certify.algebraic.planar_witness`: ``(a0, b0, start)`` for the
    exact pairs with the smallest squared lengths from which trilateration reaches every
    point, b0 at rational coordinates when the squared length is a sum of two squares
    (``start``), else on the x axis (``None``)."""
    value = exact_values(checks)
    out: list[tuple[int, int, tuple[Fraction, Fraction] | None]] = []
    for N, t, a0, b0 in sorted(_starts(value)):
        if len(out) >= 2 * starts_tried:
            break
        if not _reaches(n, value, a0, b0):
            continue
        ways = _two_squares(N)[:1]
        unit = Fraction(2) ** t
        out += [(a0, b0, (a * unit, b * unit)) for a, b in ways] + [(a0, b0, None)]
    return out


def _triangles(checks: Checks, n: int, tried: int = 3) -> list:
    """Frames for :func:`locsolve.certify.algebraic.spatial_witness`: triangles of exact pairs
    (smallest sides first) from which placing each next point from three placed ones reaches
    every point."""
    value = exact_values(checks)
    out: list[tuple[int, int, int]] = []
    for tri in sorted(itertools.combinations(range(n), 3),
                      key=lambda t: sum(value.get((a, b), math.inf)
                                        for a, b in itertools.combinations(t, 2))):
        if len(out) >= tried:
            break
        if all((a, b) in value for a, b in itertools.combinations(tri, 2)) and \
                _reaches(n, value, *tri, parents=3):
            out.append(tri)
    return out


def _starts(value: dict) -> list:
    """(N, t, i, j) with s_ij = N 4^t, N an integer not divisible by 4 (N small enough for
    :func:`_two_squares`)."""
    starts = []
    for (i, j), s in value.items():
        if i < j and s > 0:
            t = 0  # s = N 4^t, N an integer
            while s.denominator != 1:
                s, t = s * 4, t - 1
            while s.numerator % 4 == 0:  # a^2 + b^2 = 4M: a and b even
                s, t = s / 4, t + 1
            if s.numerator <= MAX_SUM_OF_SQUARES:
                starts.append((s.numerator, t, i, j))
    return starts


def _reaches(n: int, value, *start: int, parents: int = 2) -> bool:
    """Whether placing each next point from ``parents`` placed ones it has exact pairs to,
    starting from the points ``start``, places every point."""
    placed = set(start)
    grew = True
    while grew and len(placed) < n:
        grew = False
        for p in range(n):
            if p not in placed and sum((u, p) in value for u in placed) >= parents:
                placed.add(p)
                grew = True
    return len(placed) == n


#: the dyadic grids :func:`_exact_witness` rounds to at once (one numpy pass per block: all
#: 54 in one, since most fail the filter; a level's squared distances do not depend on the
#: block it is computed in)
WITNESS_BLOCK = 54


def _exact_witness(X: np.ndarray, checks: Checks) -> np.ndarray | None:
    """``X`` rounded to dyadic grids, coarsest first: the first one that meets every range
    and sign exactly (exact rational arithmetic), or None.  The grids are rounded to and
    filtered :data:`WITNESS_BLOCK` at a time (most of the 54 fail the filter: one numpy
    pass each was most of a small framework's certificate)."""
    top = float(np.abs(X).max())
    if top == 0 or not np.isfinite(top):
        return None
    e_top = math.frexp(top)[1]
    exact = checks.lo == checks.hi
    iu, ju, lo = checks.iu[exact], checks.ju[exact], checks.lo[exact]
    for first in range(e_top, e_top - 54, -WITNESS_BLOCK):
        es = np.arange(first, max(first - WITNESS_BLOCK, e_top - 54), -1)
        h = np.ldexp(1.0, es)[:, None, None]  # exact powers of two, as math.ldexp
        W = np.round(X[None] / h) * h
        d = W[:, iu] - W[:, ju]
        s = np.einsum("lpk,lpk->lp", d, d)
        for level in np.flatnonzero(~(s != lo).any(axis=1)):  # a filter only: the proof
            if point_meets(W[level], checks):                  # is point_meets
                return W[level].copy()
    return None
