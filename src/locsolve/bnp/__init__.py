"""The branch-and-prune solver in three stages: ``prepare`` (options, scale, plan, smoothed
root), ``search`` (boxes to records) and ``finish`` (records to the one Result), run in this
process (:func:`solve`) or over workers (:func:`locsolve.bnp.split.split_solve`)."""

from locsolve.bnp.result import Result, Solution, Stats, Status
from locsolve.bnp.serial import solve
from locsolve.options import Options

__all__ = ["solve", "Options", "Result", "Solution", "Stats", "Status"]
