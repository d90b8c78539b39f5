"""The problem model: what was measured between which points, and nothing about YAML.

All distance bounds are squared distances (``s = d**2``) held in two symmetric (n, n)
float64 arrays ``lower`` and ``upper`` with zeros on the diagonal.  Unmeasured pairs carry
``[0, unknown_max**2]`` and are marked False in ``measured``.  The model's invariants
(:func:`check_problem`) and equality (:func:`problems_equal`) live here, not in the file
format, so that the reader needs nothing from the writer (the writer uses the reader).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: sigma convention of Porta et al. 2016, Sec. 3
SAME, FREE, OPPOSITE = -1, 0, +1
#: the one sign vocabulary: sign -> the word problem files, ``info`` and the writer use
SIGN_WORDS = {OPPOSITE: "opposite", SAME: "same", FREE: "free"}


@dataclass(frozen=True)
class Orientation:
    """sigma_{F,i,k}: on which sides of the hyperplane through ``face`` the ``apexes`` lie.

    ``face`` holds ``dimension`` point indices, ``apexes`` two other point indices and
    ``sign`` is -1 (same side), +1 (opposite sides) or 0 (free).
    """

    face: tuple[int, ...]
    apexes: tuple[int, ...]  # two of them (check_problem); built from sequences
    sign: int


@dataclass(frozen=True)
class Direction:
    """Common-frame direction of the vector pair[0] -> pair[1] (radians).

    2-D: ``angle``; 3-D: ``azimuth`` and ``elevation`` (``angle`` is then None).
    """

    pair: tuple[int, int]
    angle: float | None = None
    azimuth: float | None = None
    elevation: float | None = None
    sigma: float | None = None


@dataclass(frozen=True)
class Bearing:
    """Angle of arrival of pair[1] measured in the local frame of pair[0] (radians, 2-D)."""

    pair: tuple[int, int]
    angle: float
    sigma: float | None = None


@dataclass(frozen=True)
class Angle:
    """The angle at point ``at`` between the directions to ``between[0]`` and ``between[1]``
    lies in ``[lower, upper]`` (radians).

    Unsigned (``signed`` False, any dimension): ``0 <= lower <= upper <= pi``.  Signed (2-D
    only): the angle turned counterclockwise from the direction to ``between[0]`` to that to
    ``between[1]``, modulo 2 pi, with ``-2 pi <= lower <= upper <= 2 pi`` and ``upper - lower
    <= 2 pi`` (two bearings taken in one frame give one: :func:`locsolve.angles.from_bearings`).
    ``sigma``: its standard deviation (the best estimate's weight; None: the range's half-width
    over the problem's ``sigma_factor``).
    """

    at: int
    between: tuple[int, int]
    lower: float
    upper: float
    signed: bool = False
    sigma: float | None = None


@dataclass
class Problem:
    labels: tuple[str, ...]
    dimension: int
    lower: np.ndarray
    upper: np.ndarray
    measured: np.ndarray
    unknown_max: float
    name: str = "problem"
    description: str = ""
    orientations: tuple[Orientation, ...] = ()
    directions: tuple[Direction, ...] = ()
    bearings: tuple[Bearing, ...] = ()
    angles: tuple[Angle, ...] = ()
    #: index -> coordinates (length ``dimension``): data (:mod:`locsolve.anchors` folds the
    #: distances among them into ``lower``/``upper``), and the frame of every result
    anchors: dict[int, np.ndarray] = field(default_factory=dict)
    #: index -> standard deviation of an anchor's position (each anchor lies within
    #: ``sigma_factor`` of them of its coordinates); anchors not listed are exact
    anchor_sigma: dict[int, float] = field(default_factory=dict)
    #: (n, n) standard deviation of each measured distance (distance units; NaN where not
    #: given: the range's half-width over ``sigma_factor``); None when no range gives one
    sigma: np.ndarray | None = None
    #: ranges are the measured value +- this many standard deviations (the best estimate's
    #: weights, and the reach of an anchor's sigma)
    sigma_factor: float = 3.0
    #: (n, n) pairs measured only because both ends are anchors (folded by
    #: :func:`locsolve.anchors.fold`; the writer leaves them out); None before folding
    anchor_pairs: np.ndarray | None = field(default=None, compare=False)
    #: (n, dimension) ground truth, NaN rows for points without truth; None when absent
    truth: np.ndarray | None = None
    solver: dict[str, Any] = field(default_factory=dict)
    expect: dict[str, Any] = field(default_factory=dict)
    #: text of the problem file this was loaded from ("" when built in code); its UTF-8
    #: encoding is exactly the file's bytes, so :meth:`sha256` is the file hash
    source_text: str = field(default="", repr=False, compare=False)
    #: path of the problem file this was loaded from (None when built in code)
    path: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        self.lower = np.asarray(self.lower, dtype=np.float64)
        self.upper = np.asarray(self.upper, dtype=np.float64)
        self.measured = np.asarray(self.measured, dtype=bool)
        n = len(self.labels)
        for name in ("lower", "upper", "measured"):
            if getattr(self, name).shape != (n, n):
                raise ValueError(f"{name} must have shape ({n}, {n})")

    @property
    def n(self) -> int:
        return len(self.labels)

    def index(self, label: str) -> int:
        return self.labels.index(label)

    def measured_pairs(self) -> list[tuple[int, int]]:
        i, k = np.nonzero(np.triu(self.measured, 1))
        return list(zip(i.tolist(), k.tolist()))

    def sha256(self) -> str:
        """Hex SHA-256 of the problem file's bytes (of "" when built in code): the one hash
        that ties results and summaries to the file they came from."""
        return hashlib.sha256(self.source_text.encode("utf-8")).hexdigest()


def check_problem(problem: Problem) -> None:
    """Raise ValueError when ``problem`` breaks an invariant of the model (so no file could
    describe it): asymmetric or non-finite bounds, a non-zero diagonal, lower > upper, an
    unmeasured pair whose bounds are not ``[0, unknown_max**2]``, bad shapes or indices."""
    n, q = problem.n, problem.dimension
    lower, upper, measured = problem.lower, problem.upper, problem.measured
    if len(set(problem.labels)) != n:
        raise ValueError("labels must be unique")
    for name, a in (("lower", lower), ("upper", upper), ("measured", measured)):
        if not np.array_equal(a, a.T):
            raise ValueError(f"{name} must be symmetric")
    if not (np.isfinite(lower).all() and np.isfinite(upper).all()):
        raise ValueError("bounds must be finite")
    if np.diag(lower).any() or np.diag(upper).any() or np.diag(measured).any():
        raise ValueError("the diagonal must be zero (and unmeasured)")
    if (lower < 0).any() or (lower > upper).any():
        raise ValueError("bounds must satisfy 0 <= lower <= upper")
    unknown = ~measured & ~np.eye(n, dtype=bool)
    # (a relative 1e-12 allows for unknown_max**2 computed by pow rather than multiplication)
    square = problem.unknown_max * problem.unknown_max
    if (lower[unknown] != 0).any() or not np.allclose(upper[unknown], square, rtol=1e-12, atol=0):
        raise ValueError("unmeasured pairs must have bounds [0, unknown_max**2]; mark pairs "
                         "with other bounds as measured")
    if not (math.isfinite(problem.unknown_max) and problem.unknown_max >= 0):
        raise ValueError("unknown_max must be finite and >= 0")
    for o in problem.orientations:
        if len(o.face) != q or len(set(o.face) | set(o.apexes)) != q + 2 or o.sign not in SIGN_WORDS:
            raise ValueError(f"invalid orientation {o}")
    for d in problem.directions:
        angles = (d.angle,) if q == 2 else (d.azimuth, d.elevation) if q == 3 else (None,)
        if any(a is None for a in angles):
            raise ValueError(f"direction {d} does not fit dimension {q}")
    if problem.bearings and q != 2:
        raise ValueError("bearings are defined in dimension 2 only")
    for b in problem.bearings:
        if (len(b.pair) != 2 or b.pair[0] == b.pair[1]
                or not all(0 <= i < n for i in b.pair)):
            raise ValueError(f"bearing {b} must name two different points")
        if not math.isfinite(b.angle):
            raise ValueError(f"bearing {b} must have a finite angle")
        if b.sigma is not None and not (math.isfinite(b.sigma) and b.sigma >= 0):
            raise ValueError(f"bearing {b} sigma must be finite and >= 0")
    for ang in problem.angles:
        pts = (ang.at, *ang.between)
        if len(ang.between) != 2 or len(set(pts)) != 3 or not all(0 <= i < n for i in pts):
            raise ValueError(f"angle {ang} must name three different points")
        if not (math.isfinite(ang.lower) and math.isfinite(ang.upper) and ang.lower <= ang.upper):
            raise ValueError(f"angle {ang} must have finite lower <= upper")
        if ang.signed:
            if q != 2:
                raise ValueError("signed angles are defined in dimension 2 only")
            if not (-2 * math.pi <= ang.lower and ang.upper <= 2 * math.pi
                    and ang.upper - ang.lower <= 2 * math.pi):
                raise ValueError(f"signed angle {ang} must lie in [-2 pi, 2 pi], at most 2 pi "
                                 "wide")
        elif not (0.0 <= ang.lower and ang.upper <= math.pi):
            raise ValueError(f"unsigned angle {ang} must lie in [0, pi]")
        if ang.sigma is not None and not (math.isfinite(ang.sigma) and ang.sigma >= 0):
            raise ValueError(f"angle {ang} sigma must be finite and >= 0")
    for i, row in problem.anchors.items():
        if not 0 <= i < n or np.shape(row) != (q,):
            raise ValueError(f"anchor {i} must be a point index with {q} coordinates")
    for i, s in problem.anchor_sigma.items():
        if i not in problem.anchors or not (math.isfinite(s) and s >= 0):
            raise ValueError(f"anchor_sigma {i} must be of an anchor, finite and >= 0")
    if not (math.isfinite(problem.sigma_factor) and problem.sigma_factor > 0):
        raise ValueError("sigma_factor must be finite and > 0")
    if problem.sigma is not None:
        sig = np.asarray(problem.sigma)
        if sig.shape != (n, n) or (sig[~np.isnan(sig)] < 0).any():
            raise ValueError(f"sigma must have shape ({n}, {n}) and be >= 0 or NaN")
    if problem.truth is not None:
        truth = np.asarray(problem.truth)
        if truth.shape != (n, q):
            raise ValueError(f"truth must have shape ({n}, {q})")
        nan = np.isnan(truth)
        if (nan.any(axis=1) & ~nan.all(axis=1)).any():
            raise ValueError("a truth row is either all NaN (no truth) or all finite")
