"""Exact arithmetic in a tower of square roots, K_k = K_{k-1}(sqrt g_k) over K_0 = Q, and the
witnesses it gives: a configuration of over-determined exact 2-D data whose coordinates are
not rational (a point placed from two others at an irrational height), and its 3-D
counterpart (:func:`spatial_witness`: each point from three placed ones).

An element of level k is a Fraction (k = 0) or ``(k, a, b)``, the number ``a + b sqrt(g_k)``
with ``a``, ``b`` of lower levels.  Each generator ``g_k`` is a positive element of K_{k-1}
that is not a square there (:meth:`Tower.sqrt` finds a square root in the tower when there is
one, by denesting, and only otherwise adds a generator), so each step is a quadratic extension
and the inverse of a non-zero element exists (its conjugate over its norm).  The proofs do not
rest on that: :meth:`Tower.sign` is exact for the real number represented whatever the
representation (``a + b sqrt g``, g > 0: the sign of ``a`` and ``b`` where they agree, else
that of ``a^2 - g b^2`` times the sign of ``a``, recursively), and equality is
``sign(x - y) == 0``.

:func:`planar_witness` rebuilds the configuration from a frame (one point at the origin, a
neighbour at rational coordinates when its squared distance is a sum of two rational squares,
else on the x axis) by trilateration over exact pairs, each point from two placed ones, on the
side the embedding says; each point adds at most one square root (of its squared height over
the parents' line, relative to their squared distance).  Every range and sign is then checked
exactly.  The reported floats come with a radius from exact rational interval evaluation
(integer square roots at 2^-bits).
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import numpy as np

#: the most square roots a witness may use (a product costs about 3^k Fraction products)
MAX_ROOTS = 6
#: bits of the rational enclosures of the square roots (doubled while too wide)
PRECISION = 128

_ZERO = Fraction(0)


def level(x) -> int:
    return 0 if isinstance(x, Fraction) else x[0]


class Tower:
    """The generators g_1, ..., g_k of K_k (``g[i]`` an element of level <= i)."""

    def __init__(self):
        self.g: list = []
        self._root_bounds: dict = {}

    # --- arithmetic ---

    @staticmethod
    def const(c) -> Fraction:
        return Fraction(c)

    @staticmethod
    def _make(k, a, b):
        if isinstance(b, Fraction) and b == 0:
            return a
        return (k, a, b)

    def add(self, x, y):
        if level(x) < level(y):
            x, y = y, x
        if level(x) == 0:
            return x + y
        k, a, b = x
        if level(y) < k:
            return (k, self.add(a, y), b)
        return self._make(k, self.add(a, y[1]), self.add(b, y[2]))

    def neg(self, x):
        if level(x) == 0:
            return -x
        return (x[0], self.neg(x[1]), self.neg(x[2]))

    def sub(self, x, y):
        return self.add(x, self.neg(y))

    def scale(self, x, c):
        c = Fraction(c)
        if level(x) == 0:
            return x * c
        if c == 0:
            return _ZERO
        return (x[0], self.scale(x[1], c), self.scale(x[2], c))

    def mul(self, x, y):
        if level(x) < level(y):
            x, y = y, x
        if level(x) == 0:
            return x * y
        k, a, b = x
        if level(y) < k:
            return self._make(k, self.mul(a, y), self.mul(b, y))
        _, c, e = y
        # (a + b r)(c + e r) = (a c + g b e) + (a e + b c) r, r = sqrt g_k
        return self._make(k, self.add(self.mul(a, c), self.mul(self.mul(b, e), self.g[k - 1])),
                          self.add(self.mul(a, e), self.mul(b, c)))

    def conj_norm(self, x):
        """(conjugate, norm) over the level below: x conj = norm, of lower level."""
        k, a, b = x
        return (k, a, self.neg(b)), self.sub(self.mul(a, a), self.mul(self.mul(b, b),
                                                                      self.g[k - 1]))

    def inv(self, x):
        if level(x) == 0:
            return 1 / x  # ZeroDivisionError for 0
        c, n = self.conj_norm(x)
        return self.mul(c, self.inv(n))

    @staticmethod
    def rational(x) -> Fraction | None:
        return x if level(x) == 0 else None

    # --- the sign, exactly ---

    def sign(self, x) -> int:
        """The sign (-1, 0, +1) of the real number x, exactly."""
        if level(x) == 0:
            return (x > 0) - (x < 0)
        _k, a, b = x
        sa, sb = self.sign(a), self.sign(b)
        if sa == sb or sb == 0:
            return sa
        if sa == 0:
            return sb
        _, n = self.conj_norm(x)  # a^2 - g b^2
        return sa * self.sign(n)

    def equal(self, x, y) -> bool:
        return self.sign(self.sub(x, y)) == 0

    # --- square roots ---

    def root_in(self, x, top: int | None = None):
        """A square root of x >= 0 in K_top (default: the whole tower), or None."""
        top = len(self.g) if top is None else top
        if self.sign(x) < 0:
            return None
        if level(x) == 0:
            root = _rational_sqrt(x)
            if root is not None or top == 0:
                return root
        if self.sign(x) == 0:
            return _ZERO
        if top == 0:
            return None
        if level(x) < top:
            r = self.root_in(x, top - 1)
            if r is not None:
                return r
            # x = g_top y^2: sqrt x = y sqrt g_top
            y = self.root_in(self.mul(x, self.inv(self.g[top - 1])), top - 1)
            return None if y is None else self._make(top, _ZERO, y)
        k, a, b = x
        # (c + e r)^2 = x: c^2 + g e^2 = a, 2 c e = b; m^2 = a^2 - g b^2, c^2 = (a +- m) / 2
        _, n = self.conj_norm(x)
        m = self.root_in(n, k - 1)
        if m is None:
            return None
        for cand in (self.add(a, m), self.sub(a, m)):
            c = self.root_in(self.scale(cand, Fraction(1, 2)), k - 1)
            if c is None or self.sign(c) == 0:
                continue
            e = self.mul(b, self.inv(self.scale(c, 2)))
            r = self._make(k, c, e)
            if self.equal(self.mul(r, r), x):
                return r if self.sign(r) >= 0 else self.neg(r)
        return None

    def sqrt(self, x):
        """sqrt(x) for x >= 0 (an element), adding a generator when the tower has none; None
        above :data:`MAX_ROOTS` generators."""
        if self.sign(x) < 0:
            raise ValueError("square root of a negative number")
        r = self.root_in(x)
        if r is not None:
            return r
        if len(self.g) >= MAX_ROOTS:
            return None
        self.g.append(x)
        k = len(self.g)
        return (k, _ZERO, Fraction(1))

    # --- enclosures ---

    def enclose(self, x, bits: int = PRECISION) -> tuple[Fraction, Fraction]:
        """Rational bounds lo <= x <= hi."""
        if level(x) == 0:
            return x, x
        k, a, b = x
        alo, ahi = self.enclose(a, bits)
        blo, bhi = self.enclose(b, bits)
        rlo, rhi = self._root(k, bits)
        prods = [blo * rlo, blo * rhi, bhi * rlo, bhi * rhi]
        return alo + min(prods), ahi + max(prods)

    def _root(self, k: int, bits: int):
        key = (k, bits)
        if key not in self._root_bounds:
            glo, ghi = self.enclose(self.g[k - 1], bits)
            glo = max(glo, _ZERO)
            scale = 1 << bits
            # isqrt(floor(v 4^b)) / 2^b <= sqrt v <= (isqrt(ceil(v 4^b)) + 1) / 2^b
            lo = Fraction(math.isqrt(math.floor(glo * scale * scale)), scale)
            hi = Fraction(math.isqrt(math.ceil(ghi * scale * scale)) + 1, scale)
            self._root_bounds[key] = (lo, hi)
        return self._root_bounds[key]


def _rational_sqrt(r: Fraction) -> Fraction | None:
    p, q = r.numerator, r.denominator
    if p < 0:
        return None
    a, b = math.isqrt(p), math.isqrt(q)
    if a * a == p and b * b == q:
        return Fraction(a, b)
    return None


# --- the planar witness ----------------------------------------------------------------------

def planar_witness(X: np.ndarray, checks, frames) -> tuple[np.ndarray | None, float, str]:
    """``(W, radius, why)``: the floats of an exact configuration in a tower of square roots
    that meets every range and sign of ``checks`` (a :class:`locsolve.certify.checks.Checks`,
    exact pairs with lo == hi), and a radius covering their rounding; ``(None, nan, why)``
    when none is found.

    ``X``: the approximate configuration (its sides pick the branch at each trilateration);
    ``frames``: ``(a0, b0, start)`` to try, ``start`` the coordinates of b0 as a pair of
    Fractions, or None for (sqrt s_{a0 b0}, 0)."""

    def start(T, value, frame):
        a0, b0, at = frame
        if at is None:
            root = T.sqrt(value[a0, b0])
            if root is None:
                return None, _too_many_roots()
            d = (root, _ZERO)
        else:
            d = (Fraction(at[0]), Fraction(at[1]))
        return {a0: (_ZERO, _ZERO), b0: d}, ""

    return _prove(X, checks, frames, start, _place,
                  "no frame from which trilateration over the exact pairs reaches every point")


def exact_values(checks) -> dict:
    exact = checks.lo == checks.hi
    value = {}
    for p in np.flatnonzero(exact):
        i, j = int(checks.iu[p]), int(checks.ju[p])
        value[i, j] = value[j, i] = Fraction(float(checks.lo[p]))
    return value


def _prove(X, checks, frames, start, place, why):
    """The witness search of :func:`planar_witness` and :func:`spatial_witness`: for each
    frame, ``start(T, value, frame)`` places the frame's points, ``place`` each next one;
    the first configuration that meets every range and sign exactly is the witness."""
    value = exact_values(checks)
    for frame in frames:
        T = Tower()
        try:
            P, why_not = start(T, value, frame)
            if P is not None:
                P, why_not = _grow(T, X, value, P, place)
        except ZeroDivisionError:  # a norm of zero: cannot happen in a proper tower
            P, why_not = None, "a division by zero in the tower"
        if P is None:
            why = why_not
            continue
        fails = _meets(T, P, checks)
        if fails is not None:
            why = (f"the configuration rebuilt in exact arithmetic (with {len(T.g)} square "
                   f"roots) misses {fails}")
            continue
        return (*_floats(T, P, X.shape), "")
    return None, math.nan, why


def _too_many_roots() -> str:
    return f"more than {MAX_ROOTS} square roots needed (the limit of the exact witness)"


def _grow(T: Tower, X, value, P: dict, place):
    """Every other point placed by ``place`` (from placed ones it has exact pairs to), as a
    list in point order, or (None, why)."""
    n = X.shape[0]
    while len(P) < n:
        for p in range(n):
            if p in P:
                continue
            got = place(T, X, value, P, p)
            if got == "roots":
                return None, _too_many_roots()
            if got == "negative":
                return None, "a squared height below zero (the data are not consistent)"
            if got is not None:
                P[p] = got
                break
        else:
            return None, "trilateration over the exact pairs does not reach every point"
    return [P[p] for p in range(n)], ""


def _floats(T: Tower, P, shape):
    """The nearest floats of the exact points and a radius covering their rounding."""
    W = np.zeros(shape)
    err = Fraction(0)
    for p, point in enumerate(P):
        for axis, c in enumerate(point):
            bits = PRECISION
            while True:
                lo, hi = T.enclose(c, bits)
                if hi - lo <= Fraction(1, 1 << 70) * (1 + abs(lo)) or bits > 4096:
                    break
                bits *= 2
            W[p, axis] = float((lo + hi) / 2)
            f = Fraction(float(W[p, axis]))
            err = max(err, hi - f, f - lo)
    radius = float(np.nextafter(float(err), np.inf)) if err else 0.0
    return W, radius


def _pick(T: Tower, trials):
    """The point of the first trial whose squared height has a root in the tower, else of the
    first trial with a new generator; ``trials`` yields ``(h2, build)`` (``build(h)`` the
    point at height root h).  "negative" for a squared height below zero, "roots" past
    :data:`MAX_ROOTS`, None without a trial."""
    first = None
    for h2, build in trials:
        if T.sign(h2) < 0:
            return "negative"
        h = T.root_in(h2)
        if h is not None:
            return build(h)
        if first is None:
            first = (h2, build)
    if first is None:
        return None
    h = T.sqrt(first[0])
    return "roots" if h is None else first[1](h)


def _place(T: Tower, X, value, P, p):
    """p from two placed points it has exact pairs to (see :func:`_pick`)."""

    def trials():
        for u, w in itertools.combinations([u for u in P if (u, p) in value], 2):
            (ux, uy), (wx, wy) = P[u], P[w]
            ex, ey = T.sub(wx, ux), T.sub(wy, uy)
            L = T.add(T.mul(ex, ex), T.mul(ey, ey))
            if T.sign(L) == 0:
                continue
            iL = T.inv(L)
            lam = T.mul(T.add(value[u, p] - value[w, p], L), T.scale(iL, Fraction(1, 2)))
            h2 = T.sub(T.scale(iL, value[u, p]), T.mul(lam, lam))  # (height / |e|)^2
            yield h2, (lambda h, u=u, w=w, ex=ex, ey=ey, lam=lam:
                       _point(T, X, P, p, u, w, ex, ey, lam, h))

    return _pick(T, trials())


def _point(T: Tower, X, P, p, u, w, ex, ey, lam, h):
    (ux, uy) = P[u]
    side = ((X[w, 0] - X[u, 0]) * (X[p, 1] - X[u, 1])
            - (X[w, 1] - X[u, 1]) * (X[p, 0] - X[u, 0]))
    if side < 0:
        h = T.neg(h)
    px = T.sub(T.add(ux, T.mul(ex, lam)), T.mul(h, ey))
    py = T.add(T.add(uy, T.mul(ey, lam)), T.mul(h, ex))
    return px, py


# --- the spatial witness -----------------------------------------------------------------------

def spatial_witness(X: np.ndarray, checks, frames) -> tuple[np.ndarray | None, float, str]:
    """:func:`planar_witness` in 3-D: ``frames`` are triangles ``(a0, b0, c0)`` of exact pairs;
    a0 at the origin, b0 on the x axis, c0 in the xy-plane (y >= 0), then each next point from
    three placed ones it has exact pairs to (one square root for its height over their plane,
    relative to the length of their normal), on the side the embedding ``X`` says."""
    return _prove(X, checks, frames, _start3, _place3,
                  "no triangle from which trilateration over the exact pairs reaches every point")


def _dot(T: Tower, u, v):
    out = _ZERO
    for a, b in zip(u, v):
        out = T.add(out, T.mul(a, b))
    return out


def _vsub(T: Tower, u, v):
    return tuple(T.sub(a, b) for a, b in zip(u, v))


def _cross(T: Tower, u, v):
    return (T.sub(T.mul(u[1], v[2]), T.mul(u[2], v[1])),
            T.sub(T.mul(u[2], v[0]), T.mul(u[0], v[2])),
            T.sub(T.mul(u[0], v[1]), T.mul(u[1], v[0])))


def _det(T: Tower, rows):
    """The determinant of 2 or 3 rows."""
    if len(rows) == 2:
        (a, b), (c, d) = rows
        return T.sub(T.mul(a, d), T.mul(b, c))
    return _dot(T, _cross(T, rows[0], rows[1]), rows[2])


def _start3(T: Tower, value, frame):
    a0, b0, c0 = frame
    r = T.sqrt(value[a0, b0])
    if r is None:
        return None, _too_many_roots()
    if T.sign(r) == 0:
        return None, "two frame points coincide"
    xc = T.mul(T.add(value[a0, b0], value[a0, c0] - value[b0, c0]), T.inv(T.scale(r, 2)))
    y2 = T.sub(value[a0, c0], T.mul(xc, xc))
    if T.sign(y2) <= 0:
        return None, "the frame's third point is on the line of the first two"
    yc = T.sqrt(y2)
    if yc is None:
        return None, _too_many_roots()
    return {a0: (_ZERO, _ZERO, _ZERO), b0: (r, _ZERO, _ZERO), c0: (xc, yc, _ZERO)}, ""


def _place3(T: Tower, X, value, P, p):
    """p from three placed points it has exact pairs to (not on one line): d = p - u =
    alpha e1 + beta e2 + gamma n with e1 = v - u, e2 = w - u, n = e1 x e2; alpha, beta from
    d.e1 and d.e2, gamma^2 |n|^2 from |d|^2 (see :func:`_pick`)."""

    def trials():
        for u, v, w in itertools.combinations([u for u in P if (u, p) in value], 3):
            e1, e2 = _vsub(T, P[v], P[u]), _vsub(T, P[w], P[u])
            nrm = _cross(T, e1, e2)
            G = _dot(T, nrm, nrm)  # = |e1|^2 |e2|^2 - (e1.e2)^2
            if T.sign(G) == 0:
                continue
            e11, e22, e12 = _dot(T, e1, e1), _dot(T, e2, e2), _dot(T, e1, e2)
            r1 = T.scale(T.add(T.sub(e11, value[v, p]), value[u, p]), Fraction(1, 2))  # d.e1
            r2 = T.scale(T.add(T.sub(e22, value[w, p]), value[u, p]), Fraction(1, 2))  # d.e2
            iG = T.inv(G)
            alpha = T.mul(T.sub(T.mul(e22, r1), T.mul(e12, r2)), iG)
            beta = T.mul(T.sub(T.mul(e11, r2), T.mul(e12, r1)), iG)
            plane = tuple(T.add(T.mul(alpha, a), T.mul(beta, b)) for a, b in zip(e1, e2))
            g2 = T.mul(T.sub(value[u, p], _dot(T, plane, plane)), iG)  # gamma^2
            yield g2, (lambda g, u=u, v=v, w=w, nrm=nrm, plane=plane:
                       _point3(T, X, P, p, u, v, w, nrm, plane, g))

    return _pick(T, trials())


def _point3(T: Tower, X, P, p, u, v, w, nrm, plane, gamma):
    # the side: sign of det(e1, e2, d) = gamma |n|^2, read off the embedding
    side = np.linalg.det(np.array([X[v] - X[u], X[w] - X[u], X[p] - X[u]]))
    if side < 0:
        gamma = T.neg(gamma)
    return tuple(T.add(T.add(P[u][i], plane[i]), T.mul(gamma, nrm[i])) for i in range(3))


def _meets(T: Tower, P, checks) -> str | None:
    """None when every range and sign holds exactly for the points ``P`` (2-D or 3-D), else
    the first that fails."""
    for p in range(len(checks.iu)):
        d = _vsub(T, P[int(checks.iu[p])], P[int(checks.ju[p])])
        s = _dot(T, d, d)
        lo, hi = Fraction(float(checks.lo[p])), Fraction(float(checks.hi[p]))
        if T.sign(T.sub(s, lo)) < 0 or T.sign(T.sub(s, hi)) > 0:
            return f"pair {p}"
    for face, apexes, sign in checks.signs:
        f0 = P[face[0]]
        edges = [_vsub(T, P[i], f0) for i in face[1:]]
        sides = [T.sign(_det(T, [*edges, _vsub(T, P[c], f0)])) for c in apexes]
        if 0 in sides or (-1 if sides[0] == sides[1] else 1) != sign:
            return f"the orientation of face {face}"
    return None
