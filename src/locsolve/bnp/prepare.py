"""Stage 1 of a solve: from a problem and its options to what the search needs.

:func:`prepare` resolves the tolerance, fixes the internal unit (the problem's scale), builds
the projection plan with the orientation signs in use, and smooths the root box (Porta et al.
2016, Sec. 5.1: D1 -> D2).  Its :class:`Setup` is all that :func:`locsolve.bnp.search.search`
needs, in this process or on a worker.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields
from functools import cached_property, lru_cache

import numpy as np

from locsolve import angles as angle_data
from locsolve.bnp.box import is_solution
from locsolve.bnp.large_network import large
from locsolve.bnp.local import feasible_point, flat_free, one_solution, twin_in_box, unflattenable
from locsolve.bounds.angle import Angles, Turns
from locsolve.bounds.contract import Plan, make_plan
from locsolve.bounds.contractors import Contractor
from locsolve.bounds.pins import Pins
from locsolve.bounds.smoothing import shortest_paths, smooth
from locsolve.embed import reflect, upper_pairs
from locsolve.flips import Flip, Pin, find_flips, pins, simplices
from locsolve.graph import Rigidity, is_connected, near_pairs, regions, rigidity
from locsolve.options import Options
from locsolve.problem import Problem

#: a pin left open in a solution box is bisected on its apexes' pair down to this fraction of
#: the pair's solution width (the twin of a flip 4 h_m h_r apart in squared distance is
#: parted from the pinned side well within a width; a pin that stays open there may be one
#: region with its twin, a near-flat simplex)
PIN_SPLIT = 1.0 / 16.0


#: a bisected box whose reduction ended after a part of a quiet cycle is reduced on to a
#: whole one when within this many times its solution widths (``search``): less and a box
#: that was one solution proven narrow stays wider than its widths (generated 2-D 30, seed
#: 202: 1 proven instead of 2); more and a sparse network's every local-test box is reduced
#: on (2-D 100 points, two flips: 453 sweeps, 30 s CPU, instead of 154 and 12 s)
NEAR_WIDTHS = 2.0


@dataclass
class Setup:
    """What a search of one problem works with; boxes are in internal units (scale 1)."""

    labels: tuple[str, ...]
    dimension: int
    options: Options
    plan: Plan
    #: the largest measured squared distance: the solver's unit
    scale: float
    #: solution width, squared units of the problem
    tolerance: float
    #: the smoothed root box (internal units), None when smoothing emptied it
    root: tuple[np.ndarray, np.ndarray] | None
    #: the smoothed box in the problem's units (written as /smoothed)
    smoothed: tuple[np.ndarray, np.ndarray]
    #: why the problem is infeasible when smoothing already shows it
    infeasible_reason: str | None
    orientations_used: int
    #: ``time.time()`` after which the search stops (the time limit), None: no limit
    deadline: float | None
    #: ``time.perf_counter()`` when the solve began
    started: float
    #: the Krawczyk threshold of contract() (None: no Newton steps: switched off, too many
    #: points, or measured pairs that are not rigid, whose Jacobian is singular everywhere)
    newton_slow: float | None = None
    #: the points (indices) ``infeasible_reason`` names
    infeasible_points: tuple[int, ...] = ()
    #: the generic rigidity of the measured pairs (Newton and the flex verdict ask it)
    rigidity: Rigidity | None = None
    #: (n, n) solution width of each pair, squared units of the problem, where it differs
    #: from ``tolerance`` (:func:`path_tolerances`); None: ``tolerance`` for every pair
    tolerances: np.ndarray | None = None
    #: the measured pairs (n, n) where the local solution test applies (bnp/local.py), else None
    measured: np.ndarray | None = None
    #: the flips of the measured graph (locsolve/flips.py): clusters that reflect through a
    #: hinge of ``dimension`` points keeping every measured range (rigid, connected networks)
    flips: tuple[Flip, ...] = ()
    #: (k, dimension + 1) the simplices that tell each flip's twins apart (flips.simplices)
    flip_simplices: np.ndarray | None = None
    #: the measured pairs (n, n) where there are flips and every measured range is an
    #: interval, else None (exact data's boxes are too narrow to hold two twins that a proof
    #: could part: the twin check of narrow boxes would only cost)
    graph: np.ndarray | None = None
    #: contractors every reduction runs after each sweep (the angles': ``bounds.angle``)
    extra: tuple[Contractor, ...] = ()
    #: the orientation signs in use: the problem's and those its signed angles imply
    #: (``locsolve.angles.orientations``)
    orientations: tuple = ()
    #: the flips held on one side (``flips.pins``): where the flips multiply to more than
    #: ``options.flip_limit`` configurations, the search keeps only those that keep every pin
    #: (the test is among ``extra``) and each solution stands for its 2^k flip twins
    pins: tuple[Pin, ...] = ()
    #: what the finish makes once per problem and reads for every solution (the best
    #: estimate's least-squares terms), keyed by name; filled by ``bnp.finish``
    memo: dict = field(default_factory=dict, repr=False, compare=False)

    def twin_pair(self, lower: np.ndarray, upper: np.ndarray, stop=None,
                  start: list | None = None, seen: list | None = None
                  ) -> tuple[np.ndarray | None, tuple | None]:
        """For a box within its solution widths: ``(X, pair)``, a configuration X in the box
        (None when none was found or there are no flips) and, when the box also holds the
        twin of X by a flip proven in another region there (``local.twin_in_box``), the
        pair to bisect to part them (else None).  Two such twins are different solutions
        however close they are (issue 22).  ``start`` and ``seen``: as :meth:`one_solution`'s;
        a large network without flips still gets its X (:meth:`point_in`)."""
        if not self.flips or self.graph is None:
            X = self.point_in(lower, upper, start or [], stop)
            if X is not None and seen is not None:
                seen.append(X)
            return X, None
        return twin_in_box(lower, upper, q=self.dimension, measured=self.graph,
                           flips=list(self.flips), widths=self.widths, stop=stop, start=start,
                           seen=seen)

    def point_in(self, lower: np.ndarray, upper: np.ndarray, starts: list, stop=None
                 ) -> np.ndarray | None:
        """A large network's configuration inside a box within its solution widths, from the
        configurations its parent's test found (``starts``) or fitted anew
        (``local.feasible_point``), so that the finish need not embed the box (1000 points:
        47 s); None where the network is small, the local test does not apply (a fit of
        measured ranges that are not intervals) or none was found."""
        graph = self.measured if self.measured is not None else self.graph
        if graph is None or not large(len(lower)):
            return None
        return feasible_point(lower, upper, self.dimension, graph, start=starts, keep=True,
                              stop=stop)

    def pin_verdict(self, lower: np.ndarray, upper: np.ndarray, point: np.ndarray | None = None
                    ) -> tuple[bool, tuple[int, int] | None, float | None]:
        """For a box taken as a solution: ``(broken, pair, at)``.  ``broken``: some pin is
        proven broken by every configuration of the box (``bnp.pinning.sides``), which then
        holds only flip twins (none of the pinned search).  ``pair``: the apexes of the first
        pin the box leaves open whose range is wider than :data:`PIN_SPLIT` of its solution
        width, to bisect, else None (the box stands).  ``at``: where to cut it, halfway (in
        distance) between the box's configuration ``point`` and its twin by that flip, which
        are on the two sides (None: the midpoint of the range): the half of the twins is then
        proven broken, where a cut at the range's middle can leave a slice of neither to
        bisect until it empties."""
        if not self.pins:
            return False, None, None
        from locsolve.bnp.pinning import sides

        test = next(c for c in self.extra if isinstance(c, Pins))
        found = sides(test, lower, upper)
        if (found < 0).any():
            return True, None, None
        w = self.widths
        for pin, side in zip(self.pins, found):
            m, r = pin.moving, pin.rest
            width = w[m, r] if isinstance(w, np.ndarray) else w
            if side == 0 and upper[m, r] - lower[m, r] > PIN_SPLIT * width:
                at = None
                if point is not None:
                    f = self.flips[pin.flip]
                    Y = reflect(point, list(f.hinge), list(f.points))
                    here, there = (float(np.linalg.norm(Z[m] - Z[r])) for Z in (point, Y))
                    at = (0.5 * (here + there)) ** 2
                return False, (min(m, r), max(m, r)), at
        return False, None, None

    def key_simplices(self, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """(k, dimension + 1) simplices that cannot flatten anywhere in the box (the hull of
        a touching group: every path between its members stays inside it): their
        orientations, relative to each other, tell regions apart (``local.region_key``):
        in 2-D the triangles of a point and two measured neighbours, and in any dimension
        those of each flip's hinge with a point either side."""
        parts = []
        graph = self.measured if self.measured is not None else self.graph
        if graph is not None and self.dimension == 2:
            parts.append(unflattenable(lower, upper, graph))
        if self.flip_simplices is not None and len(self.flip_simplices):
            cand = self.flip_simplices
            parts.append(cand[flat_free(lower, upper, cand)])
        parts = [p for p in parts if len(p)]
        if not parts:
            return np.zeros((0, self.dimension + 1), dtype=np.intp)
        return np.unique(np.concatenate(parts), axis=0)

    @property
    def tol(self) -> float:
        """The tolerance in internal units."""
        return self.tolerance / self.scale

    @cached_property
    def widths(self) -> float | np.ndarray:
        """The solution width of every pair in internal units: :attr:`tol`, or an (n, n)
        array where the widths differ by pair."""
        return self.tol if self.tolerances is None else self.tolerances / self.scale

    def near_solution(self, lower: np.ndarray, upper: np.ndarray) -> bool:
        """Whether the box is within :data:`NEAR_WIDTHS` times its solution widths: one that
        a whole cycle of sweeps may bring within them (a "narrow" proof reads them)."""
        return is_solution(lower, upper, NEAR_WIDTHS * self.widths)

    def one_solution(self, lower: np.ndarray, upper: np.ndarray, stop=None,
                     start: list | None = None, seen: list | None = None
                     ) -> tuple[np.ndarray | None, bool, tuple | None]:
        """``(X, passed, pair)`` of the local solution test of a box wider than its solution
        widths (:func:`locsolve.bnp.local.one_solution`; X in internal units, ``pair`` the
        range to bisect for a refused box, or None), ``(None, False, None)`` where the test
        does not apply.  ``start``: the configurations the parent box's test found, where
        a large network's test starts; ``seen``: a list the test's own are appended to."""
        if self.measured is None or self.root is None:
            return None, False, None
        lo, hi = self.root
        return one_solution(lower, upper, q=self.dimension, measured=self.measured,
                            data_lower=lo, data_upper=hi, widths=self.widths,
                            factor=self.options.local_factor, flips=list(self.flips),
                            stop=stop, start=start, seen=seen)

    @cached_property
    def floor(self) -> float | np.ndarray:
        """Widths below this count as converged in a reduction (internal units): the same
        fraction of each pair's solution width (so far pairs that are well within theirs do
        not keep a reduction going)."""
        return self.options.floor_fraction * self.widths

    def parameters(self) -> dict:
        """Every option used, as written to the result file."""
        # the options' fields are scalars and strings: a shallow copy is ``asdict``'s dict
        values = {f.name: getattr(self.options, f.name) for f in fields(self.options)}
        return dict(values, tolerance=self.tolerance, scale=self.scale,
                    orientations_used=self.orientations_used, combinations=self.plan.leaves,
                    oriented_combinations=self.plan.oriented_leaves)


