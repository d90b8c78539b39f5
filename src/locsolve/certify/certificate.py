"""Certificates: what is proved about each solution box (called by ``finish``).

A solution box of branch and prune is an enclosure: every configuration of the problem lies in
some solution box, but a box that the contractor could not refute need not hold one.  This
module proves, for one box, one of

``unique``
    Exact data (zero-width measured ranges).  The box holds **exactly one** configuration up to
    congruence (rotations, translations, reflections) that meets every measured distance, lies
    in the box's range of every other pair and realizes the orientation signs in use.

    Argument.  Gauge-fixed coordinates ``z`` (k = n q - q (q + 1) / 2 of them, the box of
    :func:`locsolve.bounds.newton.coordinate_box`) represent each configuration of the box
    exactly once, inside the coordinate box ``X``.  Choose ``k`` exact pairs ``E`` whose
    Jacobian at the approximate solution ``z~`` is well conditioned (all of them when the
    system is square, ``#measured = k``), ``F(z) = s_E(z) - S_E``.  (i) Existence: the Krawczyk
    operator on a small box ``Y`` around ``z~`` (epsilon-inflation) lies in the interior of
    ``Y``, so ``F`` has a zero ``z*`` in ``Y`` (Krawczyk 1969; Rump 1983).  (ii) Uniqueness:
    on ``D = hull(X, Y)`` contracted by ``D <- K(D) & D`` (which keeps every zero of ``F``),
    ``|| I - M J(D) ||_inf < 1`` holds, so every slope matrix of ``F`` over ``D`` is regular
    and ``F`` has at most one zero in ``D`` (for a quadratic ``F`` the slope of two points is
    the Jacobian at their midpoint).  (iii) ``s(Y)`` lies in the box's range of every pair
    outside ``E`` and the orientation determinants over ``Y`` have the required signs.  So
    ``z*`` is a configuration of the problem in the box, and any configuration of the box is a
    zero of ``F`` in ``X`` ⊂ ``D``, hence ``z*``.

    Over-determined exact data (more exact pairs than ``k``): (i)-(ii) prove only that the box
    holds **at most one** configuration.  That the other exact equations hold exactly at
    ``z*`` cannot be shown in floating point, and for stored data that are not exactly
    consistent it is false (no configuration at all).  Such a box is ``unique`` only when an
    exact witness is found: a floating-point configuration (the enclosure's midpoint on a
    dyadic grid) whose squared distances, in exact rational arithmetic, equal every exact
    value and lie in every other range, with the signs exact too (data such as integer
    distances on a line); else a configuration rebuilt by trilateration in exact arithmetic
    (:mod:`locsolve.certify.algebraic`: rationals, and a tower of square roots for a point at an
    irrational height over its parents; in 2-D each point from two placed ones, in 3-D from
    three), reported as floats with a radius covering their rounding.  Otherwise it is
    ``no``, with the reason "at most one".

``feasible``
    Data with ranges of positive width.  The reported coordinates are a configuration whose
    squared distances, evaluated in outward-rounded interval arithmetic (exact rational
    arithmetic where that is inconclusive), lie in every range of the problem and of the box,
    and whose orientation determinants have the required signs (exactly evaluated): the box is
    not empty.  No claim of uniqueness (the solutions of interval data form a region).  The
    witness is searched from the embedding, then the merged member boxes, then a local
    bisection (halves contracted): damped Gauss-Newton on the violations (squared distances
    projected onto the ranges shrunk by a margin; each violated sign a row, its distance to
    the sign's boundary), with discrete flips (an apex, or its flap, reflected through its
    face) for the signs continuous steps cannot reach; within ``certify_boxes`` sub-boxes
    and ``certify_time`` seconds.  Mixed
    data (some exact pairs, fewer than ``k``): the square system of the exact pairs plus
    pairs fixed at values inside their ranges has a zero in ``Y`` (Krawczyk), and (iii) holds
    over ``Y``.

``no``
    Nothing proved, and why: not an isolated solution (a flex or region), a singular or
    ill-conditioned Jacobian, more than one configuration possible in the box, "at most
    one" (over-determined exact data), or no configuration found within the budget.

The coordinates of a ``unique`` or mixed ``feasible`` solution are the midpoint of the
Krawczyk enclosure; ``radius`` bounds the distance of every coordinate from the proved
configuration in the gauge frame (0 when the coordinates are the witness themselves).

Rounding: interval operations round outward with ``nextafter`` after each correctly rounded
operation; matrix products use a midpoint-radius form with the dot-product error bound
``gamma_L |M| |c|`` (Higham 2002, Sec. 3.1) and a factor for the rounding of the bound itself.
Squared distances are worked in units of a power of four near the problem's scale, so the
problem's values and the coordinates convert exactly.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from locsolve.angles import all_angles, cos_table
from locsolve.bounds.interval import (
    abs_mul,
    angles_hold,
    down,
    iv_angle_terms,
    iv_det,
    iv_sqdist,
    iv_sub,
    mid_rad,
    mul_real_interval,
    up,
    widen,
)
from locsolve.bounds.newton import coordinate_box, signed_y, y_sides
from locsolve.certify.algebraic import exact_values, planar_witness, spatial_witness
from locsolve.certify.motion import moved_radius
from locsolve.embed import (
    embed_box,
    orientation_sign,
    realized_signs,
    reflect,
    squared_distances,
)
from locsolve.graph import angle_rows
from locsolve.numerics import ATOL, DAMPING, MIN_AXIS, TINY, U

UNIQUE, FEASIBLE, NO = "unique", "feasible", "no"
#: the values of ``Solution.certified``
KINDS = (UNIQUE, FEASIBLE, NO)

#: a selected square subsystem whose Jacobian is worse conditioned than this is "singular"
MAX_CONDITION = 1e12
#: fractions of a range's width kept clear of its ends when a witness is pulled into it
MARGINS = (0.25, 0.05, 0.005)


@dataclass
class Certificate:
    kind: str
    #: why nothing (or only "at most one") is proved; "" for unique and feasible
    reason: str = ""
    #: the configuration the certificate is about (problem units), None for ``no``
    coordinates: np.ndarray | None = None
    #: bound on |coordinates - proved configuration| per coordinate (problem length units);
    #: 0 when the coordinates themselves are the witness, NaN for ``no``
    radius: float = math.nan


def _no(reason: str) -> Certificate:
    return Certificate(NO, reason)


# --- the square system -----------------------------------------------------------------------

class _System:
    """``F(z) = s_E(z) - S_E`` on the free gauge coordinates ``z`` (``free`` mask of (n, q))."""

    def __init__(self, free: np.ndarray, pairs: np.ndarray, rhs: np.ndarray):
        self.free = free
        self.n, self.q = free.shape
        self.k = int(free.sum())
        self.pairs = pairs
        self.rhs = rhs
        self.col = np.full(free.shape, -1)
        self.col[free] = np.arange(self.k)

    def full(self, z):
        X = np.zeros((self.n, self.q))
        X[self.free] = z
        return X

    def jacobian(self, z, pairs=None):
        pairs = self.pairs if pairs is None else pairs
        X = self.full(z)
        J = np.zeros((len(pairs), self.k))
        rows = np.arange(len(pairs))
        d = X[pairs[:, 0]] - X[pairs[:, 1]]
        for axis in range(self.q):
            ci, cj = self.col[pairs[:, 0], axis], self.col[pairs[:, 1], axis]
            m = ci >= 0
            J[rows[m], ci[m]] = 2.0 * d[m, axis]
            m = cj >= 0
            J[rows[m], cj[m]] = -2.0 * d[m, axis]
        return J

    def residual(self, z):
        X = self.full(z)
        d = X[self.pairs[:, 0]] - X[self.pairs[:, 1]]
        return np.einsum("pk,pk->p", d, d) - self.rhs

    def newton(self, z, iterations: int = 12):
        for _ in range(iterations):
            try:
                step = np.linalg.solve(self.jacobian(z), -self.residual(z))
            except np.linalg.LinAlgError:
                return z
            if not np.isfinite(step).all():
                return z
            z = z + step
            if np.abs(step).max() <= 4 * U * (1.0 + np.abs(z).max()):
                break
        return z

    def _interval_jacobian(self, lo, hi):
        """Midpoint-radius enclosure of J over the box [lo, hi] of z."""
        Xlo, Xhi = self.full(lo), self.full(hi)
        p = self.pairs
        Jlo = np.zeros((len(p), self.k))
        Jhi = np.zeros((len(p), self.k))
        rows = np.arange(len(p))
        for axis in range(self.q):
            dlo, dhi = iv_sub((Xlo[p[:, 0], axis], Xhi[p[:, 0], axis]),
                              (Xlo[p[:, 1], axis], Xhi[p[:, 1], axis]))
            ci, cj = self.col[p[:, 0], axis], self.col[p[:, 1], axis]
            m = ci >= 0
            Jlo[rows[m], ci[m]], Jhi[rows[m], ci[m]] = 2.0 * dlo[m], 2.0 * dhi[m]
            m = cj >= 0
            Jlo[rows[m], cj[m]], Jhi[rows[m], cj[m]] = -2.0 * dhi[m], -2.0 * dlo[m]
        return mid_rad(Jlo, Jhi)

    def krawczyk(self, z, M, lo, hi):
        """Krawczyk image ``K = z - M F(z) + (I - M J([lo, hi])) ([lo, hi] - z)`` as (lo, hi),
        and an upper bound of ``|| I - M J([lo, hi]) ||_inf``.  ``z`` must lie in [lo, hi]."""
        k = self.k
        Xz = self.full(z)
        s_lo, s_hi = iv_sqdist(Xz, Xz, self.pairs[:, 0], self.pairs[:, 1])
        fc, fr = mid_rad(down(s_lo - self.rhs), up(s_hi - self.rhs))
        Jc, Jr = self._interval_jacobian(lo, hi)
        MJc, MJr = mul_real_interval(M, Jc, Jr)
        Rc = np.eye(k) - MJc
        Rr = (MJr + U * np.abs(Rc)) * (1.0 + 4 * U) + TINY
        vc, vr = mid_rad(down(lo - z), up(hi - z))
        Rv_c, Rv_r = mul_real_interval(Rc, vc, np.zeros(k))
        Rv_r = Rv_r + abs_mul(np.abs(Rc), vr) + abs_mul(Rr, up(np.abs(vc) + vr))
        mc, mr = mul_real_interval(M, fc, fr)
        Kc = (z - mc) + Rv_c
        Kr = ((mr + Rv_r) * (1.0 + 8 * U)
              + 4 * U * (np.abs(z) + np.abs(mc) + np.abs(Rv_c)) + TINY)
        norm = float(np.max(abs_mul(np.abs(Rc) + Rr, np.ones(k)))) if k else 0.0
        return (down(Kc - Kr), up(Kc + Kr)), up(norm * (1.0 + 4 * U))


def _existence(system: _System, z, M, rounds: int = 8):
    """A box ``Y`` around ``z`` with ``K(Y)`` inside its interior (epsilon-inflation), and that
    ``K(Y)``; None when none was found."""
    rho = 16 * np.abs(M @ system.residual(z)) + 64 * U * (1.0 + np.abs(z))
    lo, hi = down(z - rho), up(z + rho)
    for _ in range(rounds):
        (klo, khi), _ = system.krawczyk(z, M, lo, hi)
        if (klo > lo).all() and (khi < hi).all():
            return (lo, hi), (klo, khi)
        # inflate around the image (Rump's epsilon-inflation)
        c, r = mid_rad(np.minimum(klo, lo), np.maximum(khi, hi))
        r = up(r * 1.5 + 16 * U * (1.0 + np.abs(c)))
        lo, hi = down(c - r), up(c + r)
        # diverging (no zero near z, or too ill-conditioned): a NaN or an overflow fails
        # every comparison above, and a large box is no longer "around z"
        if not (r <= 1e-3 * (1.0 + np.abs(z))).all():
            return None
    return None


def _uniqueness(system: _System, z, M, lo, hi, rounds: int = 8) -> bool:
    """At most one zero of the system in [lo, hi] (which holds ``z``): contract by
    ``K & box`` (every zero stays) until ``|| I - M J || < 1`` over what is left."""
    for _ in range(rounds):
        (klo, khi), norm = system.krawczyk(z, M, lo, hi)
        if norm < 1.0:
            return True
        nlo, nhi = np.maximum(lo, klo), np.minimum(hi, khi)
        if (nlo > nhi).any():
            return False  # no zero at all: cannot happen next to an existence proof
        if np.array_equal(nlo, lo) and np.array_equal(nhi, hi):
            return False
        lo, hi = nlo, nhi
        z = np.clip(z, lo, hi)
    return False


def _select_rows(J: np.ndarray, forced: int, k: int) -> np.ndarray | None:
    """``k`` rows of ``J`` chosen by Gram-Schmidt with pivoting on the row norms (the first
    ``forced`` rows first, in that way too); None when fewer than k are independent."""
    R = J / np.maximum(np.linalg.norm(J, axis=1, keepdims=True), TINY)
    chosen: list[int] = []
    avail = np.ones(len(J), dtype=bool)
    for group in (np.arange(forced), np.arange(forced, len(J))):
        while len(chosen) < k:
            cand = group[avail[group]]
            if cand.size == 0:
                break
            norms = np.linalg.norm(R[cand], axis=1)
            j = int(cand[np.argmax(norms)])
            if norms.max() < 1e-10:
                break
            v = R[j] / np.linalg.norm(R[j])
            R = R - np.outer(R @ v, v)
            chosen.append(j)
            avail[j] = False
    return np.array(chosen) if len(chosen) == k else None


# --- gauge -----------------------------------------------------------------------------------

def _coordinate_box_1d(lo, hi):
    n = lo.shape[0]
    a, b = np.unravel_index(int(np.argmax(np.triu(lo, 1))), lo.shape)
    if math.sqrt(max(lo[a, b], 0.0)) <= MIN_AXIS:
        return None
    Xlo, Xhi = np.zeros((n, 1)), np.zeros((n, 1))
    free = np.zeros((n, 1), dtype=bool)
    blo, bhi = widen(math.sqrt(lo[a, b]), math.sqrt(hi[a, b]), ATOL)
    Xlo[b, 0], Xhi[b, 0], free[b, 0] = blo, bhi, True
    others = np.array([i for i in range(n) if i not in (a, b)], dtype=np.intp)
    if others.size:
        a_lo, a_hi = np.sqrt(np.maximum(lo[a, others], 0.0)), np.sqrt(np.maximum(hi[a, others], 0.0))
        same, opposite = y_sides(a_lo, a_hi, blo, bhi, lo[b, others], hi[b, others])
        y_lo, y_hi = signed_y(a_lo, a_hi, same, opposite)
        Xlo[others, 0], Xhi[others, 0] = widen(y_lo, y_hi, ATOL)
        free[others, 0] = True
    return Xlo, Xhi, free, (int(a), int(b))


def _gauge_box(lo, hi, q):
    """(Xlo, Xhi, free, gauge) for the box in scaled units, None when no full gauge."""
    box = _coordinate_box_1d(lo, hi) if q == 1 else coordinate_box(lo, hi, q)
    if box is None or any(g is None for g in box[3]):
        return None
    return box


def _to_gauge(X: np.ndarray, gauge) -> np.ndarray:
    """X moved into the gauge: a at 0, b on +x, c with y > 0 (3-D: in the xy-plane), d at
    z > 0; the fixed coordinates are exactly 0."""
    q = X.shape[1]
    Y = X - X[gauge[0]]
    basis: list[np.ndarray] = []
    for g in gauge[1:q + 1]:
        v = Y[g].copy()
        for e in basis:
            v = v - (v @ e) * e
        basis.append(v / np.linalg.norm(v))
    Z = Y @ np.array(basis).T
    Z[gauge[0]] = 0.0
    for j in range(1, q + 1):  # point gauge[j] has zero coordinates beyond axis j - 1
        Z[gauge[j], j:] = 0.0
    return Z


def _own_gauge(X: np.ndarray):
    """A gauge read off a configuration: the farthest pair, then the points farthest from
    the line (and plane) of the chosen ones."""
    n, q = X.shape
    s = squared_distances(X)
    a, b = np.unravel_index(int(np.argmax(s)), s.shape)
    gauge = [int(a), int(b)]
    Y = X - X[a]
    basis = [Y[b] / max(np.linalg.norm(Y[b]), TINY)]
    for _ in range(q - 1):
        R = Y - (Y @ np.array(basis).T) @ np.array(basis)
        c = int(np.argmax(np.linalg.norm(R, axis=1)))
        if np.linalg.norm(R[c]) <= 1e-9 * max(np.sqrt(s.max()), TINY):
            return None
        gauge.append(c)
        basis.append(R[c] / np.linalg.norm(R[c]))
    free = np.zeros((n, q), dtype=bool)
    for i in range(n):
        if i == gauge[0]:
            continue
        j = gauge.index(i) if i in gauge else q + 1
        free[i, :min(j, q)] = True
    return tuple(gauge), free


# --- rigorous checks of a configuration or a coordinate box ---------------------------------

@dataclass
class _Checks:
    """What a configuration must satisfy, in some unit: every pair (iu, ju) in [lo, hi]
    (exact pairs with lo == hi), and the orientation determinants' signs."""

    iu: np.ndarray
    ju: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    #: (face, (apex_1, apex_2), sign) with sign in (-1, +1)
    signs: tuple
    #: the angles, ``(points (k, 3), c_lo, c_hi)`` of :func:`locsolve.angles.cos_table`, or
    #: None: each angle's cosine within its interval
    angles: tuple | None = None


