"""The least-squares fit behind the best estimate (:mod:`locsolve.estimate`) and its
Levenberg-Marquardt minimizer.

:class:`_Fit` is one least-squares problem: pair rows ``(|x_i - x_j| - v) / sigma``, the
anchors' priors, angle rows (:func:`angle_residuals`) and the penalty on leaving the solution
box shrunk by :data:`MARGIN` of its width; the variables are the points not fixed.  It
assembles the normal equations ``J^T J`` from the pair rows (2q entries a row: the dense
Jacobian is never formed).  :func:`_levenberg_marquardt` minimizes it (Marquardt 1963, with
Nielsen's damping update, Madsen et al. 2004, Sec. 3.2), each step (:func:`_step`) solved by a
dense factorization up to a number of unknowns (:data:`DENSE_LIMIT`), else by conjugate
gradients preconditioned by the diagonal blocks.  :func:`_reseat` moves points to where their
most precise neighbours' spheres meet (:func:`_trilaterations`), to leave a local minimum.

The rows, the normal equations and the damping of a step solved dense, and the residuals of
every cost, run compiled where ``_lm.c`` was built (:data:`compiled`), for fits without angle
rows, and so do :func:`_reseat`'s trilaterations and their costs (2-D and 3-D): the numpy
code (:meth:`_Fit.rows`, :meth:`_Fit.system`, :meth:`_Fit.dense`, :func:`_damping`,
:func:`_trilaterations`, :func:`_point_costs`) is the reference, and the kernel runs its
floating-point operations in the same order, so the same numbers bit for bit
(``tests/model/test_lm_kernel.py``), without numpy's per-call overhead on the tiny arrays of
small problems.  The sum ``r . r`` and the
steps' solves stay numpy's.  Without it, or with ``LOCSOLVE_KERNEL=numpy`` in the
environment, the numpy code runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from locsolve.angles import wrap
from locsolve.compiled import load
from locsolve.embed import upper_pairs

#: the fit keeps every pair inside its box shrunk by this fraction of the box's width (in
#: distance units), so that a finite penalty puts it inside the box itself
MARGIN = 1e-3
#: a fit stops when a step gains less than STOP_RTOL of the cost, or the last STALL_STEPS
#: steps less than STALL_RTOL (a crawl along a curved valley)
STOP_RTOL = 1e-10
STALL_STEPS, STALL_RTOL = 10, 1e-6
#: above this many unknown coordinates each step is solved by preconditioned conjugate
#: gradients instead of a dense factorization ((nq)^3 costs about a second at 3000)
DENSE_LIMIT = 1500
#: conjugate gradients stop at this residual relative to the right-hand side (an inexact
#: step is still a descent step; the gain ratio judges it)
CG_RTOL = 1e-6
#: trilaterations of a point to escape a local minimum: from this many of its most precise
#: neighbours (the rounds per start: ``locsolve.estimate.RESEAT_ROUNDS``)
RESEAT_NEIGHBOURS = 5


#: the compiled rows (``_lm.c``), or None (not built, or ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve._lm", "rows", "reseat")


@dataclass
class _AngleTerms:
    """Angle rows ``(theta(X) - value) / sigma``: (k, 3) points (at, a, b), the midpoint of
    each range (radians), its sigma (0: exact) and whether it is signed (2-D); a problem's
    are made by :func:`locsolve.estimate._angle_terms`."""

    points: np.ndarray
    value: np.ndarray
    sigma: np.ndarray
    signed: np.ndarray



def angle_residuals(X: np.ndarray, terms: _AngleTerms, *, jacobian: bool = True):
    """``(theta(X) - value, d theta / dX)``: (k,) and (k, 3, q) (the derivative by the
    coordinates of at, a and b).  2-D: theta = atan2(u x v, u . v) (u, v the directions to a
    and b), signed residuals wrapped to [-pi, pi) and unsigned ones of |theta|; in 3-D the
    unsigned angle atan2(|u x v|, u . v), its derivative 0 where the angle is 0 or pi (the
    rows there carry no direction)."""
    p, a, b = terms.points.T
    u, v = X[a] - X[p], X[b] - X[p]
    d = np.einsum("kq,kq->k", u, v)
    uu, vv = np.einsum("kq,kq->k", u, u), np.einsum("kq,kq->k", v, v)
    q = X.shape[1]
    if q == 2:
        c = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
        theta = np.arctan2(c, d)
        flip = np.where(terms.signed, 1.0, np.where(theta < 0, -1.0, 1.0))
        res = np.where(terms.signed, wrap(theta - terms.value), flip * theta - terms.value)
        if not jacobian:
            return res, None
        den = np.where(uu * vv > 0, uu * vv, 1.0)  # c^2 + d^2 = |u|^2 |v|^2
        du = (d[:, None] * np.stack([v[:, 1], -v[:, 0]], 1) - c[:, None] * v) / den[:, None]
        dv = (d[:, None] * np.stack([-u[:, 1], u[:, 0]], 1) - c[:, None] * u) / den[:, None]
        du, dv = flip[:, None] * du, flip[:, None] * dv
    else:
        cross = np.sqrt(np.maximum(uu * vv - d * d, 0.0))
        theta = np.arctan2(cross, d)
        res = theta - terms.value
        if not jacobian:
            return res, None
        m = np.sqrt(uu * vv)
        ok = (cross > 1e-12 * m) & (m > 0)
        sm, mm = np.where(ok, cross, 1.0), np.where(ok, m, 1.0)
        cos = d / mm
        uu_, vv_ = np.where(ok, uu, 1.0), np.where(ok, vv, 1.0)
        # d theta = -d cos / sin theta, sin theta = cross / m
        du = -(v / mm[:, None] - (cos / uu_)[:, None] * u) * (mm / sm)[:, None]
        dv = -(u / mm[:, None] - (cos / vv_)[:, None] * v) * (mm / sm)[:, None]
        du, dv = np.where(ok[:, None], du, 0.0), np.where(ok[:, None], dv, 0.0)
    return res, np.stack([-(du + dv), du, dv], axis=1)



class _Fit:
    """One least-squares problem: pair rows ``(|x_i - x_j| - v) / sigma``, priors
    ``(x_i - at) / sigma_i`` and the penalty on leaving the box; the variables are the rows of
    the points not fixed."""

    #: the penalty's unit (set by :func:`locsolve.estimate.fit_model`)
    penalty_weight: float

    def __init__(self, n, q, iu, ju, value, weight, prior, prior_at, prior_weight, fixed,
                 box=None, angles: _AngleTerms | None = None, angle_weight=None):
        self.n, self.q = n, q
        self.var = np.full(n + 1, -1, dtype=np.intp)  # point -> variable row (n: "none")
        free = np.flatnonzero(~fixed)
        self.var[free] = np.arange(len(free))
        self.free = free
        self.nf = len(free)
        self.iu, self.ju, self.value, self.weight = iu, ju, value, weight
        self._var_iu, self._var_ju = self.var[iu], self.var[ju]  # the pair rows' variables
        self.prior, self.prior_at, self.prior_weight = prior, prior_at, prior_weight
        self.mu = 0.0
        #: angle rows ``angle_weight * (theta - value)`` (None: no angles)
        self.angles, self.angle_weight = angles, angle_weight
        self.box = None
        if box is not None:
            lower, upper = box
            pu, pv = upper_pairs(n)
            keep = ~(fixed[pu] & fixed[pv])
            pu, pv = pu[keep], pv[keep]
            a = np.sqrt(np.maximum(lower[pu, pv], 0.0))
            b = np.sqrt(np.maximum(upper[pu, pv], 0.0))
            w = b - a
            self.box = (pu, pv, a + MARGIN * w, b - MARGIN * w)
        #: the last configuration every box pair was measured at, and the box pairs sorted by
        #: their slack there (how far inside the shrunk box): a pair whose slack is at least
        #: twice the largest move of a point since cannot be outside
        self._base: tuple | None = None
        self._args: tuple | None = None  # the index arrays of the compiled rows, made once

    def _box_pairs(self, X):
        """Indices of the box pairs that may be outside at X (all of them, and a new base,
        when the points moved too far for the slack to rule out most)."""
        assert self.box is not None  # only called by rows() with a box
        pu, pv, a, b = self.box
        if self._base is not None:
            X0, order, slack = self._base
            d = X - X0
            # the largest of the moves' square roots: the square root of the largest (monotone,
            # correctly rounded; NaN kept)
            move = 2.0 * math.sqrt(float((d * d).sum(axis=1).max())) * (1.0 + 1e-9)
            k = int(slack.searchsorted(move, side="right"))
            if k <= len(order) // 8:
                return order[:k]
        e = X[pu] - X[pv]
        de = np.sqrt(np.einsum("pk,pk->p", e, e))
        slack = np.minimum(de - a, b - de)
        order = np.argsort(slack, kind="stable")
        self._base = (X.copy(), order, slack[order])
        return None

    def rows(self, X, *, jacobian=True):
        """Residuals of X and, with ``jacobian``, the rows (vi, vj, G): +G at variable vi,
        -G at vj (-1: a fixed point).  Returns (r, vi, vj, G) with the prior rows apart."""
        d = X[self.iu] - X[self.ju]
        dist = np.sqrt(np.einsum("pk,pk->p", d, d))
        r = self.weight * (dist - self.value)
        parts_r, parts = [r], []
        if jacobian:
            unit = d / np.where(dist > 0, dist, 1.0)[:, None]
            parts.append((self.iu, self.ju, self.weight[:, None] * unit))
        if self.box is not None and self.mu > 0:
            pu, pv, a, b = self.box
            sub = self._box_pairs(X)
            if sub is not None:
                pu, pv, a, b = pu[sub], pv[sub], a[sub], b[sub]
            e = X[pu] - X[pv]
            de = np.sqrt(np.einsum("pk,pk->p", e, e))
            viol = de - np.clip(de, a, b)
            on = np.flatnonzero(viol)
            w = np.sqrt(self.mu) * self.penalty_weight
            parts_r.append(w * viol[on])
            if jacobian:
                unit = e[on] / np.where(de[on] > 0, de[on], 1.0)[:, None]
                parts.append((pu[on], pv[on], w * unit))
        r = np.concatenate(parts_r)
        pr = (self.prior_weight[:, None] * (X[self.prior] - self.prior_at)).ravel()
        r = np.concatenate([r, pr])
        if not jacobian:
            return r
        vi = np.concatenate([self._var_iu] + [self.var[p[0]] for p in parts[1:]])
        vj = np.concatenate([self._var_ju] + [self.var[p[1]] for p in parts[1:]])
        G = np.concatenate([p[2] for p in parts])
        return r, vi, vj, G

    def _compiled_rows(self, X, jacobian: bool, dense: bool):
        """:meth:`rows`' residuals r by the compiled kernel (no angle rows), and with
        ``jacobian`` :meth:`system`'s g and blocks and :func:`_damping`'s D, with ``dense``
        :meth:`dense`'s A too: (r, g, blocks, diag, A), bitwise numpy's."""
        args = self._args
        # made once (and again should the fit's arrays be replaced): the index arrays and the
        # float64 copies of the rows' constants the kernel reads
        key = (self.value, self.weight, self.prior_at, self.prior_weight)
        if args is None or any(x is not y for x, y in zip(args[-1], key)):
            def i64(a):
                return np.ascontiguousarray(a, dtype=np.int64)

            def f64(a):
                return np.ascontiguousarray(a, dtype=np.float64)
            if self.box is None:
                box = (i64([]), i64([]), np.empty(0), np.empty(0))
            else:
                pu, pv, a, b = self.box
                box = (i64(pu), i64(pv), f64(a), f64(b))
            args = self._args = (i64(self.iu), i64(self.ju), i64(self._var_iu),
                                 i64(self._var_ju), i64(self.var), box, i64(self.prior),
                                 i64(self.var[self.prior]), f64(self.value), f64(self.weight),
                                 f64(self.prior_at), f64(self.prior_weight), key)
        iu, ju, viu, vju, var, box, prior, pvar, value, weight, prior_at, prior_weight, _ = args
        pu, pv, a, b = box
        sub, w = None, 0.0
        if self.box is not None and self.mu > 0:
            sub = self._box_pairs(X)
            if sub is not None:
                sub = np.ascontiguousarray(sub, dtype=np.int64)
            w = math.sqrt(self.mu) * float(self.penalty_weight)  # np.sqrt's, correctly rounded
        else:
            pu, pv, a, b = pu[:0], pv[:0], a[:0], b[:0]  # no box rows
        q, nf = self.q, self.nf
        r = np.empty(len(iu) + (len(pu) if sub is None else len(sub)) + len(prior) * q)
        g = blocks = diag = A = None
        if jacobian:
            g, blocks, diag = np.empty((nf, q)), np.empty((nf, q, q)), np.empty((nf, q))
            if dense:
                A = np.empty((nf * q, nf * q))
        m, _ = compiled.rows(np.ascontiguousarray(X, dtype=np.float64), iu, ju, value, weight,
                             viu, vju, var, pu, pv, a, b, sub, w, prior, prior_at, prior_weight,
                             pvar, nf, r, g, blocks, diag, A)
        return r[:m], g, blocks, diag, A

    def linearized(self, X, dense: bool = True):
        """``(cost, g, parts, blocks, D, A)`` at X: :meth:`system`, :func:`_damping` and (with
        ``dense``) :meth:`dense` at once, compiled where :data:`compiled` is built and the fit
        has no angle rows (then ``parts`` is None: a dense step needs only A), else numpy's."""
        if compiled is not None and self.angles is None and dense:
            r, g, blocks, diag, A = self._compiled_rows(X, True, True)
            return float(r @ r), g, None, blocks, diag, A
        cost, g, parts, blocks = self.system(X)
        return cost, g, parts, blocks, _damping(blocks), self.dense(parts, blocks) if dense else None

    def system(self, X):
        """``(cost, g, parts, blocks)`` at X: ``g = J^T r`` (nf, q), the pair rows ``parts``
        (vi, vj, G, prior weights) that :meth:`dense` and :meth:`product` build ``J^T J`` from,
        and its diagonal blocks (nf, q, q)."""
        r, vi, vj, G = self.rows(X)
        q, nf = self.q, self.nf
        m = len(vi)
        rp = r[:m]
        out = np.zeros((nf + 1, q))
        vi_, vj_ = np.where(vi < 0, nf, vi), np.where(vj < 0, nf, vj)
        for k in range(q):
            out[:, k] = (np.bincount(vi_, G[:, k] * rp, minlength=nf + 1)
                         - np.bincount(vj_, G[:, k] * rp, minlength=nf + 1))
        prior_var = self.var[self.prior]
        w2 = self.prior_weight ** 2
        if len(self.prior):
            pr = r[m:].reshape(len(self.prior), q)
            np.add.at(out, np.where(prior_var < 0, nf, prior_var), self.prior_weight[:, None] * pr)
        outer = G[:, :, None] * G[:, None, :]
        blocks = np.zeros((nf + 1, q, q))
        np.add.at(blocks, vi_, outer)
        np.add.at(blocks, vj_, outer)
        ang: tuple | None = None
        total = float(r @ r)
        if self.angles is not None:
            ra, GA = angle_residuals(X, self.angles)
            ra, GA = self.angle_weight * ra, self.angle_weight[:, None, None] * GA
            VA = self.var[self.angles.points]
            VA = np.where(VA < 0, nf, VA)
            for k in range(3):
                np.add.at(out, VA[:, k], GA[:, k] * ra[:, None])
                np.add.at(blocks, VA[:, k], GA[:, k, :, None] * GA[:, k, None, :])
            total += float(ra @ ra)
            ang = (VA, GA)
        g = out[:nf]
        if len(self.prior):
            np.add.at(blocks, np.where(prior_var < 0, nf, prior_var), w2[:, None, None] * np.eye(q))
        blocks = blocks[:nf]
        pw = np.zeros(nf + 1)
        np.add.at(pw, np.where(prior_var < 0, nf, prior_var), w2)
        pw = pw[:nf]
        return total, g, (vi_, vj_, G, pw, ang), blocks

    def dense(self, parts, blocks):
        """J^T J as a dense (nf q, nf q) matrix, summed by bincount over the pair rows."""
        vi, vj, G, _, ang = parts
        q, nf = self.q, self.nf
        N = nf * q
        both = (vi < nf) & (vj < nf)
        k = np.arange(q)
        if both.any():
            a, b, Gb = vi[both], vj[both], G[both]
            outer = -(Gb[:, :, None] * Gb[:, None, :])
            rows = a[:, None, None] * q + k[None, :, None]
            cols = b[:, None, None] * q + k[None, None, :]
            flat = np.concatenate([(rows * N + cols).ravel(),
                                   (cols.transpose(0, 2, 1) * N + rows.transpose(0, 2, 1)).ravel()])
            A = np.bincount(flat, np.concatenate([outer.ravel(), outer.ravel()]),
                            minlength=N * N).astype(np.float64).reshape(N, N)
        else:  # no row between two variables (one free point, say): the bincount's zeros
            A = np.zeros((N, N))
        # the diagonal blocks: each entry added once
        at = np.arange(nf)[:, None, None] * q
        A[at + k[None, :, None], at + k[None, None, :]] += blocks
        if ang is not None:  # the angle rows' blocks between their three points
            VA, GA = ang
            k = np.arange(q)
            for x in range(3):
                for y in range(3):
                    if x == y:
                        continue
                    use = (VA[:, x] < nf) & (VA[:, y] < nf)
                    a, b = VA[use, x], VA[use, y]
                    rows = a[:, None, None] * q + k[None, :, None]
                    cols = b[:, None, None] * q + k[None, None, :]
                    np.add.at(A, (rows, cols), GA[use, x, :, None] * GA[use, y, None, :])
        return A

    def product(self, parts, h):
        """``J^T J h`` for h (nf, q), from the pair rows (no matrix)."""
        vi, vj, G, pw, ang = parts
        q, nf = self.q, self.nf
        hp = np.vstack([h, np.zeros((1, q))])
        t = np.einsum("pk,pk->p", G, hp[vi] - hp[vj])
        out = np.empty((nf + 1, q))
        for k in range(q):
            out[:, k] = (np.bincount(vi, G[:, k] * t, minlength=nf + 1)
                         - np.bincount(vj, G[:, k] * t, minlength=nf + 1))
        if ang is not None:
            VA, GA = ang
            ta = np.einsum("kxq,kxq->k", GA, hp[VA])
            for x in range(3):
                np.add.at(out, VA[:, x], GA[:, x] * ta[:, None])
        return out[:nf] + pw[:, None] * h

    def cost(self, X) -> float:
        if compiled is not None and self.angles is None:
            r = self._compiled_rows(X, False, False)[0]
            return float(r @ r)
        r = self.rows(X, jacobian=False)
        total = float(r @ r)
        if self.angles is not None:
            ra, _ = angle_residuals(X, self.angles, jacobian=False)
            total += float(((self.angle_weight * ra) ** 2).sum())
        return total


