"""emds: edge-kernel MDS (E-MDS, Baechler et al. 2018 Sec. 3.1, eqs. 4-6, after Macagnano et al.).

The entities are the measured edge vectors (one row per direction, all measured pairs, not
only the edges at one node).  The angle matrix ``Omega`` holds the cosines of the inner angles
between edge vectors, the edge kernel is ``K = d d^T o Omega`` (eq. 5), and the rank-q factor
of eq. 6 is ``V = diag(d) U_Omega[:, :q] Lambda_Omega[:q]^(1/2)``.

The kernel determines the edge vectors only up to an orthogonal transform, so the factor is
turned back into the common frame by the orthogonal Procrustes fit to the measured edge
vectors; points then follow by least squares over every edge (the CDM solve,
``recover="edges"``) or, as in the original formulation, from the edges at one ``reference``
node (``recover="star"``).

Note: with one common-frame direction per edge vector, ``Omega = U U^T`` for the unit
vectors ``U`` is exactly rank q, so eq. 6 returns the measured edge vectors themselves (up to
the orthogonal transform the Procrustes step removes): E-MDS then denoises nothing and
``recover="edges"`` coincides with cdm.
"""

from __future__ import annotations

import numpy as np

from locsolve.embed import orthogonal_procrustes
from locsolve.methods.base import Estimate
from locsolve.methods.edges import EdgeVectors, cdm_points, prepare

NAME = "emds"


def kernel_factor(vectors: np.ndarray) -> np.ndarray:
    """Eq. 6: ``diag(d) U_Omega[:, :q] Lambda_Omega^(1/2)`` from the measured edge vectors."""
    q = vectors.shape[1]
    lengths = np.linalg.norm(vectors, axis=1)
    units = np.divide(vectors, lengths[:, None], out=np.zeros_like(vectors), where=lengths[:, None] > 0)
    omega = units @ units.T
    eigenvalues, eigenvectors = np.linalg.eigh(omega)
    top = eigenvalues[::-1][:q]
    basis = eigenvectors[:, ::-1][:, :q]
    return lengths[:, None] * basis * np.sqrt(np.maximum(top, 0.0))


def star_points(edges: EdgeVectors, vectors: np.ndarray, reference: int) -> np.ndarray | None:
    """Points from the edges at ``reference`` only (x_ref = 0); None if a point is not adjacent."""
    n, q = edges.n, vectors.shape[1]
    out_edge = edges.tail == reference
    in_edge = edges.head == reference
    nodes = np.concatenate([edges.head[out_edge], edges.tail[in_edge]])
    offsets = np.concatenate([vectors[out_edge], -vectors[in_edge]])
    count = np.bincount(nodes, minlength=n)
    count[reference] = 1
    if (count == 0).any():
        return None
    x = np.stack([np.bincount(nodes, offsets[:, a], minlength=n) for a in range(q)], axis=1)
    return x / count[:, None]


def points_from_factor(edges: EdgeVectors, factor: np.ndarray, recover: str, reference: int):
    """Common-frame points from a kernel factor: Procrustes to the measurements, then recover.

    Orthogonal Procrustes without centring (not Kabsch): edge vectors are differences, so a
    translation does not act on them.
    """
    q_rotation = orthogonal_procrustes(factor, edges.vectors)
    vectors = factor @ q_rotation
    if recover == "edges":
        return cdm_points(edges.n, edges.tail, edges.head, vectors)
    if recover == "star":
        return star_points(edges, vectors, reference)
    raise ValueError(f"recover must be 'edges' or 'star', not {recover!r}")


def estimate(
    problem,
    *,
    rng: np.random.Generator | None = None,
    distances: np.ndarray | None = None,
    recover: str = "edges",
    reference: int = 0,
) -> Estimate:
    """E-MDS estimate (deterministic; ``rng`` unused)."""
    edges = prepare(problem, NAME, distances=distances)
    if isinstance(edges, Estimate):
        return edges
    factor = kernel_factor(edges.vectors)
    x = points_from_factor(edges, factor, recover, reference)
    if x is None:
        return Estimate.failed(edges.frame, f"emds: recover='star' needs every point adjacent to {reference}")
    info = {
        "rows": int(len(edges.tail)),
        "recover": recover,
        "skipped_directions": edges.skipped,
        "directions_from": edges.source,
    }
    return Estimate([x], edges.frame, info)
