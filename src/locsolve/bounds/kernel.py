"""The compiled reduction sweep (``_sweep.c``) and when it is used.

``_sweep.c`` runs the numpy pipeline of :func:`locsolve.bounds.sweeps.sweep_numpy`
(projection, Algorithm 1 on the line, back-projection, intersection over the combinations) as
loops over one box, one axis and one point or pair at a time, with the same floating-point
operations in the same order, so that its results are bitwise those of numpy
(``tests/bounds/test_sweep_kernel.py``).  What it saves is numpy's per-call overhead on tiny arrays
(small problems: ~150 calls per level on 4 x 4 boxes) and its temporaries on large ones.

It is built by ``pip install`` (``setup.py``) where a C compiler is found; without one, or with
``LOCSOLVE_KERNEL=numpy`` in the environment, :data:`compiled` is None and the numpy pipeline
runs.
"""

from __future__ import annotations

import numpy as np

from locsolve.compiled import load
from locsolve.numerics import ATOL, MIN_AXIS, OPERAND_REL, REL, SLACK

#: the rounding constants, in the order ``_sweep.sweep`` takes them
CONSTANTS = (REL, ATOL, OPERAND_REL, SLACK, MIN_AXIS)


#: the compiled module, or None (not built, or ``LOCSOLVE_KERNEL=numpy``)
compiled = load("locsolve.bounds._sweep", "sweep", "project", "smooth_pass")


def name() -> str:
    """Which sweep runs: ``"compiled"`` or ``"numpy"``."""
    return "compiled" if compiled is not None else "numpy"


def sweep(plan, lower: np.ndarray, upper: np.ndarray, axes: np.ndarray | None,
          pivots: np.ndarray | None = None, ordered: bool = False):
    """One sweep of the box with the compiled kernel: ``(lower, upper, empty)``.

    ``axes``: the sorted first-level axes to use (None: all); ``pivots``: the chosen pivots
    of each of them (``sweeps.choose``; None: every combination and pivot); ``ordered``:
    the axes one after the other, each on the box the previous ones left (Gauss-Seidel,
    without pivots: ``sweeps.sweep_numpy(..., ordered=True)``).
    """
    lo = np.ascontiguousarray(lower, dtype=np.float64)
    hi = np.ascontiguousarray(upper, dtype=np.float64)
    out_lo, out_hi = np.empty_like(lo), np.empty_like(hi)
    if axes is not None:
        axes = np.ascontiguousarray(axes, dtype=np.int64)
    ptr, ent = plan.sign_table()
    if pivots is not None:
        pivots = np.ascontiguousarray(pivots, dtype=np.int32)
    empty = compiled.sweep(lo, hi, out_lo, out_hi, plan.levels, plan.mode == "monotone", axes,
                           ptr, ent, CONSTANTS, pivots, int(ordered))
    return out_lo, out_hi, empty