def _angles_meet(Xlo, Xhi, angles) -> str | None:
    """None when every configuration of the coordinate box meets every angle, else which
    fails (outward-rounded intervals: the angles' ranges are intervals, so a configuration
    strictly inside needs no exact arithmetic)."""
    if angles is None:
        return None
    pts, c_lo, c_hi = angles
    N, M = iv_angle_terms(Xlo, Xhi, pts)
    ok = angles_hold(N, M, c_lo, c_hi)
    if not ok.all():
        return f"angle {int(np.flatnonzero(~ok)[0])}"
    return None


def _det_iv(Xlo, Xhi, face, apex):
    q = Xlo.shape[1]
    o = face[0]
    cols = []
    for p in list(face[1:]) + [apex]:
        cols.append([iv_sub((Xlo[p, r], Xhi[p, r]), (Xlo[o, r], Xhi[o, r])) for r in range(q)])
    lo, hi = iv_det(cols)
    return float(lo), float(hi)


def _dets_iv(X, faces, apex):
    """Enclosures (lo, hi) of det [x_f1 - x_f0, ..., x_apex - x_f0] of a configuration for
    each row of ``faces`` (k, q) and ``apex`` (k,) (:func:`_det_iv` for many at once)."""
    q = X.shape[1]
    o = faces[:, 0]
    cols = [[iv_sub((X[p, r], X[p, r]), (X[o, r], X[o, r])) for r in range(q)]
            for p in [faces[:, c] for c in range(1, q)] + [apex]]
    return iv_det(cols)


