"""Equality of problems as their files hold them (the anchors' pairs folded, the source text
and path ignored): what a file written and read back must keep."""

from __future__ import annotations

from typing import Any

import numpy as np

from locsolve.anchors import fold
from locsolve.problem import Problem


def _arrays_equal(a: Any, b: Any) -> bool:
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")


def problems_equal(a: Problem, b: Problem) -> bool:
    """True when two problems hold the same data (``source_text`` and ``path`` are ignored;
    the anchors' pairs compared folded, as a file holds them: :func:`locsolve.anchors.fold`)."""
    try:
        a, b = fold(a), fold(b)
    except ValueError:
        pass
    return (
        a.labels == b.labels and a.dimension == b.dimension and a.name == b.name
        and a.description == b.description and a.unknown_max == b.unknown_max
        and _arrays_equal(a.lower, b.lower) and _arrays_equal(a.upper, b.upper)
        and _arrays_equal(a.measured, b.measured) and _arrays_equal(a.truth, b.truth)
        and tuple(a.orientations) == tuple(b.orientations)
        and tuple(a.directions) == tuple(b.directions)
        and tuple(a.bearings) == tuple(b.bearings)
        and tuple(a.angles) == tuple(b.angles)
        and a.anchors.keys() == b.anchors.keys()
        and all(_arrays_equal(a.anchors[i], b.anchors[i]) for i in a.anchors)
        and a.anchor_sigma == b.anchor_sigma and a.sigma_factor == b.sigma_factor
        and _arrays_equal(a.sigma, b.sigma)
        and a.solver == b.solver and a.expect == b.expect
    )
