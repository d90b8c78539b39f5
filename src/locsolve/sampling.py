"""Each point's uncertainty over one solution, the inner bound (sampled): how far each point
was seen to go from the estimate over configurations of the solution's box.

:func:`sampled_radius` moves the estimate along directions of the fit's Gaussian
approximation (:func:`_sample_directions`) as far as it stays a configuration of the box
(:func:`_box_test`: the pairs, anchors, orientation signs and angles; :func:`_farthest_all`:
doubling, then bisection, every walk at once).  Without anchors the distances are taken in
the gauge frame of :func:`locsolve.uncertainty.gauge_radius`, the outer bound's.

The walks run compiled where ``_walk.c`` was built (:data:`compiled`) and the box test is of
pairs and anchors only (no orientation signs, no angles: those are tested in Python): the
numpy walks of :func:`_walks_numpy` one walk at a time, the same floating-point operations in
the same order, so the same configurations bit for bit (``tests/model/test_walk_kernel.py``).
Without it, or with ``LOCSOLVE_KERNEL=numpy`` in the environment (as for
:mod:`locsolve.bounds.kernel`), or for a box test with signs or angles, the numpy walks run.
"""

from __future__ import annotations

import numpy as np

from locsolve.angles import all_angles, cos_table
from locsolve.compiled import load
from locsolve.embed import upper_pairs as _pairs
from locsolve.problem import Problem
from locsolve.uncertainty import gauge_box, gauge_frame

#: the sampled directions: the damping of J^T J (relative to its diagonal: the frame of a
#: problem without anchors is free), and the bisections of the last step out to the box
SAMPLE_DAMPING, SAMPLE_BISECTIONS = 1e-9, 10


#: the compiled walks (``_walk.c``), or None (not built, or ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve._walk", "walks")


def _angles_kept(Y, table) -> bool:
    """Whether every angle's cosine at Y is within its interval (``angles.cos_table``)."""
    pts, c_lo, c_hi = table
    u, v = Y[pts[:, 1]] - Y[pts[:, 0]], Y[pts[:, 2]] - Y[pts[:, 0]]
    m = np.sqrt(np.einsum("kq,kq->k", u, u) * np.einsum("kq,kq->k", v, v))
    if not (m > 0).all():
        return False
    c = np.einsum("kq,kq->k", u, v) / m
    return bool(((c >= c_lo) & (c <= c_hi)).all())


def sampled_radius(problem: Problem, lower, upper, estimate, rng: np.random.Generator,
                   samples: int = 32, *, frame=None, terms=None, views=None) -> np.ndarray:
    """(n,) an inner bound of each point's uncertainty: the farthest it was seen from the
    estimate over configurations of the box; 0 where none was found.

    Each sample is a direction of motion from the estimate in the metric of the fit's
    ``J^T J`` there (one factorization serves every sample): half are draws of the fit's
    Gaussian approximation (covariance ``(J^T J)^-1``), half push one random point in a random
    direction (``(J^T J)^-1 e``).  Along it the configuration goes as far as it stays a
    configuration of the box (doubling, then bisection): every pair in ``[lower, upper]``
    with no tolerance, every angle in its range (signed ones' signs: the orientation signs
    they imply), the anchors within reach and the orientation signs kept.  In the
    anchors' frame; without anchors in the gauge frame of
    :func:`locsolve.uncertainty.gauge_radius` (``frame``: its
    points; found from the box when None).  ``terms``: the problem's
    :func:`locsolve.estimate.problem_terms`, where made already (the estimate's); ``views``:
    ``gauge_frame(estimate, frame)``, where made already (``gauge_radius(..., views=True)``)."""
    from locsolve.estimate import fit_model

    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    E = np.asarray(estimate, dtype=np.float64)
    n, q = E.shape
    out = np.zeros(n)
    if problem.anchors:
        views = None
    elif frame is None or views is None:
        if frame is None:
            box = gauge_box(lower, upper, q)
            if box is None:
                return out
            frame = box[2]
        views = gauge_frame(E, frame)
    fit = fit_model(problem, terms=terms)
    if fit.nf == 0 or samples <= 0:
        return out
    D = _sample_directions(fit, E, rng, samples)
    if D is None:
        return out
    meets = _box_test(problem, lower, upper, E, fit.free)
    iu, ju = _pairs(n)
    size = float(np.sqrt(max(float(upper[iu, ju].max(initial=0.0)), np.finfo(float).tiny)))
    found = [Y for Y in _farthest_all(E, fit.free, D.T.reshape(D.shape[1], -1, q), meets,
                                      size, rng) if Y is not None]
    if not found:
        return out
    if views is None:  # every configuration's distances at once: the same numbers
        return np.maximum(out, np.linalg.norm(np.array(found) - E, axis=2).max(axis=0))
    for Y in found:  # both in the gauge frame: the nearer of the estimate's mirror images
        Z = gauge_frame(Y, frame)[0]
        out = np.maximum(out, np.min([np.linalg.norm(Z - V, axis=1) for V in views], axis=0))
    return out