def _box_meets(Xlo, Xhi, checks: _Checks, skip=None) -> str | None:
    """None when every configuration with coordinates in the box meets ``checks`` (pairs in
    ``skip`` excepted), else what fails."""
    s_lo, s_hi = iv_sqdist(Xlo, Xhi, checks.iu, checks.ju)
    ok = (s_lo >= checks.lo) & (s_hi <= checks.hi)
    if skip is not None:
        ok |= skip
    if not ok.all():
        return f"pair {int(np.flatnonzero(~ok)[0])}"
    return (_angles_meet(Xlo, Xhi, checks.angles)
            or _signs_meet(lambda f, a: _det_iv(Xlo, Xhi, f, a), checks.signs))


def _signs_meet(det, signs) -> str | None:
    for face, apexes, sign in signs:
        d1, d2 = det(face, apexes[0]), det(face, apexes[1])
        side1 = 1 if d1[0] > 0 else -1 if d1[1] < 0 else 0
        side2 = 1 if d2[0] > 0 else -1 if d2[1] < 0 else 0
        if side1 == 0 or side2 == 0 or (-1 if side1 == side2 else 1) != sign:
            return f"orientation of face {face}"
    return None


def _exact_det(X, face, apex) -> Fraction:
    o = [Fraction(float(v)) for v in X[face[0]]]
    rows = [[Fraction(float(v)) - w for v, w in zip(X[p], o)] for p in list(face[1:]) + [apex]]
    q = len(rows)
    if q == 1:
        return rows[0][0]
    if q == 2:
        return rows[0][0] * rows[1][1] - rows[0][1] * rows[1][0]
    a, b, c = rows
    return (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]))


