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

The work is split by job: :mod:`~locsolve.certify.kinds` (the kinds and :class:`Certificate`),
:mod:`~locsolve.certify.checks` (the rigorous checks of a configuration or a coordinate box),
:mod:`~locsolve.certify.system` (the square system, its Krawczyk proofs and the gauge),
:mod:`~locsolve.certify.witness` (the witness search of interval data) and
:mod:`~locsolve.certify.exact` (the certificate of exact data and its exact witnesses); this
module holds the entry point, :func:`certify`.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from locsolve.angles import all_angles, cos_table, triangles
from locsolve.certify.checks import Checks, handedness
from locsolve.certify.exact import certify_exact
from locsolve.certify.kinds import FEASIBLE, KINDS, NO, UNIQUE, Certificate, no
from locsolve.certify.motion import align
from locsolve.certify.witness import witness
from locsolve.embed import embed_box, orientation_sign, upper_pairs

__all__ = ["FEASIBLE", "KINDS", "NO", "UNIQUE", "Certificate", "certify"]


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
        cert = _certify(problem, lower, upper, coordinates, orientations=orientations,
                        members=members, subboxes=subboxes, budget=budget, deadline=deadline)
    return _turned(problem, cert)


def _turned(problem, cert: Certificate) -> Certificate:
    """A certificate whose configuration turns the signed angles' triangles the mirror way
    (allowed without anchors: the checks proved all or none of them so) reports the mirror
    image instead, which meets them as given (negating a coordinate is exact: every squared
    distance, unsigned angle and orientation sign is the same)."""
    tri = triangles(all_angles(problem)) if problem.dimension == 2 else None
    if tri is None or cert.coordinates is None:
        return cert
    X = np.asarray(cert.coordinates, dtype=np.float64)
    if handedness(X, X, tri, exact=True) != -1:
        return cert
    Y = X.copy()
    Y[:, -1] = -Y[:, -1]
    return replace(cert, coordinates=Y)


def _certify(problem, lower, upper, coordinates, *, orientations, members, subboxes,
             budget, deadline) -> Certificate:
    n, q = problem.n, problem.dimension
    iu, ju = upper_pairs(n)
    exact, t_lo, t_hi = _targets(problem, lower, upper, iu, ju)
    if (t_lo > t_hi).any():
        return no("the box misses a range of the problem (rounding of the solver's unit)")
    signs = tuple((tuple(o.face), tuple(o.apexes), int(o.sign)) for o in orientations
                  if o.sign != 0)
    angles = all_angles(problem)
    checks = Checks(iu, ju, t_lo, t_hi, signs, cos_table(angles) if angles else None,
                    triangles(angles), mirror=not problem.anchors)
    if n < q + 1:
        return no(f"fewer than {q + 1} points: the gauge of {q}-D cannot be fixed")
    k = n * q - q * (q + 1) // 2
    if not exact.any():
        return _certify_interval(problem, coordinates, checks, members=members,
                                 subboxes=subboxes, budget=budget, deadline=deadline)
    cert = certify_exact(problem, lower, upper, coordinates, checks, exact, k)
    return _anchored(cert, problem.anchors, signs)


def _targets(problem, lower, upper, iu, ju):
    """``(exact, t_lo, t_hi)`` over the pairs (iu, ju): which are exact, and the ranges a
    configuration of the box must meet."""
    measured = problem.measured[iu, ju]
    p_lo, p_hi = problem.lower[iu, ju], problem.upper[iu, ju]
    exact = measured & (p_lo == p_hi)
    # the ranges a configuration of the box must meet: the problem's, and the box's except on
    # exact pairs (the box holds the exact value up to the rounding of the solver's unit)
    t_lo = np.where(exact, p_lo, np.maximum(p_lo, lower[iu, ju]))
    t_hi = np.where(exact, p_hi, np.minimum(p_hi, upper[iu, ju]))
    return exact, t_lo, t_hi


def _certify_interval(problem, coordinates, checks: Checks, *, members, subboxes, budget,
                      deadline) -> Certificate:
    """Interval data (no exact pair): ``feasible`` with a witness found from the embedding,
    the member boxes or the sub-boxes, else ``no``."""
    n = problem.n
    anchors = problem.anchors
    place = _exact_anchors_in_place(problem)

    def finish(X):
        if place is not None:
            return X
        return align(X, anchors)[0]  # a witness: proved where it ends up

    T_lo, T_hi = checks.square(n)

    def late():
        return deadline is not None and time.perf_counter() > deadline

    starts = _candidates(problem, coordinates, members, subboxes, budget, late)
    X = witness(starts, T_lo, T_hi, checks, finish, late, place)
    if X is None:
        tried = f"{len(members)} member boxes" + (
            f", up to {budget} sub-boxes" if subboxes is not None else "")
        if late():
            tried += ", until the time budget ran out"
        return no("no configuration found in the box within the budget (the embedding, "
                  f"{tried})")
    return Certificate(FEASIBLE, "", X, 0.0)


def _exact_anchors_in_place(problem):
    """``(fixed, positions)`` of the exact anchors (n bools, their coordinates), None with
    fewer than two."""
    n, q = problem.n, problem.dimension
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
    return place


def _candidates(problem, coordinates, members, subboxes, budget, late):
    """The starting points of the witness search: the embedding, then the embeddings of the
    member boxes and of up to ``budget`` sub-boxes, none once ``late()``."""
    q = problem.dimension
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


def _anchored(cert: Certificate, anchors, signs) -> Certificate:
    """The certificate of exact data in the anchors' frame (its radius grown by the motion),
    ``no`` when a reported sign does not read as proved there."""
    if cert.coordinates is None:
        return cert
    X, radius = align(cert.coordinates, anchors, cert.radius)
    cert.coordinates, cert.radius = X, radius
    # the reported signs follow the one degeneracy rule: it must read the proved ones
    for face, apexes, sign in signs:
        if orientation_sign(X, face, apexes) != sign:
            return no(f"an orientation determinant of face {face} is below the degeneracy "
                      "rule of the reported signs (a point almost on the face)")
    return cert
