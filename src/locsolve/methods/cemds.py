"""cemds: constrained edge-kernel MDS by lift-and-project (Baechler et al. 2018 Sec. 3.2, eqs. 7-11).

Alternate between the two feasibility sets of eq. 7, starting from the measured edge kernel
``K = V V^T`` (one row per measured edge vector):

* C (eq. 9): ``M K = 0`` for the triangle-constraint matrix M (one row per triangle of measured
  pairs, ``+1`` on one edge and ``-1`` on the other two as oriented; pairs measured more than
  once add ``v_r - v_r' = 0`` rows).  ``M M^T`` is singular as soon as the triangles are
  dependent (for a complete graph C(N,3) triangles span only a cycle space of dimension
  ``E - N + 1``), so the projector of eq. 11 is built from the null space of M (SVD) instead
  of ``(M M^T)^-1``.  A kernel is symmetric, and eq. 11 as printed multiplies from the left
  only, which leaves a non-symmetric matrix; the default ``projection="two-sided"`` is the
  orthogonal projection onto {symmetric K : M K = 0}, ``P K P`` with ``P = I - M^+ M``.
  ``projection="left"`` is eq. 11 as printed (then R takes the symmetric part).
  ``constraints="cycles"`` uses every cycle (``P`` onto the range of the incidence matrix)
  instead of triangles only; on a complete graph the two are the same.
* R (eq. 8): PSD of rank q, by the top-q eigenpairs (the E-MDS projection).

The iteration stops when the kernel changes by less than ``tolerance`` (relative Frobenius)
between iterations.  The final rank-q factor is turned into the common frame and into points
as in emds (Procrustes to the measured edge vectors, least squares over every edge).
"""

from __future__ import annotations

import numpy as np

from locsolve.methods.base import Estimate
from locsolve.methods.edges import EdgeVectors, incidence, prepare
from locsolve.methods.emds import points_from_factor

NAME = "cemds"


def triangle_constraints(n: int, tail: np.ndarray, head: np.ndarray) -> np.ndarray:
    """(C, E) matrix M with ``M @ incidence(n, tail, head) = 0``: triangles plus repeats.

    Each unordered pair {a, b} (a < b) is represented by its first row r; the row measures
    ``o_r (x_b - x_a)`` with ``o_r = +1`` when ``tail < head``.  Triangle a < b < c gives
    ``(x_b - x_a) + (x_c - x_b) - (x_c - x_a) = 0``; a further row r' of a pair gives
    ``o_r' v_r' - o_r v_r = 0``.
    """
    e = len(tail)
    low, high = np.minimum(tail, head), np.maximum(tail, head)
    sign = np.where(tail < head, 1.0, -1.0)
    representative = np.full((n, n), -1, dtype=np.intp)
    # first row of each pair: assign in reverse so that the earliest row wins
    representative[low[::-1], high[::-1]] = np.arange(e)[::-1]
    present = representative >= 0
    a, b, c = np.nonzero(present[:, :, None] & present[None, :, :] & present[:, None, :])
    keep = (a < b) & (b < c)
    a, b, c = a[keep], b[keep], c[keep]
    r_ab, r_bc, r_ac = representative[a, b], representative[b, c], representative[a, c]
    repeats = np.nonzero(representative[low, high] != np.arange(e))[0]
    m = np.zeros((len(a) + len(repeats), e))
    t = np.arange(len(a))
    m[t, r_ab] = sign[r_ab]
    m[t, r_bc] = sign[r_bc]
    m[t, r_ac] = -sign[r_ac]
    u = len(a) + np.arange(len(repeats))
    m[u, repeats] = sign[repeats]
    first = representative[low[repeats], high[repeats]]
    m[u, first] = -sign[first]
    return m


def _range_projector(a: np.ndarray) -> np.ndarray:
    """Orthogonal projector onto the column space of ``a``."""
    u, s, _ = np.linalg.svd(a, full_matrices=False)
    rank = int((s > s.max(initial=0.0) * max(a.shape) * np.finfo(float).eps).sum())
    return u[:, :rank] @ u[:, :rank].T


def constraint_projector(edges: EdgeVectors, constraints: str = "triangles") -> np.ndarray:
    """Projector P onto the edge-vector space allowed by the constraints (eq. 11, two-sided)."""
    e = len(edges.tail)
    if constraints == "triangles":
        m = triangle_constraints(edges.n, edges.tail, edges.head)
        if m.shape[0] == 0:
            return np.eye(e)
        return np.eye(e) - _range_projector(m.T)
    if constraints == "cycles":
        return _range_projector(incidence(edges.n, edges.tail, edges.head))
    raise ValueError(f"constraints must be 'triangles' or 'cycles', not {constraints!r}")


def rank_projection(k: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray]:
    """Nearest PSD matrix of rank <= q to the symmetric part of k, and its factor (E, q)."""
    eigenvalues, eigenvectors = np.linalg.eigh(0.5 * (k + k.T))
    top = np.maximum(eigenvalues[::-1][:q], 0.0)
    factor = eigenvectors[:, ::-1][:, :q] * np.sqrt(top)
    return factor @ factor.T, factor


def lift_and_project(
    vectors: np.ndarray,
    projector: np.ndarray,
    *,
    projection: str = "two-sided",
    max_iterations: int = 100,
    tolerance: float = 1e-12,
) -> tuple[np.ndarray, dict]:
    """Alternate projections onto C and R from ``K = V V^T``; the final factor and a record."""
    if projection not in ("two-sided", "left"):
        raise ValueError(f"projection must be 'two-sided' or 'left', not {projection!r}")
    q = vectors.shape[1]
    k = vectors @ vectors.T
    scale = max(float(np.linalg.norm(k)), np.finfo(float).tiny)
    factor = vectors
    change = np.inf
    iterations = 0
    converged = False
    while iterations < max_iterations:
        iterations += 1
        k_c = projector @ k @ projector if projection == "two-sided" else projector @ k
        k_new, factor = rank_projection(k_c, q)
        change = float(np.linalg.norm(k_new - k)) / scale
        k = k_new
        if change <= tolerance:
            converged = True
            break
    residual = float(np.linalg.norm(k - projector @ k)) / scale
    info = {
        "iterations": iterations,
        "converged": converged,
        "last_change": change,
        "constraint_residual": residual,
        "projection": projection,
    }
    return factor, info


def estimate(
    problem,
    *,
    rng: np.random.Generator | None = None,
    distances: np.ndarray | None = None,
    constraints: str = "triangles",
    projection: str = "two-sided",
    max_iterations: int = 100,
    tolerance: float = 1e-12,
) -> Estimate:
    """Constrained E-MDS estimate (deterministic; ``rng`` unused)."""
    edges = prepare(problem, NAME, distances=distances)
    if isinstance(edges, Estimate):
        return edges
    projector = constraint_projector(edges, constraints)
    factor, info = lift_and_project(
        edges.vectors, projector, projection=projection, max_iterations=max_iterations, tolerance=tolerance
    )
    x = points_from_factor(edges, factor, "edges", 0)
    info.update(
        rows=int(len(edges.tail)),
        constraints=constraints,
        skipped_directions=edges.skipped,
        directions_from=edges.source,
    )
    return Estimate([x], edges.frame, info)