def _point_meets(X: np.ndarray, checks: _Checks) -> bool:
    """Every pair's squared distance of the configuration X in its range and every sign as
    required, proved: outward-rounded intervals, exact rationals where they are
    inconclusive."""
    if not np.isfinite(X).all():
        return False
    s_lo, s_hi = iv_sqdist(X, X, checks.iu, checks.ju)
    ok = (s_lo >= checks.lo) & (s_hi <= checks.hi)
    for p in np.flatnonzero(~ok):
        i, j = int(checks.iu[p]), int(checks.ju[p])
        s = sum((Fraction(float(x)) - Fraction(float(y))) ** 2 for x, y in zip(X[i], X[j]))
        if not Fraction(float(checks.lo[p])) <= s <= Fraction(float(checks.hi[p])):
            return False
    if _angles_meet(X, X, checks.angles) is not None:
        return False
    if checks.signs:
        # outward-rounded determinants of every sign at once; exact rationals only where an
        # interval straddles 0
        faces = np.array([f for f, _, _ in checks.signs], dtype=np.intp)
        sides = np.zeros((len(faces), 2), dtype=bool)
        for t in (0, 1):
            apex = np.array([a[t] for _, a, _ in checks.signs], dtype=np.intp)
            lo, hi = _dets_iv(X, faces, apex)
            sides[:, t] = lo > 0
            for k in np.flatnonzero(~((lo > 0) | (hi < 0))):
                d = _exact_det(X, checks.signs[k][0], int(apex[k]))
                if d == 0:
                    return False
                sides[k, t] = d > 0
        want = np.array([s for _, _, s in checks.signs])
        if not np.array_equal(np.where(sides[:, 0] == sides[:, 1], -1, 1), want):
            return False
        # and the one degeneracy rule of the reported signs agrees
        got = realized_signs(X, [f for f, _, _ in checks.signs], [a for _, a, _ in checks.signs])
        if not np.array_equal(got, want):
            return False
    return True


# --- the witness search of interval data ----------------------------------------------------

def _gauss_newton_step(X, iu, ju, r_of_s, sw):
    """One damped Gauss-Newton step on the residuals ``sw * r_of_s(s)`` of the pairs (the
    damping takes care of the rigid motions, a null space of the Jacobian)."""
    n, q = X.shape
    d = X[iu] - X[ju]
    s = np.einsum("pk,pk->p", d, d)
    r = sw * r_of_s(s)
    rows = np.arange(len(iu))
    J = np.zeros((len(iu), n, q))
    J[rows, iu] = 2.0 * d * sw[:, None]
    J[rows, ju] = -2.0 * d * sw[:, None]
    J = J.reshape(len(iu), n * q)
    N = J.T @ J
    lam = DAMPING * float(np.trace(N)) / (n * q) + TINY
    try:
        step = np.linalg.solve(N + lam * np.eye(n * q), -(J.T @ r))
    except np.linalg.LinAlgError:
        return X, 0.0
    return X + step.reshape(n, q), float(np.abs(step).max())


def _fit(X, target, weight, *, iterations=20):
    """Gauss-Newton on sum w_ij (|x_i - x_j|^2 - target_ij)^2 over the pairs of weight > 0."""
    n = X.shape[0]
    iu, ju = np.triu_indices(n, 1)
    keep = weight[iu, ju] > 0
    iu, ju = iu[keep], ju[keep]
    sw, t = np.sqrt(weight[iu, ju]), target[iu, ju]
    for _ in range(iterations):
        X, size = _gauss_newton_step(X, iu, ju, lambda s: s - t, sw)
        if not np.isfinite(X).all() or size <= 4 * U * (1.0 + np.abs(X).max()):
            break
    return X