def _damping(blocks: np.ndarray) -> np.ndarray:
    """Marquardt's scaling D: the diagonal of J^T J (nf, q), floored so that a coordinate no
    row moves still has a step of bounded size."""
    diag = np.einsum("ikk->ik", blocks).copy()
    return np.maximum(diag, 1e-12 * max(float(diag.max(initial=0.0)), np.finfo(float).tiny))


def _step(fit: _Fit, parts, blocks, diag, g, lam, A=None):
    """The Levenberg-Marquardt step ``-(J^T J + lam D)^-1 g``: dense LU below DENSE_LIMIT
    unknowns (A given), else conjugate gradients preconditioned by the diagonal blocks."""
    nf, q = fit.nf, fit.q
    if A is not None:
        M = A + np.diag(lam * diag.ravel())
        try:
            return np.linalg.solve(M, -g.ravel()).reshape(nf, q)
        except np.linalg.LinAlgError:
            return None
    eye = np.eye(q)
    P = blocks + (lam + 1e-12) * diag[:, :, None] * eye
    try:
        Pinv = np.linalg.inv(P)
    except np.linalg.LinAlgError:
        return None
    b = -g
    x = np.zeros_like(b)
    r = b.copy()
    z = np.einsum("ikl,il->ik", Pinv, r)
    p = z.copy()
    rz = float((r * z).sum())
    stop = CG_RTOL * float(np.sqrt((b * b).sum()))
    for _ in range(max(50, 2 * nf * q)):
        Ap = fit.product(parts, p) + lam * diag * p
        pAp = float((p * Ap).sum())
        if not pAp > 0:
            break
        alpha = rz / pAp
        x += alpha * p
        r -= alpha * Ap
        if float(np.sqrt((r * r).sum())) <= stop:
            break
        z = np.einsum("ikl,il->ik", Pinv, r)
        rz_new = float((r * z).sum())
        p = z + (rz_new / rz) * p
        rz = rz_new
    return x


