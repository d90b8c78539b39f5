"""A network that is not rigid, solved by its rigid components (issue 13, item 2).

The measured pairs of a flexible or disconnected network allow a continuum of
configurations: a search of the whole covers it with boxes and never ends.  Its rigid
components (:func:`locsolve.graph.rigid_components`: maximal sets of points whose pairwise
distances the measurements fix, generically) each have finitely many configurations up to
their own rigid motion, so each is solved on its own as a problem of its points, its ranges
and the orientation signs, anchors and truth among them; the result lists them and says which
points they determine.  Components of fewer than dimension + 1 points (a lone measured pair
in 2-D, a triangle hinged on others in 3-D counts) are their ranges only and are not solved.

When (:func:`wanted`): ``components`` on, or auto with more than auto_axes_above points, or
auto with measured pairs that are not connected (a point measured to nothing, two networks no
range ties together), whatever the size: a search of the whole would cover the parts' free
placement against each other with boxes until its budget.  A problem whose bound smoothing
already fails is infeasible as a whole and not split.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from locsolve.bnp.box import Box
from locsolve.bnp.finish import finish, finish_components
from locsolve.bnp.prepare import Setup, prepare
from locsolve.bnp.search import Budget, search
from locsolve.flips import Flip
from locsolve.graph import Rigidity, is_connected, rigid_components
from locsolve.options import Options
from locsolve.problem import Orientation, Problem
from locsolve.result import Component, Result, Stats, Status


def wanted(problem: Problem, options: Options, rig: Rigidity | None) -> bool:
    """Whether ``problem`` (its anchors folded) is solved by components: its measured pairs
    are not rigid (``rig``) and the options ask for it
    (:meth:`~locsolve.options.Options.split_components`: by default above auto_axes_above
    points, or when the measured pairs are not connected)."""
    if rig is None or rig.rigid or problem.n <= 2:
        return False
    return options.split_components(problem.n, is_connected(problem.measured))


def applies(problem: Problem, setup: Setup) -> bool:
    """Solve by components: :func:`wanted` with the setup's options and rigidity, unless
    bound smoothing of the whole already proved it infeasible (no root box: a conflict a
    component too small to be solved, or spread over several, would not show)."""
    return setup.root is not None and wanted(problem, setup.options, setup.rigidity)


def subproblem(problem: Problem, points: list[int], k: int) -> Problem:
    """The problem of ``points``: their ranges, and the signs, angles, bearings, anchors and
    truth among them."""
    idx = np.asarray(points)
    where = {int(p): j for j, p in enumerate(points)}
    orientations = tuple(
        Orientation(tuple(where[i] for i in o.face), tuple(where[i] for i in o.apexes), o.sign)
        for o in problem.orientations if all(i in where for i in (*o.face, *o.apexes)))
    angles = tuple(replace(a, at=where[a.at], between=(where[a.between[0]], where[a.between[1]]))
                   for a in problem.angles if all(i in where for i in (a.at, *a.between)))
    bearings = tuple(replace(b, pair=(where[b.pair[0]], where[b.pair[1]]))
                     for b in problem.bearings if all(i in where for i in b.pair))
    anchors = {where[i]: x for i, x in problem.anchors.items() if i in where}
    truth = None if problem.truth is None else np.asarray(problem.truth)[idx]
    return Problem(tuple(problem.labels[i] for i in points), problem.dimension,
                   problem.lower[np.ix_(idx, idx)], problem.upper[np.ix_(idx, idx)],
                   problem.measured[np.ix_(idx, idx)], problem.unknown_max,
                   name=f"{problem.name} component {k + 1}", orientations=orientations,
                   angles=angles, bearings=bearings,
                   anchors=anchors, truth=truth,
                   anchor_sigma={where[i]: s for i, s in problem.anchor_sigma.items()
                                 if i in where},
                   sigma=None if problem.sigma is None else problem.sigma[np.ix_(idx, idx)],
                   sigma_factor=problem.sigma_factor,
                   anchor_pairs=(None if problem.anchor_pairs is None
                                 else problem.anchor_pairs[np.ix_(idx, idx)]))


def solve_components(problem: Problem, setup: Setup, *, progress=None,
                     should_stop=None) -> Result:
    """Each rigid component of ``problem`` solved on its own, under the solve's box and time
    budget (what one component spends, the next cannot), and the one Result."""
    opts = setup.options
    comps = rigid_components(problem.measured, problem.dimension)
    done: dict[int, Component] = {}
    flips: dict[int, list[Flip]] = {}
    left = opts.max_boxes
    # the smallest first: a large component that runs out of the budget (many flips, say)
    # then leaves the small ones solved, not pending; reported in their own order
    for k in sorted(range(len(comps)), key=lambda j: (len(comps[j]), j)):
        points = comps[k]
        sub = subproblem(problem, points, k)
        if len(points) < problem.dimension + 1 or left <= 0:
            reason = None if len(points) < problem.dimension + 1 else "box budget reached"
            done[k] = Component(tuple(points), Status.COMPLETE if reason is None else Status.INCOMPLETE,
                                [], Stats(), stop_reason=reason, solved=False)
            continue
        sub_setup = prepare(sub, replace(opts, components="off", max_boxes=left))
        sub_setup.deadline = setup.deadline  # one time limit for the whole solve
        boxes = [] if sub_setup.root is None else [Box(*sub_setup.root)]
        rec = search(sub_setup, boxes, Budget.of(sub_setup, should_stop=should_stop))
        r = finish(sub, sub_setup, [rec])
        left -= r.stats.boxes_total
        done[k] = Component(tuple(points), r.status, r.solutions, r.stats,
                            stop_reason=r.stop_reason, infeasible_reason=r.infeasible_reason,
                            infeasible_points=r.infeasible_points, twins=r.twins)
        # the component's flips, in the problem's indices
        flips[k] = [Flip(points=tuple(points[i] for i in f.points),
                         hinge=tuple(points[i] for i in f.hinge)) for f in r.ambiguities]
        if progress is not None:
            progress(opts.max_boxes - left, 0, sum(len(c.solutions) for c in done.values()))
    return finish_components(problem, setup, [done[k] for k in range(len(comps))],
                             [f for k in range(len(comps)) for f in flips.get(k, [])])
