"""Soundness of whole solves at n >= 30 points (issue 13): the truth is never cut away.

Generated sensor networks (``locsolve.generate.network``), 2-D of 30 and 50 points at about
10 neighbours each and 3-D of 30 points at about 12, seeded and each checked connected and
generically rigid; exact data (the truth on a power-of-2 grid, zero-width ranges) and
interval data (sigma = 1e-3, ranges stretched to the truth where the Gaussian draw left it
outside).  At these sizes the reduced ranges reach many internal units, where an absolute
widening (``numerics.ATOL``) may no longer cover the rounding.  Every solve must keep the
truth's squared distances inside one of its solution boxes or, when a budget or a stop ended
it, inside a solution or pending box; for exact data the solution holding the truth is also
certified.

The slack of the check is 1e-12 relative plus 1e-12 absolute (``inside`` with rtol 1e-12, in
problem units, where squared distances are at most 2 or 3): the truth's worst excess over a
solution box of these exact solves is about 2e-16 relative (one rounding of the unit change
to internal units and back), while their solution boxes are 1e-11 to 1e-9 (relative) wide
on the unmeasured pairs: a truth pushed 1e-10 (relative) past a box's end is outside, and
at 1e-11 nearly always.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from test_chosen_combinations import inside, truth_of

from locsolve.bnp import solve
from locsolve.generate import network
from locsolve.graph import is_connected, rigidity

#: rtol of ``inside``: its slack is RTOL * (1 + |s|) (see the module docstring)
RTOL = 1e-12


def radius_for(n: int, q: int) -> float:
    """The sensing radius of about 10 (2-D) or 12 (3-D) neighbours, as
    ``scripts/bench_scale.py`` takes it."""
    if q == 2:
        return 1.15 * math.sqrt(10.0 / ((n - 1) * math.pi))
    return 1.2 * (12.0 / ((n - 1) * 4.0 / 3.0 * math.pi)) ** (1.0 / 3.0)


def rigid_network(n: int, q: int, noise: float, seed: int):
    """The network and its truth's squared distances; asserts it is connected and rigid (so
    that it is solved as a whole, not by components)."""
    p = network(n, q, radius=radius_for(n, q), noise_distance=noise, seed=seed)
    assert is_connected(p.measured) and rigidity(p.measured, q).rigid, (n, q, seed)
    return p, truth_of(p)


def containing_truth(p, s):
    """``p`` with each measured range that misses the truth (a noise draw beyond 3 sigma)
    stretched to it, one unit in the last place beyond; unchanged when none misses it."""
    m = p.measured
    low, high = m & (s < p.lower), m & (s > p.upper)
    lower = np.where(low, np.maximum(np.nextafter(s, -np.inf), 0.0), p.lower)
    upper = np.where(high, np.nextafter(s, np.inf), p.upper)
    q = replace(p, lower=lower, upper=upper)
    assert inside(s[m], q.lower[m], q.upper[m], 0.0)
    return q


def held(r, s) -> str | None:
    """Where the solve kept the truth: a solution, or (a search that stopped) a pending box
    of its tree; None when nowhere."""
    if r.tree is not None:  # the solution boxes themselves, not the hulls of merged ones
        for j, t in enumerate(r.tree):
            if t.kind == "solution" and inside(s, t.lower, t.upper, RTOL):
                return f"solution box {j}"
    else:
        for k, x in enumerate(r.solutions):
            if inside(s, x.lower, x.upper, RTOL):
                return f"solution {k}"
    if r.status == "incomplete":
        for j, t in enumerate(r.tree):
            if t.kind == "pending" and inside(s, t.lower, t.upper, RTOL):
                return f"pending box {j}"
    return None


def excess(s, lo, hi):
    """The pair whose range the truth misses most, relative to its size: (i, k, excess)."""
    e = np.maximum(lo - s, s - hi) / (1.0 + np.abs(s))
    np.fill_diagonal(e, -np.inf)
    i, k = np.unravel_index(int(np.argmax(e)), e.shape)
    return int(i), int(k), float(e[i, k])


def lost(r, s) -> str:
    """For the message of a failure: the deepest box of the tree that still holds the truth,
    and the pair its child boxes (or the reduced root) cut it at."""
    tree = r.tree or []
    holding = [j for j, t in enumerate(tree) if inside(s, t.lower, t.upper, RTOL)]
    if not holding:
        lo, hi = r.reduced if r.reduced is not None else r.smoothed
        return f"the root reduction cut it: pair {excess(s, lo, hi)}"
    j = max(holding, key=lambda j: tree[j].depth)
    kids = [(c, excess(s, t.lower, t.upper)) for c, t in enumerate(tree) if t.parent == j]
    return (f"deepest box holding it: node {j} ({tree[j].kind}, depth {tree[j].depth}); "
            f"its children (node, (i, k, excess)): {kids}")


def check(s, r, what):
    """The solve ``r`` kept the truth ``s`` (and it was solved as one network)."""
    assert r.components is None, what
    assert r.status in ("complete", "incomplete"), f"{what}: {r.status}, {r.infeasible_reason}"
    assert held(r, s) is not None, f"truth lost ({what}, {r.status}): {lost(r, s)}"


# (q, n, seed): the first three seeds from 0 of each size whose network is connected and rigid
EXACT = [(2, 30, 1), (2, 30, 2), (2, 30, 3), (2, 50, 1), (2, 50, 3), (2, 50, 4),
         (3, 30, 1), (3, 30, 2), (3, 30, 3)]


@pytest.mark.parametrize("q,n,seed", EXACT)
def test_exact_networks_keep_the_truth(q, n, seed):
    """Exact data: the truth is inside a solution box (these searches end within a few
    boxes; should the budget stop one, inside a pending box)."""
    p, s = rigid_network(n, q, 0.0, seed)
    r = solve(p, max_boxes=200, time_limit=30, certify=False, save_tree=True)
    check(s, r, (q, n, seed))


# (q, n, seed, max_boxes): 3-D and 2-D at 50 points with a small box budget (their boxes take
# 0.1-1 s; 2-D 50 points seed 4 has four solutions and seven boxes: stopped after four, some
# pending)
INTERVAL = [(2, 30, 1, 100), (2, 30, 2, 100), (2, 30, 3, 100),
            (3, 30, 1, 12), (3, 30, 2, 12), (3, 30, 3, 12),
            (2, 50, 1, 8), (2, 50, 4, 4)]


@pytest.mark.parametrize("q,n,seed,max_boxes", INTERVAL)
def test_interval_networks_keep_the_truth(q, n, seed, max_boxes):
    """Interval data (value +- 3 sigma, sigma 1e-3), the truth inside every input range
    (2-D 50 points seed 1 needs a range stretched to it): the truth is inside a solution box,
    or a pending box of a search stopped by its budget."""
    p, s = rigid_network(n, q, 1e-3, seed)
    p = containing_truth(p, s)
    r = solve(p, max_boxes=max_boxes, time_limit=30, certify=False, save_tree=True)
    check(s, r, (q, n, seed))


def stopper(after_boxes: int, sweeps: int):
    """(should_stop, progress) of a solve that stops once ``after_boxes`` boxes are done and
    the next one has had ``sweeps`` reduction sweeps (``should_stop`` is polled before each
    box and each sweep); that box is left pending, partly reduced."""
    state = {"boxes": 0, "polls": 0}

    def progress(done, pending, solutions):
        state["boxes"] = done

    def should_stop():
        if state["boxes"] < after_boxes:
            return False
        state["polls"] += 1
        return state["polls"] > sweeps + 1

    return should_stop, progress


@pytest.mark.parametrize("q,n,seed,stops", [(2, 50, 4, [(0, 1), (0, 3), (1, 2), (4, 2)]),
                                            (3, 30, 1, [(0, 1), (0, 3)])])
def test_stopped_searches_keep_the_truth_pending(q, n, seed, stops):
    """Exact data, searches stopped early: by a budget of one box (2-D), and by a stop a few
    sweeps into the root or a later box.  The truth is in a pending (or solution) box.  The
    2-D network has four isolated solutions (each certified unique), so its search takes at
    least seven boxes and every one of these stops leaves it incomplete; the 3-D stops end the
    root's reduction after at most three sweeps."""
    p, s = rigid_network(n, q, 0.0, seed)
    if q == 2:
        r = solve(p, max_boxes=1, certify=False, save_tree=True)
        assert r.status == "incomplete" and r.stats.boxes_pending == 2
        check(s, r, (q, n, seed, "max_boxes=1"))
    for after_boxes, sweeps in stops:
        should_stop, progress = stopper(after_boxes, sweeps)
        r = solve(p, certify=False, save_tree=True, should_stop=should_stop, progress=progress)
        what = (q, n, seed, f"stopped {sweeps} sweeps into box {after_boxes}")
        assert r.status == "incomplete", what
        check(s, r, what)


@pytest.mark.parametrize("q,n,seed", [(2, 30, 3), (2, 50, 4), (3, 30, 1)])
def test_exact_solutions_holding_the_truth_are_certified(q, n, seed):
    """With certify on (the default), the solution of exact data whose box holds the truth is
    proved: unique (over-determined exact data) or at least feasible."""
    p, s = rigid_network(n, q, 0.0, seed)
    r = solve(p, max_boxes=200)  # no time limit: it would also cut the certificates short
    check(s, r, (q, n, seed))
    assert r.status == "complete"
    for x in r.solutions:
        if inside(s, x.lower, x.upper, RTOL):
            assert x.certified in ("unique", "feasible"), (x.certified, x.certified_reason)