def _levenberg_marquardt(fit: _Fit, X: np.ndarray, max_iterations: int, *,
                         dense_limit: int = DENSE_LIMIT):
    """Minimize ``fit.cost`` from X (Nielsen's damping update); returns (X, steps).  Each step
    is dense up to ``dense_limit`` unknown coordinates, else by conjugate gradients."""
    X = X.copy()
    lam, nu = 1e-3, 2.0
    steps = 0
    size = max(float(np.abs(X).max()), 1.0)

    def linearize(X):
        return fit.linearized(X, fit.nf * fit.q <= dense_limit)

    cost, g, parts, blocks, diag, A = linearize(X)
    history = [cost]
    while steps < max_iterations and fit.nf and cost > 0:
        steps += 1
        h = _step(fit, parts, blocks, diag, g, lam, A)
        if h is None or not np.isfinite(h).all():
            break
        Y = X.copy()
        Y[fit.free] += h
        new = fit.cost(Y)
        # the linear model's decrease: -h.g + lam h.D h (h solves (J^T J + lam D) h = -g)
        predicted = float(-(h * g).sum() + lam * (diag * h * h).sum())
        rho = (cost - new) / predicted if predicted > 0 else -1.0
        if rho > 0 and np.isfinite(new):
            small = cost - new <= STOP_RTOL * cost
            history.append(new)
            # a crawl: the last STALL_STEPS accepted steps gained less than STALL_RTOL
            small |= (len(history) > STALL_STEPS
                      and history[-1 - STALL_STEPS] - new <= STALL_RTOL * new)
            X = Y
            cost, g, parts, blocks, diag, A = linearize(X)
            lam *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            nu = 2.0
            if small or float(np.abs(h).max()) <= 1e-14 * size:
                break
        else:
            lam *= nu
            nu *= 2.0
            if lam > 1e16:
                break
    return X, steps


