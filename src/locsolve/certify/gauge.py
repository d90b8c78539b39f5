"""The common frame ("gauge") of every reported solution, so solutions can be compared.

Distances and orientation signs fix a configuration only up to a rigid motion (and, without
anchors, a reflection: every sign sigma compares two apexes, so a reflection keeps it).  The
embedding leaves each solution in a frame of its own; :func:`to_gauge` puts it in one frame
that depends on the configuration alone:

* the first point at the origin;
* the next point not at the origin (the *second role*) on the +x axis;
* 2-D: the next point off that line (the *third role*) in the upper half-plane, y > 0 (by a
  reflection when needed: 2-D has no proper rotation that keeps the first two in place and
  moves the third across the axis, and the embedding's handedness carries no information);
* 3-D: the next point off that line in the xy-plane with y > 0, and the next point off that
  plane (the *fourth role*) at z > 0 (by a reflection when needed, as in 2-D: the
  handedness of an embedding without anchors carries no information, so mirror images of
  one configuration show as the same picture and a manipulator's platform sits above its
  base in every mode);
* 1-D: the second role on +x (a reflection of the line when needed).

A point closer than :data:`DEGENERATE` (relative to the configuration's size) to the origin,
or to the line of the earlier roles, is skipped and the next point takes the role.  With
anchors the anchors' frame is the frame (:func:`locsolve.embed.align_to_anchors`) and nothing
here applies.

The same frame with the roles given, ``to_gauge(X, gauge)``, is the frame of a certificate's
square system (:mod:`locsolve.certify.exact`): there the points ``(a, b, c[, d])`` come from
the box (:func:`locsolve.certify.system.gauge_box`), not from X.
"""

from __future__ import annotations

import numpy as np

from locsolve.certify.motion import moved_radius

#: a point within this fraction of the configuration's size of the origin (or of the line of
#: the earlier roles) does not take a role
DEGENERATE = 1e-9


def roles(X: np.ndarray) -> tuple[int, ...]:
    """The points that take the roles (first, second, third), as far as they exist."""
    X = np.asarray(X, dtype=np.float64)
    n, q = X.shape
    if n == 0:
        return ()
    Y = X - X[0]
    size = float(np.abs(Y).max()) if Y.size else 0.0
    chosen = [0]
    basis: list[np.ndarray] = []
    for i in range(1, n):
        if len(chosen) == min(q, 2) + 1:
            break
        v = Y[i].copy()
        for e in basis:
            v = v - (v @ e) * e
        norm = float(_norm(v))
        if norm > DEGENERATE * size:
            chosen.append(i)
            basis.append(v / norm)
    return tuple(chosen)


def _norm(v: np.ndarray):
    """``np.linalg.norm`` of a float vector, which is ``sqrt(v.dot(v))`` (numpy's own fast
    case, without its checks: a frame takes a dozen)."""
    return np.sqrt(v.dot(v))


def frame(X: np.ndarray, gauge=None) -> tuple[np.ndarray, np.ndarray]:
    """``(origin, B)``: the gauge maps a point x to ``(x - origin) @ B`` (B orthogonal, its
    columns the gauge's axes in the embedding's frame); ``gauge``: see :func:`to_gauge`."""
    X = np.asarray(X, dtype=np.float64)
    return _frame(X, _chosen(X, gauge))


def _frame(X: np.ndarray, chosen) -> tuple[np.ndarray, np.ndarray]:
    """:func:`frame` with the roles ``chosen`` (:func:`_chosen`)."""
    _n, q = X.shape
    origin = X[chosen[0]].copy() if chosen else np.zeros(q)
    axes: list[np.ndarray] = []
    for i in chosen[1:]:
        v = X[i] - origin
        for e in axes:
            v = v - (v @ e) * e
        axes.append(v / _norm(v))
    # complete to a basis: the remaining axes from the identity, orthogonalized
    for k in range(q):
        if len(axes) == q:
            break
        v = np.eye(q)[k]
        for e in axes:
            v = v - (v @ e) * e
        norm = _norm(v)
        if norm > 0.5:
            axes.append(v / norm)
    B = np.array(axes).T if axes else np.eye(q)
    if q == 3 and len(chosen) < 4:  # (a given fourth role is the z axis already)
        if np.linalg.det(B) < 0:
            B[:, 2] = -B[:, 2]  # z = x × y, unless the fourth role says otherwise
        fourth = _fourth_role(X - origin, B, chosen)
        if fourth is not None and (X[fourth] - origin) @ B[:, 2] < 0:
            B[:, 2] = -B[:, 2]
    elif q == 2 and len(chosen) < 3 and np.linalg.det(B) < 0:
        B[:, 1] = -B[:, 1]  # no third role: nothing calls for a reflection
    return origin, B


def _fourth_role(Y: np.ndarray, B: np.ndarray, chosen) -> int | None:
    """3-D: the first point (after the three roles) off the plane of the roles."""
    if len(chosen) < 3:
        return None
    size = float(np.abs(Y).max())
    z = Y @ B[:, 2]
    for i in range(chosen[-1] + 1, len(Y)):
        if abs(float(z[i])) > DEGENERATE * size:
            return i
    return None


