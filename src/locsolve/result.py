"""What a solve returns: one value object, with one vocabulary of statuses."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import StrEnum
from typing import Any

import numpy as np


class Status(StrEnum):
    """Status of a solve (the first three) and of a row of a batch (all five)."""

    COMPLETE = "complete"  # the search ended: every solution is reported
    INCOMPLETE = "incomplete"  # stopped by a budget or a signal: boxes are still pending
    INFEASIBLE = "infeasible"  # the search ended without a solution
    ERROR = "error"  # batch row: the file could not be solved (bad input)
    INTERRUPTED = "interrupted"  # batch row: the batch was interrupted before this file


@dataclass
class Stats:
    boxes_total: int = 0
    boxes_solution: int = 0
    boxes_empty: int = 0
    boxes_internal: int = 0
    boxes_pending: int = 0
    #: solution boxes wider than their solution widths, accepted by the local solution test
    boxes_local: int = 0
    reductions: int = 0  # contraction sweeps (every projection combination once)
    newton: int = 0  # Krawczyk steps (bounds/newton.py)
    seconds: float = 0.0

    #: the counters, in the order of the result file and the summary
    COUNTS = ("boxes_total", "boxes_solution", "boxes_empty", "boxes_internal", "boxes_pending",
              "boxes_local", "reductions", "newton")

    def add(self, other: Stats) -> None:
        for key in self.COUNTS:
            setattr(self, key, getattr(self, key) + getattr(other, key))

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass
class Solution:
    """One isolated solution: the hull of its touching solution boxes, embedded."""

    lower: np.ndarray  # (n, n) squared distances
    upper: np.ndarray
    coordinates: np.ndarray  # (n, q), in the anchors' frame when anchors are given
    residual: float  # largest violation of an input range by the coordinates (squared units)
    signs: tuple[int, ...]  # sigma realized by the coordinates, one per problem orientation
    boxes: int = 1  # solution boxes merged into this one
    #: what is proved (certify/certificate.py): "unique" (exactly one configuration in the box, up to
    #: congruence), "feasible" (the coordinates meet every range: the box is not empty), "no"
    certified: str = "no"
    #: why nothing is proved (for "no"), "" otherwise
    certified_reason: str = ""
    #: every coordinate is within this distance of the proved configuration (0: the
    #: coordinates are it; NaN: nothing proved)
    certified_radius: float = float("nan")
    #: why this is one solution (docs/method.md, "What a count claims"): "unique" (the certificate:
    #: exactly one configuration in the box), "narrow" (every range within its solution
    #: width: one solution at the tolerance), or "" (a region that may hold more than one)
    proof: str = ""
    #: for a region (no proof): per point, a sound bound on how far it can move between two
    #: configurations of the box, the diameter of its coordinate enclosure with point
    #: ``spread_frame[0]`` at the origin and ``spread_frame[1]`` on the +x axis
    #: (``bounds.newton.coordinate_box``); None when not computed
    spread: np.ndarray | None = None
    spread_frame: tuple[int, int] | None = None
    #: the best estimate (``locsolve.estimate``): the maximum-likelihood configuration of
    #: this solution under the ranges (weighted least squares with each range's sigma), in
    #: the frame of ``coordinates``; None when not computed
    estimate: np.ndarray | None = None
    #: its weighted least-squares cost (``locsolve.estimate.cost``)
    estimate_cost: float = float("nan")
    #: per point, a sound outer bound on how far it can be from ``estimate`` over the
    #: solution's box (``locsolve.uncertainty``), in the frame ``radius_frame`` names
    radius: np.ndarray | None = None
    #: per point, how far sampled configurations of the box were found from the estimate (an
    #: inner bound: the point can be at least that far); None when not sampled
    radius_inner: np.ndarray | None = None
    #: the frame of ``radius``: () the anchors' frame; else the points that fix it (the first
    #: at the origin, the second on the +x axis, the third on the +y side)
    radius_frame: tuple[int, ...] | None = None

    @property
    def single(self) -> bool:
        """Whether it is proven to be one solution (:attr:`proof`)."""
        return bool(self.proof)


@dataclass
class Component:
    """One rigid component of a network that is not rigid, solved on its own
    (:mod:`locsolve.bnp.components`): its solutions are of the component's points only, in
    its own frame (the component moves freely against the rest of the network)."""

    points: tuple[int, ...]  # indices into the problem's points
    status: Status
    solutions: list[Solution]
    stats: Stats
    stop_reason: str | None = None
    infeasible_reason: str | None = None
    #: the points (indices into the component's) that ``infeasible_reason`` names
    infeasible_points: tuple[int, ...] = ()
    #: a component of fewer than dimension + 1 points is only its measured ranges: not solved
    solved: bool = True
    #: with pinned flips (``Result.twins``): the configurations each solution stands for
    twins: int = 1


@dataclass
class TreeNode:
    parent: int
    depth: int
    kind: str  # solution / empty / internal / pending
    lower: np.ndarray
    upper: np.ndarray


@dataclass
class Result:
    problem: Any
    status: Status
    solutions: list[Solution]
    stats: Stats
    #: the smoothed root box; None only as read from a file whose box is NaN (hdf5._box)
    smoothed: tuple[np.ndarray, np.ndarray] | None
    reduced: tuple[np.ndarray, np.ndarray] | None
    parameters: dict = field(default_factory=dict)
    tree: list[TreeNode] | None = None
    stop_reason: str | None = None
    infeasible_reason: str | None = None
    #: the points (indices into the problem's) that ``infeasible_reason`` names, as data
    infeasible_points: tuple[int, ...] = ()
    looks_continuous: bool = False
    #: why the solution set looks continuous ("a flex: ...", "a region: ..."), None otherwise
    continuum: str | None = None
    tolerance: float = 0.0
    #: (n, n) solution width of each pair (squared units) where the widths differ by pair
    #: (interval data, unmeasured pairs far along the measured ones); None: ``tolerance``
    tolerances: np.ndarray | None = None
    #: the attributes of the result file this was read from (None when made by a solve)
    file: dict | None = None
    #: the rigid components, when the network is not rigid and was solved by components
    #: (None otherwise)
    components: list[Component] | None = None
    #: the flips of the measured graph (locsolve/flips.py): each a cluster that reflects
    #: through a hinge keeping every measured range, so k of them allow up to 2^k solutions
    ambiguities: list = field(default_factory=list)
    #: the flips pinned to one side (``flips.Pin``: its flip is ``ambiguities[pin.flip]``)
    #: where they multiply to more configurations than ``flip_limit``: the solutions are
    #: those that keep every pin, each standing for itself and its flip twins
    pins: list = field(default_factory=list)
    #: per pin: proven kept in every solution box of a complete search (then no
    #: configuration flattens it, and twins that differ in it are different regions)
    pins_proven: list[bool] = field(default_factory=list)

    @property
    def twins(self) -> int:
        """How many configurations, proven apart, each solution stands for: 2 to the number
        of proven pins (1 without pins)."""
        return 2 ** sum(bool(p) for p in self.pins_proven)

    def determined(self) -> list[bool] | None:
        """Per point: is it in a solved component (of at least dimension + 1 points), i.e.
        determined up to that component's own motion?  None when not solved by components."""
        if self.components is None:
            return None
        out = [False] * self.problem.n
        for c in self.components:
            if c.solved:
                for i in c.points:
                    out[i] = True
        return out
