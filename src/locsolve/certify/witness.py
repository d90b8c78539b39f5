"""The witness search of interval data (:mod:`locsolve.certify.certificate`, ``feasible``):
damped Gauss-Newton pulls of a configuration into the ranges, the angles and the orientation
signs (:func:`pull`: the range rows, the normal equations and the damped step are
:mod:`locsolve.embed`'s, the angle and sign rows and the fixed points this module's), discrete
flips of an apex (or its flap) through its face for the signs continuous steps cannot reach,
and :func:`witness`, the first starting point so pulled that provably meets every check.
"""

from __future__ import annotations

import numpy as np

from locsolve.certify.checks import Checks, point_meets
from locsolve.certify.motion import align
from locsolve.embed import (
    damped_step,
    hyperplane,
    range_normal,
    range_targets,
    reflect,
    squared_distances,
    upper_pairs,
)
from locsolve.graph import angle_rows
from locsolve.numerics import TINY, median

#: fractions of a range's width kept clear of its ends when a witness is pulled into it
MARGINS = (0.25, 0.05, 0.005)


def _cofactors(A: np.ndarray) -> np.ndarray:
    """C (..., q, q) with C[i, j] = d det(A) / d A[i, j] for a stack A (..., q, q), q <= 3."""
    q = A.shape[-1]
    if q == 1:
        return np.ones_like(A)
    if q == 2:
        return np.stack([np.stack([A[..., 1, 1], -A[..., 1, 0]], -1),
                         np.stack([-A[..., 0, 1], A[..., 0, 0]], -1)], -2)
    c = [A[..., :, j] for j in range(3)]
    return np.stack([np.cross(c[1], c[2]), np.cross(c[2], c[0]), np.cross(c[0], c[1])], -1)


def _sign_terms(X, signs):
    """For each required sign: ``g = -sigma det_1 det_2`` (positive when the sign holds) and
    its gradient (m, n, q) with respect to the coordinates."""
    n, q = X.shape
    m = len(signs)
    face = np.array([f for f, _, _ in signs], dtype=np.intp).reshape(m, q)
    apex = np.array([a for _, a, _ in signs], dtype=np.intp).reshape(m, 2)
    sigma = np.array([sg for _, _, sg in signs], dtype=float)
    rows = np.arange(m)
    dets, grads = [], []
    for t in range(2):
        pts = np.concatenate([face[:, 1:], apex[:, t:t + 1]], axis=1)  # (m, q): the columns
        A = np.swapaxes(X[pts] - X[face[:, :1]], 1, 2)  # (m, q, q), column j = pts[j] - f1
        C = _cofactors(A)
        grad = np.zeros((m, n, q))
        for j in range(q):
            np.add.at(grad, (rows, pts[:, j]), C[:, :, j])
        np.add.at(grad, (rows, face[:, 0]), -C.sum(axis=2))
        dets.append(np.einsum("mi,mi->m", A[:, :, 0], C[:, :, 0]))
        grads.append(grad)
    g = -sigma * dets[0] * dets[1]
    G = -sigma[:, None, None] * (dets[1][:, None, None] * grads[0]
                                 + dets[0][:, None, None] * grads[1])
    return g, G


def pull(X, lo, hi, *, margin, signs=(), iterations=200, fixed=None, angles=None):
    """Gauss-Newton on the violations of the ranges shrunk by ``margin`` of their widths (the
    squared distances projected onto them, the configuration re-fitted), of the angles'
    cosines likewise (``angles``: as :attr:`Checks.angles`) and of the required
    orientation signs (``-sigma det_1 det_2`` pushed above a small positive value), until the
    configuration is safely inside the ranges themselves (a millionth of a width clear) with
    every sign held.  ``fixed`` (n bools): points that do not move (exact anchors in place);
    the pairs between two of them are left to the final check.

    The range rows and the damped step are :mod:`locsolve.embed`'s; its pull is not called,
    since this one stops a millionth of a width inside (embed's: strictly inside; a witness
    stays clear so that the rigorous check, with its rounding, still finds it inside), adds
    angle and sign rows, holds the fixed points and runs 200 steps, not 50."""
    n, q = X.shape
    iu, ju = upper_pairs(n)
    if fixed is not None and fixed.any():
        keep = ~(fixed[iu] & fixed[ju])
        iu, ju = iu[keep], ju[keep]
        free = np.repeat(~fixed, q)  # the coordinates that move, in (n * q) order
    else:
        free = None
    L, H = lo[iu, ju], hi[iu, ju]
    targets = range_targets(L, H, margin)
    w = H - L
    safe_lo, safe_hi = L + 1e-6 * w, H - 1e-6 * w
    size = 2.0 * float(np.abs(X - X.mean(axis=0)).max()) + TINY
    # a sign row is the distance (in coordinates) to the sign's boundary, g / |grad g|, in
    # units comparable to the range rows (a move of d changes s by about 2 size d)
    kappa = 20.0 * size / max(median(w), TINY)
    want, safe = 1e-4 * size, 1e-8 * size
    if angles is not None:
        apts, c_lo, c_hi = angles
        cw = np.maximum(c_hi - c_lo, 1e-12)
        ct_lo, ct_hi = c_lo + margin * cw, c_hi - margin * cw
        cs_lo, cs_hi = c_lo + 1e-6 * cw, c_hi - 1e-6 * cw
    for _ in range(iterations):
        d = X[iu] - X[ju]
        s = np.einsum("pk,pk->p", d, d)
        cos = None if angles is None else _cosines(X, apts)
        if signs:
            g, G = _sign_terms(X, signs)
            gn = np.maximum(np.linalg.norm(G.reshape(len(g), -1), axis=1), TINY)
            dist = g / gn
        else:
            dist = np.zeros(0)
        if (((s > safe_lo) & (s < safe_hi)).all() and (dist > safe).all()
                and (cos is None or ((cos > cs_lo) & (cos < cs_hi)).all())):
            break
        N, rhs = range_normal(X, iu, ju, d, s, targets)
        if cos is not None:
            out = (cos < ct_lo) | (cos > ct_hi)
            if out.any():
                Ja = angle_rows(X, apts[out]) / cw[out, None]
                N += Ja.T @ Ja
                rhs += Ja.T @ ((cos[out] - np.clip(cos[out], ct_lo[out], ct_hi[out])) / cw[out])
        bad = dist < want
        if bad.any():
            Js = kappa * (G[bad].reshape(int(bad.sum()), n * q) / gn[bad, None])
            N += Js.T @ Js
            rhs += Js.T @ (kappa * (dist[bad] - want))
        step = _free_step(N, rhs, free)
        if step is None:
            break
        X = X + step.reshape(n, q)
        if not np.isfinite(X).all():
            break
    return X


