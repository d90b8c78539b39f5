"""The compiled kernels (``setup.py``): each one optional, each one bitwise its numpy code's
(the sweep, ``bounds/_sweep.c``; the enclosure's sweeps, ``_enclose.c``; the sampled radius's
walks, ``_walk.c``; the rows of small fits and their reseats, ``_lm.c``; a certificate's choice
of rows and its Krawczyk operator, ``certify/_certify.c``).  One rule for whether one runs: it
was built (with every function its caller names), and ``LOCSOLVE_KERNEL=numpy`` is not in the
environment (then the numpy code runs)."""

from __future__ import annotations

import importlib
import os
from typing import Any


def load(name: str, *functions: str) -> Any:
    """The compiled module ``name`` (e.g. ``"locsolve._walk"``), or None: not built,
    ``LOCSOLVE_KERNEL=numpy``, or built from older sources, without one of ``functions``
    (an editable install whose sources moved on: the numpy code runs rather than a call
    failing halfway through a solve).  (Any: the modules are C, untyped; a caller tests for
    None.)"""
    if os.environ.get("LOCSOLVE_KERNEL", "").strip().lower() == "numpy":
        return None
    try:
        module = importlib.import_module(name)
    except ImportError:
        return None
    return module if all(hasattr(module, f) for f in functions) else None
