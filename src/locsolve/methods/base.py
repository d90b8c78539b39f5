"""What every compared method returns, and the input preparation they share.

A method is a module with ``estimate(problem, *, rng=None, **options) -> Estimate``.  It never
raises for a problem it cannot handle: it returns an :class:`Estimate` whose ``status`` is
``"not_applicable"`` (inputs missing, e.g. cdm without directions or bearings) or ``"failed"``
(inputs present but the computation broke down, e.g. a disconnected measurement graph).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from locsolve.problem import Problem

OK, NOT_APPLICABLE, FAILED = "ok", "not_applicable", "failed"
STATUSES = (OK, NOT_APPLICABLE, FAILED)

#: distance-only methods: the estimate is defined up to a rigid transform with reflection
RELATIVE = "relative"
#: methods that use common-frame directions: defined up to a translation
COMMON = "common"
#: bnp: every solution, each up to a rigid transform
SOLUTIONS = "solutions"
FRAMES = (RELATIVE, COMMON, SOLUTIONS)


@dataclass
class Estimate:
    """One or more coordinate sets for a problem, plus what the method did.

    ``coordinates`` holds (n, q) arrays (one for the baselines, one per solution for bnp);
    ``frame`` says which alignment to the truth the method's information allows (see
    :mod:`locsolve.evaluate`); ``info`` holds method-specific figures such as ``iterations``
    and ``converged``.
    """

    coordinates: list[np.ndarray]
    frame: str
    info: dict[str, Any] = field(default_factory=dict)
    status: str = OK
    reason: str = ""

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, not {self.status!r}")
        if self.frame not in FRAMES:
            raise ValueError(f"frame must be one of {FRAMES}, not {self.frame!r}")
        self.coordinates = [np.asarray(x, dtype=np.float64) for x in self.coordinates]

    @property
    def ok(self) -> bool:
        return self.status == OK

    @classmethod
    def not_applicable(cls, frame: str, reason: str, **info: Any) -> Estimate:
        return cls([], frame, dict(info), NOT_APPLICABLE, reason)

    @classmethod
    def failed(cls, frame: str, reason: str, **info: Any) -> Estimate:
        return cls([], frame, dict(info), FAILED, reason)


def default_rng(rng: np.random.Generator | None) -> np.random.Generator:
    """The generator to use: the caller's, or a fixed seed so that runs repeat."""
    return rng if rng is not None else np.random.default_rng(0)


def distance_values(
    problem: Problem,
    *,
    distances: np.ndarray | None = None,
    sample: str = "midpoint",
    rng: np.random.Generator | None = None,
) -> np.ndarray:
    """(n, n) symmetric distances (not squared) for the measured pairs, NaN elsewhere.

    ``distances`` given: its values are used for the measured pairs (e.g. raw noisy
    measurements, whose range may have been clipped at zero so that its midpoint moved).
    Otherwise each measured range ``[sqrt(lower), sqrt(upper)]`` gives its midpoint
    (``sample="midpoint"``) or a uniform draw inside it (``sample="random"``, seeded).
    """
    measured = problem.measured & ~np.eye(problem.n, dtype=bool)
    if distances is not None:
        values = np.asarray(distances, dtype=np.float64)
        if values.shape != (problem.n, problem.n):
            raise ValueError(f"distances must have shape ({problem.n}, {problem.n})")
        return np.where(measured, values, np.nan)
    low = np.sqrt(np.maximum(problem.lower, 0.0))
    high = np.sqrt(np.maximum(problem.upper, 0.0))
    if sample == "midpoint":
        values = 0.5 * (low + high)
    elif sample == "random":
        u = default_rng(rng).uniform(size=(problem.n, problem.n))
        u = np.triu(u, 1)
        u = u + u.T
        values = low + u * (high - low)
    else:
        raise ValueError(f"sample must be 'midpoint' or 'random', not {sample!r}")
    return np.where(measured, values, np.nan)
