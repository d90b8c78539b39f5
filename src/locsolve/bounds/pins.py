"""Pins: orientation signs that hold each flip of the measured graph on one side.

A flip (``locsolve.flips``) reflects some points through the hyperplane of a hinge of
``dimension`` points and keeps every measured range, so a network of k independent flips has
2^k configurations for each one it would have without them.  Beyond a few hundred
(``Options.flip_limit``) the search does not enumerate them: each flip is pinned by a point of
its side and a point of the rest on the same side of the hinge (``flips.pins``), the search
finds the configurations that keep every pin, and the result reports each with its 2^k
twins, which the reflections give exactly.

:class:`Pins` is that constraint as a test of a box (the contractor interface of
``bounds.contractors``; the box itself is never narrowed): for each pin, the sub-box of its
``dimension + 2`` points is projected along the hinge (``bounds.newton.project_axis``, Porta's
projection, sound) onto the line orthogonal to the hinge's hyperplane, where each apex's
distance to the hyperplane and the two apexes' distance apart are ranges; ``newton.y_sides``
(outward-rounded) tells whether the apexes can be on the same side and on opposite sides.
Where only opposite sides fit, the box holds no configuration that keeps the pin and is
empty for the pinned search.  A configuration with an apex on the hyperplane fits both, so it
is never cut.
"""

from __future__ import annotations

import numpy as np

from locsolve.bounds.contractors import Step
from locsolve.bounds.newton import project_axis, y_sides


class Pins:
    """The pins (``points`` (k, dimension + 2): the hinge, the moving point, the rest point)
    as a test of a box: empty where some pin's apexes are proven on opposite sides."""

    name = "pin"

    def __init__(self, points: np.ndarray, dimension: int):
        self.points = np.asarray(points, dtype=np.intp).reshape(-1, dimension + 2)
        self.dimension = dimension

    def sides(self, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
        """(k,) +1 where every configuration of the box keeps the pin (the apexes on one
        side, neither on the hyperplane), -1 where every one breaks it, 0 where the box
        does not tell."""
        out = np.zeros(len(self.points), dtype=np.intp)
        for j, pts in enumerate(self.points):
            sub = np.ix_(pts, pts)
            lo, hi = lower[sub], upper[sub]
            # along the hinge's points in turn: 2-D one axis (a line), 3-D two (a plane);
            # the child's point 0 is the merged axis, then the apexes
            for _ in range(self.dimension - 1):
                lo, hi, _, _ = project_axis(lo, hi, 0, 1)
            h_lo, h_hi = np.sqrt(np.maximum(lo[0, 1:], 0.0)), np.sqrt(np.maximum(hi[0, 1:], 0.0))
            same, opposite = y_sides(h_lo[:1], h_hi[:1], h_lo[1], h_hi[1], lo[1, 2:], hi[1, 2:])
            out[j] = int(same[0]) - int(opposite[0])
        return out

    def __call__(self, lower: np.ndarray, upper: np.ndarray) -> Step:
        return Step(lower, upper, bool((self.sides(lower, upper) < 0).any()))
