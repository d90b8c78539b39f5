"""The best estimate of one solution: the maximum-likelihood configuration under the ranges.

A measured range ``[l, u]`` (squared) is read as a distance ``v = (sqrt l + sqrt u) / 2``
measured with a Gaussian error of standard deviation sigma: the problem's ``sigma`` where
given, else the range's half-width over ``sigma_factor`` (:func:`range_sigma`).  The estimate
minimizes the weighted least-squares cost (:func:`cost`)

    sum_pairs ((|x_i - x_k| - v_ik) / sigma_ik)^2 + sum_anchors |x_i - at_i|^2 / sigma_i^2

by Levenberg-Marquardt (Marquardt 1963, with Nielsen's damping update, Madsen et al. 2004,
Sec. 3.2) from each start, in the normal equations ``J^T J`` assembled from the pair rows (2q
entries a row: the dense Jacobian is never formed).  Exact anchors are not variables; exact
pairs (sigma 0) are constraints, held by a weight far above every range's.  The solution
box ``[lower, upper]`` (every pair, measured or not) is kept by a penalty on the distance
outside the box shrunk by :data:`MARGIN` of its width, raised tenfold until the fit is inside;
a fit that flips an orientation sign of the problem is refused (the start itself or another
start's fit is taken).  Without anchors the frame is free: the result is moved onto the
first start (Kabsch), so it is drawn in that start's frame.

The fit itself, its Levenberg-Marquardt steps and the reseating of points by trilateration
are :mod:`locsolve.levenberg`; this module says what is fitted (the terms), from where and
which fit is kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from locsolve.angles import all_angles, unsigned
from locsolve.embed import align_to_anchors, kabsch, realized_signs, upper_pairs
from locsolve.levenberg import (
    CG_RTOL,
    DENSE_LIMIT,
    MARGIN,
    RESEAT_NEIGHBOURS,
    STALL_RTOL,
    STALL_STEPS,
    STOP_RTOL,
    _AngleTerms,
    _Fit,
    _levenberg_marquardt,
    _neighbours,
    _reseat,
    angle_residuals,
)
from locsolve.levenberg import _damping as _damping  # re-exported: locsolve.sampling's steps
from locsolve.levenberg import _step as _step
from locsolve.numerics import median
from locsolve.problem import Problem

__all__ = [
    "CG_RTOL", "DENSE_LIMIT", "EXACT_WEIGHT", "INSIDE_RTOL", "MARGIN", "MAX_ITERATIONS",
    "PENALTY_FIRST", "PENALTY_ITERATIONS", "PENALTY_LAST", "RESEAT_NEIGHBOURS", "RESEAT_ROUNDS",
    "STALL_RTOL", "STALL_STEPS", "STOP_RTOL", "EstimateResult", "angle_residuals",
    "best_estimate", "constrained_fit", "cost", "exact_anchors", "fit_model", "inside_box",
    "range_sigma", "range_value",
]

#: a configuration is inside a box when every squared distance is within this much of the
#: pair's range, relative to the problem's scale (the largest measured squared distance)
INSIDE_RTOL = 1e-9
#: an exact pair (sigma 0) is fitted with this fraction of the smallest positive sigma
EXACT_WEIGHT = 1e-4
#: the penalty on leaving the box (relative to a typical range's weight): from this weight,
#: times ten while outside, at most the last
PENALTY_FIRST, PENALTY_LAST = 1.0, 1e12
#: Levenberg-Marquardt steps of a fit, and of each raise of the penalty
MAX_ITERATIONS, PENALTY_ITERATIONS = 200, 30
#: rounds of trilaterations per start to escape a local minimum (from the most precise
#: ``RESEAT_NEIGHBOURS`` neighbours of each point, :func:`locsolve.levenberg._reseat`)
RESEAT_ROUNDS = 3


@dataclass
class EstimateResult:
    """The best estimate of one solution."""

    coordinates: np.ndarray  # (n, q)
    cost: float  # :func:`cost` of the coordinates
    inside: bool  # within the solution box on every pair (to INSIDE_RTOL)
    iterations: int  # Levenberg-Marquardt steps of the fit returned (0: a start itself)
    #: the problem's :func:`problem_terms` the estimate was fitted with (for later fits of it)
    terms: _Terms | None = field(default=None, repr=False, compare=False)


def range_sigma(problem: Problem) -> np.ndarray:
    """(n, n) standard deviation of each measured distance: ``problem.sigma`` where finite,
    else the range's half-width over ``sigma_factor`` (distance units); NaN where unmeasured."""
    lo = np.sqrt(np.maximum(problem.lower, 0.0))
    hi = np.sqrt(np.maximum(problem.upper, 0.0))
    out = (hi - lo) / 2.0 / problem.sigma_factor
    if problem.sigma is not None:
        given = np.asarray(problem.sigma, dtype=np.float64)
        out = np.where(np.isfinite(given), given, out)
    return np.where(problem.measured, out, np.nan)


