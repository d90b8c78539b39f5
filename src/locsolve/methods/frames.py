"""Frames from local bearings: planar orientation localization (Piovan et al. 2013, Sec. 4).

Each node measures the bearing of its neighbours in its own frame.  For an edge measured from
both ends the relative orientation of the two frames follows from the two bearings (eq. 8,
noisy: eq. 9).  Edges are oriented from the lower index j to the higher i, and
``psi_e ~ theta_i - theta_j``.  The cycle errors over a fundamental cycle basis (one cycle per
edge outside a BFS spanning tree) are distributed over their edges by the iteration of eq. 12,
``psi <- psi - kappa C_f^T wrap(C_f psi)``, with a step inside the bound of Theorem 12,
``kappa < 2 / (1 + lambda_max(C_f C_f^T))``.  Node orientations follow by integration along
the spanning tree from the reference node (orientation 0), and each bearing becomes a
direction in the reference node's frame: ``angle = bearing + theta_observer``.

In the linear regime (no wrapping) the iteration starts at y and moves only within the row
space of C_f, so it converges to the orthogonal projection of y onto the null space of C_f:
the least-squares estimate of eq. 15, whose mean-squared error is that of eq. 16.

This is the input preparation of every direction-based method on a bearings-only problem
(:mod:`locsolve.methods.edges` builds edge vectors from it), so it sits below them and knows
nothing of edge vectors or estimates.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from locsolve.angles import wrap
from locsolve.graph import connected_components
from locsolve.problem import Direction, Problem


@dataclass(frozen=True)
class RelativeOrientations:
    """Two-way measured edges (tail < head) and y_e ~ theta_head - theta_tail (eq. 9)."""

    n: int
    tail: np.ndarray
    head: np.ndarray
    y: np.ndarray
    #: (n, n) circular mean of the bearings of k seen from i, NaN where not measured
    bearing: np.ndarray


def relative_orientations(problem: Problem) -> RelativeOrientations:
    """Eq. 9 for every pair whose bearings are measured from both ends (repeats: circular mean)."""
    n = problem.n
    pairs = np.array([b.pair for b in problem.bearings], dtype=np.intp).reshape(-1, 2)
    angles = np.array([b.angle for b in problem.bearings], dtype=float)
    key = pairs[:, 0] * n + pairs[:, 1]
    c = np.bincount(key, np.cos(angles), minlength=n * n).reshape(n, n)
    s = np.bincount(key, np.sin(angles), minlength=n * n).reshape(n, n)
    seen = np.bincount(key, minlength=n * n).reshape(n, n) > 0
    np.fill_diagonal(seen, False)
    bearing = np.where(seen, np.arctan2(s, c), np.nan)
    tail, head = np.nonzero(np.triu(seen & seen.T, 1))
    y = wrap(bearing[tail, head] - bearing[head, tail] + np.pi)
    return RelativeOrientations(n, tail, head, y, bearing)


@dataclass(frozen=True)
class CycleBasis:
    """Spanning tree from ``root`` over the reached nodes and the fundamental cycle matrix."""

    root: int
    reached: np.ndarray
    #: (n, m): theta_x - theta_root = path[x] @ psi along the tree
    path: np.ndarray
    #: (r, m) fundamental cycle matrix C_f, r = m' - n' + 1 on the reached component
    cycles: np.ndarray


def cycle_basis(n: int, tail: np.ndarray, head: np.ndarray, root: int | None = None) -> CycleBasis:
    """BFS spanning tree and one fundamental cycle per non-tree edge of root's component.

    ``root`` None: the lowest index of the largest connected component.
    """
    m = len(tail)
    adjacency = np.full((n, n), -1, dtype=np.intp)
    adjacency[tail, head] = np.arange(m)
    adjacency[head, tail] = np.arange(m)
    if root is None:
        # max keeps the first of equal sizes, and components come ordered by their lowest point
        root = max(connected_components(adjacency >= 0), key=len)[0]
    path = np.zeros((n, m))
    reached = np.zeros(n, dtype=bool)
    reached[root] = True
    in_tree = np.zeros(m, dtype=bool)
    frontier = np.array([root])
    linked = adjacency >= 0
    while len(frontier):
        # BFS level by level: each new node hangs from its first neighbour in the frontier
        hits = linked[frontier] & ~reached
        children = np.nonzero(hits.any(axis=0))[0]
        if len(children) == 0:
            break
        parents = frontier[np.argmax(hits[:, children], axis=0)]
        e = adjacency[parents, children]
        reached[children] = True
        in_tree[e] = True
        path[children] = path[parents]
        path[children, e] += np.where(tail[e] == parents, 1.0, -1.0)
        frontier = children
    chords = np.nonzero(~in_tree & reached[tail])[0]
    cycles = np.zeros((len(chords), m))
    cycles[np.arange(len(chords)), chords] = 1.0
    cycles -= path[head[chords]] - path[tail[chords]]
    return CycleBasis(int(root), reached, path, cycles)


def step_bound(cycles: np.ndarray) -> float:
    """Theorem 12: the iteration converges for kappa < 2 / (1 + lambda_max(C_f C_f^T))."""
    if cycles.shape[0] == 0:
        return 1.0
    return 2.0 / (1.0 + float(np.linalg.eigvalsh(cycles @ cycles.T)[-1]))


def distribute_cycle_errors(
    y: np.ndarray,
    cycles: np.ndarray,
    *,
    step: float,
    max_iterations: int = 10_000,
    tolerance: float = 1e-12,
    finish: str = "limit",
) -> tuple[np.ndarray, dict[str, Any]]:
    """Eq. 12 from psi(0) = y; returns its limit (or the last iterate) and a record.

    The iteration runs on the cycle errors, ``eps(t+1) = wrap((I - kappa F) eps(t))`` with
    ``F = C_f C_f^T`` (eq. 13 of the proof), which is eq. 12 exactly because
    ``psi(t) = y - kappa C_f^T sum_{s<t} eps(s)``.

    ``finish="iterate"``: iterate until every cycle error is below ``tolerance``.
    ``finish="limit"`` (default): iterate only until the linear regime is certified, i.e.
    ``||eps||_2 < pi`` and ``rho = max |1 - kappa lambda_i(F)| < 1``; from then on the wrap
    (proj, eq. 1) changes no error (every later error vector is shorter than pi), the rest of
    the iteration is linear, and its sum is the geometric series
    ``sum_{s>=t} eps(s) = (kappa F)^-1 eps(t)``, so the limit ``psi(t) - C_f^T F^-1 eps(t)``
    is taken in one solve.  ``iterations`` counts the explicit steps;
    ``predicted_iterations`` the steps eq. 12 would need to reach ``tolerance`` from there.
    """
    if finish not in ("limit", "iterate"):
        raise ValueError(f"finish must be 'limit' or 'iterate', not {finish!r}")
    y = np.asarray(y, dtype=float)
    r = cycles.shape[0]
    info: dict[str, Any] = {"finish": finish, "predicted_iterations": 0}
    if r == 0:
        info.update(iterations=0, converged=True, cycle_error=0.0)
        return y.copy(), info
    f = cycles @ cycles.T
    eigenvalues = np.linalg.eigvalsh(f)
    rho = float(np.max(np.abs(1.0 - step * eigenvalues)))
    a = np.eye(r) - step * f
    error = wrap(cycles @ y)
    total = np.zeros(r)
    iterations = 0
    linear = False
    while iterations < max_iterations:
        if finish == "limit" and rho < 1.0 and float(np.sqrt(error @ error)) < np.pi:
            linear = True
            break
        if np.abs(error).max() <= tolerance:
            break
        total += error
        error = wrap(a @ error)
        iterations += 1
    psi = y - step * (cycles.T @ total)
    if linear:
        size = float(np.abs(error).max())
        if size > tolerance:
            info["predicted_iterations"] = (int(np.ceil(np.log(tolerance / size) / np.log(rho))) if rho > 0
                                            else 1)
        psi = psi - cycles.T @ np.linalg.solve(f, error)
    residual = float(np.abs(wrap(cycles @ psi)).max())
    info.update(
        iterations=iterations,
        converged=bool(linear or np.abs(error).max() <= tolerance),
        cycle_error=residual,
        contraction=rho,
    )
    return psi, info


@dataclass
class Orientations:
    """Node orientations (radians, relative to the root; NaN outside root's component)."""

    theta: np.ndarray
    root: int
    info: dict[str, Any] = field(default_factory=dict)


def localize_orientations(
    problem: Problem,
    *,
    reference: int | None = None,
    step: float | None = None,
    step_fraction: float = 0.9,
    max_iterations: int = 10_000,
    tolerance: float = 1e-12,
    finish: str = "limit",
) -> Orientations:
    """Planar orientation localization (Piovan et al. 2013) on ``problem.bearings``.

    ``step`` None: ``step_fraction`` times the bound of Theorem 12.  ``finish``: see
    :func:`distribute_cycle_errors`.
    """
    rel = relative_orientations(problem)
    if len(rel.tail) == 0:
        return Orientations(np.full(problem.n, np.nan), -1, {"edges": 0, "cycles": 0, "converged": False})
    basis = cycle_basis(problem.n, rel.tail, rel.head, reference)
    bound = step_bound(basis.cycles)
    kappa = step_fraction * bound if step is None else float(step)
    psi, info = distribute_cycle_errors(
        rel.y, basis.cycles, step=kappa, max_iterations=max_iterations, tolerance=tolerance, finish=finish
    )
    theta = np.where(basis.reached, wrap(basis.path @ psi), np.nan)
    info.update(
        edges=int(len(rel.tail)),
        cycles=int(basis.cycles.shape[0]),
        step=kappa,
        step_bound=bound,
        reached=int(basis.reached.sum()),
        psi=psi,
        y=rel.y,
    )
    return Orientations(theta, basis.root, info)


def oriented_bearings(problem: Problem, orientations: Orientations) -> tuple[np.ndarray, np.ndarray]:
    """(pairs (k, 2), angles (k,)) of the bearings seen from oriented nodes, in the root's frame."""
    pairs = np.array([b.pair for b in problem.bearings], dtype=np.intp).reshape(-1, 2)
    angles = np.array([b.angle for b in problem.bearings], dtype=float)
    observer = orientations.theta[pairs[:, 0]]
    keep = np.isfinite(observer)
    return pairs[keep], wrap(angles[keep] + observer[keep])


def directions_from_bearings(problem: Problem, orientations: Orientations) -> tuple[Direction, ...]:
    """Each bearing seen from an oriented node, as a direction in the root's frame."""
    pairs, angles = oriented_bearings(problem, orientations)
    sigma = [b.sigma for b in problem.bearings if np.isfinite(orientations.theta[b.pair[0]])]
    return tuple(
        Direction(pair=(int(p[0]), int(p[1])), angle=float(a), sigma=s)
        for p, a, s in zip(pairs.tolist(), angles.tolist(), sigma)
    )


def bearings_to_directions(problem: Problem, **options: Any) -> Problem:
    """A copy of ``problem`` whose ``directions`` come from its bearings (reference node's frame).

    Options as :func:`localize_orientations`.  Bearings seen from nodes outside the reference
    node's component (no chain of two-way bearings) are left out.  The directions are in the
    reference node's frame, not a compass frame: a method run on the copy reports ``common``,
    but its estimate is only defined up to a rotation (evaluate it as ``relative``).  The
    methods convert by themselves, and then say ``relative``.
    """
    orientations = localize_orientations(problem, **options)
    return replace(problem, directions=directions_from_bearings(problem, orientations))
