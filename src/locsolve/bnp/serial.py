"""A solve in this process: prepare -> search of the root -> finish."""

from __future__ import annotations

from locsolve.anchors import fold
from locsolve.bnp import components
from locsolve.bnp.box import Box
from locsolve.bnp.finish import finish
from locsolve.bnp.prepare import prepare
from locsolve.bnp.search import Budget, search
from locsolve.options import Options
from locsolve.problem import Problem
from locsolve.result import Result


def solve(problem: Problem, *, progress=None, should_stop=None, **options) -> Result:
    """Find every configuration allowed by the problem's ranges and signs.

    ``options`` are the fields of :class:`locsolve.options.Options` (over the problem's
    ``solver:`` section).  ``progress(done, pending, solution_boxes)`` is called after every
    box; ``should_stop()`` (an interrupt) is polled before every reduction sweep: when it
    returns True the search ends, incomplete, with the boxes it has not finished pending.
    """
    problem = fold(problem)  # anchors are data (a problem built in code is not folded yet)
    setup = prepare(problem, Options.from_problem(problem, **options))
    if components.applies(problem, setup):
        return components.solve_components(problem, setup, progress=progress,
                                           should_stop=should_stop)
    boxes = [] if setup.root is None else [Box(*setup.root)]
    record = search(setup, boxes, Budget.of(setup, progress=progress, should_stop=should_stop))
    return finish(problem, setup, [record])
