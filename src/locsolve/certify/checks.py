"""Rigorous checks of a configuration, or of every configuration in a coordinate box, against
what a certificate requires (:mod:`locsolve.certify.certificate`): every pair's squared
distance in its range, every angle's cosine in its interval and every orientation
determinant of the required sign.

Outward-rounded interval arithmetic (:mod:`locsolve.bounds.interval`) throughout; for a single
configuration, exact rational arithmetic where an interval is inconclusive.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from locsolve.bounds.interval import angles_hold, iv_angle_terms, iv_det, iv_sqdist, iv_sub
from locsolve.embed import realized_signs


@dataclass
class Checks:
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
    #: the triangles whose orientation signed angles decide, ``(points (k, 3), sign (k,))``
    #: of :func:`locsolve.angles.triangles`, or None: every one turning the way its sign says
    #: (``mirror``: or every one the other way, the mirror image being as good where no
    #: anchors fix the handedness; :func:`locsolve.certify.certificate.certify` then reports
    #: the mirror image)
    triangles: tuple | None = None
    mirror: bool = True

    def square(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` as symmetric (n, n) matrices (0 on the diagonal)."""
        lo, hi = np.zeros((n, n)), np.zeros((n, n))
        lo[self.iu, self.ju] = lo[self.ju, self.iu] = self.lo
        hi[self.iu, self.ju] = hi[self.ju, self.iu] = self.hi
        return lo, hi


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


def _handedness(sides: np.ndarray, want: np.ndarray, mirror: bool) -> int:
    """+1 where every triangle turns as its sign says, -1 where every one turns the other way
    and the mirror image is allowed, else 0 (``sides``: each triangle's turn, 0 undecided)."""
    turn = sides * want
    if (turn == 1).all():
        return 1
    if mirror and (turn == -1).all():
        return -1
    return 0


def _triangle_dets(Xlo, Xhi, pts):
    """Enclosures (lo, hi) of det [x_b - x_at, x_c - x_at] for each triangle (at, b, c) over
    the coordinate box (2-D)."""
    p, b, c = pts.T
    cols = [[iv_sub((Xlo[v, r], Xhi[v, r]), (Xlo[p, r], Xhi[p, r])) for r in range(2)]
            for v in (b, c)]
    return iv_det(cols)


def handedness(Xlo, Xhi, tri, *, mirror: bool = True, exact: bool = False) -> int:
    """How every configuration of the coordinate box turns the signed angles' triangles
    ``tri`` (:attr:`Checks.triangles`; :func:`_handedness`; 1 without triangles);
    ``exact``: a single configuration (``Xlo`` is ``Xhi``), its undecided determinants
    decided in rational arithmetic."""
    if tri is None:
        return 1
    pts, want = tri
    lo, hi = _triangle_dets(Xlo, Xhi, pts)
    sides = np.where(lo > 0, 1, np.where(hi < 0, -1, 0))
    if exact:
        for k in np.flatnonzero(sides == 0):
            d = _exact_det(Xlo, (int(pts[k, 0]), int(pts[k, 1])), int(pts[k, 2]))
            sides[k] = 1 if d > 0 else -1 if d < 0 else 0
    return _handedness(sides, np.asarray(want), mirror)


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


def box_meets(Xlo, Xhi, checks: Checks, skip=None) -> str | None:
    """None when every configuration with coordinates in the box meets ``checks`` (pairs in
    ``skip`` excepted), else what fails."""
    s_lo, s_hi = iv_sqdist(Xlo, Xhi, checks.iu, checks.ju)
    ok = (s_lo >= checks.lo) & (s_hi <= checks.hi)
    if skip is not None:
        ok |= skip
    if not ok.all():
        return f"pair {int(np.flatnonzero(~ok)[0])}"
    if handedness(Xlo, Xhi, checks.triangles, mirror=checks.mirror) == 0:
        return "the turn of a signed angle"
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


def point_meets(X: np.ndarray, checks: Checks) -> bool:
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
    if handedness(X, X, checks.triangles, mirror=checks.mirror, exact=True) == 0:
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