def problem_scale(problem: Problem) -> float:
    """The largest measured squared distance: the unit the solver works in."""
    iu = upper_pairs(problem.n)
    meas = problem.measured[iu]
    ups = problem.upper[iu][meas] if meas.any() else problem.upper[iu]
    s = float(ups.max()) if ups.size else 1.0
    return s if s > 0 else 1.0


def auto_tolerance(problem: Problem, options: Options) -> float:
    """Default solution width (squared units): ``uncertainty_factor`` times the widest measured
    range, or for exact data ``exact_relative`` of the problem's scale (also the floor)."""
    iu = upper_pairs(problem.n)
    widths = (problem.upper - problem.lower)[iu][problem.measured[iu]]
    exact = options.exact_relative * problem_scale(problem)
    if widths.size and widths.max() > 0:
        return max(options.uncertainty_factor * float(widths.max()), exact)
    return exact


def path_tolerances(lower: np.ndarray, upper: np.ndarray, measured: np.ndarray,
                    tolerance: float, factor: float) -> np.ndarray | None:
    """Per-pair solution widths for interval data (squared units of ``lower, upper``, the
    smoothed box): ``tolerance``, or for an unmeasured pair at least ``factor`` x 2 x its
    largest distance x the smallest sum of distance widths over a path of measured pairs
    between its ends (``smoothing.shortest_paths``).

    Why: a far pair of a sparse network inherits the uncertainty of every range on the way, so
    the region of one solution is wider there than any single range; a uniform tolerance would
    bisect that region into thousands of fragments which are then merged again.  Near pairs
    (measured, or both measured to a common point) keep ``tolerance``, so distinct
    configurations (a flip moves a point against its neighbours' neighbours) stay apart.
    None when no pair's width exceeds ``tolerance``.
    """
    dl, dh = np.sqrt(np.maximum(lower, 0.0)), np.sqrt(np.maximum(upper, 0.0))
    path = shortest_paths(np.where(measured, dh - dl, np.inf))
    widths = np.where(near_pairs(measured) | ~np.isfinite(path), tolerance,
                      np.maximum(tolerance, factor * 2.0 * dh * path))
    np.fill_diagonal(widths, tolerance)
    return None if (widths <= tolerance).all() else widths


