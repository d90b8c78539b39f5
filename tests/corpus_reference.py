"""Reference computations for the corpus in problems/, independent of the solver.

They work on a loaded problem only (its ranges, signs and truth) and use nothing of
``locsolve`` (numpy only), so that the expectations they establish cannot inherit a solver bug:

* :func:`trilaterate_all`: exact enumeration for problems that can be built point by point,
  each new point placed at the (two) intersections of ``q`` spheres about already placed
  points (a brute-force walk over every branch choice, i.e. every mirror sign pattern),
  filtered by every other range and by the orientation signs;
* :func:`line_configurations`: in dimension 1, every sign of every link of a spanning tree;
* :func:`newton_realizations`: multi-start Gauss-Newton on the Cartesian equations
  ``|x_i - x_k|^2 = s_ik`` with a few points fixed, followed by a brute-force filter on the
  orientation signs;
* :func:`rpr_poses`: multi-start Newton on the pose (x, y, phi) of a 3-RPR platform;
* :func:`predicted_rmse`: the first-order RMSE of the coordinate-difference least squares at
  a given noise level (checked by Monte Carlo in tests/test_corpus_expectations.py).

Realizations are counted up to congruence (distinct squared-distance matrices), which is what
the solver's boxes count.

Two users: ``tests/test_corpus_expectations.py`` recomputes every expectation from the files
(it imports this module like ``tests/reference.py``), and ``scripts/make_corpus.py`` writes the
expectations of the files it generates (it loads this file by its path).  Neither of them
imports the other.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

#: relative tolerance (of the largest measured squared distance) for "equal" and "exact"
REL_TOL = 1e-7



def squared(x: np.ndarray) -> np.ndarray:
    d = x[:, None, :] - x[None, :, :]
    return np.einsum("ijk,ijk->ij", d, d)


def scale_of(problem) -> float:
    up = problem.upper[problem.measured]
    return float(up.max()) if up.size and up.max() > 0 else 1.0


def sign_pattern(x: np.ndarray, orientations) -> list[int]:
    """sigma of each orientation realized by x: -1 same side, +1 opposite, 0 degenerate."""
    out = []
    for o in orientations:
        face = list(o.face)
        origin = x[face[0]]
        rows = [x[p] - origin for p in face[1:]]
        dets = [np.linalg.det(np.array([*rows, x[a] - origin])) for a in o.apexes]
        product = dets[0] * dets[1]
        out.append(0 if product == 0 else (-1 if product > 0 else 1))
    return out


def signs_hold(x: np.ndarray, orientations) -> bool:
    return all(o.sign == 0 or o.sign == got
               for o, got in zip(orientations, sign_pattern(x, orientations)))


def within_ranges(x: np.ndarray, problem, tol: float) -> bool:
    s = squared(x)
    return bool(np.all(s >= problem.lower - tol) and np.all(s <= problem.upper + tol))


def distinct(configs, tol: float) -> list[np.ndarray]:
    """One configuration per squared-distance matrix (up to congruence)."""
    out: list[np.ndarray] = []
    for x in configs:
        s = squared(x)
        if not any(np.abs(s - squared(y)).max() <= tol for y in out):
            out.append(x)
    return out


def classical_mds(s: np.ndarray, q: int) -> np.ndarray:
    m = len(s)
    j = np.eye(m) - 1.0 / m
    w, v = np.linalg.eigh(-0.5 * j @ s @ j)
    w, v = w[::-1][:q], v[:, ::-1][:, :q]
    return v * np.sqrt(np.maximum(w, 0.0))


def sphere_intersections(centres: np.ndarray, r2: np.ndarray, tol: float) -> list[np.ndarray]:
    """The points of R^q at squared distances ``r2`` from the ``q`` affinely independent
    ``centres``: two mirror images through their hyperplane, one when tangent, none."""
    q = centres.shape[1]
    p0 = centres[0]
    if q == 1:
        r = math.sqrt(max(r2[0], 0.0))
        return [p0 + r, p0 - r]
    a = centres[1:] - p0
    b = 0.5 * (r2[0] - r2[1:] + (a * a).sum(axis=1))
    foot = p0 + a.T @ np.linalg.solve(a @ a.T, b)
    normal = np.linalg.svd(a)[2][-1]
    h2 = r2[0] - float(((foot - p0) ** 2).sum())
    if h2 < -tol:
        return []
    h = math.sqrt(max(h2, 0.0))
    return [foot + h * normal, foot - h * normal]


def build_order(problem, tol: float):
    """(clique, order, parents): a first (q+1)-clique of exact pairs, then every other point
    with q exact pairs to points placed before it (lowest index first)."""
    n, q = problem.n, problem.dimension
    exact = problem.measured & (problem.upper - problem.lower <= tol)
    clique = next((c for c in itertools.combinations(range(n), q + 1)
                   if all(exact[i, k] for i, k in itertools.combinations(c, 2))), None)
    if clique is None:
        raise ValueError("no clique of q + 1 points with exact distances")
    order, parents = list(clique), {}
    while len(order) < n:
        for j in range(n):
            if j in order:
                continue
            near = [i for i in order if exact[i, j]]
            if len(near) >= q:
                parents[j] = near[:q]
                order.append(j)
                break
        else:
            raise ValueError("the problem cannot be built by trilateration")
    return list(clique), order, parents


def trilaterate_all(problem, *, midpoints: bool = False) -> list[np.ndarray]:
    """Every realization, by trilateration over every branch (see the module docstring).

    Exact data: the placing pairs have lower == upper.  ``midpoints=True`` places with the
    midpoint of each measured squared range instead (for interval data), and then every
    range is checked with the half-width added.
    """
    n, q = problem.n, problem.dimension
    tol = REL_TOL * scale_of(problem)
    mid = 0.5 * (problem.lower + problem.upper)
    if midpoints:
        exact_view = type("P", (), {})()
        exact_view.n, exact_view.dimension = n, q
        exact_view.measured = problem.measured
        exact_view.lower = exact_view.upper = np.where(problem.measured, mid, 0.0)
        clique, order, parents = build_order(exact_view, tol)
        slack = tol + float((problem.upper - problem.lower)[problem.measured].max())
    else:
        clique, order, parents = build_order(problem, tol)
        slack = tol
    x0 = np.zeros((n, q))
    x0[clique] = classical_mds(mid[np.ix_(clique, clique)], q)
    configs, placed = [x0], list(clique)
    for j in order[q + 1:]:
        grown = []
        for x in configs:
            for c in sphere_intersections(x[parents[j]], mid[j, parents[j]], tol):
                s = ((x[placed] - c) ** 2).sum(axis=1)
                if (np.all(s >= problem.lower[j, placed] - slack)
                        and np.all(s <= problem.upper[j, placed] + slack)):
                    y = x.copy()
                    y[j] = c
                    grown.append(y)
        configs = grown
        placed.append(j)
    return distinct([x for x in configs if signs_hold(x, problem.orientations)], tol)


def line_configurations(problem) -> list[np.ndarray]:
    """Dimension 1: x_k - x_j = +-d_jk over a BFS spanning tree of the measured pairs, every
    one of the 2^(n-1) sign patterns, kept when every range and sign holds."""
    assert problem.dimension == 1
    n = problem.n
    d = np.sqrt(0.5 * (problem.lower + problem.upper))
    tree, seen, frontier = [], {0}, [0]
    while frontier:
        j = frontier.pop(0)
        for k in range(n):
            if problem.measured[j, k] and k not in seen:
                tree.append((j, k))
                seen.add(k)
                frontier.append(k)
    assert len(seen) == n, "the measurement graph must be connected"
    tol = REL_TOL * scale_of(problem)
    out = []
    for signs in itertools.product((1.0, -1.0), repeat=n - 1):
        x = np.zeros((n, 1))
        for (j, k), sg in zip(tree, signs):
            x[k] = x[j] + sg * d[j, k]
        if within_ranges(x, problem, tol) and signs_hold(x, problem.orientations):
            out.append(x)
    return distinct(out, tol)


def newton_realizations(problem, fixed, *, starts: int, seed: int,
                        spread: float | None = None) -> tuple[list[np.ndarray], float]:
    """Multi-start Gauss-Newton on |x_i - x_k|^2 = s_ik (range midpoints) with the points
    ``fixed`` placed by classical MDS; returns the distinct converged realizations that
    satisfy every range and sign, and the smallest residual reached over all starts."""
    n, q = problem.n, problem.dimension
    scale = scale_of(problem)
    tol = REL_TOL * scale
    mid = 0.5 * (problem.lower + problem.upper)
    fixed = list(fixed)
    free = [i for i in range(n) if i not in fixed]
    col = {p: j for j, p in enumerate(free)}
    eqs = [(i, k) for i, k in zip(*np.nonzero(np.triu(problem.measured, 1)))
           if not (i in fixed and k in fixed)]
    target = np.array([mid[i, k] for i, k in eqs])
    base = np.zeros((n, q))
    base[fixed] = classical_mds(mid[np.ix_(fixed, fixed)], q)
    centre = base[fixed].mean(axis=0)
    spread = spread if spread is not None else 1.5 * math.sqrt(scale)
    rng = np.random.default_rng(seed)

    def residual(x):
        return np.array([((x[i] - x[k]) ** 2).sum() for i, k in eqs]) - target

    found, best = [], math.inf
    for _ in range(starts):
        x = base.copy()
        x[free] = centre + rng.uniform(-spread, spread, (len(free), q))
        r = residual(x)
        for _ in range(100):
            jac = np.zeros((len(eqs), len(free) * q))
            for row, (i, k) in enumerate(eqs):
                g = 2.0 * (x[i] - x[k])
                if i in col:
                    jac[row, col[i] * q:(col[i] + 1) * q] = g
                if k in col:
                    jac[row, col[k] * q:(col[k] + 1) * q] = -g
            step = np.linalg.lstsq(jac, -r, rcond=None)[0].reshape(len(free), q)
            t = 1.0
            while t > 1e-3:  # damped: accept the first step that does not increase |r|
                y = x.copy()
                y[free] += t * step
                ry = residual(y)
                if np.linalg.norm(ry) <= np.linalg.norm(r):
                    break
                t *= 0.5
            x, r = y, ry
            if np.abs(t * step).max() < 1e-13 * math.sqrt(scale):
                break
        best = min(best, float(np.abs(r).max()))
        if np.abs(r).max() <= 1e-9 * scale:
            found.append(x)
    good = [x for x in found if within_ranges(x, problem, tol) and signs_hold(x, problem.orientations)]
    return distinct(good, 1e-6 * scale), best


def rpr_poses(base: np.ndarray, platform: np.ndarray, legs, *, starts: int, seed: int) -> list[np.ndarray]:
    """Poses (x, y, phi) of a planar platform with joints ``platform`` (in its own frame)
    whose joint i is at distance legs[i] from base joint i: multi-start Newton, distinct."""
    rng = np.random.default_rng(seed)
    legs2 = np.square(legs)
    reach = float(np.abs(base).max() + max(legs) + np.abs(platform).max())
    out: list[np.ndarray] = []
    for _ in range(starts):
        z = np.array([*rng.uniform(-reach, reach, 2), rng.uniform(-np.pi, np.pi)])
        for _ in range(100):
            c, s = math.cos(z[2]), math.sin(z[2])
            rot, drot = np.array([[c, -s], [s, c]]), np.array([[-s, -c], [c, -s]])
            v = platform @ rot.T + z[:2] - base
            r = (v * v).sum(axis=1) - legs2
            jac = np.column_stack([2 * v[:, 0], 2 * v[:, 1],
                                   2 * np.einsum("ij,ij->i", v, platform @ drot.T)])
            try:
                step = np.linalg.solve(jac, -r)
            except np.linalg.LinAlgError:
                break
            z = z + step
            if np.abs(step).max() < 1e-13:
                break
        c, s = math.cos(z[2]), math.sin(z[2])
        v = platform @ np.array([[c, -s], [s, c]]).T + z[:2] - base
        if np.abs((v * v).sum(axis=1) - legs2).max() < 1e-8:
            z[2] = (z[2] + np.pi) % (2 * np.pi) - np.pi
            if not any(np.abs(z - w).max() < 1e-6 for w in out):
                out.append(z)
    return out


def predicted_rmse(problem, noise_distance: float, noise_angle: float) -> float:
    """First-order RMSE of the per-axis least squares over measured edge vectors (CDM,
    paper 002 eq. 13), aligned by translation: an edge vector d (cos a, sin a) with noise
    sigma_d on d and sigma_a on a has error variance sigma_d^2 + d^2 sigma_a^2 (both axes
    together), and the least-squares point errors have covariance var * L^+ per axis, L the
    Laplacian of the measured graph, so E[MSE] = trace(L^+) / n * mean(var)."""
    m = problem.measured.astype(float)
    lap = np.diag(m.sum(axis=1)) - m
    i, k = np.nonzero(np.triu(problem.measured, 1))
    d2 = squared(np.asarray(problem.truth))[i, k]
    var = float(np.mean(noise_distance**2 + d2 * noise_angle**2))
    return math.sqrt(np.trace(np.linalg.pinv(lap)) / problem.n * var)


def rmse_bound(problem, noise_distance: float, noise_angle: float) -> float:
    """The bound written into the range-and-direction files: 2.5 x :func:`predicted_rmse`,
    rounded up to two significant digits (the squared error is a weighted sum of about
    2 (n - 1) chi-square terms, so 2.5 times its root mean is far in the tail)."""
    value = 2.5 * predicted_rmse(problem, noise_distance, noise_angle)
    digits = 1 - int(math.floor(math.log10(value)))
    return math.ceil(value * 10**digits) / 10**digits


def rigidity_rank(x: np.ndarray, measured: np.ndarray) -> int:
    n, q = x.shape
    rows = []
    for i, k in zip(*np.nonzero(np.triu(measured, 1))):
        row = np.zeros(n * q)
        row[i * q:(i + 1) * q] = x[i] - x[k]
        row[k * q:(k + 1) * q] = x[k] - x[i]
        rows.append(row)
    return int(np.linalg.matrix_rank(np.array(rows)))


def truth_is_one_of(problem, configs) -> bool:
    s = squared(np.asarray(problem.truth))
    tol = 1e-6 * scale_of(problem)
    return any(np.abs(s - squared(x)).max() <= tol for x in configs)


def free_realizations(problem, *, starts: int, seed: int, iterations: int = 200) -> list[np.ndarray]:
    """Multi-start Levenberg-Marquardt on |x_i - x_k|^2 = s_ik (range midpoints) over the
    measured pairs, every point free (the damping handles the rigid motions), all starts at
    once; returns one converged realization per distinct squared-distance matrix (up to
    congruence) that satisfies every range and sign."""
    n, q = problem.n, problem.dimension
    scale = scale_of(problem)
    i, k = np.nonzero(np.triu(problem.measured, 1))
    target = 0.5 * (problem.lower + problem.upper)[i, k]
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, (starts, n, q)) * math.sqrt(scale)
    lam = np.full(starts, 1e-3)
    rows = np.arange(len(i))
    eye = np.eye(n * q)

    def residual(x):
        d = x[:, i] - x[:, k]
        return np.einsum("spj,spj->sp", d, d) - target, d

    r, d = residual(x)
    for _ in range(iterations):
        J = np.zeros((starts, len(i), n, q))
        J[:, rows, i] = 2.0 * d
        J[:, rows, k] = -2.0 * d
        J = J.reshape(starts, len(i), n * q)
        A = np.einsum("spa,spb->sab", J, J)
        g = np.einsum("spa,sp->sa", J, r)
        damp = lam * (np.trace(A, axis1=1, axis2=2) / (n * q)) + 1e-12 * scale
        step = -np.linalg.solve(A + damp[:, None, None] * eye, g[..., None])[..., 0]
        y = x + step.reshape(starts, n, q)
        ry, dy = residual(y)
        better = (ry * ry).sum(-1) < (r * r).sum(-1)
        x = np.where(better[:, None, None], y, x)
        r = np.where(better[:, None], ry, r)
        d = np.where(better[:, None, None], dy, d)
        lam = np.clip(np.where(better, lam * 0.3, lam * 10.0), 1e-12, 1e8)
    # polish the near-converged ones with undamped Gauss-Newton (minimum-norm steps): near a
    # nearly singular solution Levenberg-Marquardt creeps, and a start that stopped short of
    # a solution must not count as one of its own
    near = np.abs(r).max(-1) <= 1e-6 * scale
    x, r, d = x[near], r[near], d[near]
    for _ in range(40):
        J = np.zeros((len(x), len(i), n, q))
        J[:, rows, i] = 2.0 * d
        J[:, rows, k] = -2.0 * d
        step = -np.einsum("sap,sp->sa", np.linalg.pinv(J.reshape(len(x), len(i), n * q)), r)
        x = x + step.reshape(len(x), n, q)
        r, d = residual(x)
    tol = REL_TOL * scale
    good = [xs for xs, rs in zip(x, r) if np.abs(rs).max() <= 1e-12 * scale
            and within_ranges(xs, problem, tol) and signs_hold(xs, problem.orientations)]
    return distinct(good, 1e-6 * scale)
