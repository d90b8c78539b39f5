"""The square system of a certificate of exact data (:mod:`locsolve.certify.certificate`):
``F(z) = s_E(z) - S_E`` on gauge-fixed coordinates ``z``, the Krawczyk proofs of a zero
(existence, by epsilon-inflation) and of at most one zero in a box (uniqueness), the choice of
its ``k`` well-conditioned pairs, and the gauge that fixes ``z`` (from the solution box, or
read off a configuration; a configuration is moved into it by
:func:`locsolve.certify.gauge.to_gauge` with these roles).
"""

from __future__ import annotations

import math

import numpy as np

from locsolve.bounds.interval import abs_mul, down, iv_sqdist, iv_sub, mid_rad, mul_real_interval, up, widen
from locsolve.bounds.newton import coordinate_box, signed_y, y_sides
from locsolve.compiled import load
from locsolve.embed import squared_distances
from locsolve.numerics import ATOL, MIN_AXIS, TINY, U

#: the compiled ``select_rows`` (``_certify.c``), or None (not built, or
#: ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve.certify._certify", "select_rows", "krawczyk")


class System:
    """``F(z) = s_E(z) - S_E`` on the free gauge coordinates ``z`` (``free`` mask of (n, q)).

    The pairs' coordinates are gathered straight from ``z`` padded with one 0 (the fixed
    gauge coordinates), and a Jacobian is scattered into one extra column that takes the
    fixed coordinates' entries and is dropped (a certificate asks a system for a dozen
    Jacobians and Krawczyk images).
    """

    def __init__(self, free: np.ndarray, pairs: np.ndarray, rhs: np.ndarray):
        self.free = free
        self.n, self.q = free.shape
        self.k = int(free.sum())
        self.pairs = pairs
        self.rhs = rhs
        self.col = np.full(free.shape, -1)
        self.col[free] = np.arange(self.k)
        # X = pad(z)[at]: the fixed coordinates read (and the Jacobians write) index k
        at = np.where(free, self.col, self.k)
        self._ai, self._aj = at[pairs[:, 0]], at[pairs[:, 1]]
        self._rows = np.arange(len(pairs))[:, None]
        self._ai_c = np.ascontiguousarray(self._ai, dtype=np.int64)
        self._aj_c = np.ascontiguousarray(self._aj, dtype=np.int64)

    def full(self, z):
        X = np.zeros((self.n, self.q))
        X[self.free] = z
        return X

    def _padded(self, z):
        zp = np.zeros(self.k + 1)
        zp[:self.k] = z
        return zp

    def _differences(self, z):
        """``X[i] - X[j]`` of every pair (pairs, q), ``X = full(z)``."""
        zp = self._padded(z)
        return zp[self._ai] - zp[self._aj]

    def _scatter(self, at_i, at_j):
        """The (pairs, k) matrix with ``at_i`` (pairs, q) at the columns of the pairs' first
        points and ``at_j`` at the second's (no two at one place: i != j)."""
        J = np.zeros((len(self.pairs), self.k + 1))
        J[self._rows, self._ai] = at_i
        J[self._rows, self._aj] = at_j
        return J[:, :self.k].copy()

    def jacobian(self, z):
        D = 2.0 * self._differences(z)
        return self._scatter(D, -D)

    def residual(self, z):
        d = self._differences(z)
        return np.einsum("pk,pk->p", d, d) - self.rhs

    def newton(self, z, iterations: int = 12):
        for _ in range(iterations):
            d = self._differences(z)  # the Jacobian's and the residual's, computed once
            D = 2.0 * d
            try:
                step = np.linalg.solve(self._scatter(D, -D),
                                       -(np.einsum("pk,pk->p", d, d) - self.rhs))
            except np.linalg.LinAlgError:
                return z
            if not np.isfinite(step).all():
                return z
            z = z + step
            if np.abs(step).max() <= 4 * U * (1.0 + np.abs(z).max()):
                break
        return z

    def _interval_jacobian(self, lo, hi):
        """Midpoint-radius enclosure of J over the box [lo, hi] of z: at (p, col of i)
        ``2 [d_lo, d_hi]``, at (p, col of j) ``-2 [d_lo, d_hi] = [-2 d_hi, -2 d_lo]``."""
        zlo, zhi = self._padded(lo), self._padded(hi)
        dlo, dhi = iv_sub((zlo[self._ai], zhi[self._ai]), (zlo[self._aj], zhi[self._aj]))
        Dlo, Dhi = 2.0 * dlo, 2.0 * dhi
        return mid_rad(self._scatter(Dlo, -Dhi), self._scatter(Dhi, -Dlo))

    def krawczyk(self, z, M, lo, hi):
        """Krawczyk image ``K = z - M F(z) + (I - M J([lo, hi])) ([lo, hi] - z)`` as (lo, hi),
        and an upper bound of ``|| I - M J([lo, hi]) ||_inf``.  ``z`` must lie in [lo, hi].

        Every product's sums added in order (:func:`_dot`), so that ``_certify.c``'s
        ``krawczyk`` (run where it is built, :data:`compiled`) is bitwise this one."""
        k = self.k
        if compiled is not None and k > 0 and len(self.pairs) == k:
            klo, khi = np.empty(k), np.empty(k)
            norm = compiled.krawczyk(*_contiguous(z, M, lo, hi, self.rhs), self._ai_c,
                                     self._aj_c, U, TINY, klo, khi)
            return (klo, khi), norm
        return self._krawczyk(z, M, lo, hi)

    def _krawczyk(self, z, M, lo, hi):
        """:meth:`krawczyk` in numpy: the compiled one's reference."""
        k = self.k
        zp = self._padded(z)
        s_lo, s_hi = iv_sqdist(zp, zp, self._ai, self._aj)
        fc, fr = mid_rad(down(s_lo - self.rhs), up(s_hi - self.rhs))
        Jc, Jr = self._interval_jacobian(lo, hi)
        MJc, MJr = mul_real_interval(M, Jc, Jr, _dot)
        Rc = np.eye(k) - MJc
        Rr = (MJr + U * np.abs(Rc)) * (1.0 + 4 * U) + TINY
        vc, vr = mid_rad(down(lo - z), up(hi - z))
        Rv_c, Rv_r = mul_real_interval(Rc, vc, np.zeros(k), _dot)
        Rv_r = Rv_r + abs_mul(np.abs(Rc), vr, _dot) + abs_mul(Rr, up(np.abs(vc) + vr), _dot)
        mc, mr = mul_real_interval(M, fc, fr, _dot)
        Kc = (z - mc) + Rv_c
        Kr = ((mr + Rv_r) * (1.0 + 8 * U)
              + 4 * U * (np.abs(z) + np.abs(mc) + np.abs(Rv_c)) + TINY)
        norm = float(np.max(abs_mul(np.abs(Rc) + Rr, np.ones(k), _dot))) if k else 0.0
        return (down(Kc - Kr), up(Kc + Kr)), up(norm * (1.0 + 4 * U))


