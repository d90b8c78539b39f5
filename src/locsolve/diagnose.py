"""Which measurements cannot all be true: the smallest sets whose removal makes an infeasible
problem feasible, and an irreducible conflicting subset (``locsolve diagnose``).

The constraints are the measured pairs (removing one makes the pair unknown, ``[0,
unknown_max^2]``) and the orientation signs in use.  Every statement rests on a proof:

*infeasible*
    bound smoothing empties a range (the solver's first stage), or a branch-and-prune
    sub-solve ends ``infeasible`` (its search is complete: no box is left pending);
*feasible*
    a configuration is exhibited that meets every kept range and sign, checked in
    outward-rounded interval arithmetic (:func:`locsolve.certify.certificate.certify` started from the
    embedding of the smoothed box), or a sub-solve returns a certified solution;
*unknown*
    neither within the sub-solve's budget (boxes, seconds): such a set is reported as
    undecided, never as a repair or a conflict.

The search is the implicit hitting-set scheme of diagnosis (Reiter 1987): every proven
infeasible subset (a *core*) must lose a member, so a repair is a hitting set of the cores.
The minimal hitting sets of the cores found so far are tried in order of size; a set that
fails gives a new core that it misses, found from the solver's own explanation (the smoothing
triangle, or the points a projection names), grown over the measurement graph until it is
infeasible on its own and shrunk by a deletion filter.  A repair of size k is therefore
minimal (each smaller subset misses a core) and no repair is smaller (every smaller hitting
set failed or is listed as undecided).

A core on a subset of the points proves the whole problem infeasible (a restriction of a
configuration is a configuration).  Conversely a configuration of the points of a subset
extends to all points by placing the others on one of them, as long as every kept upper bound
is at most ``unknown_max`` (checked; otherwise sub-problems keep every point).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from locsolve.hitting import hitting_sets
from locsolve.problem import SIGN_WORDS, Problem

#: per sub-solve budget by default: boxes, seconds
SUB_BOXES, SUB_SECONDS = 2000, 10.0
#: seconds a witness configuration is searched for before the sub-solve searches boxes
WITNESS_SECONDS = 2.0
#: random starting points tried after the smoothed box's midpoint
WITNESS_RESTARTS = 6
FEASIBLE, INFEASIBLE, UNKNOWN = "feasible", "infeasible", "unknown"


# --- constraints ------------------------------------------------------------------------------

@dataclass(frozen=True)
class Constraint:
    """One removable measurement: a measured pair ``(i, k)`` or orientation number ``index``."""

    kind: str  # "pair" or "sign"
    pair: tuple[int, int] | None = None
    index: int | None = None

    def points(self, problem: Problem) -> tuple[int, ...]:
        if self.kind == "pair":
            assert self.pair is not None  # a "pair" constraint has its pair
            return self.pair
        assert self.index is not None  # a "sign" constraint has its index
        o = problem.orientations[self.index]
        return tuple(o.face) + tuple(o.apexes)

    def describe(self, problem: Problem) -> dict[str, Any]:
        lab = problem.labels
        if self.kind == "pair":
            assert self.pair is not None  # a "pair" constraint has its pair
            i, k = self.pair
            lo, hi = float(problem.lower[i, k]), float(problem.upper[i, k])
            return {"kind": "distance", "pair": [lab[i], lab[k]],
                    "range": [float(np.sqrt(lo)), float(np.sqrt(hi))], "squared": [lo, hi]}
        assert self.index is not None  # a "sign" constraint has its index
        o = problem.orientations[self.index]
        return {"kind": "orientation", "index": self.index, "face": [lab[i] for i in o.face],
                "apexes": [lab[i] for i in o.apexes], "sign": SIGN_WORDS[o.sign]}

    def text(self, problem: Problem) -> str:
        d = self.describe(problem)
        if d["kind"] == "distance":
            lo, hi = d["range"]
            assert self.pair is not None  # a distance is a "pair" constraint
            if all(i in problem.anchors for i in self.pair):  # data from the anchors' places
                return (f"anchors {d['pair'][0]}-{d['pair'][1]} (their coordinates: "
                        f"[{lo:.6g}, {hi:.6g}] apart)")
            return f"distance {d['pair'][0]}-{d['pair'][1]} (measured [{lo:.6g}, {hi:.6g}])"
        return (f"orientation {d['index']}: apexes {', '.join(d['apexes'])} {d['sign']} about "
                f"face {', '.join(d['face'])}")


def constraints(problem: Problem, *, orientation: bool = True) -> list[Constraint]:
    """The measured pairs, in index order, then the orientation signs in use (free signs
    constrain nothing and are left out)."""
    out = [Constraint("pair", pair=p) for p in problem.measured_pairs()]
    if orientation:
        out += [Constraint("sign", index=j) for j, o in enumerate(problem.orientations)
                if o.sign != 0]
    return out


def keep_only(problem: Problem, cons: list[Constraint], kept: Iterable[int],
              points: Iterable[int] | None = None) -> Problem:
    """``problem`` with only the constraints numbered ``kept`` (the other measured pairs
    unknown, the other signs dropped), restricted to ``points`` when given (anchors, truth
    and ``expect`` dropped: they are no constraints)."""
    kept = set(kept)
    n = problem.n
    square = problem.unknown_max * problem.unknown_max
    lower, upper = np.zeros((n, n)), np.full((n, n), square)
    np.fill_diagonal(upper, 0.0)
    measured = np.zeros((n, n), dtype=bool)
    signs = []
    for j, c in enumerate(cons):
        if j not in kept:
            continue
        if c.kind == "pair":
            assert c.pair is not None  # a "pair" constraint has its pair
            i, k = c.pair
            lower[i, k] = lower[k, i] = problem.lower[i, k]
            upper[i, k] = upper[k, i] = problem.upper[i, k]
            measured[i, k] = measured[k, i] = True
        else:
            assert c.index is not None  # a "sign" constraint has its index
            signs.append(problem.orientations[c.index])
    sub = replace(problem, lower=lower, upper=upper, measured=measured,
                  orientations=tuple(signs), anchors={}, anchor_sigma={}, anchor_pairs=None,
                  truth=None, expect={}, source_text="", path=None)
    if points is None:
        return sub
    idx = sorted(set(points))
    remap = {old: new for new, old in enumerate(idx)}
    ix = np.ix_(idx, idx)
    from locsolve.problem import Orientation

    return replace(sub, labels=tuple(problem.labels[i] for i in idx), lower=lower[ix],
                   upper=upper[ix], measured=measured[ix],
                   sigma=None if problem.sigma is None else np.asarray(problem.sigma)[ix],
                   orientations=tuple(
                       Orientation(tuple(remap[i] for i in o.face),
                                   tuple(remap[i] for i in o.apexes), o.sign)
                       for o in signs))


# --- the oracle: one sub-solve ----------------------------------------------------------------

@dataclass
class Verdict:
    kind: str  # feasible / infeasible / unknown
    how: str  # smoothing / witness / search
    detail: str = ""
    #: the smoothing conflict (pair, via), when smoothing proved it
    conflict: tuple[int, int, int] | None = None
    #: point indices the search's infeasibility reason names
    named: tuple[int, ...] = ()


def smoothing_conflict(problem: Problem, scale: float) -> tuple[int, int, int] | None:
    """The triangle (i, via, k) in which bound smoothing empties a range, or None."""
    from locsolve.bounds.smoothing import smooth

    _, _, c = smooth(problem.lower / scale, problem.upper / scale)
    return None if c is None else (c.pair[0], c.via, c.pair[1])


def _search(problem: Problem, options: dict[str, Any]) -> Verdict | None:
    """A branch-and-prune sub-solve: its proof, or None when it proves nothing."""
    from locsolve.bnp import solve
    from locsolve.result import Status

    r = solve(problem, **{k: v for k, v in options.items() if v is not None})
    if r.status == Status.INFEASIBLE:
        return Verdict(INFEASIBLE, "search", r.infeasible_reason or "",
                       named=tuple(r.infeasible_points))
    if any(s.certified != "no" for s in r.solutions):
        return Verdict(FEASIBLE, "search", "a certified solution of the sub-solve")
    return None


def refute(problem: Problem, *, scale: float | None = None, root: bool = True) -> Verdict | None:
    """The cheap proofs of infeasibility: bound smoothing (in the unit ``scale``), then
    (``root``) the reduction of the root box alone (a search of one box).  None: neither."""
    from locsolve.bnp.prepare import problem_scale

    c = smoothing_conflict(problem, scale or problem_scale(problem))
    if c is not None:
        return Verdict(INFEASIBLE, "smoothing", conflict=c)
    if root:
        v = _search(problem, {"max_boxes": 1, "certify": False})
        if v is not None and v.kind == INFEASIBLE:
            v.how = "root reduction"
            return v
    return None


def witness(problem: Problem, seconds: float) -> Verdict | None:
    """A configuration meeting every range and sign, proved (``certify`` from the embedding
    of the smoothed box), or None."""
    from locsolve.bnp.prepare import problem_scale
    from locsolve.bounds.smoothing import smooth
    from locsolve.certify import FEASIBLE as CERT_FEASIBLE
    from locsolve.certify import UNIQUE, certify
    from locsolve.embed import embed_box

    q = problem.dimension
    if problem.n < q + 1:
        return None
    scale = problem_scale(problem)
    lo, hi, c = smooth(problem.lower / scale, problem.upper / scale)
    if c is not None:
        return None
    # the midpoint of the smoothed box first, then seeded random points of it: a starting
    # point near some configuration is all the certificate needs
    rng = np.random.default_rng(0)
    deadline = time.perf_counter() + seconds
    for attempt in range(1 + WITNESS_RESTARTS):
        if attempt == 0:
            S = 0.5 * (lo + hi)
        else:
            u = np.triu(rng.uniform(size=lo.shape), 1)
            S = lo + (u + u.T) * (hi - lo)
        with np.errstate(all="ignore"):
            X, _ = embed_box(S * scale, S * scale, q, input_lower=problem.lower,
                             input_upper=problem.upper)
        left = deadline - time.perf_counter()
        if left <= 0:
            break
        cert = certify(problem, problem.lower, problem.upper, X,
                       orientations=problem.orientations, seconds=left)
        if cert.kind in (CERT_FEASIBLE, UNIQUE):
            return Verdict(FEASIBLE, "witness", f"a configuration, certified {cert.kind}")
    return None


def decide(problem: Problem, budget: dict[str, Any], *, scale: float | None = None) -> Verdict:
    """Is ``problem`` feasible?  The cheapest proof first: bound smoothing, the root box's
    reduction, a witness configuration, then a branch-and-prune search within ``budget``
    (``max_boxes``, ``time_limit``)."""
    v = refute(problem, scale=scale)
    if v is not None:
        return v
    seconds = float(budget.get("time_limit") or SUB_SECONDS)
    v = witness(problem, min(seconds, WITNESS_SECONDS))
    if v is not None:
        return v
    v = _search(problem, budget)
    if v is not None:
        return v
    return Verdict(UNKNOWN, "search", f"no proof within {budget.get('max_boxes')} boxes and "
                   f"{seconds:g} s")


# --- cores: proven infeasible subsets ---------------------------------------------------------

@dataclass
class Checker:
    """Decides subsets of the constraints of one problem, on the points they touch, and
    counts what it ran."""

    problem: Problem
    cons: list[Constraint]
    budget: dict[str, Any]
    counts: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        from locsolve.bnp.prepare import problem_scale

        self.scale = problem_scale(self.problem)
        ups = [self.problem.upper[c.pair] for c in self.cons if c.kind == "pair"]
        square = self.problem.unknown_max * self.problem.unknown_max
        #: whether a configuration of a subset's points extends to every point (module doc)
        self.local = not ups or max(ups) <= square

    def points(self, kept: Iterable[int]) -> list[int]:
        pts: set[int] = set()
        for j in kept:
            pts.update(self.cons[j].points(self.problem))
        if not self.local:
            return list(range(self.problem.n))
        # at least q + 1 points, so that a configuration can be certified
        for i in range(self.problem.n):
            if len(pts) > self.problem.dimension:
                break
            pts.add(i)
        return sorted(pts)

    def sub(self, kept: Iterable[int]) -> tuple[Problem, list[int]]:
        kept = list(kept)
        pts = self.points(kept)
        return keep_only(self.problem, self.cons, kept, pts), pts

    def refutes(self, kept: Iterable[int], *, root: bool) -> bool:
        """True when smoothing (in the problem's unit) or, with ``root``, the root box's
        reduction proves ``kept`` infeasible on its points."""
        sub, _ = self.sub(kept)
        v = refute(sub, scale=self.scale, root=root)
        key = f"local {v.how if v else ('root reduction' if root else 'smoothing')}"
        self.counts[key] = self.counts.get(key, 0) + 1
        return v is not None

    def decide(self, kept: Iterable[int]) -> Verdict:
        sub, pts = self.sub(kept)
        v = decide(sub, self.budget)
        self.counts[f"local {v.how}"] = self.counts.get(f"local {v.how}", 0) + 1
        if v.conflict is not None:
            i, via, k = v.conflict
            v.conflict = (pts[i], pts[via], pts[k])
        v.named = tuple(pts[i] for i in v.named)
        return v

    def core(self, kept: Iterable[int], verdict: Verdict, near: Iterable[int] = ()) -> list[int]:
        """A proven infeasible subset of ``kept`` (which ``verdict`` proved infeasible), small:
        grown from the points the proof names (else the points ``near``, e.g. of the
        constraints just removed), then shrunk (QuickXplain, or a deletion filter)."""
        kept = set(kept)
        by_smoothing = verdict.conflict is not None
        start = set(verdict.conflict) if verdict.conflict is not None else set(verdict.named) or set(near)
        pts = start or {i for j in kept for i in self.cons[j].points(self.problem)}

        def inside(p):
            return sorted(j for j in kept if set(self.cons[j].points(self.problem)) <= p)

        def infeasible(subset) -> bool:
            return self.refutes(subset, root=not by_smoothing)

        # one point at a time, the one most bound to the points so far first: a conflict
        # is found on few points, where each check is cheap
        subset = inside(pts)
        while not (subset and infeasible(subset)):
            ties: dict[int, int] = {}
            for j in kept:
                touched = set(self.cons[j].points(self.problem))
                if touched & pts:
                    for i in touched - pts:
                        ties[i] = ties.get(i, 0) + 1
            if not ties:  # every point reached: the whole kept set, proven by ``verdict``
                subset = sorted(kept)
                break
            pts = pts | {max(ties, key=lambda i: (ties[i], -i))}
            subset = inside(pts)
        # QuickXplain (Junker 2004): about k log(m / k) checks for a core of k among m,
        # preferring members that touch the named points; its answer is checked again (the
        # cheap proofs need not be monotone), else a plain deletion filter
        order = sorted(subset, key=lambda j: (-len(set(self.cons[j].points(self.problem))
                                                    & start), j))

        def qx(background, added, todo):
            if added and background and infeasible(background):
                return []
            if len(todo) == 1:
                return list(todo)
            half = len(todo) // 2
            first, second = todo[:half], todo[half:]
            d2 = qx(background + first, True, second)
            d1 = qx(background + d2, bool(d2), first)
            return d1 + d2

        core = sorted(qx([], False, order))
        if core and infeasible(core):
            return core
        core = list(subset)
        for j in reversed(order):
            trial = [x for x in core if x != j]
            if trial and infeasible(trial):
                core = trial
        return sorted(core)

    def irreducible(self, core: list[int]) -> tuple[bool, list[int]]:
        """Whether every proper subset of ``core`` is proven feasible (it suffices that each
        one-smaller subset is), and the members for which that was not proven."""
        unproven = [j for j in core
                    if self.decide([x for x in core if x != j]).kind != FEASIBLE]
        return not unproven, unproven


# --- one candidate: the whole problem without a set -------------------------------------------

def test_drop(task) -> dict[str, Any]:
    """Decide the problem without the constraints ``drop`` and, when infeasible, find a core
    of what is left.  Module level and picklable: runs on any executor."""
    problem, cons, drop, budget = task
    t0 = time.perf_counter()
    checker = Checker(problem, cons, budget)
    kept = [j for j in range(len(cons)) if j not in set(drop)]
    v = decide(keep_only(problem, cons, kept), budget, scale=checker.scale)
    near = {i for j in drop for i in cons[j].points(problem)}
    core = checker.core(kept, v, near) if v.kind == INFEASIBLE else None
    return {"drop": tuple(drop), "kind": v.kind, "how": v.how, "detail": v.detail,
            "core": core, "counts": checker.counts, "seconds": time.perf_counter() - t0}


# --- the diagnosis ----------------------------------------------------------------------------

@dataclass
class Diagnosis:
    """What :func:`diagnose` found.  ``status``: ``feasible`` (nothing to remove),
    ``repaired`` (``repairs`` holds every smallest set found), ``no repair`` (every set of at
    most ``max_drop`` was proven to leave the problem infeasible), ``undecided`` (no repair
    proven, some sets undecided)."""

    problem: Problem
    status: str
    constraints: list[Constraint]
    max_drop: int
    repairs: list[tuple[int, ...]] = field(default_factory=list)
    #: an infeasible subset, proven; ``irreducible`` when each one-smaller subset is proven
    #: feasible (``unproven``: members for which that was not shown)
    conflict: list[int] = field(default_factory=list)
    irreducible: bool = False
    unproven: list[int] = field(default_factory=list)
    cores: list[list[int]] = field(default_factory=list)
    #: sets whose sub-solve proved nothing within its budget, and why
    undecided: list[tuple[tuple[int, ...], str]] = field(default_factory=list)
    #: sub-solves of the whole problem without a candidate set (the first: without nothing)
    subsolves: int = 0
    #: how the sub-solves and the local checks on subsets were decided
    counts: dict[str, int] = field(default_factory=dict)
    seconds: float = 0.0
    note: str = ""

    def repaired_problem(self, which: int = 0) -> Problem:
        """The problem without the constraints of repair ``which`` (name ``-repaired``;
        ``expect`` dropped: it described the original)."""
        drop = set(self.repairs[which])
        p = self.problem
        kept = [j for j in range(len(self.constraints)) if j not in drop]
        sub = keep_only(p, self.constraints, kept)
        # only the dropped signs go (those not in use stay, as they were)
        gone = {self.constraints[j].index for j in drop if self.constraints[j].kind == "sign"}
        signs = tuple(o for j, o in enumerate(p.orientations) if j not in gone)
        names = "; ".join(self.constraints[j].text(p) for j in sorted(drop))
        text = f"removed by locsolve diagnose: {names}"
        return replace(sub, orientations=signs, anchors=p.anchors, anchor_sigma=p.anchor_sigma,
                       anchor_pairs=p.anchor_pairs,
                       truth=p.truth,
                       name=f"{p.name}-repaired",
                       description=(p.description + "; " if p.description else "") + text)

    def as_dict(self) -> dict[str, Any]:
        p, cons = self.problem, self.constraints

        def named(js):
            return [cons[j].describe(p) for j in js]

        return {
            "problem": p.name, "file": p.path, "status": self.status, "max_drop": self.max_drop,
            "repairs": [named(r) for r in self.repairs],
            "conflict": {"constraints": named(self.conflict), "irreducible": self.irreducible,
                         "unproven": named(self.unproven)} if self.conflict else None,
            "cores": len(self.cores),
            "undecided": [{"constraints": named(d), "reason": why} for d, why in self.undecided],
            "subsolves": self.subsolves, "counts": dict(self.counts),
            "seconds": self.seconds, "note": self.note,
        }


def diagnose(problem: Problem, *, max_drop: int = 3, max_boxes: int | None = None,
             time_limit: float | None = None, executor=None,
             progress: Callable[[dict], None] | None = None) -> Diagnosis:
    """Find the smallest sets of at most ``max_drop`` measurements whose removal makes
    ``problem`` feasible (see the module docstring).  Each sub-solve searches at most
    ``max_boxes`` boxes for ``time_limit`` seconds (defaults :data:`SUB_BOXES`,
    :data:`SUB_SECONDS`; the problem's ``solver:`` section gives its other options).
    ``executor``: where the candidate sets are tried (``imap``; default: this process);
    ``progress(state)`` hears of each tried set."""
    from locsolve.executors import Serial
    from locsolve.options import Options

    t0 = time.perf_counter()
    ex = executor or Serial()
    orientation = Options.from_problem(problem).orientation
    cons = constraints(problem, orientation=orientation)
    budget = {"max_boxes": max_boxes or SUB_BOXES, "time_limit": time_limit or SUB_SECONDS}
    d = Diagnosis(problem, "", cons, max_drop)

    first = test_drop((problem, cons, (), budget))
    _tally(d, first, progress)
    if first["kind"] == FEASIBLE:
        d.status, d.note = FEASIBLE, first['detail'] or first['how']
        d.seconds = time.perf_counter() - t0
        return d
    if first["kind"] == UNKNOWN:
        d.status = "undecided"
        d.note = f"the problem as given is neither solved nor refuted: {first['detail']}"
        d.undecided.append(((), first["detail"]))
        d.seconds = time.perf_counter() - t0
        return d
    cores = [frozenset(first["core"])]
    d.conflict = list(first["core"])
    _try_repairs(d, problem, cons, budget, cores, ex, progress)
    _conclude(d, problem, cons, budget, cores)
    d.seconds = time.perf_counter() - t0
    return d


def _add_counts(d: Diagnosis, counts: dict[str, int]) -> None:
    """Add ``counts`` (how checks were decided) to the diagnosis's counts."""
    for k, v in counts.items():
        d.counts[k] = d.counts.get(k, 0) + v


def _tally(d: Diagnosis, row: dict[str, Any], progress: Callable[[dict], None] | None) -> None:
    """Count one sub-solve (a :func:`test_drop` row) into the diagnosis, and tell
    ``progress``."""
    d.subsolves += 1
    d.counts[row["how"]] = d.counts.get(row["how"], 0) + 1
    _add_counts(d, row["counts"])
    if progress is not None:
        progress({"tried": d.subsolves, "cores": len(d.cores), "repairs": len(d.repairs),
                  "size": len(row["drop"])})


def _try_repairs(d: Diagnosis, problem: Problem, cons: list[Constraint], budget: dict[str, Any],
                 cores: list[frozenset[int]], ex, progress: Callable[[dict], None] | None) -> None:
    """Try the minimal hitting sets of ``cores`` by size, up to ``d.max_drop``, until a size
    gives a repair: each feasible set into ``d.repairs``, each new core into ``cores``, each
    undecided set into ``d.undecided``."""
    tried: set[frozenset[int]] = {frozenset()}
    undecided: list[frozenset[int]] = []
    workers = max(1, getattr(ex, "workers", 1))
    for size in range(1, d.max_drop + 1):
        while True:
            def skip(h):
                return h in tried or any(u <= h for u in undecided)

            todo = hitting_sets(cores, size, skip)
            if not todo:
                break
            # a few at a time: each failure's core prunes the rest
            batch = todo[:workers]
            tasks = [(problem, cons, tuple(sorted(h)), budget) for h in batch]
            for _, row in ex.imap(test_drop, tasks):
                h = frozenset(row["drop"])
                tried.add(h)
                _tally(d, row, progress)
                if row["kind"] == FEASIBLE:
                    d.repairs.append(tuple(sorted(h)))
                elif row["kind"] == INFEASIBLE:
                    core = frozenset(row["core"])
                    if core not in cores:
                        cores.append(core)
                else:
                    undecided.append(h)
                    d.undecided.append((tuple(sorted(h)), row["detail"]))
        if d.repairs:
            break


def _conclude(d: Diagnosis, problem: Problem, cons: list[Constraint], budget: dict[str, Any],
              cores: list[frozenset[int]]) -> None:
    """The diagnosis's repairs in order, its cores, whether its conflict is irreducible, and
    its status (with a note where no repair exists)."""
    d.repairs.sort()
    d.cores = [sorted(c) for c in cores]
    checker = Checker(problem, cons, budget)
    d.irreducible, d.unproven = checker.irreducible(d.conflict)
    _add_counts(d, checker.counts)
    if d.repairs:
        d.status = "repaired"
    elif d.undecided:
        d.status = "undecided"
    else:
        d.status = "no repair"
        d.note = (f"every set of at most {d.max_drop} measurements was proven to leave the "
                  "problem infeasible")
