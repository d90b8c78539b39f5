"""Stage 3 of a solve: from the records of one or more searches to the :class:`Result`.

The only place a Result is made.  The raw solution boxes of every record are put in path order
(that of a depth-first search taking the left half first, whatever order they were searched
in), merged into solutions where they touch, and each solution takes a member's configuration
from the local solution test or is embedded (Cholesky, Porta et al. 2016 Sec. 3), falling back
on its members when the hull's embedding misses an input range.  Status, stop and infeasibility
reasons and the flex verdict
follow from the union alone, so a serial solve and a split one agree.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np

from locsolve.anchors import trilaterate
from locsolve.bnp.box import Box, split
from locsolve.bnp.local import region_key
from locsolve.bnp.pinning import sides
from locsolve.bnp.prepare import Setup
from locsolve.bnp.search import PENDING, SearchRecord
from locsolve.bounds.contract import contract
from locsolve.bounds.newton import coordinate_box
from locsolve.bounds.pins import Pins
from locsolve.certify import NO, UNIQUE, Certificate, certify, gauge_solution
from locsolve.embed import align_to_anchors, embed_box, orientation_sign, residual
from locsolve.numerics import MERGE_FLOOR
from locsolve.problem import Problem
from locsolve.result import Component, Result, Solution, Stats, Status, TreeNode

#: the inner radius (sampled configurations of a solution box: a few fits each) is drawn up to
#: this many points (3-D campaign of 92 points: 3.4 s of a 7 s solve)
INNER_POINTS = 60
#: and from this many sampled directions (robots6-free: the median inner radius of 8 is within
#: 0.01 of 32's, at a quarter of the 57 ms)
INNER_SAMPLES = 8
#: cells a side of the 2-D uncertainty enclosure of a problem with angles (8 without)
ANGLE_GRID = 16


#: neighbours in the sweep order whose contact is tested for every box at once (a chain of
#: boxes, as a flex leaves, touches only its next ones: 15 750 boxes in 0.2 s instead of 2.4 s)
NEAR = 4
#: boxes x n^2 entries compared at a time in those vectorized tests (memory: 8 bytes each)
NEAR_BLOCK = 1 << 21


def touching_groups(boxes: list[Box], slack: float | np.ndarray) -> np.ndarray:
    """Group label of each box: boxes that touch (within ``slack``), directly or in a chain,
    share a label; labels are numbered in order of first appearance.

    A sweep line over the pair with the widest spread of positions keeps it near-linear in the
    number of boxes: only boxes whose ranges overlap on that pair are compared, and only those
    not yet in the same group (a search that went deep in one spot leaves thousands of boxes
    within the slack of each other: one group, found without comparing every pair).  The
    :data:`NEAR` next boxes in that order are compared for every box at once first.
    """
    k = len(boxes)
    if k == 0:
        return np.zeros(0, dtype=np.intp)
    L = np.array([b.lower for b in boxes])
    H = np.array([b.upper for b in boxes])
    spread = L.max(axis=0) - L.min(axis=0)
    i, j = np.unravel_index(int(np.argmax(spread)), spread.shape)
    order = np.argsort(L[:, i, j], kind="stable")
    # slack: one value, or an (n, n) array of them (per-pair solution widths)
    slack = np.asarray(slack, dtype=np.float64)
    reach = slack[i, j] if slack.ndim else slack
    stops = np.searchsorted(L[order, i, j], H[order, i, j] + reach, side="right")
    at = np.arange(k)

    def touch(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (np.all(L[a] <= H[b] + slack, axis=(1, 2))
                & np.all(L[b] <= H[a] + slack, axis=(1, 2)))

    # the near neighbours, vectorized: a union-find over the touching pairs
    parent = list(range(k))

    def find(x: int) -> int:
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    block = max(1, NEAR_BLOCK // max(1, L[0].size))
    for d in range(1, NEAR + 1):
        p = at[at + d < stops]
        for s0 in range(0, len(p), block):
            a, b = order[p[s0:s0 + block]], order[p[s0:s0 + block] + d]
            hit = touch(a, b)
            for x, y in zip(a[hit].tolist(), b[hit].tolist()):
                rx, ry = find(x), find(y)
                if rx != ry:
                    parent[ry] = rx
    comp = np.array([find(x) for x in range(k)], dtype=np.intp)
    # each group's members, so that a merge relabels the smaller groups only
    members: dict[int, list[int]] = {}
    for x, r in enumerate(comp.tolist()):
        if x != r:
            members.setdefault(r, [r]).append(x)
    # the farther ones, box by box
    for pos in at[at + NEAR + 1 < stops].tolist():
        a = order[pos]
        cand = order[pos + NEAR + 1:stops[pos]]
        cand = cand[comp[cand] != comp[a]]
        if cand.size == 0:
            continue
        hit = (np.all(L[a] <= H[cand] + slack, axis=(1, 2))
               & np.all(L[cand] <= H[a] + slack, axis=(1, 2)))
        if hit.any():
            groups = set(comp[cand[hit]].tolist()) | {int(comp[a])}
            big = max(groups, key=lambda g: len(members.get(g, (g,))))
            into = members.setdefault(big, [big])
            for g in groups - {big}:
                moved = members.pop(g, [g])
                comp[moved] = big
                into.extend(moved)
    first: dict[int, int] = {}
    return np.array([first.setdefault(int(r), len(first)) for r in comp], dtype=np.intp)


def split_by_key(labels: np.ndarray, keys: list) -> np.ndarray:
    """``labels`` of touching groups split by the region keys of their boxes (None: no key):
    a group whose keyed boxes have several keys holds that many regions proven distinct
    (``local.region_key``), one solution each; its boxes without a key join the first key's.
    Never more solutions than proven regions, whatever order the boxes come in; labels are
    numbered in order of first appearance."""
    out = [(int(g), key) for g, key in zip(labels, keys)]
    firsts: dict[int, object] = {}
    for g, key in out:
        if key is not None:
            firsts.setdefault(g, key)
    first: dict[tuple, int] = {}
    return np.array([first.setdefault((g, key if key is not None else firsts.get(g)),
                                      len(first)) for g, key in out], dtype=np.intp)


def group_keys(setup: Setup, sol: list[Box], labels: np.ndarray, extra: Sequence[Box] = ()
               ) -> list:
    """The region key of each box with a configuration (``local.region_key``; None without
    one), from the simplices that cannot flatten in the hull of its touching group: any
    path between two members stays in the hull, so different keys are different regions
    (the unflattenable triangles of 2-D and the flips' simplices, flips.py).  ``labels``
    may also cover ``extra`` boxes after ``sol`` (pending ones), which widen the hulls."""
    keys: list = [None] * len(sol)
    boxes = list(sol) + list(extra)
    for g in np.unique(labels):
        group = np.flatnonzero(labels == g)
        members = [j for j in group if j < len(sol) and sol[j].point is not None]
        if len(members) < 2:
            continue
        lo = np.min([boxes[j].lower for j in group], axis=0)
        hi = np.max([boxes[j].upper for j in group], axis=0)
        simplex = setup.key_simplices(lo, hi)
        if len(simplex):
            for j in members:
                point = sol[j].point
                assert point is not None  # members have a configuration
                keys[j] = region_key(point, simplex)
    return keys


def finish(problem: Problem, setup: Setup, records: list[SearchRecord]) -> Result:
    """The result of a solve whose searches left ``records``."""
    opts = setup.options
    scale = setup.scale
    stats = Stats()
    for r in records:
        stats.add(r.stats)
    if setup.root is None:  # smoothing emptied the root: one box, empty
        stats.boxes_total = stats.boxes_empty = 1
    by_path = lambda b: b.path  # noqa: E731 - path order: one left-first depth-first search
    sol = sorted((b for r in records for b in r.solutions), key=by_path)
    pending = sorted((b for r in records for b in r.pending), key=by_path)
    stats.boxes_pending = len(pending)
    root = next((r for r in records if r.reduced is not None), None)
    root_box = None if root is None else root.reduced  # not None: how root was chosen

    if pending:
        status = Status.INCOMPLETE
        stop_reason = next((r.stop_reason for r in records if r.stop_reason), "stopped")
    else:
        status, stop_reason = Status.COMPLETE, None

    slack = np.maximum(opts.merge_slack * setup.widths, MERGE_FLOOR)
    labels = touching_groups(sol, slack)
    # the hulls that key regions: of touching solution boxes, and of the pending boxes that
    # join them (a path between two solution boxes may run through an unexplored one, where
    # a simplex may flatten: the review's case, two boxes keyed apart through a pending one)
    both = touching_groups(sol + pending, slack) if pending else labels
    keys = group_keys(setup, sol, both, pending)
    labels = split_by_key(labels, keys)  # each group of ``labels`` lies in one of ``both``
    continuum = _continuum(problem, setup, sol, labels, incomplete=status == Status.INCOMPLETE)
    continuous = continuum is not None
    if continuous and pending:
        # a continuum whose search stopped: pieces separated only by unexplored (pending)
        # boxes may be one region, so they are not reported as isolated solutions
        labels = split_by_key(both[:len(sol)], keys)
        _, labels = np.unique(labels, return_inverse=True)

    solutions = [_solution(problem, setup, [b for b, g in zip(sol, labels) if g == group],
                           continuum=continuum)
                 for group in range(int(labels.max()) + 1 if len(sol) else 0)]

    infeasible_reason = None
    infeasible_points: tuple[int, ...] = ()
    if status == Status.COMPLETE and not solutions:
        status = Status.INFEASIBLE
        infeasible_reason = (setup.infeasible_reason or (root and root.infeasible_reason)
                             or "every box was emptied by range reduction")
        infeasible_points = (setup.infeasible_points if setup.infeasible_reason
                             else root.infeasible_points if root and root.infeasible_reason
                             else ())
    stats.seconds = time.perf_counter() - setup.started
    return Result(
        problem=problem,
        status=status,
        solutions=solutions,
        stats=stats,
        smoothed=setup.smoothed,
        reduced=None if root_box is None else (root_box[0] * scale, root_box[1] * scale),
        parameters=setup.parameters(),
        tree=_tree(records, pending, scale) if opts.save_tree else None,
        stop_reason=stop_reason,
        infeasible_reason=infeasible_reason,
        infeasible_points=infeasible_points,
        looks_continuous=continuous,
        continuum=continuum,
        tolerance=setup.tolerance,
        tolerances=setup.tolerances,
        ambiguities=list(setup.flips),
        pins=list(setup.pins),
        pins_proven=_pins_proven(setup, solutions, status),
    )


def _pins_proven(setup: Setup, solutions: list[Solution], status: Status) -> list[bool]:
    """Per pin (``setup.pins``): whether the complete search proved it kept in every
    solution box (``bnp.pinning.sides``).  Then no configuration of the data flattens
    the pin's simplices: one that did would be taken by reflections of the other flips
    (which keep its flatness) to one that keeps every pin, in some solution box.  So a
    configuration and its twin by that flip are in different regions."""
    if not setup.pins:
        return []
    if status != Status.COMPLETE or not solutions:
        return [False] * len(setup.pins)
    test = Pins(np.array([p.points for p in setup.pins]), setup.dimension)
    kept = np.ones(len(setup.pins), dtype=bool)
    for sol in solutions:
        kept &= sides(test, sol.lower / setup.scale, sol.upper / setup.scale) > 0
    return [bool(k) for k in kept]


def finish_components(problem: Problem, setup: Setup, parts: list[Component],
                      flips: list | None = None) -> Result:
    """The result of a network solved by its rigid components (:mod:`locsolve.bnp.components`):
    no isolated solution of the whole (its components move against each other), the
    components with their own solutions, which points they determine, and the components'
    flips (``flips``, in the problem's indices)."""
    stats = Stats()
    for c in parts:
        stats.add(c.stats)
    bad = next((c for c in parts if c.status == Status.INFEASIBLE), None)
    open_ = next((c for c in parts if c.status == Status.INCOMPLETE), None)
    labels = problem.labels
    infeasible_reason = stop_reason = None
    infeasible_points: tuple[int, ...] = ()
    if bad is not None:
        status = Status.INFEASIBLE
        infeasible_reason = (f"component {parts.index(bad) + 1} "
                             f"({', '.join(labels[i] for i in bad.points)}): "
                             f"{bad.infeasible_reason}")
        infeasible_points = tuple(bad.points[i] for i in bad.infeasible_points)
    elif open_ is not None:
        status = Status.INCOMPLETE
        stop_reason = open_.stop_reason or "stopped"
    else:
        status = Status.COMPLETE
    r = setup.rigidity
    assert r is not None  # prepare() always sets it
    solved = sum(c.solved for c in parts)
    free = [labels[i] for i in range(problem.n) if not any(i in c.points for c in parts if c.solved)]
    continuum = (f"a flex: the measured pairs are not rigid in {problem.dimension}-D (rigidity "
                 f"rank {r.rank} of {r.required}); solved as {len(parts)} rigid component"
                 f"{'s' if len(parts) != 1 else ''} of at least {problem.dimension + 1} points"
                 f" ({solved} solved), each up to its own motion"
                 + (f"; not determined: {', '.join(free[:8])}" + (" ..." if len(free) > 8 else "")
                    if free else ""))
    stats.seconds = time.perf_counter() - setup.started
    params = setup.parameters()
    params["rigid_components"] = len(parts)
    return Result(problem=problem, status=status, solutions=[], stats=stats,
                  smoothed=setup.smoothed, reduced=None, parameters=params,
                  stop_reason=stop_reason, infeasible_reason=infeasible_reason,
                  infeasible_points=infeasible_points,
                  looks_continuous=status != Status.INFEASIBLE,
                  continuum=continuum if status != Status.INFEASIBLE else None,
                  tolerance=setup.tolerance, components=parts, ambiguities=list(flips or []))


def _continuum(problem: Problem, setup: Setup, sol: list[Box], labels: np.ndarray, *,
               incomplete: bool) -> str | None:
    """Why the solution set looks continuous, or None when it looks like isolated solutions.

    Touching solution boxes alone are no evidence: one isolated solution can be cut into a few
    fragments.  A continuum shows as a group of many boxes, or of several boxes spanning many
    tolerances (or many of its widest local-test boxes); with measured pairs that are not rigid,
    a few touching boxes (or a stopped search with many solution boxes) suffice, since a flex
    is what rigidity theory predicts.
    """
    if not sol:
        return None
    opts = setup.options
    counts = np.bincount(labels)
    lo = np.array([b.lower for b in sol])
    hi = np.array([b.upper for b in sol])
    g_lo = np.full((len(counts),) + lo.shape[1:], np.inf)
    g_hi = np.full((len(counts),) + hi.shape[1:], -np.inf)
    np.minimum.at(g_lo, labels, lo)
    np.maximum.at(g_hi, labels, hi)
    # a box of the local solution test spans several widths on its own: a group is measured
    # in its widest such member where that is wider than the widths
    local = np.array([b.point is not None for b in sol])
    unit = np.zeros_like(g_hi)
    if local.any():
        np.maximum.at(unit, labels[local], (hi - lo)[local])
    unit = np.maximum(unit, setup.widths)
    extent = ((g_hi - g_lo) / unit).reshape(len(counts), -1).max(axis=1)
    many = counts >= opts.continuum_boxes
    wide = (counts >= opts.flex_boxes) & (extent >= opts.flex_extent)
    if not (many.any() or wide.any() or (counts >= opts.flex_boxes).any()
            or (incomplete and len(sol) >= opts.continuum_boxes)):
        return None
    r = setup.rigidity
    assert r is not None  # prepare() always sets it
    if not r.rigid:
        if (counts >= opts.flex_boxes).any() or (incomplete and len(sol) >= opts.continuum_boxes):
            return (f"a flex: the measured pairs are not rigid in {problem.dimension}-D "
                    f"(rigidity rank {r.rank} of {r.required})")
        return None
    if many.any() or wide.any():
        g = int(np.argmax(extent))
        widest = float((g_hi[g] - g_lo[g]).max()) * setup.scale
        return (f"a region: {int(counts[g])} touching solution boxes span {extent[g]:.3g} "
                "solution widths; the ranges allow a continuum of configurations "
                f"(--tolerance {widest:.3g} or more reports it as one box)")
    return None


def _solution(problem: Problem, setup: Setup, members: list[Box], *,
              continuum: str | None = None) -> Solution:
    """The hull of ``members``, embedded; when the hull's embedding misses an input range, the
    best embedding of its first members (the hull is larger than the solution set).  Then its
    certificate (:mod:`locsolve.certify.certificate`): a certified solution reports the configuration
    the certificate is about."""
    scale = setup.scale
    lo = np.min([b.lower for b in members], axis=0) * scale
    hi = np.max([b.upper for b in members], axis=0) * scale

    def embed(lower, upper):
        return embed_box(lower, upper, problem.dimension, input_lower=problem.lower,
                         input_upper=problem.upper, anchors=problem.anchors)

    # a member's configuration from the local solution test meets its box, so the input
    # ranges: no embedding needed (which costs seconds at 200 points)
    X, res = None, np.inf
    for b in members:
        if b.point is not None:
            Y = align_to_anchors(b.point * np.sqrt(scale), problem.anchors)
            r2 = residual(Y, problem.lower, problem.upper)
            if r2 < res:
                X, res = Y, r2
            if res == 0:
                break
    # with anchors fixing the frame: the estimate from a placement by the anchors alone, a
    # configuration of the box when it meets it (no embedding of the whole box needed)
    est = None
    if res > 0 and (T := trilaterate(problem, lo, hi)) is not None:
        est = _estimate(problem, setup, lo, hi, [T])
        if est is not None and est.inside:
            r2 = residual(est.coordinates, problem.lower, problem.upper)
            if r2 < res:
                X, res = est.coordinates, r2
    if res > 0:
        Y, r2 = embed(lo, hi)
        if r2 < res:
            X, res = Y, r2
    if res > 0 and len(members) > 1:
        for b in members[:setup.options.member_embeddings]:
            if setup.deadline is not None and time.time() > setup.deadline:
                break  # past the time limit: the hull's embedding (or the best so far) it is
            Y, r2 = embed(b.lower * scale, b.upper * scale)
            if r2 < res:
                X, res = Y, r2
            if res == 0:
                break
    # the best estimate first: a configuration inside the box is the certificate's best start
    if est is None or X is not est.coordinates:
        est = _estimate(problem, setup, lo, hi, [X] + ([] if est is None else [est.coordinates]))
    first = est.coordinates if est is not None and est.inside else X
    cert = _certificate(problem, setup, members, lo, hi, first, continuum)
    if cert.coordinates is not None:
        X = cert.coordinates
    # one frame for every solution (locsolve/certify/gauge.py), the certificate carried along
    X, cert = gauge_solution(problem, lo, hi, X, cert, orientations=setup.orientations)
    res = residual(X, problem.lower, problem.upper)
    signs = tuple(orientation_sign(X, o.face, o.apexes) for o in problem.orientations)
    proof = _proof(setup, lo, hi, cert, continuum)
    spread, frame = (None, None) if proof else _spread(setup, lo, hi)
    sol = Solution(lo, hi, X, res, signs, len(members), certified=cert.kind,
                   certified_reason=cert.reason, certified_radius=cert.radius,
                   proof=proof, spread=spread, spread_frame=frame)
    if est is not None:
        _uncertain(problem, setup, sol, est)
    return sol


def _estimate(problem: Problem, setup: Setup, lo, hi, starts):
    """The best estimate of the solution box (:func:`locsolve.estimate.best_estimate`) from
    ``starts`` (configurations; None entries skipped), or None past the time limit or
    without a start."""
    starts = [X for X in starts if X is not None and np.isfinite(X).all()]
    if not starts or (setup.deadline is not None and time.time() > setup.deadline):
        return None
    from locsolve.estimate import best_estimate, problem_terms

    # the terms are the problem's: made once for all its solutions (the same arrays)
    held = setup.memo.get("terms")
    if held is None or held[0] is not problem:
        held = setup.memo["terms"] = (problem, problem_terms(problem))
    return best_estimate(problem, starts, lo, hi, terms=held[1])


def _uncertain(problem: Problem, setup: Setup, sol: Solution, est) -> None:
    """The estimate in the frame of the solution's coordinates, and each point's radius: in
    the anchors' frame with anchors (:func:`locsolve.uncertainty.enclosure`), else in the
    gauge frame of :func:`locsolve.uncertainty.gauge_radius`."""
    from locsolve import sampling, uncertainty
    from locsolve.anchors import reach
    from locsolve.angles import all_angles, cos_table
    from locsolve.embed import kabsch

    E = np.asarray(est.coordinates, dtype=float)
    if not problem.anchors:  # the gauge moved the coordinates: the estimate follows
        R, t = kabsch(E, sol.coordinates)
        E = E @ R + t
    sol.estimate, sol.estimate_cost = E, float(est.cost)
    q = problem.dimension
    views = None  # E in the gauge frame (gauge_radius's, for the sampled radius)
    if problem.anchors:
        fixed = {i: (np.asarray(x, dtype=float), reach(problem, i))
                 for i, x in problem.anchors.items()}
        angles = all_angles(problem)
        # angles' arcs are thin: a finer grid of cells pays in 2-D (measured: the radii of a
        # campaign's poses 0.49 -> 0.37 m from 8 to 16 cells a side)
        Xlo, Xhi = uncertainty.enclosure(sol.lower, sol.upper, q, fixed,
                                         grid=ANGLE_GRID if angles and q == 2 else None,
                                         angles=cos_table(angles) if angles else None)
        sol.radius, sol.radius_frame = uncertainty.radius(Xlo, Xhi, E), ()
    else:
        found = uncertainty.gauge_radius(sol.lower, sol.upper, q, E, views=True)
        if found is not None:
            sol.radius, sol.radius_frame = found[0], tuple(int(i) for i in found[1])
            views = found[2]
    if sol.radius is not None and problem.n <= INNER_POINTS and (
            setup.deadline is None or time.time() < setup.deadline):
        rng = np.random.default_rng(setup.options.seed)
        sol.radius_inner = sampling.sampled_radius(
            problem, sol.lower, sol.upper, E, rng, samples=INNER_SAMPLES,
            frame=sol.radius_frame or None, terms=getattr(est, "terms", None), views=views)


def _spread(setup: Setup, lo, hi) -> tuple[np.ndarray | None, tuple[int, int] | None]:
    """Per point, the diameter of its coordinate enclosure over the box (squared units of
    the problem) in the gauge frame of ``bounds.newton.coordinate_box`` (its points a at the
    origin, b on the +x axis): a sound bound on how far each point can move between
    configurations of a region; (None, None) where no frame can be fixed."""
    if setup.dimension not in (2, 3):
        return None, None
    box = coordinate_box(lo / setup.scale, hi / setup.scale, setup.dimension)
    if box is None:
        return None, None
    Xlo, Xhi, _, gauge = box
    diameter = np.sqrt(((Xhi - Xlo) ** 2).sum(axis=1)) * np.sqrt(setup.scale)
    return diameter, (int(gauge[0]), int(gauge[1]))


def _proof(setup: Setup, lo, hi, cert: Certificate, continuum: str | None) -> str:
    """Why the solution is one (``Solution.proof``): its certificate proves exactly one
    configuration, or its every range is within the pair's solution width (two
    configurations that close are one solution at the tolerance; with the merge slack, for
    touching fragments); "" otherwise: a region that may hold several."""
    if continuum is not None:
        return ""
    if cert.kind == UNIQUE:
        return "unique"
    slack = np.maximum(setup.options.merge_slack * setup.widths, MERGE_FLOOR)
    if np.all((hi - lo) / setup.scale <= setup.widths + slack):
        return "narrow"
    return ""


def _certificate(problem: Problem, setup: Setup, members: list[Box], lo, hi, X,
                 continuum: str | None) -> Certificate:
    opts = setup.options
    if continuum is not None:
        return Certificate(NO, f"not an isolated solution: {continuum}")
    if not opts.certify:
        return Certificate(NO, "not attempted (certify: false)")
    seconds = opts.certify_time
    if setup.deadline is not None:  # the solve's time limit covers its certificates too
        seconds = min(seconds, setup.deadline - time.time())
        if seconds <= 0:
            return Certificate(NO, "not attempted: the time limit ran out")
    stop_at = time.perf_counter() + seconds
    scale = setup.scale
    orientations = setup.orientations
    first = members[:opts.member_embeddings] if len(members) > 1 else []
    hull = Box(lo / scale, hi / scale)

    def subboxes(budget: int):
        """A local bisection of the hull, each half contracted (empty ones dropped)."""
        queue, made = [hull], 0
        newton_slow = opts.newton_slow if opts.newton else None
        while queue and made < budget:
            for half in split(queue.pop(0), setup.widths):
                made += 1
                c = contract(setup.plan, half.lower, half.upper, stall=opts.stall,
                             max_sweeps=opts.max_sweeps, floor=setup.floor,
                             newton_slow=newton_slow, extra=setup.extra,
                             stop=lambda: time.perf_counter() > stop_at)
                if c.stopped:
                    return
                if not c.empty:
                    yield c.lower * scale, c.upper * scale
                    queue.append(Box(c.lower, c.upper))

    return certify(problem, lo, hi, X, orientations=orientations,
                   members=[(b.lower * scale, b.upper * scale) for b in first],
                   subboxes=subboxes, budget=opts.certify_boxes, seconds=seconds)


def _tree(records: list[SearchRecord], pending: list[Box], scale: float) -> list[TreeNode]:
    """Every processed and pending box in depth-first order, parents by index."""
    nodes = sorted([entry for r in records for entry in r.tree]
                   + [(b.path, PENDING, b.lower, b.upper) for b in pending],
                   key=lambda e: e[0])
    index = {path: j for j, (path, *_) in enumerate(nodes)}
    return [TreeNode(index.get(path[:-1], -1) if path else -1, len(path), kind,
                     lo * scale, hi * scale) for path, kind, lo, hi in nodes]
