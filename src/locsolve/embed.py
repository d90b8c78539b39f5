"""Cholesky embedding of a squared-distance box (Porta et al. 2016, Sec. 3), alignment and
residuals."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from locsolve.compiled import load
from locsolve.numerics import DAMPING, ORIENTATION_RTOL, REFINE_STEP_RTOL, TINY


@lru_cache(maxsize=32)
def upper_pairs(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``np.triu_indices(n, 1)``, made once per n (read-only: shared by every caller)."""
    iu, ju = np.triu_indices(n, 1)
    iu.flags.writeable = ju.flags.writeable = False
    return iu, ju


def gram(s: np.ndarray) -> np.ndarray:
    """Gram matrix with point 0 as origin: G_ij = (s_0i + s_0j - s_ij) / 2, i, j >= 1 (eq. 3)."""
    return 0.5 * (s[0, 1:, None] + s[0, None, 1:] - s[1:, 1:])


def cholesky_embed(s: np.ndarray, q: int) -> tuple[np.ndarray, float]:
    """Coordinates (n, q) from the first q steps of a pivoted Cholesky factorization.

    Returns ``(X, smallest_pivot)``; a pivot <= 0 means ``s`` does not embed in q dimensions
    (the affected columns are then left at zero).
    """
    n = s.shape[0]
    G = gram(s)
    X = np.zeros((n, q))
    smallest = np.inf
    for c in range(q):
        if G.size == 0:
            break
        d = G.diagonal()  # a view of this step's G (the next step's is a new array)
        p = int(d.argmax())
        smallest = min(smallest, float(d[p]))
        if d[p] <= 0.0:
            break
        col = G[:, p] / np.sqrt(d[p])
        X[1:, c] = col
        G = G - col[:, None] * col  # np.outer(col, col)'s products
    return X, smallest


def squared_distances(X: np.ndarray) -> np.ndarray:
    """(n, n) squared distances between the rows of X, computed from the differences (not
    ``|x|^2 + |y|^2 - 2 x.y``, which cancels for nearby points); the diagonal is exactly 0."""
    diff = X[:, None, :] - X[None, :, :]
    return np.einsum("ijk,ijk->ij", diff, diff)


def normal_equations(n: int, q: int, iu, ju, g, r) -> tuple[np.ndarray, np.ndarray]:
    """``J^T J`` (nq x nq) and ``J^T r`` of the pair rows of a squared-distance fit: the row of
    pair (iu, ju) is ``+g`` at point iu and ``-g`` at ju (g: (P, q)), summed pair by pair
    (the dense (P x nq) Jacobian costs seconds a step at 100 points)."""
    outer = g[:, :, None] * g[:, None, :]  # (P, q, q)
    H = np.zeros((n, n, q, q))
    np.add.at(H, (iu, iu), outer)
    np.add.at(H, (ju, ju), outer)
    np.add.at(H, (iu, ju), -outer)
    np.add.at(H, (ju, iu), -outer)
    b = np.zeros((n, q))
    np.add.at(b, iu, g * r[:, None])
    np.add.at(b, ju, -g * r[:, None])
    return H.transpose(0, 2, 1, 3).reshape(n * q, n * q), b.reshape(n * q)


