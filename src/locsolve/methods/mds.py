"""mds: MDS-MAP as Porta et al. 2016 (Sec. 5.1) describes it.

A distance inside each measured range (its midpoint, or a seeded uniform draw with
``sample="random"``), shortest-path completion of the unmeasured pairs over the measurement
graph (Floyd-Warshall), then classical MDS: double centering of the squared distances and the
top-q eigenpairs.  Distance-only, so the frame is ``relative``.  Any dimension.
"""

from __future__ import annotations

import numpy as np

from locsolve.methods.base import RELATIVE, Estimate, default_rng, distance_values

NAME = "mds"


def floyd_warshall(d: np.ndarray) -> np.ndarray:
    """All-pairs shortest paths; ``d`` (n, n) with ``inf`` for missing edges, 0 diagonal.

    Vectorized over (i, k) for each intermediate point j.
    """
    d = np.array(d, dtype=np.float64)
    for j in range(d.shape[0]):
        np.minimum(d, d[:, j, None] + d[None, j, :], out=d)
    return d


def classical_mds(d: np.ndarray, dimension: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (n, dimension) from a complete distance matrix, and all eigenvalues (descending).

    ``B = -1/2 J D^2 J`` with ``J = I - 11^T / n``; coordinates ``U_q sqrt(max(lambda_q, 0))``.
    """
    n = d.shape[0]
    s = d * d
    # double centering without forming J: subtract row and column means, add the grand mean
    row = s.mean(axis=1)
    b = -0.5 * (s - row[:, None] - row[None, :] + row.mean())
    eigenvalues, eigenvectors = np.linalg.eigh(b)
    order = np.argsort(eigenvalues)[::-1]
    eigenvalues, eigenvectors = eigenvalues[order], eigenvectors[:, order]
    q = min(dimension, n)
    x = eigenvectors[:, :q] * np.sqrt(np.maximum(eigenvalues[:q], 0.0))
    if q < dimension:
        x = np.hstack([x, np.zeros((n, dimension - q))])
    return x, eigenvalues


def estimate(
    problem,
    *,
    rng: np.random.Generator | None = None,
    sample: str = "midpoint",
    distances: np.ndarray | None = None,
) -> Estimate:
    """MDS-MAP estimate.

    ``sample``: "midpoint" (default) or "random" (uniform distance inside each range, drawn
    from ``rng``; a fixed seed when ``rng`` is None).  ``distances``: optional (n, n) values
    replacing the ranges for the measured pairs.
    """
    values = distance_values(problem, distances=distances, sample=sample, rng=default_rng(rng))
    graph = np.where(np.isfinite(values), values, np.inf)
    np.fill_diagonal(graph, 0.0)
    completed = floyd_warshall(graph)
    if not np.isfinite(completed).all():
        return Estimate.failed(RELATIVE, "mds: the measurement graph is not connected")
    x, eigenvalues = classical_mds(completed, problem.dimension)
    unmeasured = int((~np.isfinite(values)).sum() - problem.n) // 2
    info = {
        "sample": sample if distances is None else "given",
        "completed_pairs": unmeasured,
        "eigenvalues": eigenvalues[: problem.dimension + 1].tolist(),
    }
    return Estimate([x], RELATIVE, info)