def _sample_directions(fit, E, rng: np.random.Generator, samples: int) -> np.ndarray | None:
    """(nf q, samples) directions of motion from E in the metric of the fit's ``J^T J``:
    ``samples - samples // 2`` pushes of one random point in a random direction (``(J^T J)^-1
    e``) and, where ``J^T J`` is factorized densely, ``samples // 2`` draws of the Gaussian
    approximation (covariance ``(J^T J)^-1``); None where it is singular."""
    from locsolve.estimate import DENSE_LIMIT, _step

    q = fit.q
    N = fit.nf * q
    # the system, its damping and (small fits) the dense J^T J, compiled where built
    _, _, parts, blocks, diag, A = fit.linearized(E, N <= DENSE_LIMIT)
    pushes = samples - samples // 2
    RHS = np.zeros((N, pushes))
    who = rng.choice(fit.nf, size=pushes)
    e = rng.normal(size=(pushes, q))
    for k in range(pushes):
        RHS[who[k] * q:(who[k] + 1) * q, k] = e[k] / np.linalg.norm(e[k])
    if A is None:  # conjugate gradients, pushes only
        return np.column_stack([_step(fit, parts, blocks, diag, -RHS[:, k].reshape(-1, q),
                                      SAMPLE_DAMPING).ravel() for k in range(pushes)])
    A = A + np.diag(SAMPLE_DAMPING * diag.ravel())
    try:
        C = np.linalg.cholesky(A)  # A = C C^T: C^-T z is a draw of N(0, A^-1)
        D = np.linalg.solve(A, RHS)
        draws = np.linalg.solve(C.T, rng.normal(size=(N, samples // 2)))
    except np.linalg.LinAlgError:
        return None
    return np.hstack([D, draws])


def _box_test(problem: Problem, lower, upper, base=None, moving=None) -> _BoxTest:
    """``meets(Ys)``: for each configuration of ``Ys`` (m, n, q), whether it is one of the
    box: every pair in ``[lower, upper]`` with no tolerance, the orientation signs kept,
    every angle in its range and the anchors within reach ((m,) bool; the pairs and anchors
    tested for all at once, the signs and angles of those that pass one by one).

    With ``base`` (n, q) and ``moving`` (indices): every configuration tested is ``base``
    outside the points ``moving``, so the pairs and anchors of the others are tested once, on
    ``base`` (the same numbers, the same verdict), and only those of a moving point each time."""
    from locsolve.anchors import reach

    n, q = lower.shape[0], problem.dimension
    iu, ju = _pairs(n)
    held = np.array(sorted(problem.anchors), dtype=np.intp)  # anchors, their positions, reach
    at_anchor = np.array([problem.anchors[i] for i in held], dtype=np.float64).reshape(-1, q)
    reaches = np.array([reach(problem, i) for i in held], dtype=np.float64)
    angles = all_angles(problem)
    table = cos_table(angles) if angles else None
    signed = any(o.sign != 0 for o in problem.orientations)
    still = True  # the verdict on what does not move
    if base is not None and moving is not None:
        move = np.zeros(n, dtype=bool)
        move[np.asarray(moving, dtype=np.intp)] = True
        pair_moves, held_moves = move[iu] | move[ju], move[held]
        B = np.asarray(base, dtype=np.float64)[None]
        still = bool(_pairs_meet(B, iu[~pair_moves], ju[~pair_moves],
                                 lower[iu[~pair_moves], ju[~pair_moves]],
                                 upper[iu[~pair_moves], ju[~pair_moves]], q)[0]
                     and _anchors_meet(B, held[~held_moves], at_anchor[~held_moves],
                                       reaches[~held_moves], q)[0])
        iu, ju = iu[pair_moves], ju[pair_moves]
        held, at_anchor, reaches = held[held_moves], at_anchor[held_moves], reaches[held_moves]
    return _BoxTest(problem, q, still, iu, ju, lower[iu, ju], upper[iu, ju], held, at_anchor,
                    reaches, signed, table)


class _BoxTest:
    """:func:`_box_test`'s ``meets``, callable on configurations (m, n, q), with what it
    tests: ``still`` (the verdict on what does not move), the pairs ``iu, ju`` with their
    ranges ``L, U``, the anchors ``held`` at ``at_anchor`` within ``reaches``; ``plain``: no
    orientation sign and no angle to test (in Python) beside them."""

    def __init__(self, problem: Problem, q: int, still: bool, iu, ju, L, U, held, at_anchor,
                 reaches, signed: bool, table) -> None:
        self.problem, self.q, self.still = problem, q, still
        self.iu, self.ju = np.ascontiguousarray(iu, np.intp), np.ascontiguousarray(ju, np.intp)
        self.L, self.U = np.ascontiguousarray(L, np.float64), np.ascontiguousarray(U, np.float64)
        self.held = np.ascontiguousarray(held, np.intp)
        self.at_anchor = np.ascontiguousarray(at_anchor, np.float64)
        self.reaches = np.ascontiguousarray(reaches, np.float64)
        self.signed, self.table = signed, table
        self.plain = not signed and table is None

    def __call__(self, Ys) -> np.ndarray:
        from locsolve.estimate import _signs_kept

        m = Ys.shape[0]
        if m == 0 or not self.still:
            return np.zeros(m, dtype=bool)
        q, table = self.q, self.table
        ok = _pairs_meet(Ys, self.iu, self.ju, self.L, self.U, q) & _anchors_meet(
            Ys, self.held, self.at_anchor, self.reaches, q)
        if not self.plain:
            for j in np.flatnonzero(ok):
                if (self.signed and not _signs_kept(self.problem, Ys[j])) or (
                        table is not None and not _angles_kept(Ys[j], table)):
                    ok[j] = False
        return ok


def _squares(d) -> np.ndarray:
    """(p,) the squared length of each row of d (p, q), summed in a fixed order, whatever
    numpy's build: ``d0 d0 + d1 d1``, and for q = 3 ``(d0 d0 + d2 d2) + d1 d1`` (the order
    ``einsum("pk,pk->p")`` summed it in on the build the sampled radii were recorded with;
    ``_walk.c`` sums the same)."""
    q = d.shape[1]
    s = d[:, 0] * d[:, 0]
    if q == 3:
        s = s + d[:, 2] * d[:, 2]
    if q >= 2:
        s = s + d[:, 1] * d[:, 1]
    for k in range(3, q):
        s = s + d[:, k] * d[:, k]
    return s


def _pairs_meet(Ys, iu, ju, L, U, q: int) -> np.ndarray:
    """(m,) whether each configuration of Ys (m, n, q) has the squared distance of every pair
    (iu, ju) in its range ``[L, U]`` (no tolerance)."""
    m = Ys.shape[0]
    if len(iu) == 0:
        return np.ones(m, dtype=bool)
    d = (Ys[:, iu] - Ys[:, ju]).reshape(-1, q)
    s = _squares(d).reshape(m, -1)
    return ((s >= L) & (s <= U)).all(axis=1)


def _anchors_meet(Ys, held, at_anchor, reaches, q: int) -> np.ndarray:
    """(m,) whether each configuration of Ys keeps the anchors ``held`` within reach of their
    places."""
    m = Ys.shape[0]
    if len(held) == 0:
        return np.ones(m, dtype=bool)
    off = (Ys[:, held] - at_anchor).reshape(-1, q)
    return (np.sqrt(_squares(off)).reshape(m, -1) <= reaches).all(axis=1)


def _farthest(E, free, h, meets, size: float, rng: np.random.Generator):
    """The configuration farthest along ``E + alpha h`` (h moves the points ``free``, a random
    sign) that :func:`_box_test`'s ``meets`` accepts: doubling from a millionth of the scale,
    then :data:`SAMPLE_BISECTIONS` bisections; None where not even the first step is."""
    return _farthest_all(E, free, [h], meets, size, rng)[0]


#: the most doublings of a walk (from the least float step to overflow: more never happen)
_DOUBLINGS = 2100


def _farthest_all(E, free, hs, meets, size: float, rng: np.random.Generator) -> list:
    """:func:`_farthest` of each direction of ``hs`` (a sequence of (nf, q), or an array
    (k, nf, q)) in turn (the same signs drawn from ``rng`` in the same order, the same steps
    tested, the same configurations returned), walked together (:func:`_walks_numpy`), or
    compiled one by one where :data:`compiled` is built and ``meets`` is a plain
    :func:`_box_test` (pairs and anchors only)."""
    E = np.asarray(E, dtype=np.float64)
    out: list = [None] * len(hs)
    if not len(hs):
        return out
    Hs = np.asarray(hs, dtype=np.float64)
    flat = Hs.reshape(len(Hs), -1)
    tops = np.abs(flat).max(axis=1)
    drawn = np.flatnonzero(np.isfinite(flat).all(axis=1) & (tops > 0))  # the others: no sign
    if not drawn.size:
        return out
    H, top = Hs[drawn], tops[drawn]  # (walks, nf, q), each one's largest |h|
    sign = np.where(rng.random(len(drawn)) < 0.5, 1.0, -1.0)  # one draw a walk, in order
    first = sign * 1e-6 * size / top  # a millionth of the scale
    if compiled is not None and isinstance(meets, _BoxTest) and meets.plain:
        lo, Ys = _walks_compiled(E, free, H, top, first, meets, size)
    else:
        lo, Ys = _walks_numpy(E, free, H, top, first, meets, size)
    for j, k in enumerate(drawn.tolist()):
        if lo[j] != 0.0:
            out[k] = Ys[j]
    return out


def _walks_compiled(E, free, H, top, first, meets: _BoxTest, size: float):
    """:func:`_walks_numpy` by ``_walk.c``: the same steps and configurations."""
    lo, Ys = np.zeros(len(H)), np.empty((len(H),) + E.shape)
    if not meets.still:  # nothing passes: no step inside
        return lo, Ys
    compiled.walks(np.ascontiguousarray(E), np.ascontiguousarray(free, dtype=np.intp),
                   np.ascontiguousarray(H), np.ascontiguousarray(first),
                   np.ascontiguousarray(top), float(size), meets.iu, meets.ju, meets.L, meets.U,
                   meets.held, meets.at_anchor, meets.reaches, _DOUBLINGS, SAMPLE_BISECTIONS,
                   lo, Ys)
    return lo, Ys


def _walks_numpy(E, free, H, top, first, meets, size: float):
    """The walks along H (walks, nf, q) (``top``: each one's largest |h|, ``first``: its
    first step) together: every doubling of every walk tested at once (the first that fails
    ends a walk, as one by one), then each bisection of all walks at once.  Returns each
    walk's last step inside (0: none) and its configuration."""
    walks = len(H)
    base = E[free]

    def at(alphas, which):
        """``E`` with ``Y[free] += alpha * h`` for each step ``alpha`` of walk ``which``:
        the same elementwise operations, every configuration at once."""
        Ys = np.repeat(E[None], len(alphas), axis=0)
        Ys[:, free] = base[None] + np.asarray(alphas, dtype=np.float64)[:, None, None] * H[which]
        return Ys

    # the doublings: hi, 2 hi, 4 hi, ... while below the scale, each tested
    steps: list[tuple[list[float], float]] = []
    for t, step in zip(top.tolist(), first.tolist()):
        chain: list[float] = []
        while abs(step) * t < size and len(chain) < _DOUBLINGS:
            chain.append(step)
            step = 2.0 * step
        steps.append((chain, step))
    counts = [len(chain) for chain, _ in steps]
    passed = meets(at([a for chain, _ in steps for a in chain],
                      np.repeat(np.arange(walks), counts)))
    lo, hi = np.zeros(walks), np.zeros(walks)
    start = 0
    for j, (chain, last) in enumerate(steps):
        ok = passed[start:start + len(chain)]
        start += len(chain)
        fails = len(chain) if ok.all() else int(np.argmin(ok))  # the first that fails
        lo[j] = 0.0 if fails == 0 else chain[fails - 1]
        hi[j] = chain[fails] if fails < len(chain) else last
    every = np.arange(walks)
    for _ in range(SAMPLE_BISECTIONS):
        mid = 0.5 * (lo + hi)
        ok = meets(at(mid, every))
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    return lo, at(lo, every)