#: the region covers of :func:`region_cover` kept for this many graphs (the size limit asks
#: for one before the solve's prepare does: computed once)
REGION_COVERS = 4


@lru_cache(maxsize=REGION_COVERS)
def _cover(shape: tuple[int, int], bits: bytes, m: int, limit: int
           ) -> tuple[np.ndarray, ...] | None:
    """``graph.regions`` of the measured graph given as its shape and bytes (hashable)."""
    measured = np.frombuffer(bits, dtype=bool).reshape(shape)
    cover = regions(measured, m, limit=limit)
    return None if cover is None else tuple(cover)


def region_cover(problem: Problem, options: Options, signed: bool
                 ) -> list[np.ndarray] | None:
    """The regions of :func:`use_regions` (``graph.regions``), or None where region sweeps
    do not pay or do not apply: at most ``regions_above`` points, a dimension other than 2
    and 3, orientation signs in use (``signed``), regions that cannot hold a pair's
    neighbours or more regions than pay (a cycle over them may cost at most half a cycle
    over the whole box: regions x m^4 against n^4; a dense network needs too many).  Kept
    for the last :data:`REGION_COVERS` graphs (the answer depends on the graph, the size and
    the limit alone)."""
    n, q, m = problem.n, problem.dimension, options.region_points
    if n <= options.regions_above or q not in (2, 3) or signed or not q + 2 <= m < n:
        return None
    limit = int(n ** 4 / (2.0 * m ** 4))
    measured = np.asarray(problem.measured, dtype=bool)
    cover = _cover(measured.shape, measured.tobytes(), m, limit)
    return None if cover is None else [r.copy() for r in cover]


