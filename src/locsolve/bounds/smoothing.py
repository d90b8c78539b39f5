"""Triangle-inequality bound smoothing (Porta et al. 2016, Sec. 5.1: D1 -> D2).

In distance space, Floyd-Warshall order: ``u_ik <= u_ij + u_jk`` and
``l_ik >= max(l_ij - u_jk, l_jk - u_ij)``.  One pass over the pivots j is vectorized over all
(i, k) (compiled: ``_sweep.smooth_pass``, bitwise numpy's); passes repeat until nothing moves
(usually one or two; above :data:`SETTLE_POINTS` points, nothing beyond rounding).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from locsolve.bounds import kernel
from locsolve.numerics import REL, SLACK, SQUARE_ABS, crossed

#: above this many points the passes of :func:`smooth` end once no bound moved by more than
#: ``SETTLE_RTOL`` of its range's width (distance units) in a pass, not only once none moved
#: at all: 500 points, after its first pass the root's upper bounds moved by at most 6e-16
#: of their widths in each of 7 more (sums of one path in another order), 0.06 s each.
#: Up to it, every pass until nothing moves, bit for bit as before
SETTLE_POINTS = 100
SETTLE_RTOL = 1e-9


@dataclass(frozen=True)
class Conflict:
    """The pair whose range emptied, and the third point of the triangle that emptied it."""

    pair: tuple[int, int]
    via: int
    lower: float
    upper: float


def smooth(lower: np.ndarray, upper: np.ndarray, *, max_passes: int = 8,
           pivots: np.ndarray | None = None):
    """Smooth squared-distance bounds; returns ``(lower, upper, conflict)``.

    ``conflict`` is None when every range stays non-empty; otherwise the arrays are the state
    at the moment the first range emptied.  ``pivots``: the passes go over these points only
    (sorted indices; None: every point), a sound subset of the triangle inequalities (those
    with a vertex among them: after a change of the ranges among some points, the ones that
    carry it on).
    """
    lo = np.sqrt(np.maximum(lower, 0.0))
    hi = np.sqrt(np.maximum(upper, 0.0))
    n = lo.shape[0]
    order = range(n) if pivots is None else [int(j) for j in pivots]
    if pivots is not None:
        pivots = np.ascontiguousarray(pivots, dtype=np.int64)
    for _ in range(max_passes):
        before_lo, before_hi = lo.copy(), hi.copy()
        _pass(lo, hi, pivots=pivots)
        # a crossed range stays crossed (lower bounds only rise, upper ones only fall), so one
        # check per pass finds whether one emptied; the pass is then replayed from its start,
        # checking after every pivot, for the state at the moment the first range emptied
        if crossed(lo, hi, SLACK * (1.0 + hi)).any():
            lo, hi = before_lo, before_hi
            for j in order:
                _pass(lo, hi, j)
                crossed_at = crossed(lo, hi, SLACK * (1.0 + hi))
                if crossed_at.any():
                    i, k = map(int, np.argwhere(crossed_at)[0])
                    return _square(lo, hi, lower, upper) + (
                        Conflict((min(i, k), max(i, k)), j, float(lo[i, k] ** 2),
                                 float(hi[i, k] ** 2)),
                    )
            raise AssertionError("a crossing found after a smoothing pass but not during it")
        if np.array_equal(lo, before_lo) and np.array_equal(hi, before_hi):
            break
        if n > SETTLE_POINTS:
            # what a further pass changes is rounding (the sums of a path taken in another
            # order): done once no bound moved by more than SETTLE_RTOL of its range
            slack = SETTLE_RTOL * (hi - lo)
            if bool(np.all((lo - before_lo <= slack) & (before_hi - hi <= slack))):
                break
    return _square(lo, hi, lower, upper) + (None,)


def shortest_paths(weights: np.ndarray) -> np.ndarray:
    """(n, n) smallest sums of ``weights`` (inf: no edge) over paths between two points: the
    upper bounds of one smoothing pass (Floyd-Warshall) on a box whose lower bounds are 0."""
    path = np.array(weights, dtype=np.float64)
    np.fill_diagonal(path, 0.0)
    _pass(np.zeros_like(path), path)
    return path


def _pass(lo, hi, only: int | None = None, pivots: np.ndarray | None = None) -> None:
    """One Floyd-Warshall pass over the pivots j (or pivot ``only``, or the int64
    ``pivots``), in place: the compiled kernel's (``_sweep.smooth_pass``, bitwise these
    numpy lines) where it is built."""
    n = lo.shape[0]
    if (kernel.compiled is not None and lo.dtype == hi.dtype == np.float64
            and lo.flags.c_contiguous and hi.flags.c_contiguous and lo.flags.writeable
            and hi.flags.writeable):
        if pivots is not None and only is None:
            kernel.compiled.smooth_pass(lo, hi, 0, n, pivots)
        else:
            first, last = (0, n) if only is None else (only, only + 1)
            kernel.compiled.smooth_pass(lo, hi, first, last)
        return
    _pass_numpy(lo, hi, only, pivots)


def _pass_numpy(lo, hi, only: int | None = None, pivots: np.ndarray | None = None) -> None:
    """:func:`_pass` in numpy."""
    order = range(lo.shape[0]) if pivots is None else pivots
    for j in (order if only is None else (only,)):
        np.minimum(hi, hi[:, j, None] + hi[None, j, :], out=hi)
        np.maximum(lo, lo[:, j, None] - hi[None, j, :], out=lo)
        np.maximum(lo, lo[None, j, :] - hi[:, j, None], out=lo)


def _square(lo, hi, lower, upper):
    # widen outward (n additions per bound at most), never past the input box
    n = lo.shape[0]
    lo2 = np.maximum(lo * lo * (1.0 - 4 * n * REL) - SQUARE_ABS, lower)
    hi2 = np.minimum(hi * hi * (1.0 + 4 * n * REL) + SQUARE_ABS, upper)
    lo2 = np.minimum(lo2, hi2)  # a crossing within slack is rounding, not emptiness
    np.fill_diagonal(lo2, 0.0)
    np.fill_diagonal(hi2, 0.0)
    return lo2, hi2