def _contiguous(*arrays):
    return [np.ascontiguousarray(a, dtype=np.float64) for a in arrays]


def _dot(A, B):
    """``A @ B`` (B a vector or a matrix) with every sum added in order from its first term
    (cumsum's running sums: BLAS leaves the order, and fused multiply-adds, to the build),
    the reference of the compiled Krawczyk operator."""
    if A.shape[-1] == 0:
        return np.zeros(A.shape[:-1] + B.shape[1:])
    if B.ndim == 1:
        return _row_sums(A * B)
    return np.cumsum(A[:, :, None] * B[None], axis=1)[:, -1]


def existence(system: System, z, M, rounds: int = 8):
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


def uniqueness(system: System, z, M, lo, hi, rounds: int = 8) -> bool:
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


def _row_sums(A):
    """Each row's sum (the last axis) added in order from its first entry: ``cumsum``'s
    running sums, which fix the order (``add.reduce`` and BLAS leave it to the build), so
    the compiled :func:`select_rows` is bitwise this one."""
    return np.cumsum(A, axis=-1)[..., -1]


def select_rows(J: np.ndarray, forced: int, k: int) -> np.ndarray | None:
    """``k`` rows of ``J`` chosen by Gram-Schmidt with pivoting on the row norms (the first
    ``forced`` rows first, in that way too); None when fewer than k are independent.

    Every sum added in order (:func:`_row_sums`), so that ``_certify.c``'s ``select_rows``
    (run where it is built, :data:`compiled`) is bitwise this; each row's norm does not
    depend on which rows are candidates, so every row of the group is measured at once and
    the ones already taken are ruled out (-1 is below every norm, and a NaN stays the first
    maximum, as ``argmax`` takes it)."""
    if compiled is not None and J.shape[0] > 0 and J.shape[1] > 0:
        out = np.empty(max(k, 0), dtype=np.int64)
        got = compiled.select_rows(np.ascontiguousarray(J, dtype=np.float64), int(forced),
                                   int(k), TINY, out)
        return out.astype(np.intp) if got == k else None
    return _select_rows(J, forced, k)


def _select_rows(J: np.ndarray, forced: int, k: int) -> np.ndarray | None:
    """:func:`select_rows` in numpy: the compiled one's reference."""
    sqrt = np.sqrt
    R = J / np.maximum(sqrt(_row_sums(J * J))[:, None], TINY)
    chosen: list[int] = []
    avail = np.ones(len(J), dtype=bool)
    for start, stop in ((0, forced), (forced, len(J))):
        while len(chosen) < k and stop > start:
            G = R[start:stop]
            norms = np.where(avail[start:stop], sqrt(_row_sums(G * G)), -1.0)
            i = int(norms.argmax())
            if norms[i] < 1e-10:  # no row left (-1), or none independent of the chosen
                break
            j = start + i
            r = R[j]
            v = r / sqrt(_row_sums(r * r))
            R -= _row_sums(R * v)[:, None] * v
            chosen.append(j)
            avail[j] = False
    return np.array(chosen) if len(chosen) == k else None


# --- gauge -----------------------------------------------------------------------------------

def _coordinate_box_1d(lo, hi):
    """:func:`locsolve.bounds.newton.coordinate_box` of a line (q = 1), which that one does
    not do: only a certificate needs it (the solver's Newton step and spreads are 2-D, 3-D)."""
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


def gauge_box(lo, hi, q):
    """(Xlo, Xhi, free, gauge) for the box in scaled units, None when no full gauge."""
    box = _coordinate_box_1d(lo, hi) if q == 1 else coordinate_box(lo, hi, q)
    if box is None or any(g is None for g in box[3]):
        return None
    return box


def own_gauge(X: np.ndarray):
    """A gauge read off a configuration: the farthest pair, then the points farthest from
    the line (and plane) of the chosen ones (best conditioned for the square system, where
    :func:`locsolve.certify.gauge.roles` takes the first points in index order, so that
    reported solutions compare), and the mask of its free coordinates."""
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