def range_value(problem: Problem) -> np.ndarray:
    """(n, n) measured distance of each pair: the midpoint of its range in distance units."""
    return 0.5 * (np.sqrt(np.maximum(problem.lower, 0.0)) + np.sqrt(np.maximum(problem.upper, 0.0)))


def exact_anchors(problem: Problem) -> list[int]:
    """Anchors without a sigma (or sigma 0): fixed at their coordinates."""
    return sorted(i for i in problem.anchors if not problem.anchor_sigma.get(i, 0.0) > 0)


@dataclass
class _Terms:
    """The least-squares terms of a problem: pair rows and anchor priors."""

    iu: np.ndarray
    ju: np.ndarray
    value: np.ndarray
    sigma: np.ndarray  # 0 for exact pairs
    prior: np.ndarray  # anchors with a sigma
    prior_at: np.ndarray  # (len(prior), q)
    prior_sigma: np.ndarray
    fixed: np.ndarray  # (n,) bool: exact anchors
    #: the angles (:func:`_angle_terms`), None without
    angles: _AngleTerms | None = None



def _angle_terms(problem: Problem) -> _AngleTerms | None:
    """The problem's angles and its bearings' (:func:`locsolve.angles.all_angles`) as terms:
    each a measured angle ``value`` (its range's midpoint) with a Gaussian error of its sigma,
    else its range's half-width over ``sigma_factor``; an angle that allows every value
    (``angles.triples`` leaves it out too) is no measurement.  None without angles (or in
    1-D, where every angle is 0 or pi)."""
    angles = [a for a in all_angles(problem) if unsigned(a) != (0.0, math.pi)]
    if not angles or problem.dimension < 2:
        return None
    pts = np.array([(a.at, *a.between) for a in angles], dtype=np.intp)
    lo = np.array([a.lower for a in angles], dtype=np.float64)
    hi = np.array([a.upper for a in angles], dtype=np.float64)
    half = (hi - lo) / 2.0 / problem.sigma_factor
    sigma = np.array([half[k] if a.sigma is None else a.sigma for k, a in enumerate(angles)])
    signed = np.array([a.signed for a in angles], dtype=bool) & (problem.dimension == 2)
    return _AngleTerms(pts, 0.5 * (lo + hi), sigma, signed)



def problem_terms(problem: Problem) -> _Terms:
    """Which pairs carry the cost: measured, not between two exact anchors, and not a pair the
    anchors' fold added between two anchors (their positions carry it, through the prior)."""
    n, q = problem.n, problem.dimension
    sig = range_sigma(problem)
    val = range_value(problem)
    fixed = np.zeros(n, dtype=bool)
    fixed[exact_anchors(problem)] = True
    is_anchor = np.zeros(n, dtype=bool)
    is_anchor[list(problem.anchors)] = True
    iu, ju = np.nonzero(np.triu(problem.measured, 1))
    keep = ~(fixed[iu] & fixed[ju])
    if problem.anchor_pairs is not None:
        keep &= ~(is_anchor[iu] & is_anchor[ju] & problem.anchor_pairs[iu, ju])
    keep &= np.isfinite(sig[iu, ju])
    iu, ju = iu[keep], ju[keep]
    prior = np.array(sorted(i for i in problem.anchors if problem.anchor_sigma.get(i, 0.0) > 0),
                     dtype=np.intp)
    at = np.array([problem.anchors[i] for i in prior], dtype=np.float64).reshape(len(prior), q)
    psig = np.array([problem.anchor_sigma[i] for i in prior], dtype=np.float64)
    return _Terms(iu, ju, val[iu, ju], sig[iu, ju], prior, at, psig, fixed, _angle_terms(problem))