def use_regions(plan: Plan, problem: Problem, options: Options) -> None:
    """Give ``plan`` region sweeps (docs/method.md, "Large problems") where they pay
    (:func:`region_cover`).  The caller asks only where far pairs have path widths
    (:func:`path_tolerances`): a pair in no region is reduced by smoothing alone, which cannot
    bring it below one uniform tolerance."""
    cover = region_cover(problem, options, bool(plan.signs))
    if cover is None:
        return
    plan.regions = cover
    plan.region_plans = [make_plan(len(r), problem.dimension, mode=options.projection,
                                   axes_per_sweep=options.axes(len(r)), seed=options.seed,
                                   pivots=options.pivot_count(len(r))) for r in cover]


#: the graph facts of :func:`graph_facts` kept for this many graphs (a campaign's snapshots
#: share one graph: a batch of them tests its rigidity and finds its flips once)
GRAPH_FACTS = 16
_graph_facts: dict = {}


def graph_facts(measured: np.ndarray, dimension: int, triples: np.ndarray | None,
                orientations: tuple, turns: np.ndarray | None = None
                ) -> tuple[Rigidity, bool, tuple[Flip, ...]]:
    """``(rigidity, pairs_rigid, flips)`` of the measurement graph: the generic rigidity of
    the measured pairs with the angles' ``triples``, whether the measured pairs alone are
    rigid (Krawczyk's system is theirs: with a flex among them it is singular), and the flips
    (:func:`locsolve.flips.find_flips`, where the network is rigid and connected; an angle
    couples its three points as their pairs would: a flip must keep it, and one that turns
    some of the signed angles' triangles ``turns`` but not all is none).

    Each depends on the graph, the dimension, the triples and the signs alone (the rigidity's
    realization is seeded), so the answer for the last :data:`GRAPH_FACTS` graphs is kept and
    handed back as it was computed: the same values, computed once."""
    measured = np.asarray(measured, dtype=bool)
    key = (measured.shape, measured.tobytes(), int(dimension),
           None if triples is None else (triples.shape, np.asarray(triples).tobytes()),
           tuple(orientations), None if turns is None else np.asarray(turns).tobytes())
    facts = _graph_facts.get(key)
    if facts is None:
        rig = rigidity(measured, dimension, angles=triples)
        pairs_rigid = rig.rigid if triples is None else rigidity(measured, dimension).rigid
        graph = measured.copy()
        if triples is not None:
            for u, v in ((0, 1), (0, 2), (1, 2)):
                graph[triples[:, u], triples[:, v]] = graph[triples[:, v], triples[:, u]] = True
        flips = (tuple(find_flips(graph, dimension, orientations,
                                  () if turns is None else turns))
                 if rig.rigid and is_connected(graph) else ())
        facts = (rig, pairs_rigid, flips)
        if len(_graph_facts) >= GRAPH_FACTS:
            _graph_facts.pop(next(iter(_graph_facts)))  # the oldest
        _graph_facts[key] = facts
    return facts