def _cofactors(A: np.ndarray) -> np.ndarray:
    """C (..., q, q) with C[i, j] = d det(A) / d A[i, j] for a stack A (..., q, q), q <= 3."""
    q = A.shape[-1]
    if q == 1:
        return np.ones_like(A)
    if q == 2:
        return np.stack([np.stack([A[..., 1, 1], -A[..., 1, 0]], -1),
                         np.stack([-A[..., 0, 1], A[..., 0, 0]], -1)], -2)
    c = [A[..., :, j] for j in range(3)]
    return np.stack([np.cross(c[1], c[2]), np.cross(c[2], c[0]), np.cross(c[0], c[1])], -1)


def _sign_terms(X, signs):
    """For each required sign: ``g = -sigma det_1 det_2`` (positive when the sign holds) and
    its gradient (m, n, q) with respect to the coordinates."""
    n, q = X.shape
    m = len(signs)
    face = np.array([f for f, _, _ in signs], dtype=np.intp).reshape(m, q)
    apex = np.array([a for _, a, _ in signs], dtype=np.intp).reshape(m, 2)
    sigma = np.array([sg for _, _, sg in signs], dtype=float)
    rows = np.arange(m)
    dets, grads = [], []
    for t in range(2):
        pts = np.concatenate([face[:, 1:], apex[:, t:t + 1]], axis=1)  # (m, q): the columns
        A = np.swapaxes(X[pts] - X[face[:, :1]], 1, 2)  # (m, q, q), column j = pts[j] - f1
        C = _cofactors(A)
        grad = np.zeros((m, n, q))
        for j in range(q):
            np.add.at(grad, (rows, pts[:, j]), C[:, :, j])
        np.add.at(grad, (rows, face[:, 0]), -C.sum(axis=2))
        dets.append(np.einsum("mi,mi->m", A[:, :, 0], C[:, :, 0]))
        grads.append(grad)
    g = -sigma * dets[0] * dets[1]
    G = -sigma[:, None, None] * (dets[1][:, None, None] * grads[0]
                                 + dets[0][:, None, None] * grads[1])
    return g, G


def _pair_normal(n, q, iu, ju, g, r):
    """``(J^T J, J^T r)`` of the pair rows ``J[p, i] = g[p], J[p, j] = -g[p]`` (a row per
    pair, nonzero on the coordinates of its two points), assembled block by block: the
    dense Jacobian's product costs pairs x (n q)^2, this pairs x q^2."""
    m = n * q
    B = np.einsum("pa,pb->pab", g, g).reshape(len(iu), q * q)  # (pairs, q*q)
    a = np.arange(q)
    ca, cb = np.repeat(a, q), np.tile(a, q)  # the q*q components (a, b) of a block
    ri, rj = iu[:, None] * q + ca, ju[:, None] * q + ca  # rows of the blocks' entries
    ci, cj = iu[:, None] * q + cb, ju[:, None] * q + cb
    flat = np.concatenate([ri * m + ci, rj * m + cj, ri * m + cj, rj * m + ci], axis=None)
    N = np.bincount(flat, weights=np.concatenate([B, B, -B, -B], axis=None), minlength=m * m)
    gr = g * r[:, None]
    rows = np.concatenate([iu[:, None] * q + a, ju[:, None] * q + a], axis=None)
    rhs = np.bincount(rows, weights=np.concatenate([gr, -gr], axis=None), minlength=m)
    return N.reshape(m, m), rhs


def _pull(X, lo, hi, *, margin, signs=(), iterations=200, fixed=None, angles=None):
    """Gauss-Newton on the violations of the ranges shrunk by ``margin`` of their widths (the
    squared distances projected onto them, the configuration re-fitted), of the angles'
    cosines likewise (``angles``: as :attr:`_Checks.angles`) and of the required
    orientation signs (``-sigma det_1 det_2`` pushed above a small positive value), until the
    configuration is safely inside the ranges themselves (a millionth of a width clear) with
    every sign held.  ``fixed`` (n bools): points that do not move (exact anchors in place);
    the pairs between two of them are left to the final check."""
    n, q = X.shape
    iu, ju = np.triu_indices(n, 1)
    if fixed is not None and fixed.any():
        keep = ~(fixed[iu] & fixed[ju])
        iu, ju = iu[keep], ju[keep]
        free = np.repeat(~fixed, q)  # the coordinates that move, in (n * q) order
    else:
        free = None
    L, H = lo[iu, ju], hi[iu, ju]
    w = H - L
    tlo, thi = L + margin * w, H - margin * w
    safe_lo, safe_hi = L + 1e-6 * w, H - 1e-6 * w
    sw = 1.0 / np.maximum(w, 1e-12 * max(float(H.max()), TINY))
    size = 2.0 * float(np.abs(X - X.mean(axis=0)).max()) + TINY
    # a sign row is the distance (in coordinates) to the sign's boundary, g / |grad g|, in
    # units comparable to the range rows (a move of d changes s by about 2 size d)
    kappa = 20.0 * size / max(float(np.median(w)), TINY)
    want, safe = 1e-4 * size, 1e-8 * size
    if angles is not None:
        apts, c_lo, c_hi = angles
        cw = np.maximum(c_hi - c_lo, 1e-12)
        ct_lo, ct_hi = c_lo + margin * cw, c_hi - margin * cw
        cs_lo, cs_hi = c_lo + 1e-6 * cw, c_hi - 1e-6 * cw
    for _ in range(iterations):
        d = X[iu] - X[ju]
        s = np.einsum("pk,pk->p", d, d)
        cos = None if angles is None else _cosines(X, apts)
        if signs:
            g, G = _sign_terms(X, signs)
            gn = np.maximum(np.linalg.norm(G.reshape(len(g), -1), axis=1), TINY)
            dist = g / gn
        else:
            dist = np.zeros(0)
        if (((s > safe_lo) & (s < safe_hi)).all() and (dist > safe).all()
                and (cos is None or ((cos > cs_lo) & (cos < cs_hi)).all())):
            break
        r = sw * (s - np.clip(s, tlo, thi))
        N, rhs = _pair_normal(n, q, iu, ju, 2.0 * d * sw[:, None], r)
        if cos is not None:
            out = (cos < ct_lo) | (cos > ct_hi)
            if out.any():
                Ja = angle_rows(X, apts[out]) / cw[out, None]
                N += Ja.T @ Ja
                rhs += Ja.T @ ((cos[out] - np.clip(cos[out], ct_lo[out], ct_hi[out])) / cw[out])
        bad = dist < want
        if bad.any():
            Js = kappa * (G[bad].reshape(int(bad.sum()), n * q) / gn[bad, None])
            N += Js.T @ Js
            rhs += Js.T @ (kappa * (dist[bad] - want))
        if free is not None:
            N, rhs = N[np.ix_(free, free)], rhs[free]
        m = N.shape[0]
        lam = DAMPING * float(np.trace(N)) / m + TINY
        try:
            step = np.linalg.solve(N + lam * np.eye(m), -rhs)
        except np.linalg.LinAlgError:
            break
        if free is not None:
            full = np.zeros(n * q)
            full[free] = step
            step = full
        X = X + step.reshape(n, q)
        if not np.isfinite(X).all():
            break
    return X


