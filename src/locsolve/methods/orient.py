"""orient: orientation localization from bearings (Piovan et al. 2013, Sec. 4), then cdm.

The frames come from :mod:`locsolve.methods.frames` (relative orientation per edge, cycle
errors distributed by eq. 12, node orientations along a spanning tree); the coordinates are
cdm's (Baechler et al. 2018) on the bearings turned into directions in the reference node's
frame.  What orient adds is the orientation record: the node orientations, the reference node
and the iteration's figures, and it takes the orientation options that cdm does not.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from locsolve.methods import cdm
from locsolve.methods.base import RELATIVE, Estimate, distance_values
from locsolve.methods.edges import bearing_edges
from locsolve.methods.frames import localize_orientations
from locsolve.problem import Problem

NAME = "orient"


def estimate(
    problem: Problem,
    *,
    rng: np.random.Generator | None = None,
    distances: np.ndarray | None = None,
    **options: Any,
) -> Estimate:
    """Node orientations from bearings, and coordinates from cdm on the recovered directions.

    The coordinates live in the reference node's frame: ``relative`` (rotation unknown).
    Options as :func:`~locsolve.methods.frames.localize_orientations`; ``rng`` unused.
    """
    if not problem.bearings:
        return Estimate.not_applicable(RELATIVE, "orient needs bearings")
    if problem.dimension != 2:
        return Estimate.not_applicable(RELATIVE, "orient is planar (Piovan et al. 2013, Sec. 4)")
    orientations = localize_orientations(problem, **options)
    info = {k: v for k, v in orientations.info.items() if k not in ("psi", "y")}
    info.update(
        orientations=orientations.theta.tolist(),
        reference=orientations.root,
        coordinates_from="cdm on the recovered directions",
    )
    if orientations.root < 0:
        return Estimate.failed(RELATIVE, "orient: no edge has bearings from both ends", **info)
    edges = bearing_edges(problem, orientations, distance_values(problem, distances=distances))
    if not edges.connected:
        return Estimate.failed(
            RELATIVE, "orient: the oriented bearings with distances do not connect all points", **info
        )
    info["rows"] = int(len(edges.tail))
    return Estimate(cdm.from_edges(edges).coordinates, RELATIVE, info)