def damped_step(N: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The Gauss-Newton step ``-(N + lam I)^-1 b`` with a tiny damping (the trivial motions
    make N singular): an LU solve, several times cheaper than ``lstsq``'s SVD at 400
    coordinates; None when even that is singular."""
    lam = DAMPING * float(np.trace(N)) / len(N) + TINY
    try:
        return np.linalg.solve(N + lam * np.eye(len(N)), -b)
    except np.linalg.LinAlgError:
        return None


def range_targets(L: np.ndarray, H: np.ndarray, margin: float):
    """``(tlo, thi, sw)`` of a pull into the pairs' ranges ``[L, H]``: the targets, each range
    shrunk by ``margin`` of its width, and the rows' scale, 1 / width (floored at 1e-12 of the
    largest bound: exact pairs)."""
    w = H - L
    sw = 1.0 / np.maximum(w, 1e-12 * max(float(H.max()), TINY))
    return L + margin * w, H - margin * w, sw


def range_normal(X: np.ndarray, iu, ju, d, s, targets) -> tuple[np.ndarray, np.ndarray]:
    """:func:`normal_equations` of a pull's range rows: the violations ``sw (s - clip(s, tlo,
    thi))`` of the targets (``targets``: :func:`range_targets`) by the squared distances ``s``
    of the pairs (iu, ju), ``d`` their differences (a squared distance inside its target has a
    zero residual, and its row holds it there to first order)."""
    tlo, thi, sw = targets
    r = sw * (s - np.clip(s, tlo, thi))
    return normal_equations(X.shape[0], X.shape[1], iu, ju, 2.0 * d * sw[:, None], r)


def pull(X: np.ndarray, lower: np.ndarray, upper: np.ndarray, *, margin: float = 0.01,
         iterations: int = 50, stop=None) -> np.ndarray:
    """Gauss-Newton on the violations of every pair's range ``[lower, upper]`` shrunk by
    ``margin`` of its width (:func:`range_normal`), until every squared distance is strictly
    inside its range.  The ranges-only form of the certificate's pull
    (:func:`locsolve.certify.witness.pull`, on the same rows), in the normal equations (any
    n).  ``stop()`` (a budget) is polled before every step."""
    n, q = X.shape
    iu, ju = upper_pairs(n)
    L, H = lower[iu, ju], upper[iu, ju]
    targets = range_targets(L, H, margin)
    for _ in range(iterations):
        d = X[iu] - X[ju]
        s = np.einsum("pk,pk->p", d, d)
        if ((s > L) & (s < H)).all() or (stop is not None and stop()):
            break
        step = damped_step(*range_normal(X, iu, ju, d, s, targets))
        if step is None:
            break
        X = X + step.reshape(n, q)
        if not np.isfinite(X).all():
            break
    return X


def refine(X: np.ndarray, target: np.ndarray, weight: np.ndarray, *, iterations: int = 20,
           damped: bool = False, rtol: float = REFINE_STEP_RTOL, assemble=None) -> np.ndarray:
    """Gauss-Newton steps on sum w_ij (|x_i - x_j|^2 - target_ij)^2 over pairs i < j.

    Each step is the least-squares step of minimum norm, from the normal equations: the
    Jacobian has 2q entries a row, so J^T J (nq x nq) and J^T r are summed pair by pair and
    the small system is solved by ``lstsq`` (the dense (pairs x nq) one cost seconds per step
    at 100 points), or with ``damped`` by :func:`damped_step` (faster, nearly the same step).
    Stops after a step below ``rtol`` of the coordinates (the certificate's fit of exact
    pairs, :mod:`locsolve.certify.exact`, asks for 4 u, a little tighter).  ``assemble``:
    the normal equations' assembly, same signature as :func:`normal_equations` (a large
    network's: ``bnp.large_network.normal_equations``).
    """
    n = X.shape[0]
    iu, ju = upper_pairs(n)
    sel = weight[iu, ju] > 0
    iu, ju = iu[sel], ju[sel]
    w = np.sqrt(weight[iu, ju])
    return _refine(X.copy(), target[iu, ju], iu, ju, w, iterations, damped, rtol, assemble)


#: the compiled normal equations (``_embed.c``), or None (not built, or
#: ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve._embed", "normal")


def einsum_order() -> int | None:
    """How ``np.einsum("ij,ij->i", d, d)`` sums three squares on this build and machine (its
    SIMD lanes decide): 0 ``(d0^2 + d1^2) + d2^2``, 1 ``(d0^2 + d2^2) + d1^2``, None neither
    (then three dimensions run the numpy code).  Probed once, on rows where the orders
    differ."""
    d = np.random.default_rng(12345).normal(size=(256, 3)) * np.array([1.0, 1e-3, 1e3])
    s = np.einsum("ij,ij->i", d, d)
    a, b, c = (d * d).T
    for order, want in ((0, (a + b) + c), (1, (a + c) + b)):
        if (want == s).all():
            return order
    return None


#: :func:`einsum_order`, probed where the kernel is built
ORDER = einsum_order() if compiled is not None else None

def lstsq_step(H: np.ndarray, nb: np.ndarray) -> np.ndarray:
    """``np.linalg.lstsq(H, nb, rcond=None)[0]``: a refine's step.  (Its gufunc called
    directly would save its checks, tens of microseconds, but it is numpy's private API,
    whose names and signature have changed between releases.)"""
    return np.linalg.lstsq(H, nb, rcond=None)[0]


def _refine(X, t, iu, ju, w, iterations, damped, rtol, assemble):
    """:func:`refine`'s steps on the pairs (iu, ju) with targets t and root weights w (X its
    own copy): the normal equations compiled where :data:`compiled` is built (and no other
    ``assemble`` is asked), bitwise :func:`normal_equations`'."""
    n, q = X.shape
    fast = compiled is not None and assemble is None and (q in (1, 2) or (q == 3 and ORDER is not None))
    if fast:
        iu, ju = np.ascontiguousarray(iu, dtype=np.int64), np.ascontiguousarray(ju, dtype=np.int64)
        w, t = np.ascontiguousarray(w, dtype=np.float64), np.ascontiguousarray(t, dtype=np.float64)
    for _ in range(iterations):
        if fast:
            H, nb = np.empty((n * q, n * q)), np.empty(n * q)
            if not compiled.normal(np.ascontiguousarray(X, dtype=np.float64), iu, ju, w, t, H, nb,
                                   ORDER or 0):
                break
        else:
            diff = X[iu] - X[ju]
            r = w * (np.einsum("ij,ij->i", diff, diff) - t)
            if not np.isfinite(r).all():
                break
            H, b = (assemble or normal_equations)(n, q, iu, ju, 2.0 * diff * w[:, None], r)
            nb = -b
        step = damped_step(H, -nb) if damped else lstsq_step(H, nb)
        if step is None:
            break
        X = X + step.reshape(n, q)
        if np.abs(step).max() <= rtol * (1.0 + np.abs(X).max()):
            break
    return X


