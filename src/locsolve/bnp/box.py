"""A box of the search, its bisection and the solution criterion: the vocabulary the search,
the local test and the finish share (apart from the search itself, so that they can use it
without importing it)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Box:
    """A box of the search (internal units) and its path from the root."""

    lower: np.ndarray
    upper: np.ndarray
    path: tuple[int, ...] = ()
    #: the range whose bisection made this box (its first sweep takes the axes through its
    #: ends), None for the root
    split: tuple[int, int] | None = None
    #: a configuration inside a solution box that passed the local solution test (internal
    #: units: its squared distances are in the box), None otherwise
    point: np.ndarray | None = None



def split(box: Box, widths: float | np.ndarray | None = None,
          pair: tuple[int, int] | None = None, at: float | None = None) -> tuple[Box, Box]:
    """Bisect the widest range (or the range of ``pair``), measured in distance, at its
    midpoint in distance (or, with ``pair``, at the squared distance ``at`` where it is
    inside the range).  With per-pair solution ``widths`` (an array), each range's width
    counts in proportion to the smallest of them over its own (the same choice when every
    pair has one width)."""
    lower, upper = box.lower, box.upper
    dl, dh = np.sqrt(lower), np.sqrt(upper)
    i: int | np.integer
    k: int | np.integer
    if pair is not None and dh[pair] > dl[pair]:
        i, k = pair
    else:
        w = np.triu(dh - dl, 1)
        if isinstance(widths, np.ndarray):
            w = w * (widths.min() / widths)
        i, k = np.unravel_index(int(np.argmax(w)), w.shape)
    mid = (0.5 * (dl[i, k] + dh[i, k])) ** 2
    if pair is not None and at is not None and lower[i, k] < at < upper[i, k]:
        mid = at
    left_hi = upper.copy()
    left_hi[i, k] = left_hi[k, i] = mid
    right_lo = lower.copy()
    right_lo[i, k] = right_lo[k, i] = mid
    pair = (int(i), int(k))
    return (Box(lower, left_hi, box.path + (0,), pair),
            Box(right_lo, upper, box.path + (1,), pair))


def is_solution(lower, upper, widths) -> bool:
    """Every range narrower than its solution width (see docs/method.md, "Solution criterion"):
    ``widths`` is one width, or an (n, n) array of them (Setup.widths)."""
    return bool(np.triu(upper - lower - widths, 1).max() <= 0.0)
