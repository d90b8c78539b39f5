"""Compared localization methods, all with one call shape.

``METHODS[name].estimate(problem, *, rng=None, **options) -> Estimate``; :func:`run` adds the
wall time of the call alone (``info["seconds"]``) and turns a numerical breakdown into a
``failed`` estimate, which is what ``locsolve compare`` needs.
"""

from __future__ import annotations

import time
from types import ModuleType
from typing import Any

import numpy as np

from locsolve.io import as_problem
from locsolve.methods import bnp, cdm, cemds, emds, mds, orient
from locsolve.methods.base import (
    COMMON,
    FAILED,
    NOT_APPLICABLE,
    OK,
    RELATIVE,
    SOLUTIONS,
    Estimate,
)
from locsolve.methods.frames import bearings_to_directions
from locsolve.problem import Problem

#: name -> module with ``estimate(problem, *, rng=None, **options) -> Estimate``
METHODS: dict[str, ModuleType] = {
    "mds": mds,
    "emds": emds,
    "cemds": cemds,
    "cdm": cdm,
    "orient": orient,
    "bnp": bnp,  # the branch-and-prune solver: every solution (frame SOLUTIONS)
}


def run(name: str, problem: Problem | str, *, rng: np.random.Generator | None = None,
        **options: Any) -> Estimate:
    """Call method ``name`` on ``problem`` (a problem or the path of its file);
    ``info["seconds"]`` is the time of that call alone (loading the file is not counted)."""
    problem = as_problem(problem)
    try:
        method = METHODS[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; choose from {', '.join(METHODS)}") from None
    start = time.perf_counter()
    try:
        result = method.estimate(problem, rng=rng, **options)
    except np.linalg.LinAlgError as error:
        result = Estimate.failed(RELATIVE, f"{name}: {error}")
    result.info["seconds"] = time.perf_counter() - start
    return result


__all__ = [
    "COMMON",
    "FAILED",
    "METHODS",
    "NOT_APPLICABLE",
    "OK",
    "RELATIVE",
    "SOLUTIONS",
    "Estimate",
    "bearings_to_directions",
    "run",
]
