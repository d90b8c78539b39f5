"""locsolve: every configuration that bounded-error distances and orientation signs allow."""

from locsolve._version import __version__
from locsolve.problem import Bearing, Direction, Orientation, Problem


def solve(problem, **options):
    """Solve ``problem`` (a :class:`Problem`, or a path to a problem file) with bnp.

    Options as for ``locsolve solve``: tolerance, max_boxes, time_limit, projection
    ("monotone" | "interval"), orientation (bool), save_tree, max_pending; also
    ``progress(done, pending, solutions)`` and ``should_stop()`` callbacks.
    Returns a :class:`locsolve.bnp.Result`.
    """
    from locsolve.bnp import solve as _solve
    from locsolve.io import as_problem

    return _solve(as_problem(problem), **options)


__all__ = ["solve", "Problem", "Orientation", "Direction", "Bearing", "__version__"]
