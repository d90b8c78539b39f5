"""Stage 2 of a solve: branch and prune over boxes of squared distances (Porta et al. 2016,
Sec. 4 and Fig. 2).

Each box is contracted to a fixpoint (``bounds.contract``); an emptied box is dropped, a box
whose every range is narrower than the tolerance (or that passes the local solution test,
``bnp/local.py``) is a solution box, and any other box is split
at the midpoint (in distance) of its widest range, or of the range the local test refused it
on; the half that holds the local test's configuration, if any, is searched first.  Boxes are
named by their path from the root
(0 = left half, 1 = right half), so records of searches of different subtrees, on any worker,
fit together into one tree, put in path order (the order of a depth-first search that always
takes the left half first) whatever order they were searched in.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from locsolve.bnp.box import Box, is_solution, split
from locsolve.bnp.large_network import large
from locsolve.bnp.prepare import Setup
from locsolve.bounds.contract import contract
from locsolve.bounds.explain import Reason, explain_empty
from locsolve.result import Stats

#: kinds of search-tree nodes
SOLUTION, EMPTY, INTERNAL, PENDING = "solution", "empty", "internal", "pending"


@dataclass
class Budget:
    """What one call of :func:`search` may spend.

    ``deadline`` is ``time.time()`` (one clock for every process); ``should_stop()`` (a
    signal, in the process that runs the search) and the deadline are polled before every
    reduction sweep.
    """

    max_boxes: int
    deadline: float | None = None
    #: the time limit behind ``deadline`` (seconds), as the stop reason names it
    time_limit: float | None = None
    should_stop: Callable[[], bool] | None = None
    progress: Callable[[int, int, int], None] | None = None

    @classmethod
    def of(cls, setup: Setup, max_boxes: int | None = None, **callbacks) -> Budget:
        """The setup's time limit, with ``max_boxes`` (default: the options' budget)."""
        opts = setup.options
        return cls(opts.max_boxes if max_boxes is None else max_boxes, setup.deadline,
                   opts.time_limit, **callbacks)

    def stop_reason(self) -> str | None:
        """Why the search must stop now (a time limit or a signal), or None.  A
        ``should_stop()`` that returns text names the reason itself ("interrupted by SIGINT")."""
        stop = self.should_stop() if self.should_stop is not None else None
        if stop:
            return stop if isinstance(stop, str) else "interrupted"
        if self.deadline is not None and time.time() > self.deadline:
            return f"time limit reached ({self.time_limit:g} s)"
        return None


@dataclass(frozen=True)
class Carry:
    """What a box takes from its parent besides its ranges: work its search need not redo."""

    #: plans with regions: the regions settled at the end of the parent's reduction
    #: (``bounds.contract``'s ``settled``), None: none
    settled: np.ndarray | None = None
    #: large networks (``local.large``): the configurations the parent's local solution
    #: test found in the parent (internal units), where the box's own test starts
    starts: tuple[np.ndarray, ...] = ()


@dataclass
class SearchRecord:
    """What one search did: raw solution boxes, boxes left pending, statistics and tree."""

    solutions: list[Box] = field(default_factory=list)
    pending: list[Box] = field(default_factory=list)
    stats: Stats = field(default_factory=Stats)
    #: (path, kind, lower, upper) of every processed box, when the options save the tree
    tree: list[tuple[tuple[int, ...], str, np.ndarray, np.ndarray]] = field(default_factory=list)
    #: the root box after reduction, when this search processed the root
    reduced: tuple[np.ndarray, np.ndarray] | None = None
    #: why the root was empty, when this search processed it and it was
    infeasible: Reason | None = None
    #: why the search stopped with boxes pending (None when it ran out of boxes)
    stop_reason: str | None = None
    #: for pending boxes (by path): the width up to which Newton is tried in them, from their
    #: parent (``bounds.contract``'s ``newton_retry``); a search of them takes it along
    retry: dict[tuple[int, ...], float] = field(default_factory=dict)
    #: for pending boxes (by path): what else they take from their parent (:class:`Carry`);
    #: a search of them takes it along
    carry: dict[tuple[int, ...], Carry] = field(default_factory=dict)

    @property
    def infeasible_reason(self) -> str | None:
        """The words of ``infeasible`` (the result's ``infeasible_reason``)."""
        return None if self.infeasible is None else str(self.infeasible)

    @property
    def infeasible_points(self) -> tuple[int, ...]:
        """The points ``infeasible`` names (the result's ``infeasible_points``)."""
        return () if self.infeasible is None else self.infeasible.points


def search(setup: Setup, boxes: list[Box], budget: Budget,
           retry: dict[tuple[int, ...], float] | None = None,
           carry: dict[tuple[int, ...], Carry] | None = None) -> SearchRecord:
    """Process ``boxes`` and their descendants depth first, within ``budget``.  ``retry``:
    the Newton widths of some of the boxes, by path, and ``carry`` what else they take from
    their parents (a record's ``retry`` and ``carry``, so that the search of a record's
    pending boxes is the search their parent's would have been)."""
    opts = setup.options
    rec = SearchRecord()
    st = rec.stats
    pending = list(reversed(boxes))  # a stack: the first box is processed first
    stop = budget.stop_reason
    # the width up to which Newton is tried in a pending box, from its parent (by path)
    retry = {b.path: retry[b.path] for b in boxes if b.path in retry} if retry else {}
    # what a pending box takes from its parent (by path)
    carry = {b.path: carry[b.path] for b in boxes if b.path in carry} if carry else {}

    while pending:
        if st.boxes_total >= budget.max_boxes:
            rec.stop_reason = f"box budget reached ({budget.max_boxes} boxes)"
            break
        if (reason := stop()) is not None:
            rec.stop_reason = reason
            break
        box = pending.pop()
        newton_retry = retry.pop(box.path, None)
        got = carry.pop(box.path, Carry())
        c = _reduce(setup, box.lower, box.upper, box.split, newton_retry, got.settled, stop)
        st.reductions += c.sweeps
        st.newton += c.newton
        if c.early and not c.empty and setup.near_solution(c.lower, c.upper):
            # a box near its solution widths is reduced to a whole quiet cycle, as before
            # the halves' shorter rule (a proof that it is one solution reads its ranges)
            c = _reduce(setup, c.lower, c.upper, box.split, c.retry, c.settled, stop,
                        whole=True)
            st.reductions += c.sweeps
            st.newton += c.newton
        if c.stopped:  # a sound, partly reduced box: pending again
            pending.append(Box(c.lower, c.upper, box.path))
            if c.retry is not None:
                retry[box.path] = c.retry
            rec.stop_reason = stop() or "interrupted"
            break
        if box.path == ():
            rec.reduced = (c.lower, c.upper)
            if c.empty:
                rec.infeasible = _root_reason(setup, c)
        seen: list[np.ndarray] = []  # the configurations a large network's test found
        within, passed, point, pair, at = _verdict(setup, c, lambda: stop() is not None,
                                                   got.starts, seen)
        if c.empty:
            st.boxes_empty += 1
            kind = EMPTY
        elif within or passed:
            st.boxes_solution += 1
            st.boxes_local += passed and not within
            rec.solutions.append(Box(c.lower, c.upper, box.path, point=point if passed else None))
            kind = SOLUTION
        elif len(pending) + 2 > opts.max_pending:
            # the queue is full: keep the box, unsplit, as pending; its sweeps are given back
            pending.append(Box(c.lower, c.upper, box.path))
            if (r := newton_retry) is not None:
                retry[box.path] = r
            st.reductions -= c.sweeps
            st.newton -= c.newton
            rec.stop_reason = f"pending-box queue full ({opts.max_pending} boxes)"
            break
        else:
            st.boxes_internal += 1
            kind = INTERNAL
            # the pair the local test refused the box on, if any, else the widest range
            left, right = split(Box(c.lower, c.upper, box.path), setup.widths, pair, at=at)
            # the half holding the local test's configuration first (a stopped search reports it)
            first, second = (right, left) if _holds(right, point) else (left, right)
            pending.append(second)
            pending.append(first)
            if c.retry is not None:
                retry[left.path] = retry[right.path] = c.retry
            starts = tuple(seen) if large(len(c.lower)) else ()
            if c.settled is not None or starts:
                carry[left.path] = carry[right.path] = Carry(c.settled, starts)
        st.boxes_total += 1
        if opts.save_tree:
            rec.tree.append((box.path, kind, c.lower, c.upper))
        if budget.progress is not None:
            budget.progress(st.boxes_total, len(pending), len(rec.solutions))

    rec.pending = pending[::-1]  # in the order this search would take them
    rec.retry = {b.path: retry[b.path] for b in rec.pending if b.path in retry}
    rec.carry = {b.path: carry[b.path] for b in rec.pending if b.path in carry}
    if not rec.pending:
        rec.stop_reason = None
    return rec


def _reduce(setup: Setup, lower, upper, focus, newton_retry, settled, stop, whole=False):
    """The contraction of a box of the search (``bounds.contract.contract``)."""
    opts = setup.options
    return contract(setup.plan, lower, upper, stall=opts.stall, max_sweeps=opts.max_sweeps,
                    floor=setup.floor, stop=lambda: stop() is not None,
                    newton_slow=setup.newton_slow, newton_width=opts.newton_width,
                    cycle_stall=opts.cycle_stall or None, focus=focus, extra=setup.extra,
                    newton_retry=newton_retry, settled=settled, whole=whole)


def _verdict(setup: Setup, c, stop, starts: tuple = (), seen: list | None = None
             ) -> tuple[bool, bool, np.ndarray | None, tuple | None, float | None]:
    """What a reduced box ``c`` is: ``(within, passed, point, pair, at)``: within its widths,
    passed by the local solution test, the configuration found in it, and for a box to split
    the pair (and the squared distance ``at`` where to cut it, None: the middle) that the
    tests name.  A box of pinned twins only is made empty here (``c.empty``).

    A large network's tests (``local.large``) start from ``starts`` (the configurations its
    parent's test found) and append theirs to ``seen``; a box they refuse because it holds
    a second configuration apart from the first is cut halfway (in distance) between the
    two on the pair they name, so that each half holds one (the middle of the range can
    leave both in one half: 500 points, the same pair bisected again and again)."""
    within = not c.empty and is_solution(c.lower, c.upper, setup.widths)
    point, passed, pair, at = None, False, None, None
    big = {"start": list(starts), "seen": seen} if large(len(c.lower)) else {}
    if within:
        # a box within its widths that holds a proven flip's twins is two solutions
        point, pair = setup.twin_pair(c.lower, c.upper, stop, **big)
        within = pair is None
        passed = within and point is not None  # its configuration is kept (region keys)
    elif not c.empty:
        point, passed, pair = setup.one_solution(c.lower, c.upper, stop, **big)
    if big and seen is not None and len(seen) > 1 and pair is not None:
        at = _between(seen[0], seen[-1], pair)
    if within or passed:
        # pinned flips (flip_limit): a box of twins only is empty here, an open pin split
        broken, pin, at = setup.pin_verdict(c.lower, c.upper, point)
        if broken:
            c.empty = True
        elif pin is not None:
            within = passed = False
            pair = pin
    return within, passed, point, pair, at


def _between(X: np.ndarray, Y: np.ndarray, pair: tuple[int, int]) -> float:
    """The squared distance halfway, in distance, between X's and Y's on ``pair``."""
    i, k = pair
    return (0.5 * (float(np.linalg.norm(X[i] - X[k])) + float(np.linalg.norm(Y[i] - Y[k])))) ** 2


def _holds(box: Box, point: np.ndarray | None) -> bool:
    """Whether ``point``'s squared distance on the pair that made ``box`` is in its range."""
    if point is None:
        return False
    assert box.split is not None  # a box made by split()
    i, k = box.split
    s = float(((point[i] - point[k]) ** 2).sum())
    return bool(box.lower[i, k] <= s <= box.upper[i, k])


def _root_reason(setup: Setup, c) -> Reason:
    lab = tuple(setup.labels)
    if c.conflict is not None:
        i, k = c.conflict.pair
        return Reason(lab, by="smoothing", pair=((i,), (k,)), pivot=(c.conflict.via,))
    if c.by in ("angle", "turn"):
        return Reason(lab, by="angles" if c.by == "angle" else "turns")
    why = explain_empty(setup.plan, c.lower, c.upper, lab)
    return replace(why, root=True) if why is not None else Reason(lab, root=True)

