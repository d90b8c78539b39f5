"""Contractors: each a sound reduction of a box of squared distances, behind one signature.

A contractor takes ``(lower, upper)`` (n x n, internal units) and returns a :class:`Step`:
the reduced box, whether it is empty, and what it did.  Sound means that every configuration
whose squared distances lie in the box also lies in the result (an empty result: there is
none).  :func:`locsolve.bounds.contract.contract` composes them to a fixpoint (as Ibex's
``CtcCompo`` and ``CtcFixPoint`` do): smoothing, the projection sweep, the Krawczyk step, and
any ``extra`` contractors after each sweep, so a new reduction is a class here and an entry in
that list, not an edit of the loop.

- :class:`Smoothing`: the triangle inequalities (``bounds.smoothing``);
- :class:`locsolve.bounds.sweeps.Sweep`: one pass of the projection combinations of a plan,
  or a part of them (beside its plan and ``sweep``, the compiled kernel behind it);
- :class:`Krawczyk`: the interval Newton step on gauge-fixed coordinates (``bounds.newton``);
  it does not apply to every box (``Step.applied`` False: the box unchanged).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from locsolve.bounds.newton import krawczyk
from locsolve.bounds.smoothing import Conflict, smooth


@dataclass
class Step:
    lower: np.ndarray
    upper: np.ndarray
    #: no configuration in the box (then ``lower``/``upper`` mean nothing)
    empty: bool
    #: False where the contractor does not apply to this box (the box is returned as it was)
    applied: bool = True
    #: the triangle that emptied the box, when smoothing did
    conflict: Conflict | None = None
    #: inner iterations (Krawczyk steps)
    steps: int = 0


class Contractor(Protocol):
    """``(lower, upper) -> Step``: a sound reduction of the box."""

    name: str

    def __call__(self, lower: np.ndarray, upper: np.ndarray) -> Step: ...


class Smoothing:
    """Bound smoothing (Porta et al. 2016, Sec. 4.1: the triangle inequalities); with
    ``pivots``, those with a vertex among them only (``smoothing.smooth``)."""

    name = "smoothing"

    def __init__(self, pivots: np.ndarray | None = None):
        self.pivots = pivots

    def __call__(self, lower: np.ndarray, upper: np.ndarray) -> Step:
        lo, hi, conflict = smooth(lower, upper, pivots=self.pivots)
        return Step(lo, hi, conflict is not None, conflict=conflict)


class Krawczyk:
    """The Krawczyk step in ``dimension`` (``bounds.newton.krawczyk``)."""

    name = "newton"

    def __init__(self, dimension: int):
        self.dimension = dimension

    def __call__(self, lower: np.ndarray, upper: np.ndarray) -> Step:
        step = krawczyk(lower, upper, self.dimension)
        if step is None:
            return Step(lower, upper, False, applied=False)
        return Step(step.lower, step.upper, step.empty, steps=step.steps)


def shrink(w_old, w_new, floor) -> float | None:
    """Largest relative shrink of a range wider than ``floor`` (None: all below it)."""
    big = w_old > floor
    if not big.any():
        return None
    return float(((w_old - w_new)[big] / w_old[big]).max())


def cycle_gain(w_old, w_new, floor) -> float | None:
    """Mean relative shrink of the ranges wider than ``floor`` (None: all below it)."""
    big = w_old > floor
    if not big.any():
        return None
    return float(((w_old - w_new)[big] / w_old[big]).mean())


def stalled(cycle_w, widths, floor, limit: float) -> bool:
    """Whether the full cycle of sweeps since the widths ``cycle_w`` (None: the first cycle)
    shrank the ranges by less than ``limit`` on average (:func:`cycle_gain`)."""
    if cycle_w is None:
        return False
    gain = cycle_gain(cycle_w, widths, floor)
    return gain is None or gain < limit
