"""Networks with many independent flips, built with truth (for tests/bnp/test_pins.py and
scripts/bench_flips.py): a generated rigid core and ``leaves`` points each measured to
exactly ``dimension`` core points, well off their line or plane.  Each leaf is a flip of
its own (its twin meets every range), so the network has 2^leaves configurations."""

from __future__ import annotations

import numpy as np

from locsolve.generate import network
from locsolve.problem import Problem

SIGMA = 1e-3


def with_leaves(core: int, leaves: int, dim: int, *, radius: float, seed: int) -> Problem:
    """The core network (``generate.network``, sigma 1e-3 at +-3 sigma) with ``leaves`` more
    points: each on its own measured edge (2-D) or triangle (3-D) of the core, at a height
    of 0.4 to 0.8 of the hinge's size off its line or plane, ranged to it alone."""
    p = network(core, dim, radius=radius, noise_distance=SIGMA, seed=seed)
    rng = np.random.default_rng(seed + 1000)
    M = p.measured
    cliques = [c for c in _cliques(M, dim) if _spread(p.truth[list(c)]) > 0.05]
    rng.shuffle(cliques)
    n = core + leaves
    T = np.zeros((n, dim))
    T[:core] = p.truth
    lo = np.zeros((n, n))
    hi = np.zeros((n, n))
    lo[:core, :core], hi[:core, :core] = p.lower, p.upper
    meas = np.zeros((n, n), dtype=bool)
    meas[:core, :core] = M
    for j, hinge in enumerate(cliques[:leaves]):
        H = p.truth[list(hinge)]
        centre = H.mean(axis=0)
        normal = _normal(H)
        size = float(np.max(np.linalg.norm(H - centre, axis=1)))
        v = core + j
        T[v] = centre + rng.uniform(0.4, 0.8) * size * normal * rng.choice([-1.0, 1.0])
        for h in hinge:
            d = float(np.linalg.norm(T[v] - T[h]))
            value = d + float(np.clip(rng.normal(0.0, SIGMA), -3 * SIGMA, 3 * SIGMA))
            lo[v, h] = lo[h, v] = max(value - 3 * SIGMA, 0.0) ** 2
            hi[v, h] = hi[h, v] = (value + 3 * SIGMA) ** 2
            meas[v, h] = meas[h, v] = True
    unknown = p.unknown_max + 1.0  # leaves may stand a little outside the core's square
    off = ~meas
    np.fill_diagonal(off, False)
    hi[off] = unknown ** 2
    return Problem(labels=tuple(f"P{i + 1}" for i in range(n)), dimension=dim, lower=lo,
                   upper=hi, measured=meas, unknown_max=unknown, truth=T,
                   name=f"leaves-{dim}d-{core}-{leaves}-{seed}")


def _cliques(M: np.ndarray, dim: int) -> list[tuple[int, ...]]:
    n = len(M)
    if dim == 2:
        return [(a, b) for a in range(n) for b in range(a + 1, n) if M[a, b]]
    return [(a, b, c) for a in range(n) for b in range(a + 1, n) if M[a, b]
            for c in range(b + 1, n) if M[a, c] and M[b, c]]


def _spread(H: np.ndarray) -> float:
    """The hinge's size across: its edge (2-D) or its triangle's smallest height (3-D)."""
    if len(H) == 2:
        return float(np.linalg.norm(H[1] - H[0]))
    a, b, c = H
    area = 0.5 * float(np.linalg.norm(np.cross(b - a, c - a)))
    return 2 * area / max(float(np.linalg.norm(b - a)), float(np.linalg.norm(c - a)),
                          float(np.linalg.norm(c - b)))


def _normal(H: np.ndarray) -> np.ndarray:
    if len(H) == 2:
        e = H[1] - H[0]
        return np.array([-e[1], e[0]]) / np.linalg.norm(e)
    n = np.cross(H[1] - H[0], H[2] - H[0])
    return n / np.linalg.norm(n)
