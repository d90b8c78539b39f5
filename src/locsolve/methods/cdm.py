"""cdm: coordinate difference matrices (Baechler et al. 2018, Sec. 4, Algorithm 1, eqs. 12-16).

Each axis is a 1-D least-squares problem (eq. 13) over the measured edge vectors, with the
mask W counting missing (0) and repeated (> 1) measurements.  2-D from angles, 3-D from
azimuth and elevation.  The result is the weighted least-squares solution of eq. 13 with the
first point at the origin; it is unique up to translation, so the frame is ``common`` (or
``relative`` when the directions were recovered from bearings, :mod:`locsolve.methods.frames`).
"""

from __future__ import annotations

import numpy as np

from locsolve.methods.base import Estimate
from locsolve.methods.edges import EdgeVectors, cdm_points, prepare

NAME = "cdm"


def estimate(
    problem,
    *,
    rng: np.random.Generator | None = None,
    distances: np.ndarray | None = None,
) -> Estimate:
    """CDM estimate of ``problem`` (``rng`` unused: the method is deterministic).

    ``distances``: optional (n, n) distance values replacing the range midpoints.
    """
    edges = prepare(problem, NAME, distances=distances)
    if isinstance(edges, Estimate):
        return edges
    return from_edges(edges)


def from_edges(edges: EdgeVectors) -> Estimate:
    x = cdm_points(edges.n, edges.tail, edges.head, edges.vectors)
    info = {
        "rows": int(len(edges.tail)),
        "skipped_directions": edges.skipped,
        "directions_from": edges.source,
    }
    return Estimate([x], edges.frame, info)
