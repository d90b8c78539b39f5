"""The compiled kernels (``setup.py``): each one optional, each one bitwise its numpy code's
(the sweep, ``bounds/_sweep.c``; the enclosure's sweeps, ``_enclose.c``; the sampled radius's
walks, ``_walk.c``; the rows of small fits, ``_lm.c``; a certificate's choice of rows,
``certify/_certify.c``).  One rule for whether one runs: it was
built, and ``LOCSOLVE_KERNEL=numpy`` is not in the environment (then the numpy code runs)."""

from __future__ import annotations

import importlib
import os
from typing import Any


def load(name: str) -> Any:
    """The compiled module ``name`` (e.g. ``"locsolve._walk"``), or None: not built, or
    ``LOCSOLVE_KERNEL=numpy``.  (Any: the modules are C, untyped; a caller tests for None.)"""
    if os.environ.get("LOCSOLVE_KERNEL", "").strip().lower() == "numpy":
        return None
    try:
        return importlib.import_module(name)
    except ImportError:
        return None