def _cosines(X, points):
    """cos of each angle (at, a, b) of ``points`` at the configuration X (1 where undefined)."""
    u, v = X[points[:, 1]] - X[points[:, 0]], X[points[:, 2]] - X[points[:, 0]]
    m = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
    return np.where(m > 0, np.einsum("kq,kq->k", u, v) / np.where(m > 0, m, 1.0), 1.0)


def _flap(X, face, apex, near):
    """The apex and the points joined to it (``near``) on its side of the face's hyperplane:
    what a flip through a hinge moves together."""
    f1 = X[face[0]]
    edges = np.array([X[f] - f1 for f in face[1:]]).reshape(len(face) - 1, X.shape[1])
    normal = np.ones(1) if edges.shape[0] == 0 else np.linalg.svd(edges)[2][-1]
    side = (X - f1) @ normal
    same = np.flatnonzero((np.sign(side) == np.sign(side[apex])) & near[apex])
    return sorted(set(same.tolist()) - set(face) | {int(apex)})


def _standing(X, lo, hi, signs):
    """(violated signs, largest range violation relative to the widths): smaller is better."""
    n = X.shape[0]
    iu, ju = np.triu_indices(n, 1)
    s = squared_distances(X)[iu, ju]
    w = np.maximum(hi[iu, ju] - lo[iu, ju], TINY)
    over = float(np.max(np.maximum(lo[iu, ju] - s, s - hi[iu, ju]) / w))
    bad = int((_sign_terms(X, signs)[0] <= 0).sum()) if signs else 0
    return bad, over


def _flips(X, lo, hi, signs, *, margin, late, rounds=12, tries=8, fixed=None, angles=None):
    """Greedy local search over the discrete flips that continuous steps cannot make: an apex
    of a violated sign (alone, or with the points joined to it by narrow ranges on its side:
    a flap) reflected through its face, then pulled back into the ranges; the best of the
    moves of up to ``tries`` violated signs per round, while the standing improves."""
    iu, ju = np.triu_indices(X.shape[0], 1)
    narrow = np.zeros((X.shape[0],) * 2, dtype=bool)
    w = (hi - lo)[iu, ju]
    tight = w <= 4 * np.median(w)
    narrow[iu[tight], ju[tight]] = narrow[ju[tight], iu[tight]] = True
    best = _standing(X, lo, hi, signs)
    for _ in range(rounds):
        if best[0] == 0 or late():
            break
        g, _ = _sign_terms(X, signs)
        found = None
        for r in np.flatnonzero(g <= 0)[:tries]:
            face, apexes, _ = signs[r]
            for apex in apexes:
                for moved in ([apex], _flap(X, face, apex, narrow)):
                    Y = _pull(reflect(X, face, moved), lo, hi, margin=margin, signs=signs,
                              iterations=50, fixed=fixed, angles=angles)
                    st = _standing(Y, lo, hi, signs)
                    if st < (found[0] if found else best):
                        found = (st, Y)
        if found is None:
            break
        best, X = found
    return _pull(X, lo, hi, margin=margin, signs=signs, fixed=fixed, angles=angles)


def _witness(candidates, lo, hi, checks: _Checks, finish, late=lambda: False, place=None):
    """The first configuration pulled from ``candidates`` into [lo, hi] (with flips for the
    orientation signs) that provably meets ``checks`` (after ``finish``, the alignment to
    anchors), or None.  ``place = (fixed, positions)``: each candidate is first moved onto
    the exact anchors (their rows set to their coordinates), which stay there."""
    fixed = None
    for X0 in candidates:
        if X0 is None or not np.isfinite(X0).all():
            continue
        if place is not None:
            fixed, positions = place
            X0 = _align(X0, {int(i): positions[i] for i in np.flatnonzero(fixed)})[0].copy()
            X0[fixed] = positions[fixed]
        for margin in MARGINS:
            X = _pull(X0, lo, hi, margin=margin, signs=checks.signs, fixed=fixed,
                      angles=checks.angles)
            if _point_meets(finish(X), checks):
                return finish(X)
            if checks.signs and not late():
                X = _flips(X, lo, hi, checks.signs, margin=margin, late=late, fixed=fixed,
                           angles=checks.angles)
                if _point_meets(finish(X), checks):
                    return finish(X)
            if late():
                return None
    return None


# --- the entry point -----------------------------------------------------------------------

def certify(problem, lower, upper, coordinates, *, orientations: Sequence = (),
            members: Sequence = (), subboxes=None, budget: int = 16,
            seconds: float | None = None) -> Certificate:
    """What can be proved about the solution box ``lower, upper`` (problem units) of
    ``problem``: a :class:`Certificate` (see the module docstring).

    ``coordinates``: its embedding; ``orientations``: the signs the solve used;
    ``members``: (lower, upper) of the boxes merged into it (problem units), tried as
    starting points; ``subboxes(k)``: an iterator of up to ``k`` non-empty sub-boxes (a local
    bisection, contracted), tried last; ``seconds``: no new starting point after this long.
    """
    deadline = None if seconds is None else time.perf_counter() + seconds
    with np.errstate(over="ignore", invalid="ignore", divide="ignore", under="ignore"):
        return _certify(problem, lower, upper, coordinates, orientations=orientations,
                        members=members, subboxes=subboxes, budget=budget, deadline=deadline)