def hyperplane(X: np.ndarray, face) -> tuple[np.ndarray, np.ndarray]:
    """``(f1, normal)``: a point of the hyperplane of ``face`` (a point in 1-D, a line in 2-D, a
    plane in 3-D) and its unit normal."""
    f1 = X[face[0]]
    edges = np.array([X[f] - f1 for f in face[1:]]).reshape(len(face) - 1, X.shape[1])
    if edges.shape[0] == 0:
        return f1, np.ones(1)
    return f1, np.linalg.svd(edges)[2][-1]


def reflect(X: np.ndarray, face, points) -> np.ndarray:
    """X with ``points`` reflected through the hyperplane of ``face``."""
    f1, normal = hyperplane(X, face)
    Y = X.copy()
    Y[points] = X[points] - 2.0 * ((X[points] - f1) @ normal)[..., None] * normal
    return Y


def residual(X: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Largest violation of [lower, upper] by the squared distances of X (0 when inside)."""
    s = squared_distances(X)
    return float(np.max(np.maximum(np.maximum(lower - s, s - upper), 0.0)))


def orientation_determinants(X: np.ndarray, face, apex) -> np.ndarray:
    """det [x_f2 - x_f1, ..., x_fq - x_f1, x_apex - x_f1] for each row of ``face`` (m, q)."""
    X = np.asarray(X, dtype=np.float64)
    face = np.asarray(face, dtype=np.intp).reshape(-1, X.shape[1])
    origin = X[face[:, 0]]
    columns = np.concatenate([X[face[:, 1:]], X[np.asarray(apex, dtype=np.intp)][:, None, :]], axis=1)
    return np.linalg.det(columns - origin[:, None, :])


def realized_signs(X: np.ndarray, face, apexes, *, rtol: float = ORIENTATION_RTOL) -> np.ndarray:
    """Sign sigma realized by X for each (face, apex pair) row (Porta et al. 2016):
    -1 both apexes on the same side of the face's hyperplane, +1 opposite, 0 an apex on it.

    The one degeneracy rule: an apex is on the hyperplane when ``|det| <= rtol * s^q`` with
    ``s = max(|X|, 1)``, since the determinant scales as a length to the power q.
    """
    X = np.asarray(X, dtype=np.float64)
    apexes = np.asarray(apexes, dtype=np.intp).reshape(-1, 2)
    scale = max(float(np.abs(X).max()), 1.0) ** X.shape[1]
    sides = []
    for apex in apexes.T:
        det = orientation_determinants(X, face, apex)
        sides.append(np.where(np.abs(det) <= rtol * scale, 0, np.sign(det)).astype(int))
    return np.where((sides[0] == 0) | (sides[1] == 0), 0, np.where(sides[0] == sides[1], -1, 1))


def orientation_sign(X: np.ndarray, face, apexes, *, rtol: float = ORIENTATION_RTOL) -> int:
    """The sign sigma realized by X for one face and apex pair (see :func:`realized_signs`)."""
    return int(realized_signs(X, [face], [apexes], rtol=rtol)[0])


def orthogonal_procrustes(A: np.ndarray, B: np.ndarray, *, reflection: bool = True) -> np.ndarray:
    """Orthogonal R minimizing |A R - B|_F: ``U V^T`` of the SVD of ``A^T B``.

    Without ``reflection`` the last singular direction is flipped when ``det(U V^T) < 0``.
    Written out rather than ``scipy.linalg.orthogonal_procrustes``: numpy is the only
    dependency, and the reflection-free variant is needed too.
    """
    U, _, Vt = np.linalg.svd(A.T @ B)
    R = U @ Vt
    if not reflection and np.linalg.det(R) < 0:
        U[:, -1] *= -1
        R = U @ Vt
    return R


def kabsch(X: np.ndarray, Y: np.ndarray, *, reflection: bool = True):
    """Rigid transform (R, t) minimizing |X R + t - Y| over the rows given (Kabsch): the
    orthogonal Procrustes rotation of the centred rows, then the centroids' offset."""
    cx, cy = X.mean(axis=0), Y.mean(axis=0)
    R = orthogonal_procrustes(X - cx, Y - cy, reflection=reflection)
    return R, cy - cx @ R


def align_to_anchors(X: np.ndarray, anchors: dict[int, np.ndarray]) -> np.ndarray:
    """Move X into the anchors' frame (a reflection is allowed: distances cannot tell)."""
    if not anchors:
        return X
    idx = sorted(anchors)
    Y = np.array([anchors[i] for i in idx], dtype=float)
    if len(idx) == 1:
        return X - X[idx[0]] + Y[0]
    R, t = kabsch(X[idx], Y)
    return X @ R + t


def embed_box(lower, upper, q, *, input_lower, input_upper, anchors=None):
    """Coordinates for a solution box: Cholesky of its midpoint, refined to the box.

    Returns ``(X, residual)``; the residual is measured against the input ranges.
    """
    mid = 0.5 * (lower + upper)
    X, _ = cholesky_embed(mid, q)  # a negative pivot is what refine() is for
    scale = max(float(np.max(upper)), np.finfo(float).tiny)  # all-zero boxes: no division by 0
    weight = np.ones_like(mid) / scale
    # refine(X, target, weight)'s pairs and weights, made once for its every call here
    iu, ju = upper_pairs(X.shape[0])
    sel = weight[iu, ju] > 0
    iu, ju = iu[sel], ju[sel]
    w = np.sqrt(weight[iu, ju])
    X = _refine(X, mid[iu, ju], iu, ju, w, 20, False, REFINE_STEP_RTOL, None)  # X its own
    # then pull every pair into the box itself (a point inside it usually exists), while that
    # gains: a box narrower than rounding (exact data) is never entered exactly
    best = np.inf
    lo_p, hi_p = lower[iu, ju], upper[iu, ju]
    for _ in range(40):
        s = squared_distances(X)
        miss = float(np.max(np.maximum(np.maximum(lower - s, s - upper), 0.0)))
        if miss == 0.0 or miss >= 0.5 * best:
            break
        best = miss
        # refine(X, np.clip(s, lower, upper), weight, iterations=3), on the pairs only
        X = _refine(X, np.clip(s[iu, ju], lo_p, hi_p), iu, ju, w, 3, False,
                    REFINE_STEP_RTOL, None)
    if anchors:
        X = align_to_anchors(X, anchors)
    return X, residual(X, input_lower, input_upper)