def cost(problem: Problem, X: np.ndarray, terms: _Terms | None = None) -> float:
    """The weighted least-squares cost of X: pairs with sigma > 0 (see :func:`problem_terms`), the
    angles with sigma > 0 and the priors of anchors with a sigma.  Exact pairs and angles are
    constraints, not terms.  ``terms``: the problem's :func:`problem_terms`, where made already."""
    t = problem_terms(problem) if terms is None else terms
    X = np.asarray(X, dtype=np.float64)
    use = t.sigma > 0
    d = np.linalg.norm(X[t.iu[use]] - X[t.ju[use]], axis=1)
    total = float((((d - t.value[use]) / t.sigma[use]) ** 2).sum())
    if len(t.prior):
        total += float(((((X[t.prior] - t.prior_at) ** 2).sum(axis=1)) / t.prior_sigma ** 2).sum())
    if t.angles is not None:
        res, _ = angle_residuals(X, t.angles, jacobian=False)
        on = t.angles.sigma > 0
        total += float(((res[on] / t.angles.sigma[on]) ** 2).sum())
    return total


def _scale(lower: np.ndarray, upper: np.ndarray, measured: np.ndarray | None = None) -> float:
    """The problem's scale: its largest measured squared distance (the largest of the box
    without measured pairs)."""
    iu, ju = upper_pairs(lower.shape[0])
    vals = upper[iu, ju] if measured is None or not measured[iu, ju].any() else \
        upper[iu, ju][measured[iu, ju]]
    return max(float(vals.max()) if vals.size else 0.0, np.finfo(float).tiny)


def inside_box(X: np.ndarray, lower: np.ndarray, upper: np.ndarray, scale: float) -> bool:
    """Whether every squared distance of X lies in [lower, upper] to INSIDE_RTOL * scale."""
    n = X.shape[0]
    iu, ju = upper_pairs(n)
    d = X[iu] - X[ju]
    s = np.einsum("pk,pk->p", d, d)
    tol = INSIDE_RTOL * scale
    return bool(((s >= lower[iu, ju] - tol) & (s <= upper[iu, ju] + tol)).all())

def _signs_kept(problem: Problem, X: np.ndarray) -> bool:
    """Whether X realizes every nonzero orientation sign of the problem."""
    os_ = [o for o in problem.orientations if o.sign != 0]
    if not os_:
        return True
    got = realized_signs(X, [o.face for o in os_], [o.apexes for o in os_])
    return bool(np.array_equal(got, [o.sign for o in os_]))


def fit_model(problem: Problem, lower=None, upper=None, value: np.ndarray | None = None,
              terms: _Terms | None = None) -> _Fit:
    """The fit of a problem's terms (``value`` (P,) replaces the pairs' measured distances:
    random targets for sampling), with the penalty of the box ``[lower, upper]`` when given
    (``terms``: the problem's :func:`problem_terms`, where made already)."""
    t = problem_terms(problem) if terms is None else terms
    scale = _scale(problem.lower, problem.upper, problem.measured)
    positive = t.sigma[t.sigma > 0]
    floor = EXACT_WEIGHT * (float(positive.min()) if positive.size else np.sqrt(scale))
    sigma = np.where(t.sigma > 0, t.sigma, floor)
    angle_weight = None
    if t.angles is not None:
        # an exact angle (sigma 0): held by a weight far above the others', as exact pairs
        given = t.angles.sigma[t.angles.sigma > 0]
        a_floor = EXACT_WEIGHT * (float(given.min()) if given.size else 1e-3)
        angle_weight = 1.0 / np.where(t.angles.sigma > 0, t.angles.sigma, a_floor)
    fit = _Fit(problem.n, problem.dimension, t.iu, t.ju, t.value if value is None else value,
               1.0 / sigma, t.prior, t.prior_at, 1.0 / t.prior_sigma, t.fixed,
               box=None if lower is None else (lower, upper), angles=t.angles,
               angle_weight=angle_weight)
    # the penalty's unit: a typical range's sigma
    fit.penalty_weight = 1.0 / (median(positive) if positive.size else np.sqrt(scale))
    return fit