def _free_step(N, rhs, free):
    """:func:`locsolve.embed.damped_step` of the normal equations restricted to the ``free``
    coordinates (a mask, None: all), zero on the others; None when singular."""
    if free is None:
        return damped_step(N, rhs)
    step = damped_step(N[np.ix_(free, free)], rhs[free])
    if step is None:
        return None
    full = np.zeros(len(rhs))
    full[free] = step
    return full


def _cosines(X, points):
    """cos of each angle (at, a, b) of ``points`` at the configuration X (1 where undefined)."""
    u, v = X[points[:, 1]] - X[points[:, 0]], X[points[:, 2]] - X[points[:, 0]]
    m = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
    return np.where(m > 0, np.einsum("kq,kq->k", u, v) / np.where(m > 0, m, 1.0), 1.0)


def _flap(X, face, apex, near):
    """The apex and the points joined to it (``near``) on its side of the face's hyperplane:
    what a flip through a hinge moves together."""
    f1, normal = hyperplane(X, face)
    side = (X - f1) @ normal
    same = np.flatnonzero((np.sign(side) == np.sign(side[apex])) & near[apex])
    return sorted(set(same.tolist()) - set(face) | {int(apex)})


def _standing(X, lo, hi, signs):
    """(violated signs, largest range violation relative to the widths): smaller is better."""
    n = X.shape[0]
    iu, ju = upper_pairs(n)
    s = squared_distances(X)[iu, ju]
    w = np.maximum(hi[iu, ju] - lo[iu, ju], TINY)
    over = float(np.max(np.maximum(lo[iu, ju] - s, s - hi[iu, ju]) / w))
    bad = int((_sign_terms(X, signs)[0] <= 0).sum()) if signs else 0
    return bad, over


def _flips(X, lo, hi, signs, *, margin, late, rounds=12, tries=8, fixed=None, angles=None):
    """Greedy local search over the discrete flips that continuous steps cannot make: an apex
    of a violated sign (alone, or with the points joined to it by narrow ranges on its side:
    a flap) reflected through its face, then pulled back into the ranges; the best of the
    moves of up to ``tries`` violated signs per round, while the standing improves."""
    iu, ju = upper_pairs(X.shape[0])
    narrow = np.zeros((X.shape[0],) * 2, dtype=bool)
    w = (hi - lo)[iu, ju]
    tight = w <= 4 * median(w)
    narrow[iu[tight], ju[tight]] = narrow[ju[tight], iu[tight]] = True
    best = _standing(X, lo, hi, signs)
    for _ in range(rounds):
        if best[0] == 0 or late():
            break
        g, _ = _sign_terms(X, signs)
        found = None
        for r in np.flatnonzero(g <= 0)[:tries]:
            face, apexes, _ = signs[r]
            for apex in apexes:
                for moved in ([apex], _flap(X, face, apex, narrow)):
                    Y = pull(reflect(X, face, moved), lo, hi, margin=margin, signs=signs,
                              iterations=50, fixed=fixed, angles=angles)
                    st = _standing(Y, lo, hi, signs)
                    if st < (found[0] if found else best):
                        found = (st, Y)
        if found is None:
            break
        best, X = found
    return pull(X, lo, hi, margin=margin, signs=signs, fixed=fixed, angles=angles)


def witness(candidates, lo, hi, checks: Checks, finish, late=lambda: False, place=None):
    """The first configuration pulled from ``candidates`` into [lo, hi] (with flips for the
    orientation signs) that provably meets ``checks`` (after ``finish``, the alignment to
    anchors), or None.  ``place = (fixed, positions)``: each candidate is first moved onto
    the exact anchors (their rows set to their coordinates), which stay there."""
    fixed = None
    for X0 in candidates:
        if X0 is None or not np.isfinite(X0).all():
            continue
        if place is not None:
            fixed, positions = place
            X0 = align(X0, {int(i): positions[i] for i in np.flatnonzero(fixed)})[0].copy()
            X0[fixed] = positions[fixed]
        for margin in MARGINS:
            X = pull(X0, lo, hi, margin=margin, signs=checks.signs, fixed=fixed,
                      angles=checks.angles)
            if point_meets(finish(X), checks):
                return finish(X)
            if checks.signs and not late():
                X = _flips(X, lo, hi, checks.signs, margin=margin, late=late, fixed=fixed,
                           angles=checks.angles)
                if point_meets(finish(X), checks):
                    return finish(X)
            if late():
                return None
    return None
