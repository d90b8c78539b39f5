"""The branch-and-prune solver in three stages: ``prepare`` (options, scale, plan, smoothed
root), ``search`` (boxes to records) and ``finish`` (records to the one Result), run in this
process (:func:`solve`) or over workers (:func:`locsolve.bnp.split.split_solve`).

The result model is :mod:`locsolve.result` (beside the problem model), re-exported here;
``solve`` and ``Options`` are loaded on first use, so that importing the package for those
types does not load the solver.
"""

from locsolve.result import Result, Solution, Stats, Status

__all__ = ["Options", "Result", "Solution", "Stats", "Status", "solve"]


def __getattr__(name):
    if name == "solve":
        from locsolve.bnp.serial import solve

        return solve
    if name == "Options":
        from locsolve.options import Options

        return Options
    raise AttributeError(f"module 'locsolve.bnp' has no attribute {name!r}")