def _chosen(X: np.ndarray, gauge) -> tuple[int, ...]:
    """The points that take the roles: ``gauge`` (its first q + 1) when given, else
    :func:`roles`."""
    return roles(X) if gauge is None else tuple(int(i) for i in gauge[:X.shape[1] + 1])


def to_gauge(X: np.ndarray, gauge=None) -> np.ndarray:
    """``X`` (n, q) in the gauge frame (see the module docstring).

    ``gauge``: the points that take the roles, ``(first, second[, third[, fourth]])``, given
    instead of read off X (no point is skipped as degenerate: the caller chose them apart);
    each orients one axis, so a fourth role (3-D) is the z axis itself, its point at z > 0.
    The box of such coordinates over a whole box of squared distances is
    :func:`locsolve.bounds.newton.coordinate_box`'s: it encloses, this moves one
    configuration."""
    return _in_gauge(X, gauge)[0]


def _in_gauge(X: np.ndarray, gauge=None):
    """``(to_gauge(X, gauge), origin, B)``: the moved coordinates and their :func:`frame`
    (computed once: :func:`gauge_solution` needs it three times)."""
    X = np.asarray(X, dtype=np.float64)
    if X.size == 0:
        return X.copy(), None, None
    chosen = _chosen(X, gauge)
    origin, B = _frame(X, chosen)
    Y = (X - origin) @ B
    # the coordinates the roles fix are zero exactly, not rounding noise
    if chosen:
        Y[chosen[0]] = 0.0
    for j, i in enumerate(chosen[1:], start=1):
        Y[i, j:] = 0.0
    return Y, origin, B


def carried_radius(X: np.ndarray, Y: np.ndarray, radius: float, *, moved=None) -> float:
    """A certificate's radius for ``Y = to_gauge(X)``, given ``radius`` for X: each
    coordinate of X within ``radius`` of a proved configuration Z puts each coordinate of Y
    within the returned bound of the same rigid motion of Z (:func:`moved_radius`, plus the
    coordinates set to zero, each within that much of its exact value).  ``moved``: the
    ``(origin, B)`` of :func:`frame` of X, when known."""
    X = np.asarray(X, dtype=np.float64)
    n, _q = X.shape
    if n == 0 or not np.isfinite(radius):
        return float(radius)
    origin, B = frame(X) if moved is None else moved
    zeroed = float(np.abs((X - origin) @ B - Y).max())
    return moved_radius(X, B, radius, origin=origin, zeroed=zeroed)


def _signed_permutation(B: np.ndarray) -> bool:
    return bool(np.isin(B, (-1.0, 0.0, 1.0)).all())


def _same_distances_exactly(X: np.ndarray, Y: np.ndarray) -> bool:
    """Every squared distance of Y equal to X's in exact rational arithmetic (so Y is
    congruent to X)."""
    from fractions import Fraction

    n = X.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            sx = sum((Fraction(float(a)) - Fraction(float(b))) ** 2 for a, b in zip(X[i], X[j]))
            sy = sum((Fraction(float(a)) - Fraction(float(b))) ** 2 for a, b in zip(Y[i], Y[j]))
            if sx != sy:
                return False
    return True


def gauge_solution(problem, lower, upper, X, cert, *, orientations=()):
    """``(X, cert)`` of one solution moved into the gauge, its certificate carried along
    (``cert`` a :class:`locsolve.certify.certificate.Certificate`; its ``coordinates`` are not used):

    * nothing proved: just moved;
    * an enclosure (radius > 0): the radius grows by :func:`carried_radius`;
    * a witness (radius 0, "the coordinates are it"): kept as a witness when the motion is
      exact (a signed permutation with the same squared distances in rational arithmetic),
      else proved again where it now is (interval data: :func:`locsolve.certify.certificate.certify`
      of the moved coordinates, which are returned as proved or pulled a rounding's width),
      else (exact data) an enclosure of radius :func:`carried_radius`.

    With anchors, or when the moved coordinates cannot keep the proof (a sign the degeneracy
    rule reads otherwise, a witness that no longer proves), ``(X, cert)`` unchanged.
    """
    from dataclasses import replace

    from locsolve.certify.certificate import FEASIBLE, NO, certify
    from locsolve.embed import orientation_sign

    X = np.asarray(X, dtype=np.float64)
    if problem.anchors or X.size == 0:
        return X, cert
    Y, origin, B = _in_gauge(X)
    original = cert
    if cert.kind != NO:
        if cert.radius == 0 and _signed_permutation(B) and _same_distances_exactly(X, Y):
            pass
        elif cert.radius == 0 and cert.kind == FEASIBLE:
            again = certify(problem, lower, upper, Y, orientations=orientations, budget=0)
            if again.kind != FEASIBLE or again.radius != 0:
                return X, cert
            assert again.coordinates is not None  # a feasible certificate has coordinates
            Y = again.coordinates
        else:
            cert = replace(cert, radius=carried_radius(X, Y, cert.radius, moved=(origin, B)))
    for o in problem.orientations:
        if orientation_sign(Y, o.face, o.apexes) != orientation_sign(X, o.face, o.apexes):
            return X, original
    return Y, cert