def _certify(problem, lower, upper, coordinates, *, orientations, members, subboxes,
             budget, deadline) -> Certificate:
    n, q = problem.n, problem.dimension
    iu, ju = np.triu_indices(n, 1)
    measured = problem.measured[iu, ju]
    p_lo, p_hi = problem.lower[iu, ju], problem.upper[iu, ju]
    exact = measured & (p_lo == p_hi)
    # the ranges a configuration of the box must meet: the problem's, and the box's except on
    # exact pairs (the box holds the exact value up to the rounding of the solver's unit)
    t_lo = np.where(exact, p_lo, np.maximum(p_lo, lower[iu, ju]))
    t_hi = np.where(exact, p_hi, np.minimum(p_hi, upper[iu, ju]))
    if (t_lo > t_hi).any():
        return _no("the box misses a range of the problem (rounding of the solver's unit)")
    signs = tuple((tuple(o.face), tuple(o.apexes), int(o.sign)) for o in orientations
                  if o.sign != 0)
    angles = all_angles(problem)
    checks = _Checks(iu, ju, t_lo, t_hi, signs, cos_table(angles) if angles else None)
    if n < q + 1:
        return _no(f"fewer than {q + 1} points: the gauge of {q}-D cannot be fixed")
    k = n * q - q * (q + 1) // 2
    anchors = problem.anchors

    # exact anchors in place: the witness keeps them at their coordinates (the pairs among
    # them, met by construction, would otherwise dominate the pull) and is in their frame
    exact_anchors = [i for i in anchors if not problem.anchor_sigma.get(i)]
    place = None
    if len(exact_anchors) >= 2:
        fixed = np.zeros(n, dtype=bool)
        fixed[exact_anchors] = True
        positions = np.zeros((n, q))
        for i in exact_anchors:
            positions[i] = anchors[i]
        place = (fixed, positions)

    def finish(X):
        if place is not None:
            return X
        return _align(X, anchors)[0]  # a witness: proved where it ends up

    if not exact.any():
        T_lo, T_hi = np.zeros((n, n)), np.zeros((n, n))
        T_lo[iu, ju] = T_lo[ju, iu] = t_lo
        T_hi[iu, ju] = T_hi[ju, iu] = t_hi

        def late():
            return deadline is not None and time.perf_counter() > deadline

        def candidates():
            yield np.asarray(coordinates, dtype=float)
            for mlo, mhi in members:
                if late():
                    return
                yield embed_box(mlo, mhi, q, input_lower=problem.lower,
                                input_upper=problem.upper)[0]
            if subboxes is not None:
                for slo, shi in subboxes(budget):
                    if late():
                        return
                    yield embed_box(slo, shi, q, input_lower=problem.lower,
                                    input_upper=problem.upper)[0]

        X = _witness(candidates(), T_lo, T_hi, checks, finish, late, place)
        if X is None:
            tried = f"{len(members)} member boxes" + (
                f", up to {budget} sub-boxes" if subboxes is not None else "")
            if late():
                tried += ", until the time budget ran out"
            return _no("no configuration found in the box within the budget (the embedding, "
                       f"{tried})")
        return Certificate(FEASIBLE, "", X, 0.0)
    cert = _certify_exact(problem, lower, upper, coordinates, checks, exact, k)
    if cert.coordinates is None:
        return cert
    X, radius = _align(cert.coordinates, anchors, cert.radius)
    cert.coordinates, cert.radius = X, radius
    # the reported signs follow the one degeneracy rule: it must read the proved ones
    for face, apexes, sign in signs:
        if orientation_sign(X, face, apexes) != sign:
            return _no(f"an orientation determinant of face {face} is below the degeneracy "
                       "rule of the reported signs (a point almost on the face)")
    return cert


def _align(X: np.ndarray, anchors, radius: float = 0.0) -> tuple[np.ndarray, float]:
    """X in the anchors' frame (:func:`locsolve.embed.align_to_anchors`) and the radius of the
    aligned coordinates, given ``radius`` for X: each within it of an exact rigid motion of
    the proved configuration (:func:`locsolve.certify.motion.moved_radius`: the rotation's mixing
    of the coordinates, the rounding of the transform and the departure of the computed
    rotation from an orthogonal one)."""
    if not anchors:
        return X, radius
    from locsolve.embed import kabsch

    idx = sorted(anchors)
    Y = np.array([anchors[i] for i in idx], dtype=float)
    q = X.shape[1]
    if len(idx) == 1:  # a translation: (X - X[i]) I + Y[0]
        out = X - X[idx[0]] + Y[0]
        return out, moved_radius(X, np.eye(q), radius, origin=X[idx[0]], shift=Y[0])
    R, t = kabsch(X[idx], Y)
    out = X @ R + t
    return out, moved_radius(X, R, radius, shift=t)