def prepare(problem: Problem, options: Options) -> Setup:
    """Everything the search needs, from ``problem`` and its resolved ``options``."""
    started = time.perf_counter()
    scale = problem_scale(problem)
    tolerance = options.tolerance if options.tolerance is not None else auto_tolerance(
        problem, options)
    angles = angle_data.all_angles(problem)
    orientations = (tuple(problem.orientations) + angle_data.orientations(problem, angles)
                    if options.orientation else ())
    extra: tuple[Contractor, ...] = ()
    triples = None
    turned = angle_data.triangles(angles) if problem.dimension == 2 else None
    if angles:
        extra = (Angles(*angle_data.cos_table(angles)),)
        triples = angle_data.triples(angles)
    if turned is not None and len(turned[1]) > 1:
        extra += (Turns(*turned),)
    plan = make_plan(problem.n, problem.dimension, orientations, mode=options.projection,
                     axes_per_sweep=options.axes(problem.n), seed=options.seed,
                     pivots=options.pivot_count(problem.n))
    lo, hi, conflict = smooth(problem.lower / scale, problem.upper / scale)
    reason, reason_points = None, ()
    if conflict is not None:
        lab = problem.labels
        i, k = conflict.pair
        reason_points = tuple(sorted({i, conflict.via, k}))
        reason = (
            f"bound smoothing emptied the range of {lab[i]}-{lab[k]} through {lab[conflict.via]} "
            f"(triangle {lab[i]}, {lab[conflict.via]}, {lab[k]}): squared distance would need "
            f"to be >= {conflict.lower * scale:.6g} and <= {conflict.upper * scale:.6g}")
    tolerances = None
    if options.tolerance is None and conflict is None:
        tolerances = path_tolerances(lo * scale, hi * scale, problem.measured, tolerance,
                                     options.path_factor)
    if tolerances is not None:
        use_regions(plan, problem, options)
    deadline = None if options.time_limit is None else time.time() + options.time_limit
    rig, pairs_rigid, flips = graph_facts(problem.measured, problem.dimension, triples,
                                          orientations, None if turned is None else turned[0])
    pinned = pin_flips(flips, problem.measured, options.flip_limit,
                       None if conflict is not None else 0.5 * (lo + hi))
    if pinned:
        extra += (Pins(np.array([p.points for p in pinned]), problem.dimension),)
    newton_slow = None
    if (options.newton and problem.n <= options.newton_points and problem.dimension in (2, 3)
            and pairs_rigid):
        newton_slow = options.newton_slow
    iu = upper_pairs(problem.n)
    # every measured range an interval: a configuration cannot be pulled onto an exact one
    spans = (problem.upper - problem.lower)[iu][problem.measured[iu]]
    interval = bool(spans.size and (spans > 0).all())
    # (the local solution test joins configurations by paths that keep the ranges only)
    local = (options.local and options.tolerance is None and conflict is None and interval
             and not orientations and not angles and rig.rigid)
    return Setup(labels=tuple(problem.labels), dimension=problem.dimension, options=options,
                 plan=plan, scale=scale, tolerance=tolerance,
                 root=None if conflict is not None else (lo, hi),
                 smoothed=(lo * scale, hi * scale), infeasible_reason=reason,
                 infeasible_points=reason_points,
                 orientations_used=len(orientations), deadline=deadline, started=started,
                 newton_slow=newton_slow, rigidity=rig, tolerances=tolerances,
                 measured=problem.measured.copy() if local else None, flips=flips,
                 flip_simplices=simplices(list(flips), problem.measured) if flips else None,
                 graph=problem.measured.copy() if flips and interval else None,
                 extra=extra, orientations=orientations, pins=pinned)


def pin_flips(flips: tuple[Flip, ...], measured: np.ndarray, limit: int,
              s: np.ndarray | None = None) -> tuple[Pin, ...]:
    """The pins of ``flips`` (``flips.pins``) where they multiply to more than ``limit``
    configurations, else none (the search enumerates the twins as solutions; so it does
    where the flips cannot be pinned apart: they move one another's hinges).  ``s``: the
    smoothed box's midpoints, to choose pins far off their hinges."""
    if not flips or 2 ** min(len(flips), 62) <= limit:
        return ()
    return pins(list(flips), measured, s) or ()
