"""Which side of its hinge a pinned flip is on, in a box (``Options.flip_limit``).

``bounds.pins.Pins`` tests each pin by one projection of its sub-box along the hinge; it runs
after every sweep, so it is cheap, and it is loose where the hinge is thin (a plane through
three points 0.12 from one another's line: an apex 0.14 off it reads 0 to 0.21 at +-3e-3).
Where it leaves a pin open, :func:`sides` asks the solver's own branch and prune on the
pin's ``dimension + 2`` points, with the pin as an orientation sign (Porta's signs are
closed: an apex on the hyperplane meets both): no configuration with the apexes on opposite
sides proves the pin kept, none with them on one side proves it broken.
"""

from __future__ import annotations

import functools

import numpy as np

from locsolve.bnp.local import _no_realization
from locsolve.bounds.contract import make_plan
from locsolve.bounds.pins import Pins
from locsolve.problem import Orientation


@functools.lru_cache(maxsize=4)
def _signed_plan(q: int, sign: int):
    """The plan of a pin's sub-box (hinge 0..q-1, then the two apexes) with its sign: -1
    the apexes on one side, +1 on opposite sides."""
    return make_plan(q + 2, q, [Orientation(face=tuple(range(q)), apexes=(q, q + 1), sign=sign)])


def sides(test: Pins, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(k,) per pin of ``test``: +1 proven kept by every configuration of the box, -1 proven
    broken by every one, 0 open (:class:`Pins`, then the signed branch and prune)."""
    out = test.sides(lower, upper)
    q = test.dimension
    for j in np.flatnonzero(out == 0):
        sub = np.ix_(test.points[j], test.points[j])
        lo, hi = lower[sub], upper[sub]
        if _no_realization(lo, hi, q, _signed_plan(q, +1)):
            out[j] = 1
        elif _no_realization(lo, hi, q, _signed_plan(q, -1)):
            out[j] = -1
    return out