def _certify_exact(problem, lower, upper, coordinates, checks, exact, k):
    n, q = problem.n, problem.dimension
    iu, ju = checks.iu, checks.ju
    # units: a power of 4 near the scale, so that values and coordinates convert exactly
    top = float(np.max(checks.hi[exact])) if exact.any() else float(np.max(checks.hi))
    m = int(round(math.log(max(top, TINY), 4)))
    unit, length = 4.0 ** m, 2.0 ** m
    lo_s, hi_s = checks.lo / unit, checks.hi / unit
    if not (np.array_equal(lo_s * unit, checks.lo) and np.array_equal(hi_s * unit, checks.hi)):
        return _no("squared distances too small to be scaled exactly (subnormal numbers)")
    scaled = _Checks(iu, ju, lo_s, hi_s, checks.signs, checks.angles)
    B_lo, B_hi = np.zeros((n, n)), np.zeros((n, n))
    B_lo[iu, ju] = B_lo[ju, iu] = np.minimum(lower[iu, ju], checks.lo) / unit
    B_hi[iu, ju] = B_hi[ju, iu] = np.maximum(upper[iu, ju], checks.hi) / unit
    n_exact = int(exact.sum())
    square = n_exact >= k
    if square:
        box = _gauge_box(B_lo, B_hi, q)
        if box is None:
            return _no("the box does not fix a gauge (no two points surely apart, or every "
                       "point possibly on their line or plane): a degenerate pose")
        Xlo, Xhi, free, gauge = box
    else:
        got = _own_gauge(np.asarray(coordinates, dtype=float))
        if got is None:
            return _no("a degenerate pose: the embedding is flat")
        gauge, free = got
    Z = _to_gauge(np.asarray(coordinates, dtype=float) / length, gauge)
    if not square:  # mixed data: first the other pairs strictly inside their ranges
        T_lo, T_hi = np.zeros((n, n)), np.zeros((n, n))
        T_lo[iu, ju] = T_lo[ju, iu] = lo_s
        T_hi[iu, ju] = T_hi[ju, iu] = hi_s
        Z = _pull(Z, T_lo, T_hi, margin=MARGINS[0], signs=checks.signs, angles=checks.angles)
    # then every exact pair fitted (the others held where they are, loosely)
    ex_i, ex_j = iu[exact], ju[exact]
    target = squared_distances(Z)
    target[ex_i, ex_j] = target[ex_j, ex_i] = lo_s[exact]
    weight = np.full((n, n), 0.0 if square else 1e-6)
    weight[ex_i, ex_j] = weight[ex_j, ex_i] = 1.0
    Z = _to_gauge(_fit(Z, target, weight, iterations=20), gauge)
    z = Z[free]
    pairs_all = np.stack([iu, ju], axis=1)
    sys_all = _System(free, pairs_all, lo_s)
    J = sys_all.jacobian(z)
    # square or over-determined: k exact pairs; mixed: every exact pair, then others
    order = (np.flatnonzero(exact) if square
             else np.concatenate([np.flatnonzero(exact), np.flatnonzero(~exact)]))
    rows = _select_rows(J[order], n_exact, k)
    if rows is None:
        return _no("singular Jacobian: the exact distances do not fix the configuration to "
                   "first order (a singular pose, or a flex)")
    chosen = order[rows]
    if not square and exact[chosen].sum() < n_exact:
        return _no("singular Jacobian: the exact pairs are dependent at this pose")
    rhs = lo_s[chosen].copy()
    extra = ~exact[chosen]
    if extra.any():  # mixed data: the other chosen pairs fixed at their current values
        s_now = squared_distances(Z)[iu[chosen[extra]], ju[chosen[extra]]]
        inside = (s_now > lo_s[chosen[extra]]) & (s_now < hi_s[chosen[extra]])
        if not inside.all():
            return _no("no configuration found in the box: the exact pairs could not be met "
                       "with the other pairs inside their ranges")
        rhs[extra] = s_now
    system = _System(free, pairs_all[chosen], rhs)
    z = system.newton(z)
    Jz = system.jacobian(z)
    cond = np.linalg.cond(Jz)
    if not np.isfinite(cond) or cond > MAX_CONDITION:
        return _no(f"singular Jacobian: condition number {cond:.3g} at the solution (a "
                   "singular pose, or a flex)")
    M = np.linalg.inv(Jz)
    found = _existence(system, z, M)
    if found is None:
        return _no("the Krawczyk test failed around the embedding (an ill-conditioned "
                   f"Jacobian, condition number {cond:.3g}, or no solution near it)")
    (ylo, yhi), (klo, khi) = found
    kind = UNIQUE if square else FEASIBLE
    if square:
        dlo, dhi = np.minimum(Xlo[free], ylo), np.maximum(Xhi[free], yhi)
        if not _uniqueness(system, z, M, dlo, dhi):
            return _no("more than one configuration may lie in the box: the Jacobian is not "
                       "provably regular over it (a near-singular pose, or nearby solutions)")
    skip = exact.copy()  # the exact pairs: the chosen hold at z*, the rest are judged below
    skip[chosen] = True
    Ylo, Yhi = system.full(klo), system.full(khi)
    fails = _box_meets(Ylo, Yhi, scaled, skip=skip)
    if fails is not None:
        return _no(f"the proved configuration is not shown inside the box ({fails}: its "
                   "enclosure reaches past the box's range or an orientation)")
    c, r = mid_rad(klo, khi)
    rest = exact.copy()
    rest[chosen] = False
    Zc = system.full(c)
    if rest.any():
        W = _exact_witness(Zc * length, checks)
        radius = 0.0
        why = ""
        if W is None and q == 2:
            W, radius, why = planar_witness(Zc * length, checks, _frames(checks, n))
        if W is None and q == 3:
            W, radius, why = spatial_witness(Zc * length, checks, _triangles(checks, n))
        if W is None:
            return _no(f"at most one configuration: {k} of the {n_exact} exact pairs have "
                       "exactly one solution in the box, but floating point cannot prove that "
                       f"the other {int(rest.sum())} hold exactly (no rational configuration "
                       "meets them: its coordinates are irrational, or the data are not "
                       "exactly consistent and have no configuration at all"
                       + (f"; exact arithmetic with square roots: {why}" if why else "") + ")")
        return Certificate(kind, "", W, radius)
    W = _exact_witness(Zc * length, checks)
    if W is not None:
        return Certificate(kind, "", W, 0.0)
    radius = float(up(np.max(r) * length)) if r.size else 0.0
    return Certificate(kind, "", Zc * length, radius)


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


def _frames(checks: _Checks, n: int, starts_tried: int = 3) -> list:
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


def _triangles(checks: _Checks, n: int, tried: int = 3) -> list:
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


def _exact_witness(X: np.ndarray, checks: _Checks) -> np.ndarray | None:
    """``X`` rounded to dyadic grids, coarsest first: the first one that meets every range
    and sign exactly (exact rational arithmetic), or None."""
    top = float(np.abs(X).max())
    if top == 0 or not np.isfinite(top):
        return None
    e_top = math.frexp(top)[1]
    exact = checks.lo == checks.hi
    for e in range(e_top, e_top - 54, -1):
        h = math.ldexp(1.0, e)
        W = np.round(X / h) * h
        s = squared_distances(W)[checks.iu, checks.ju]
        if (s != checks.lo)[exact].any():  # a filter only: the proof is _point_meets
            continue
        if _point_meets(W, checks):
            return W
    return None