def _neighbours(fit: _Fit):
    """Each point's pair rows as padded tables (n, K): the other point (-1: padding), the
    measured distance and the weight (0: padding)."""
    n = fit.n
    src = np.concatenate([fit.iu, fit.ju])
    dst = np.concatenate([fit.ju, fit.iu])
    val = np.concatenate([fit.value, fit.value])
    w = np.concatenate([fit.weight, fit.weight])
    order = np.lexsort((-w, src))  # by point, the most precise rows first
    src, dst, val, w = src[order], dst[order], val[order], w[order]
    counts = np.bincount(src, minlength=n)
    K = max(int(counts.max(initial=0)), 1)
    slot = np.arange(len(src)) - np.repeat(np.cumsum(counts) - counts, counts)
    nb = np.full((n, K), -1, dtype=np.intp)
    nv, nw = np.zeros((n, K)), np.zeros((n, K))
    nb[src, slot], nv[src, slot], nw[src, slot] = dst, val, w
    return nb, nv, nw


def _point_costs(X, nb, nv, nw, Y):
    """Cost of the pair rows of each point i placed at Y[i, c] (n, C, q), the others where
    X puts them: (n, C)."""
    other = X[np.maximum(nb, 0)]  # (n, K, q)
    d = np.linalg.norm(Y[:, :, None, :] - other[:, None, :, :], axis=-1)  # (n, C, K)
    return ((nw[:, None, :] * (d - nv[:, None, :])) ** 2).sum(axis=-1)


