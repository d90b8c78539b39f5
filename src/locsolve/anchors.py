"""Anchors are data: the distances among known positions join the measured ranges.

An anchor is a point whose coordinates the problem gives.  Between two anchors the distance is
known, so :func:`fold` marks every anchor pair measured with the range their positions allow:

* two exact anchors: the squared distance of their coordinates, widened by a relative
  :data:`SLACK` (the rounding of coordinates written in decimal).  The positions decide: a
  range the user measured between them must meet this one (:func:`conflicts` names those that
  do not), and is replaced by it, so that a configuration with its anchors in place meets
  every range up to rounding (a certificate that needs no Jacobian of exact pairs);
* an anchor with a ``sigma``: it lies within ``sigma_factor * sigma`` of its coordinates, so
  the distance is widened by the sum of both reaches; a measured range is intersected with it.

The folded problem is rigid, connected and split into components with these pairs, by every
method, so that a network whose points each range to three landmarks is one rigid whole.  The
pairs added only by the fold are marked in ``Problem.anchor_pairs``: the problem writer leaves
them out, so a file round-trips.  Orientation signs among anchors are not added: the exact
distances already fix the anchors' configuration up to a reflection, and a reflection keeps
every sign.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from locsolve.problem import Problem

#: relative width of the squared distance between two exact anchors (decimal rounding of
#: coordinates: a file's values hold 15-17 digits; 1e-9 leaves room for a CSV of 10)
SLACK = 1e-9


def reach(problem: Problem, i: int) -> float:
    """How far anchor ``i`` may lie from its coordinates (0 for an exact anchor)."""
    return problem.sigma_factor * float(problem.anchor_sigma.get(i, 0.0))


def anchor_ranges(problem: Problem) -> list[tuple[int, int, float, float]]:
    """``(i, k, lower, upper)`` squared-distance ranges of every anchor pair ``i < k``."""
    idx = sorted(problem.anchors)
    reaches = {i: reach(problem, i) for i in idx}
    at = {i: [float(x) for x in problem.anchors[i]] for i in idx}  # math.dist is slow on arrays
    out = []
    for a, i in enumerate(idx):
        for k in idx[a + 1:]:
            d = math.dist(at[i], at[k])
            r = reaches[i] + reaches[k]
            if r == 0.0:
                s = d * d
                lo, hi = s * (1.0 - SLACK), s * (1.0 + SLACK)
            else:
                lo, hi = max(0.0, d - r) ** 2, (d + r) ** 2
            out.append((i, k, lo, hi))
    return out


def conflicts(problem: Problem, ranges: list | None = None) -> list[tuple[int, int, float, float]]:
    """The measured anchor pairs whose range misses what the anchors allow: ``(i, k, lower,
    upper)`` with the anchors' range (squared).  Loading such a file is an error.
    (``ranges``: :func:`anchor_ranges` of the problem, where made already.)"""
    ranges = anchor_ranges(problem) if ranges is None else ranges
    return [(i, k, lo, hi) for i, k, lo, hi in ranges
            if problem.measured[i, k] and (problem.upper[i, k] < lo or problem.lower[i, k] > hi)]


def fold(problem: Problem) -> Problem:
    """``problem`` with every anchor pair measured (see the module docstring); the problem
    itself when it is folded already or has fewer than two anchors.  Raises ValueError for a
    measured pair that misses the anchors' range (:func:`conflicts`)."""
    if problem.anchor_pairs is not None or len(problem.anchors) < 2:
        return problem
    ranges = anchor_ranges(problem)
    bad = conflicts(problem, ranges)
    if bad:
        i, k, lo, hi = bad[0]
        raise ValueError(f"{problem.labels[i]}-{problem.labels[k]}: measured "
                         f"[{math.sqrt(problem.lower[i, k]):.6g}, "
                         f"{math.sqrt(problem.upper[i, k]):.6g}] but the anchors put them "
                         f"[{math.sqrt(lo):.6g}, {math.sqrt(hi):.6g}] apart")
    lower, upper = problem.lower.copy(), problem.upper.copy()
    measured = problem.measured.copy()
    added = np.zeros_like(measured)
    for i, k, lo, hi in ranges:
        exact = reach(problem, i) + reach(problem, k) == 0.0
        if measured[i, k] and not exact:
            lo, hi = max(lo, lower[i, k]), min(hi, upper[i, k])
        elif not measured[i, k]:
            added[i, k] = added[k, i] = True
        lower[i, k] = lower[k, i] = lo
        upper[i, k] = upper[k, i] = hi
        measured[i, k] = measured[k, i] = True
    return replace(problem, lower=lower, upper=upper, measured=measured, anchor_pairs=added)


def frame_fixed(problem: Problem) -> bool:
    """Whether the anchors fix the frame, mirror included: ``dimension + 1`` of them in
    general position (their coordinates span the space)."""
    q = problem.dimension
    if len(problem.anchors) < q + 1:
        return False
    Y = np.array([problem.anchors[i] for i in sorted(problem.anchors)], dtype=float)
    Y = Y - Y.mean(axis=0)
    s = np.linalg.svd(Y, compute_uv=False)
    return bool(s[-1] > 1e-9 * max(s[0], 1e-300)) if len(s) == q else False


def trilaterate(problem: Problem, lower: np.ndarray, upper: np.ndarray) -> np.ndarray | None:
    """A configuration placed point by point from the anchors (linear least squares on the
    differences of squared distances, each anchor's row weighted by one over its range's
    width; the midpoint of each distance range): a start for the best estimate that does
    not depend on an embedding of the whole box.  None with fewer than ``dimension + 1``
    anchors in general position."""
    if not frame_fixed(problem):
        return None
    idx = np.array(sorted(problem.anchors))
    Y = np.array([problem.anchors[i] for i in idx], dtype=float)  # (a, q)
    d = 0.5 * (np.sqrt(np.maximum(lower[:, idx], 0.0)) + np.sqrt(np.maximum(upper[:, idx], 0.0)))
    w = 1.0 / np.maximum(np.sqrt(np.maximum(upper[:, idx], 0.0))
                         - np.sqrt(np.maximum(lower[:, idx], 0.0)), 1e-9 * (1.0 + d))
    # |x - y_a|^2 = d_a^2 minus the same for the best anchor b of each point: linear in x
    b = np.argmax(w, axis=1)  # (n,)
    A = 2.0 * (Y[None, :, :] - Y[b][:, None, :])  # (n, a, q)
    rhs = (d[np.arange(len(b)), b][:, None] ** 2 - d ** 2
           + (Y ** 2).sum(axis=1)[None, :] - (Y[b] ** 2).sum(axis=1)[:, None])  # (n, a)
    W = np.minimum(w, w[np.arange(len(b)), b][:, None])
    W[np.arange(len(b)), b] = 0.0
    N = np.einsum("na,naq,nar->nqr", W ** 2, A, A)
    g = np.einsum("na,naq,na->nq", W ** 2, A, rhs)
    N += 1e-12 * np.trace(N, axis1=1, axis2=2)[:, None, None] * np.eye(problem.dimension)
    try:
        X = np.linalg.solve(N, g[..., None])[..., 0]
    except np.linalg.LinAlgError:
        return None
    X[idx] = Y
    return X if np.isfinite(X).all() else None
