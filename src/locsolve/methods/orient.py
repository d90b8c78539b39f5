"""orient: orientation localization from bearings (Piovan et al. 2013, Sec. 4), then cdm.

The frames come from :mod:`locsolve.methods.frames` (relative orientation per edge, cycle
errors distributed by eq. 12, node orientations along a spanning tree); the coordinates are
cdm's (Baechler et al. 2018) on the bearings turned into directions in the reference node's
frame.  What orient adds is the orientation record: the node orientations, the reference node
and the iteration's figures, and it takes the orientation options that cdm does not.

One-way bearings.  Eq. 8 needs the bearings of both ends of an edge; a bearing taken from one
end only (a robot sighting a landmark) says nothing of the relative orientation.  It gives the
heading of its observer i once the direction from i to the sighted point j is known
otherwise, i.e. once both are placed: ``theta_i = angle(x_j - x_i) - bearing_ij``.  When some
node that takes bearings is left unoriented by the two-way step, orient alternates:

1. place what can be placed: cdm's least squares (eq. 13) on the bearings of the oriented
   nodes with their distances, holding the anchors at their coordinates (or, without two
   anchors, the reference node at the origin), then trilateration of each remaining point
   from its ranges to three or more placed points in general position;
2. orient every two-way group (a component of the two-way edges, its relative orientations
   from eq. 12 as above; a single node otherwise) that has a bearing from a member to a
   placed point while the member is placed itself: the group's heading is the circular mean
   of what its bearings say;

until no group is added.  With two or more anchors the frame is theirs (every group, the
reference node's included, is oriented from sightings); otherwise it is the reference node's,
and one-way bearings carry headings out of its two-way component.  Then (``fit``, the default)
the positions and the sighted groups' headings are refined together by a weighted
least-squares fit of the ranges and the oriented bearings, each by its sigma (the problem's,
else a range's half-width over ``sigma_factor``; a bearing without sigma is exact): cdm weighs
every edge vector alike, so a sighting's error across its line of sight (distance times
bearing error) counts as much as a range's, and where it is the larger the cdm positions are
worse than those the ranges alone give.

Once every point is placed every bearing joins two placed points, so a heading stays
undetermined only beside a point that cannot be placed: the estimate then fails, and its
``reason`` names the points not placed and the nodes whose heading is not determined, each
with why (also in ``info["unplaced"]`` and ``info["undetermined"]``).  A problem whose every
bearing observer the two-way step orients takes the path of the first paragraph unchanged
(the same result as before; anchors are not used there).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from locsolve.angles import wrap
from locsolve.estimate import range_sigma
from locsolve.graph import connected_components
from locsolve.methods import cdm
from locsolve.methods.base import RELATIVE, Estimate, distance_values
from locsolve.methods.edges import bearing_edges, incidence
from locsolve.methods.frames import Orientations, localize_orientations, relative_orientations
from locsolve.problem import Problem

NAME = "orient"

#: ranges to placed points that place a point by trilateration (the plane: three, not collinear)
TRILATERATION_RANGES = 3
#: Gauss-Newton steps that refine a trilateration's linear solution
TRILATERATION_STEPS = 10
#: the fit's Levenberg-Marquardt steps, and its stop: a step that gains less than this of the cost
FIT_ITERATIONS, FIT_RTOL = 100, 1e-12
#: an exact range or bearing is fitted with this fraction of the smallest given sigma
EXACT_WEIGHT = 1e-4
#: relative size of the smallest singular value of the centred placed points below which they
#: are taken as collinear (a trilateration from them leaves a mirror ambiguity)
COLLINEAR = 1e-9


def estimate(
    problem: Problem,
    *,
    rng: np.random.Generator | None = None,
    distances: np.ndarray | None = None,
    fit: bool = True,
    **options: Any,
) -> Estimate:
    """Node orientations from bearings, and coordinates from cdm on the recovered directions.

    The coordinates live in the reference node's frame (or the anchors', when one-way bearings
    are oriented from them): ``relative`` either way (the other baselines ignore anchors).
    ``fit``: with one-way bearings, finish by a weighted least-squares fit of the ranges and
    the oriented bearings (``False``: cdm and trilateration only).  Other options
    as :func:`~locsolve.methods.frames.localize_orientations`; ``rng`` unused.
    """
    if not problem.bearings:
        return Estimate.not_applicable(RELATIVE, "orient needs bearings")
    if problem.dimension != 2:
        return Estimate.not_applicable(RELATIVE, "orient is planar (Piovan et al. 2013, Sec. 4)")
    orientations = localize_orientations(problem, **options)
    info = {k: v for k, v in orientations.info.items() if k not in ("psi", "y")}
    info.update(
        orientations=orientations.theta.tolist(),
        reference=orientations.root,
        coordinates_from="cdm on the recovered directions",
    )
    values = distance_values(problem, distances=distances)
    observers = np.unique([b.pair[0] for b in problem.bearings])
    if orientations.root < 0 or not np.isfinite(orientations.theta[observers]).all():
        return _one_way(problem, orientations, values, info, fit, options)
    edges = bearing_edges(problem, orientations, values)
    if not edges.connected:
        return Estimate.failed(
            RELATIVE, "orient: the oriented bearings with distances do not connect all points", **info
        )
    info["rows"] = int(len(edges.tail))
    return Estimate(cdm.from_edges(edges).coordinates, RELATIVE, info)


def trilaterate(points: np.ndarray, d: np.ndarray) -> np.ndarray | None:
    """The point at distances ``d`` from ``points`` (k, 2), k >= 3 not collinear, else None.

    Linear least squares on the differences of the squared distances from their mean (the
    ``|x|^2`` term cancels), then Gauss-Newton on ``sum (|x - p_k| - d_k)^2``.
    """
    centred = points - points.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    if len(points) < TRILATERATION_RANGES or s[-1] <= COLLINEAR * max(s[0], 1e-300):
        return None
    sq = (points**2).sum(axis=1)
    rhs = (sq - sq.mean()) - (d**2 - (d**2).mean())
    x = np.linalg.lstsq(2.0 * centred, rhs, rcond=None)[0]
    for _ in range(TRILATERATION_STEPS):
        diff = x - points
        r = np.sqrt((diff**2).sum(axis=1))
        if (r == 0).any():
            break
        step = np.linalg.lstsq(diff / r[:, None], d - r, rcond=None)[0]
        x = x + step
        if np.abs(step).max() <= 1e-15 * (1.0 + np.abs(x).max()):
            break
    return x if np.isfinite(x).all() else None


def _place(
    theta: np.ndarray,
    pairs: np.ndarray,
    angles: np.ndarray,
    values: np.ndarray,
    fixed: dict[int, np.ndarray],
) -> tuple[np.ndarray, np.ndarray, int]:
    """Positions (n, 2) (NaN: not placed), which were trilaterated, and the rows used.

    Least squares over the edge vectors of the oriented bearings with a distance (cdm's eq. 13)
    on the row components that hold a fixed point, the fixed points held; then trilateration,
    point by point in index order and repeated while any is added, from the ranges to placed
    points.
    """
    n = len(theta)
    x = np.full((n, 2), np.nan)
    is_fixed = np.zeros(n, dtype=bool)
    for k, position in fixed.items():
        x[k], is_fixed[k] = position, True
    length = values[pairs[:, 0], pairs[:, 1]]
    keep = np.isfinite(theta[pairs[:, 0]]) & np.isfinite(length) & (pairs[:, 0] != pairs[:, 1])
    tail, head = pairs[keep, 0], pairs[keep, 1]
    direction = angles[keep] + theta[tail]
    vectors = length[keep, None] * np.stack([np.cos(direction), np.sin(direction)], axis=1)
    linked = np.eye(n, dtype=bool)
    linked[tail, head] = linked[head, tail] = True
    solvable = np.zeros(n, dtype=bool)
    for component in connected_components(linked):
        if is_fixed[component].any():
            solvable[component] = True
    free = solvable & ~is_fixed
    if free.any():
        b = incidence(n, tail, head)
        rows = solvable[tail]  # a row joins two points of one component
        rhs = vectors[rows] - b[rows][:, is_fixed] @ x[is_fixed]
        x[free] = np.linalg.lstsq(b[rows][:, free], rhs, rcond=None)[0]
    trilaterated = np.zeros(n, dtype=bool)
    ranged = np.isfinite(values)
    np.fill_diagonal(ranged, False)
    added = True
    while added:
        added = False
        for i in np.nonzero(~np.isfinite(x[:, 0]))[0].tolist():
            near = ranged[i] & np.isfinite(x[:, 0])
            if near.sum() < TRILATERATION_RANGES:
                continue
            at = trilaterate(x[near], values[i, near])
            if at is not None:
                x[i], trilaterated[i], added = at, True, True
    return x, trilaterated, int(len(tail))


def _sighted_heading(
    members: np.ndarray,
    within: np.ndarray,
    pairs: np.ndarray,
    angles: np.ndarray,
    x: np.ndarray,
) -> tuple[float, int, float] | None:
    """The heading offset of a group from its members' bearings of placed points, the count of
    bearings used and their mean resultant length (1: they agree); None without any.

    Each bearing (i, j) with i and j placed says ``offset = angle(x_j - x_i) - bearing -
    within_i``.  The offsets are averaged on the circle, as the argument of the sum of their
    unit phasors: the arithmetic mean of angles depends on where the cut at +-pi falls (the
    mean of 3.1 and -3.1 would be 0, not pi), whereas the phasor sum does not, and its
    argument is the least-squares (von Mises maximum-likelihood) direction.
    """
    placed = np.isfinite(x[:, 0])
    use = np.isin(pairs[:, 0], members) & placed[pairs[:, 0]] & placed[pairs[:, 1]]
    use &= pairs[:, 0] != pairs[:, 1]
    if not use.any():
        return None
    i, j = pairs[use, 0], pairs[use, 1]
    v = x[j] - x[i]
    offset = np.arctan2(v[:, 1], v[:, 0]) - angles[use] - within[i]
    total = np.exp(1j * offset).sum()
    count = int(use.sum())
    if abs(total) <= 1e-12 * count:  # the sightings cancel: no direction
        return None
    return float(np.angle(total)), count, float(abs(total) / count)


def _sigmas(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """(n, n) range sigmas and (k,) bearing sigmas for the fit; exact ones (0, or a bearing
    without sigma, as :func:`locsolve.angles.from_bearings` reads it) get :data:`EXACT_WEIGHT`
    of the smallest given one (of 1e-3 of the median distance, or 1e-3 rad, when none is
    given), so that they hold far above the others."""
    range_sd = range_sigma(problem)
    given = range_sd[np.isfinite(range_sd) & (range_sd > 0)]
    if given.size:
        floor = EXACT_WEIGHT * float(given.min())
    else:
        lengths = np.sqrt(np.maximum(problem.upper[problem.measured], 0.0))
        floor = 1e-3 * (float(np.median(lengths)) if lengths.size else 1.0)
    range_sd = np.where(np.isfinite(range_sd) & (range_sd > 0), range_sd, floor)
    bearing_sd = np.array([b.sigma or 0.0 for b in problem.bearings], dtype=float)
    given = bearing_sd[bearing_sd > 0]
    floor = EXACT_WEIGHT * float(given.min()) if given.size else 1e-3
    return range_sd, np.where(bearing_sd > 0, bearing_sd, floor)


def _fit(
    x: np.ndarray,
    offsets: np.ndarray,
    *,
    free: np.ndarray,
    free_offset: np.ndarray,
    group: np.ndarray,
    within: np.ndarray,
    ranges: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    bearings: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    iterations: int = FIT_ITERATIONS,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Levenberg-Marquardt on the ranges and the oriented bearings from ``(x, offsets)``.

    Residuals ``(|x_i - x_k| - d_ik) / sigma_ik`` and ``wrap(angle(x_j - x_i) - bearing_ij -
    within_i - offset_g(i)) / sigma_ij``: their maximum-likelihood fit under Gaussian noise,
    the points ``free`` and the group offsets ``free_offset`` as variables (the anchors, or the
    reference node and its group's offset, held).  Returns the fit and the steps taken.
    """
    ri, rk, rd, rsd = ranges
    bi, bj, bangle, bsd = bearings
    columns = np.full((len(x), 2), -1, dtype=np.intp)
    columns[free] = np.arange(2 * int(free.sum())).reshape(-1, 2)
    offset_column = np.full(len(offsets), -1, dtype=np.intp)
    offset_column[free_offset] = 2 * int(free.sum()) + np.arange(int(free_offset.sum()))
    size = 2 * int(free.sum()) + int(free_offset.sum())

    def residuals(x: np.ndarray, offsets: np.ndarray) -> np.ndarray:
        v = x[rk] - x[ri]
        w = x[bj] - x[bi]
        return np.concatenate([
            (np.sqrt((v**2).sum(axis=1)) - rd) / rsd,
            wrap(np.arctan2(w[:, 1], w[:, 0]) - bangle - within[bi] - offsets[group[bi]]) / bsd,
        ])

    def jacobian(x: np.ndarray) -> np.ndarray:
        m = len(ri)
        jac = np.zeros((m + len(bi), size))
        v = x[rk] - x[ri]
        u = v / np.sqrt((v**2).sum(axis=1))[:, None] / rsd[:, None]
        w = x[bj] - x[bi]
        t = np.stack([-w[:, 1], w[:, 0]], axis=1) / (w**2).sum(axis=1)[:, None] / bsd[:, None]
        for rows, a, b, g in ((np.arange(m), ri, rk, u), (m + np.arange(len(bi)), bi, bj, t)):
            for ends, sign in ((b, 1.0), (a, -1.0)):
                held = columns[ends, 0] < 0
                for axis in (0, 1):
                    jac[rows[~held], columns[ends[~held], axis]] += sign * g[~held, axis]
        on = offset_column[group[bi]] >= 0
        jac[m + np.nonzero(on)[0], offset_column[group[bi[on]]]] = -1.0 / bsd[on]
        return jac

    r = residuals(x, offsets)
    cost = float(r @ r)
    damping = 1e-3
    steps = 0
    for _ in range(iterations):
        jac = jacobian(x)
        normal = jac.T @ jac
        gradient = jac.T @ r
        while True:
            step = np.linalg.solve(normal + damping * np.diag(np.diag(normal) + 1e-12), -gradient)
            tx, toffsets = x.copy(), offsets.copy()
            tx[free] += step[columns[free]]
            toffsets[free_offset] += step[offset_column[free_offset]]
            tr = residuals(tx, toffsets)
            trial = float(tr @ tr)
            if trial < cost:
                damping = max(damping / 3.0, 1e-12)
                break
            damping *= 4.0
            if damping > 1e12:
                return x, offsets, steps
        steps += 1
        gain = cost - trial
        x, offsets, r, cost = tx, toffsets, tr, trial
        if gain <= FIT_RTOL * cost:
            break
    return x, offsets, steps


def _one_way(
    problem: Problem,
    orientations: Orientations,
    values: np.ndarray,
    info: dict[str, Any],
    fit: bool,
    options: dict[str, Any],
) -> Estimate:
    """orient with bearings the two-way step leaves unoriented (see the module docstring)."""
    n, labels = problem.n, problem.labels
    pairs = np.array([b.pair for b in problem.bearings], dtype=np.intp).reshape(-1, 2)
    angles = np.array([b.angle for b in problem.bearings], dtype=float)
    groups, group, within = _two_way_groups(problem, orientations, options)
    offsets = np.full(len(groups), np.nan)
    if len(problem.anchors) >= 2:
        fixed = {int(i): np.asarray(at, dtype=float) for i, at in problem.anchors.items()}
        frame = "anchors"
    elif orientations.root >= 0:
        fixed = {orientations.root: np.zeros(2)}
        frame = "reference node"
        offsets[group[orientations.root]] = 0.0
    else:
        return Estimate.failed(
            RELATIVE, "orient: no edge has bearings from both ends, and there are not two anchors "
            "to orient one-way bearings from", **info)
    sighted: dict[int, tuple[int, float]] = {}  # group -> (bearings used, their agreement)
    rounds = 0
    while True:
        rounds += 1
        theta = within + offsets[group]
        x, trilaterated, rows = _place(theta, pairs, angles, values, fixed)
        added = False
        for g, members in enumerate(groups):
            if np.isfinite(offsets[g]):
                continue
            heading = _sighted_heading(members, within, pairs, angles, x)
            if heading is not None:
                offsets[g], sighted[g] = heading[0], heading[1:]
                added = True
        if not added:
            break
    theta = within + offsets[group]
    placed = np.isfinite(x[:, 0])
    steps = 0
    if fit and placed.all():
        root = group[orientations.root] if frame == "reference node" else None
        x, offsets, steps = _final_fit(problem, x, offsets, theta, fixed, group, within,
                                       pairs, angles, values, root)
        theta = within + offsets[group]
    # every bearing joins two placed points once all are placed, so a heading stays
    # undetermined only beside a point that is not placed: that is a failure, named
    observers = np.unique(pairs[pairs[:, 0] != pairs[:, 1], 0]).tolist()
    undetermined = {labels[i]: _why_no_heading(i, groups[group[i]], pairs, values, x, labels)
                    for i in observers if not np.isfinite(theta[i])}
    unplaced = {labels[i]: _why_not_placed(i, values, x) for i in range(n) if not placed[i]}
    held = "the anchors" if frame == "anchors" else "the reference node"
    info.update(
        orientations=wrap(theta).tolist(),
        reference=orientations.root if frame == "reference node" else -1,
        frame_from=frame,
        coordinates_from=(f"cdm on the recovered directions ({held} held) and trilateration from "
                          "ranges" + (", then a fit of the ranges and the oriented bearings"
                                      if steps else "")),
        one_way_rounds=rounds,
        fit_steps=steps,
        sighted={", ".join(labels[i] for i in groups[g]): {"bearings": c, "agreement": a}
                 for g, (c, a) in sighted.items()},
        trilaterated=[labels[i] for i in np.nonzero(trilaterated)[0]],
        undetermined=undetermined,
        rows=rows,
    )
    if unplaced:
        info["unplaced"] = unplaced
        headings = f"; heading not determined: {_listing(undetermined)}" if undetermined else ""
        return Estimate.failed(
            RELATIVE, "orient: the oriented bearings with distances do not connect all points; not "
            f"placed: {_listing(unplaced)}{headings}", **info)
    return Estimate([x], RELATIVE, info)


def _two_way_groups(problem: Problem, orientations: Orientations, options: dict[str, Any]):
    """``(groups, group, within)``: the groups of nodes joined by two-way edges, each node's
    group, and each node's heading relative to its group (eq. 8-12 of the paper, as the
    two-way step computes them; 0 for a node alone)."""
    n = problem.n
    rel = relative_orientations(problem)
    linked = np.eye(n, dtype=bool)
    linked[rel.tail, rel.head] = linked[rel.head, rel.tail] = True
    groups = [np.array(c, dtype=np.intp) for c in connected_components(linked)]
    group = np.empty(n, dtype=np.intp)
    within = np.zeros(n)
    others = {k: v for k, v in options.items() if k != "reference"}
    for g, members in enumerate(groups):
        group[members] = g
        if len(members) < 2:
            continue
        if orientations.root in members:
            within[members] = orientations.theta[members]
        else:
            within[members] = localize_orientations(problem, reference=int(members[0]),
                                                    **others).theta[members]
    return groups, group, within


def _final_fit(problem: Problem, x, offsets, theta, fixed, group, within, pairs, angles,
               values, root):
    """The weighted fit of every range and oriented bearing (:func:`_fit`) from the placed
    configuration: the fixed points held, and the heading of group ``root`` (the reference
    node's, None: every group's heading free)."""
    n = problem.n
    is_fixed = np.zeros(n, dtype=bool)
    is_fixed[list(fixed)] = True
    range_sd, bearing_sd = _sigmas(problem)
    ri, rk = np.nonzero(np.triu(np.isfinite(values), 1))
    keep = ~(is_fixed[ri] & is_fixed[rk])
    ri, rk = ri[keep], rk[keep]
    use = np.isfinite(theta[pairs[:, 0]]) & (pairs[:, 0] != pairs[:, 1])
    free_offset = np.isfinite(offsets)
    if root is not None:
        free_offset[root] = False
    return _fit(x, offsets, free=~is_fixed, free_offset=free_offset, group=group, within=within,
                ranges=(ri, rk, values[ri, rk], range_sd[ri, rk]),
                bearings=(pairs[use, 0], pairs[use, 1], angles[use], bearing_sd[use]))


def _listing(why: dict[str, str]) -> str:
    """``"a, b (reason); c (other reason)"``: the points named by their reason."""
    by_reason: dict[str, list[str]] = {}
    for label, reason in why.items():
        by_reason.setdefault(reason, []).append(label)
    return "; ".join(f"{', '.join(names)} ({reason})" for reason, names in by_reason.items())


def _why_not_placed(i: int, values: np.ndarray, x: np.ndarray) -> str:
    """Why point ``i`` has no position: too few ranges to placed points, or collinear ones."""
    near = np.isfinite(values[i]) & np.isfinite(x[:, 0])
    near[i] = False
    count = int(near.sum())
    how = (f"its {count} ranges to placed points are collinear" if count >= TRILATERATION_RANGES
           else f"ranges to {count} placed point{'' if count == 1 else 's'}, {TRILATERATION_RANGES} needed")
    return how + ", and no oriented bearing with a distance reaches it"


def _why_no_heading(i: int, members: np.ndarray, pairs: np.ndarray, values: np.ndarray,
                    x: np.ndarray, labels: tuple[str, ...]) -> str:
    """Why the heading of point ``i`` (of the two-way group ``members``) stays undetermined."""
    placed = np.isfinite(x[:, 0])
    if len(members) > 1:
        where = f"in two-way group {', '.join(labels[k] for k in members)}, "
        if not placed[members].any():
            return where + "no member placed"
    elif not placed[i]:
        return "not placed: " + _why_not_placed(i, values, x)
    else:
        where = ""
    mine = np.isin(pairs[:, 0], members) & placed[pairs[:, 0]] & (pairs[:, 0] != pairs[:, 1])
    seen = ", ".join(labels[j] for j in sorted(set(pairs[mine, 1].tolist())))
    if not seen:
        return where + "no placed member takes a bearing"
    return where + ("its placed members sight " if where else "it sights ") + seen + ", none placed"