def _trilaterations(X, nb, nv, q, m=RESEAT_NEIGHBOURS):
    """Candidate places of each point: where the spheres of its m most precise neighbours
    (radius the measured distance) meet, q at a time, both mirror sides (n, C, q); NaN where
    fewer neighbours or a degenerate choice."""
    n, K = nb.shape
    m = min(m, K)
    if m < q or q not in (2, 3):  # the sphere meetings are written out for 2-D and 3-D
        return np.full((n, 0, q), np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        choice = np.array(list(combinations(range(m), q)), dtype=np.intp)  # (P, q)
        c = X[np.maximum(nb[:, choice], 0)]  # (n, P, q, q): the centres
        r = nv[:, choice]
        bad = (nb[:, choice] < 0).any(axis=-1)
        e1 = c[:, :, 1] - c[:, :, 0]
        d = np.linalg.norm(e1, axis=-1)
        e1 = e1 / d[..., None]
        x = (r[..., 0] ** 2 - r[..., 1] ** 2 + d ** 2) / (2 * d)
        if q == 2:
            e2 = np.stack([-e1[..., 1], e1[..., 0]], axis=-1)
            h = np.sqrt(np.maximum(r[..., 0] ** 2 - x ** 2, 0.0))
            base = c[:, :, 0] + x[..., None] * e1
        else:
            v = c[:, :, 2] - c[:, :, 0]
            i = np.einsum("npk,npk->np", e1, v)
            e2 = v - i[..., None] * e1
            j = np.linalg.norm(e2, axis=-1)
            e2 = e2 / j[..., None]
            y = (r[..., 0] ** 2 - r[..., 2] ** 2 + i ** 2 + j ** 2) / (2 * j) - i * x / j
            h = np.sqrt(np.maximum(r[..., 0] ** 2 - x ** 2 - y ** 2, 0.0))
            base = c[:, :, 0] + x[..., None] * e1 + y[..., None] * e2
            e2 = np.cross(e1, e2)
        out = np.concatenate([base + h[..., None] * e2, base - h[..., None] * e2], axis=1)
    bad = np.concatenate([bad, bad], axis=1) | ~np.isfinite(out).all(axis=-1)
    out[bad] = np.nan
    return out


def _reseat(fit: _Fit, X: np.ndarray, tables) -> np.ndarray | None:
    """X with each free point moved to the best of its trilaterations where that lowers its
    own rows' cost by more than 1 (a local minimum of the whole is often one point on the
    wrong side of its neighbours); None when no point moves."""
    nb, nv, nw = tables
    # the points that may move: free, and not held by an anchor's prior (each point's
    # candidates and costs are its own rows' alone: the others' were never used)
    rows = np.setdiff1d(fit.free, fit.prior)
    nb, nv, nw = nb[rows], nv[rows], nw[rows]
    q, m = fit.q, min(RESEAT_NEIGHBOURS, nb.shape[1])
    if compiled is not None and q in (2, 3) and m >= q and len(rows):
        # the same candidates, costs and moves, compiled (bitwise: test_lm_kernel)
        Y = np.empty_like(X, dtype=np.float64)
        moved = compiled.reseat(np.ascontiguousarray(X, dtype=np.float64),
                                np.ascontiguousarray(nb, dtype=np.int64),
                                np.ascontiguousarray(nv, dtype=np.float64),
                                np.ascontiguousarray(nw, dtype=np.float64),
                                rows.astype(np.int64), m, Y)
        return Y if moved else None
    cand = _trilaterations(X, nb, nv, fit.q)
    if cand.shape[1] == 0:
        return None
    here = _point_costs(X, nb, nv, nw, X[rows][:, None, :])[:, 0]
    with np.errstate(invalid="ignore"):
        there = _point_costs(X, nb, nv, nw, np.nan_to_num(cand, nan=0.0))
    there[np.isnan(cand).any(axis=-1)] = np.inf
    best = np.argmin(there, axis=1)
    gain = here - there[np.arange(len(rows)), best]
    move = gain > 1.0
    if not move.any():
        return None
    Y = X.copy()
    Y[rows[move]] = cand[move, best[move]]
    return Y