def constrained_fit(problem: Problem, fit: _Fit, start: np.ndarray, lower, upper, scale, *,
                    iterations: int = MAX_ITERATIONS, penalty: float = PENALTY_FIRST,
                    raise_by: float = 10.0, penalty_iterations: int = PENALTY_ITERATIONS):
    """Fit from ``start`` (exact anchors put in place) under the box penalty, from weight
    ``penalty`` raised by ``raise_by`` while the fit is outside the box (the penalty is 0
    inside the shrunk box: where the optimum is inside, it is the optimum).  Returns
    (X, steps, inside)."""
    X = np.array(start, dtype=np.float64)
    for i in exact_anchors(problem):
        X[i] = problem.anchors[i]
    fit.mu = penalty
    # this module's DENSE_LIMIT, read at each call (the switch to conjugate gradients)
    X, steps = _levenberg_marquardt(fit, X, iterations, dense_limit=DENSE_LIMIT)
    inside = inside_box(X, lower, upper, scale)
    while not inside and fit.mu * raise_by <= PENALTY_LAST:
        fit.mu *= raise_by
        X, more = _levenberg_marquardt(fit, X, penalty_iterations, dense_limit=DENSE_LIMIT)
        steps += more
        inside = inside_box(X, lower, upper, scale)
    return X, steps, inside


def _escape(problem, fit, X, steps, inside, lower, upper, scale, terms=None):
    """Rounds of :func:`_reseat` and a new fit, each kept when it lowers the cost without
    leaving the box or flipping a sign (``terms``: the problem's :func:`problem_terms`)."""
    tables = _neighbours(fit)
    best = cost(problem, X, terms)
    for _ in range(RESEAT_ROUNDS):
        Y = _reseat(fit, X, tables)
        if Y is None:
            break
        Y, more, ins = constrained_fit(problem, fit, Y, lower, upper, scale)
        steps += more
        c = cost(problem, Y, terms)
        if not (c < best and (ins or not inside) and _signs_kept(problem, Y)):
            break
        X, best, inside = Y, c, ins
    return X, steps, inside


def best_estimate(problem: Problem, starts, lower: np.ndarray, upper: np.ndarray, *,
                  terms: _Terms | None = None) -> EstimateResult:
    """The maximum-likelihood configuration of the solution box ``[lower, upper]``: the best
    of the Levenberg-Marquardt fits from each of ``starts`` and of the starts themselves,
    inside the box first, keeping every nonzero orientation sign (a fit that flips one is
    dropped).  In the anchors' frame (each start is aligned to the anchors first), or without
    anchors in the first start's.  ``terms``: the problem's :func:`problem_terms`, where made
    already."""
    starts = [np.asarray(s, dtype=np.float64) for s in starts]
    if not starts:
        raise ValueError("best_estimate needs at least one start")
    scale = _scale(lower, upper, problem.measured)
    if terms is None:  # made once: every fit and cost of this estimate reads them
        terms = problem_terms(problem)
    fit = fit_model(problem, lower, upper, terms=terms)
    candidates = []  # (outside, cost, order, steps, X)

    def frame(Y):
        if problem.anchors:
            return Y
        R, t = kabsch(Y, starts[0])  # the frame is free: the first start's
        return Y @ R + t

    for order, start in enumerate(starts):
        start = align_to_anchors(start, problem.anchors) if len(problem.anchors) > 1 else start
        X, steps, inside = constrained_fit(problem, fit, start, lower, upper, scale)
        X, steps, inside = _escape(problem, fit, X, steps, inside, lower, upper, scale, terms)
        for Y, k, ins in ((X, steps, inside), (start, 0, None)):
            if not np.isfinite(Y).all() or not _signs_kept(problem, Y):
                continue
            if ins is None:
                ins = inside_box(Y, lower, upper, scale)
            Y = frame(Y)
            candidates.append((not ins, cost(problem, Y, terms), order, k, Y))
    if not candidates:
        Y = starts[0]
        return EstimateResult(Y.copy(), cost(problem, Y, terms), inside_box(Y, lower, upper, scale),
                              0, terms)
    outside, c, _, k, Y = min(candidates, key=lambda c: c[:3])
    return EstimateResult(np.array(Y, dtype=np.float64), c, not outside, k, terms)
