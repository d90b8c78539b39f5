"""Edge vectors from distances and directions, and points from edge vectors.

Shared by cdm, emds and cemds (Baechler et al. 2018): a measured edge vector is
``v = d * u`` with ``d`` the pair's distance value and ``u`` the unit vector of its
common-frame direction (eq. 3; in 3-D from azimuth and elevation).  One row per
direction, so a pair measured twice (e.g. both ways) gives two rows.  A bearings-only
problem gets its directions from :mod:`locsolve.methods.frames` (Piovan et al. 2013) first.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from locsolve.graph import is_connected
from locsolve.methods.base import COMMON, RELATIVE, Estimate, distance_values
from locsolve.methods.frames import Orientations, localize_orientations, oriented_bearings
from locsolve.problem import Direction, Problem


@dataclass(frozen=True)
class EdgeVectors:
    """Measured edge vectors ``vectors[r] ~ x[head[r]] - x[tail[r]]``."""

    n: int
    tail: np.ndarray
    head: np.ndarray
    vectors: np.ndarray
    #: directions dropped because their pair has no measured distance
    skipped: int = 0
    #: "directions" (common frame given) or "bearings" (frame recovered by methods.frames)
    source: str = "directions"

    @property
    def frame(self) -> str:
        return COMMON if self.source == "directions" else RELATIVE

    @property
    def connected(self) -> bool:
        """Whether the rows connect all n points: else the points cannot be placed together."""
        measured = np.zeros((self.n, self.n), dtype=bool)
        measured[self.tail, self.head] = measured[self.head, self.tail] = True
        return is_connected(measured)


def unit_vectors(directions: tuple[Direction, ...] | list[Direction], dimension: int) -> np.ndarray:
    """(m, dimension) unit vectors of common-frame directions (2-D angle; 3-D azimuth, elevation)."""
    if dimension == 2:
        angle = np.array([d.angle if d.angle is not None else d.azimuth for d in directions], dtype=float)
        return np.stack([np.cos(angle), np.sin(angle)], axis=-1).reshape(-1, 2)
    if dimension == 3:
        azimuth = np.array([d.azimuth for d in directions], dtype=float)
        elevation = np.array([d.elevation for d in directions], dtype=float)
        ce = np.cos(elevation)
        return np.stack([ce * np.cos(azimuth), ce * np.sin(azimuth), np.sin(elevation)],
                        axis=-1).reshape(-1, 3)
    raise ValueError(f"directions are defined in 2-D and 3-D, not {dimension}-D")


def _usable(direction: Direction, dimension: int) -> bool:
    if dimension == 2:
        return direction.angle is not None or direction.azimuth is not None
    return direction.azimuth is not None and direction.elevation is not None


def edge_vectors(problem: Problem, values: np.ndarray, source: str = "directions") -> EdgeVectors:
    """Edge vectors from ``problem.directions`` and (n, n) distance ``values`` (NaN: unmeasured)."""
    q = problem.dimension
    directions = [d for d in problem.directions if _usable(d, q)]
    pairs = np.array([d.pair for d in directions], dtype=np.intp).reshape(-1, 2)
    length = values[pairs[:, 0], pairs[:, 1]] if len(pairs) else np.zeros(0)
    keep = np.isfinite(length) & (pairs[:, 0] != pairs[:, 1])
    u = unit_vectors(directions, q) if directions else np.zeros((0, q))
    return EdgeVectors(
        n=problem.n,
        tail=pairs[keep, 0],
        head=pairs[keep, 1],
        vectors=length[keep, None] * u[keep],
        skipped=int((~keep).sum()),
        source=source,
    )


def bearing_edges(problem: Problem, orientations: Orientations, values: np.ndarray) -> EdgeVectors:
    """Edge vectors from the oriented bearings and (n, n) distance values: the same rows that
    :func:`~locsolve.methods.frames.bearings_to_directions` followed by :func:`edge_vectors`
    gives, without building Direction objects."""
    pairs, angles = oriented_bearings(problem, orientations)
    length = values[pairs[:, 0], pairs[:, 1]]
    keep = np.isfinite(length)
    vectors = length[keep, None] * np.stack([np.cos(angles[keep]), np.sin(angles[keep])], axis=1)
    return EdgeVectors(problem.n, pairs[keep, 0], pairs[keep, 1], vectors, int((~keep).sum()), "bearings")


def prepare(
    problem: Problem,
    method: str,
    *,
    distances: np.ndarray | None = None,
) -> EdgeVectors | Estimate:
    """The edge vectors a direction-based method needs, or the Estimate saying why there are none.

    A problem with bearings but no directions is first oriented by the method of Piovan et
    al. 2013 (2-D only): the rows are those of
    :func:`locsolve.methods.frames.bearings_to_directions` (built by :func:`bearing_edges`,
    without Direction objects); the directions are then in the frame of the reference node,
    so the estimate is ``relative``.
    """
    source = "directions"
    if problem.dimension not in (2, 3):
        return Estimate.not_applicable(COMMON, f"{method} handles 2-D and 3-D problems")
    if not problem.directions:
        if not problem.bearings:
            return Estimate.not_applicable(COMMON, f"{method} needs directions or bearings")
        if problem.dimension != 2:
            return Estimate.not_applicable(RELATIVE, f"{method}: bearings are handled in 2-D only")
        orientations = localize_orientations(problem)
        if orientations.root < 0:
            return Estimate.failed(RELATIVE, f"{method}: no edge has bearings from both ends")
        edges = bearing_edges(problem, orientations, distance_values(problem, distances=distances))
    else:
        edges = edge_vectors(problem, distance_values(problem, distances=distances), source)
    if not edges.connected:
        return Estimate.failed(
            edges.frame,
            f"{method}: the pairs with both a distance and a direction do not connect all points",
            rows=len(edges.tail),
            skipped=edges.skipped,
        )
    return edges


def incidence(n: int, tail: np.ndarray, head: np.ndarray) -> np.ndarray:
    """(E, n) signed incidence: row r is e_head - e_tail, so ``B @ X`` are the edge vectors."""
    rows = np.arange(len(tail))
    b = np.zeros((len(tail), n))
    b[rows, head] += 1.0
    b[rows, tail] -= 1.0
    return b


def cdm_points(n: int, tail: np.ndarray, head: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """Algorithm 1 of Baechler et al. 2018 on every axis at once: points ``[0, s']`` from edge vectors.

    The coordinate difference matrix of an axis has ``S[m, k] = s_m - s_k``, so a row
    ``v ~ x_head - x_tail`` adds ``v`` to ``S[head, tail]`` and ``-v`` to ``S[tail, head]``, and
    the mask W counts both (``W[m, k]`` = measurements of the pair).  Then
    ``N_m = sum_k W[m, k]``, ``d = Lambda (S o W) 1``, ``A = I - Lambda W``, and with
    ``s_1 = 0`` the reduced system ``A' s' = d'`` (eq. 16) gives the other points.  Repeated
    measurements enter through W: ``S o W`` holds their sum, i.e. W times their average.
    """
    q = vectors.shape[1]
    w = np.bincount(head * n + tail, minlength=n * n).reshape(n, n).astype(np.float64)
    w = w + w.T
    count = w.sum(axis=1)
    row_sums = np.empty((n, q))
    for axis in range(q):
        row_sums[:, axis] = np.bincount(head, vectors[:, axis], minlength=n) - np.bincount(
            tail, vectors[:, axis], minlength=n
        )
    d = row_sums / count[:, None]
    a = np.eye(n) - w / count[:, None]
    s = np.linalg.solve(a[1:, 1:], d[1:])
    return np.vstack([np.zeros((1, q)), s])
