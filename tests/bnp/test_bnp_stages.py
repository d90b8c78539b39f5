"""The staged solver: prepare -> search -> finish, serial and split over workers agree.

A complete search visits the same tree whichever worker takes which subtree (boxes are named
by their path), so serial and split results must be identical; a budget-stopped one must agree
on status and flex verdict and never spend more than its budget.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve import generate
from locsolve.bnp import Status, solve
from locsolve.bnp.box import Box
from locsolve.bnp.finish import finish
from locsolve.bnp.prepare import prepare
from locsolve.bnp.search import Budget, search
from locsolve.bnp.split import split_solve
from locsolve.bounds.contract import contract
from locsolve.executors import executor
from locsolve.io import load_problem
from locsolve.options import Options


@pytest.fixture(scope="module", params=["serial", "processes", "dask"])
def ex(request):
    kw = {"serial": {"jobs": 1}, "processes": {"jobs": 2},
          "dask": {"scheduler": "local", "jobs": 2}}[request.param]
    with executor(**kw) as e:
        yield e


def _consistent(r) -> None:
    """Status, stop reason and pending count always agree."""
    incomplete = r.status == Status.INCOMPLETE
    assert incomplete == (r.stats.boxes_pending > 0) == (r.stop_reason is not None), (
        r.status, r.stats.boxes_pending, r.stop_reason)


@pytest.mark.parametrize("name", ["octahedral", "robots6-free", "robots6",
                                  "infeasible-triangle", "infeasible-planar-k4"])
def test_split_equals_serial_on_complete_and_infeasible_problems(ex, name):
    p = load_problem(PROBLEMS / f"{name}.yaml")
    serial = solve(p, save_tree=True)
    split = split_solve(p, ex, parts=4, save_tree=True)
    for r in (serial, split):
        _consistent(r)
    assert split.status == serial.status != Status.INCOMPLETE
    assert [s.boxes for s in split.solutions] == [s.boxes for s in serial.solutions]
    assert split.looks_continuous == serial.looks_continuous
    assert split.infeasible_reason == serial.infeasible_reason
    for a, b in zip(split.solutions, serial.solutions):  # the same boxes, in the same order
        assert np.array_equal(a.lower, b.lower) and np.array_equal(a.upper, b.upper)
    # the same tree: every box, its kind and its parent
    assert split.stats.boxes_total == serial.stats.boxes_total
    assert [(t.parent, t.depth, t.kind) for t in split.tree] == [
        (t.parent, t.depth, t.kind) for t in serial.tree]
    if serial.reduced is not None:
        assert np.array_equal(split.reduced[0], serial.reduced[0])


def _flexible_network():
    # 7 points with few pairs: not rigid in 2-D (checked below), so the solutions form a continuum
    p = generate.network(7, 2, radius=0.45, noise_distance=0.003, seed=3)
    from locsolve.graph import rigidity

    assert not rigidity(p.measured, 2).rigid
    return p


@pytest.mark.parametrize("case", ["fourbar", "flexible", "noisy"])
def test_split_agrees_with_serial_on_flexes_and_budget_stopped_runs(ex, case):
    if case == "fourbar":
        p, options = load_problem(PROBLEMS / "fourbar-flex.yaml"), {}
    elif case == "flexible":
        p, options = _flexible_network(), {"max_boxes": 200, "tolerance": 1e-3}
    else:  # the example: a tolerance far below the noise, stopped by the budget
        p = generate.network(7, 2, radius=0.9, noise_distance=0.003, seed=0)
        options = {"max_boxes": 300, "tolerance": 1e-4}
    serial = solve(p, **options)
    split = split_solve(p, ex, parts=4, **options)
    budget = Options.from_problem(p, **options).max_boxes
    for r in (serial, split):
        _consistent(r)
        assert r.stats.boxes_total <= budget
    assert split.status == serial.status == Status.INCOMPLETE
    assert split.looks_continuous == serial.looks_continuous
    # one region, not several "isolated" solutions because workers cut it
    assert len(split.solutions) <= max(1, len(serial.solutions))


@pytest.mark.parametrize("max_boxes", [1, 2, 3, 7, 22])
def test_split_never_spends_more_than_the_global_budget(max_boxes):
    p = load_problem(PROBLEMS / "octahedral.yaml")
    with executor(jobs=1) as ex:
        r = split_solve(p, ex, parts=4, max_boxes=max_boxes)
    _consistent(r)
    assert r.stats.boxes_total == max_boxes and r.status == Status.INCOMPLETE


def test_serial_is_prepare_search_finish():
    p = load_problem(PROBLEMS / "robots6.yaml")
    setup = prepare(p, Options.from_problem(p))
    record = search(setup, [Box(*setup.root)], Budget.of(setup))
    r = finish(p, setup, [record])
    s = solve(p)
    assert r.status == s.status and len(r.solutions) == len(s.solutions) == 1
    assert np.array_equal(r.solutions[0].lower, s.solutions[0].lower)
    # the search of two halves of the root, finished together, is the search of the root
    first = search(setup, [Box(*setup.root)], Budget.of(setup, 1))
    halves = [search(setup, [b], Budget.of(setup)) for b in first.pending]
    first.pending = []
    r2 = finish(p, setup, [first] + halves)
    assert r2.stats.boxes_total == s.stats.boxes_total
    assert np.array_equal(r2.solutions[0].upper, s.solutions[0].upper)


def _near_pose_box(p, setup, pose):
    """The box around one pose of the manipulator, unknown pairs widened by 1: it takes
    hundreds of sweeps to reduce (projection contracts linearly near this pose)."""
    lo = np.where(p.measured, p.lower, np.maximum(pose.lower - 1.0, 0.0)) / setup.scale
    hi = np.where(p.measured, p.upper, pose.upper + 1.0) / setup.scale
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    return lo, hi


def test_a_stop_bites_inside_a_long_reduction():
    """The poll comes before every sweep: a stop mid-reduction leaves the box pending, sound.
    (Projection alone: the Newton endgame would reduce this box in two sweeps.)"""
    p = load_problem(PROBLEMS / "octahedral.yaml")
    setup = prepare(p, Options.from_problem(p, newton=False))
    poses = solve(p).solutions
    lo, hi = _near_pose_box(p, setup, poses[-1])
    full = contract(setup.plan, lo, hi, stall=0.01, max_sweeps=1000, floor=setup.floor)
    assert full.sweeps > 100  # a long reduction
    calls = []
    c = contract(setup.plan, lo, hi, stall=0.01, max_sweeps=1000, floor=setup.floor,
                 stop=lambda: calls.append(1) or len(calls) > 3)
    assert c.stopped and c.sweeps == 3 and not c.empty
    polls = []
    record = search(setup, [Box(lo, hi)], Budget.of(setup, should_stop=lambda: (
        polls.append(1) or len(polls) > 5) and "interrupted by SIGINT"))
    assert record.stats.boxes_total == 0 and record.stats.reductions == 4
    assert len(record.pending) == 1 and record.stop_reason == "interrupted by SIGINT"
    r = finish(p, setup, [record])
    assert r.status == Status.INCOMPLETE and r.stats.boxes_pending == 1
    # the partly reduced box still holds its pose
    plo, phi = record.pending[0].lower * setup.scale, record.pending[0].upper * setup.scale
    assert (plo <= poses[-1].lower + 1e-9).all() and (poses[-1].upper <= phi + 1e-9).all()


def test_an_interrupted_search_keeps_every_solution_in_its_boxes():
    """Stopped after any number of polls, the solution and pending boxes cover every pose."""
    p = load_problem(PROBLEMS / "octahedral.yaml")
    setup = prepare(p, Options.from_problem(p))
    poses = solve(p).solutions
    for after in (1, 2, 5, 17, 60):
        polls = []
        record = search(setup, [Box(*setup.root)], Budget.of(
            setup, should_stop=lambda polls=polls, after=after: polls.append(1) or len(polls) > after))
        r = finish(p, setup, [record])
        _consistent(r)
        boxes = [(b.lower * setup.scale, b.upper * setup.scale)
                 for b in record.solutions + record.pending]
        for pose in poses:
            assert any((lo <= pose.lower + 1e-9).all() and (pose.upper <= hi + 1e-9).all()
                       for lo, hi in boxes), after


def test_solver_seed_takes_effect():
    p = generate.network(14, 2, radius=0.6, noise_distance=0.001, seed=2)
    a = prepare(p, Options.from_problem(p, seed=0)).plan.order
    b = prepare(p, Options.from_problem(p, seed=1)).plan.order
    assert a is not None and not np.array_equal(a, b)


def test_the_time_limit_bites_inside_the_root_reduction_of_a_large_network():
    """The issue's 100-point network (not even connected): the root's reduction never ended and
    the time limit was looked at only between boxes (17 minutes).  Now it is polled before every
    sweep: the solve stops soon after its limit (the bound is generous: a loaded machine)."""
    import time

    p = generate.network(100, 2, radius=0.22, noise_distance=0.001, seed=3)
    t0 = time.perf_counter()
    r = solve(p, time_limit=1.0)
    elapsed = time.perf_counter() - t0
    assert r.status == Status.INCOMPLETE and r.stop_reason == "time limit reached (1 s)"
    assert r.stats.boxes_pending >= 1
    assert elapsed < 15.0, elapsed
