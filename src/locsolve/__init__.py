"""locsolve: every configuration that bounded-error distances and orientation signs allow."""

from locsolve._version import __version__

#: names loaded on first use, so that ``import locsolve`` does not import numpy (the command
#: line sets its BLAS threads first: locsolve.cli)
_LAZY = {"Problem", "Orientation", "Direction", "Bearing"}


def __dir__():
    return sorted(set(globals()) | _LAZY)


def __getattr__(name):
    if name in _LAZY:
        from locsolve import problem

        return getattr(problem, name)
    raise AttributeError(f"module 'locsolve' has no attribute {name!r}")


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


__all__ = ["Bearing", "Direction", "Orientation", "Problem", "__version__", "solve"]
