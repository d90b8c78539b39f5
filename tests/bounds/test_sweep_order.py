"""The per-box cost of a search (issue: fewer sweeps and cheaper Newton steps per box), sound.

- the ordered (Gauss-Seidel) sweep that ``contract`` runs: the compiled kernel against
  ``sweep_numpy(..., ordered=True)`` bit for bit, and the truth kept by every ordered sweep;
- the compiled projection along one axis that the Krawczyk step's coordinate box uses
  (``newton.project_axis``) against numpy's ``projection.project``, bit for bit;
- the Krawczyk step with its least-squares weights 1 / width^2 and the slopes of the quadratic
  distance equations: quadratic near an exact framework's solution (one step from 1e-8 to
  below 1e-10 of the scale), and never cuts the truth;
- a box's halves inherit the width up to which Newton is tried (``Contraction.retry``), in a
  serial search and in one split over workers alike.
"""

from __future__ import annotations

import numpy as np
import pytest
from test_bnp_soundness import inside, random_problem
from test_sweep_kernel import built, compare_sweeps, draw  # noqa: F401  (built: a fixture)

from locsolve.bnp import solve
from locsolve.bnp.split import split_solve
from locsolve.bounds import kernel
from locsolve.bounds.contract import contract, make_plan, sweep
from locsolve.bounds.newton import coordinate_box, krawczyk, project_axis
from locsolve.bounds.projection import axes_of, project
from locsolve.bounds.smoothing import smooth
from locsolve.embed import squared_distances
from locsolve.executors import executor
from locsolve.generate import framework

try:
    from locsolve.bounds import _sweep
except ImportError:  # reported by test_sweep_kernel.test_kernel_is_built
    _sweep = None

# the kernel's tests fail, not skip, where pip could not build it (test_sweep_kernel.built)
needs_kernel = pytest.mark.usefixtures("built")


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
@pytest.mark.parametrize("mode,subset", [("monotone", None), ("interval", None), ("monotone", 3)])
def test_ordered_sweep_is_bitwise_numpy(q, mode, subset):
    """Six ordered sweeps from each smoothed root, the next from numpy's result, then random
    sub-boxes (most of them empty somewhere): the kernel and numpy agree bit for bit, the
    first axis that empties the box included."""
    emptied = 0
    for seed in range(20):
        n, orientations, lo, hi, ok = draw(300 * q + seed, q)
        if not ok:
            continue
        plan = make_plan(n, q, orientations, mode=mode, axes_per_sweep=subset, seed=seed)
        emptied += compare_sweeps(plan, lo, hi, seed, steps=6, ordered=True)
    assert emptied >= 5, emptied


@needs_kernel
def test_ordered_sweep_rejects_pivots_and_other_masks():
    n, orientations, lo, hi, _ = draw(5, 3)
    plan = make_plan(n, 3, orientations)
    ptr, ent = plan.sign_table()
    out = np.empty_like(lo), np.empty_like(hi)
    sel = np.arange(3, dtype=np.int64)
    piv = np.full((3, 1), -1, dtype=np.int32)
    with pytest.raises(ValueError, match="no pivots"):
        _sweep.sweep(lo, hi, *out, 2, True, sel, ptr, ent, kernel.CONSTANTS, piv, 1)
    with pytest.raises(ValueError, match="0 or 1"):
        _sweep.sweep(lo, hi, *out, 2, True, None, ptr, ent, kernel.CONSTANTS, None, 3)


@pytest.mark.parametrize("q", [1, 2, 3])
def test_ordered_sweeps_keep_the_truth(q, kernel):
    """As test_bnp_soundness's Jacobi sweeps: ordered sweeps never cut the truth, and they do
    real work."""
    halved = 0
    for seed in range(30):
        p, s = random_problem(5000 + 1000 * q + seed, q)
        scale = p.upper[p.measured].max()
        lo, hi, conflict = smooth(p.lower / scale, p.upper / scale)
        assert conflict is None, seed
        width = (hi - lo).sum()
        plan = make_plan(p.n, q, p.orientations)
        for step in range(6):
            lo, hi, empty = sweep(plan, lo, hi, ordered=True)
            assert not empty, f"sweep {step} emptied a box holding the truth (seed {seed})"
            assert inside(s / scale, lo, hi), f"sweep {step} cut the truth (seed {seed})"
        halved += (hi - lo).sum() < 0.5 * width
    assert halved >= 5, halved


def _to_fixpoint(plan, lo, hi, ordered: bool):
    """Sweeps until none shrinks a range by more than 1 %: (lower, upper, sweeps)."""
    for k in range(1, 301):
        nlo, nhi, empty = sweep(plan, lo, hi, ordered=ordered)
        assert not empty
        w0, w1 = hi - lo, nhi - nlo
        big = w0 > 1e-10
        lo, hi = nlo, nhi
        if not big.any() or ((w0 - w1)[big] / w0[big]).max() < 0.01:
            return lo, hi, k
    return lo, hi, 300


@pytest.mark.parametrize("q", [2, 3])
def test_ordered_sweeps_reach_the_fixpoint_in_fewer_sweeps(q):
    """The ordered sweep is a reordering, not a weaker reduction: from the roots of random
    frameworks, sweeps to a fixpoint end as narrow as Jacobi sweeps (within 5 % of the total
    width) in fewer sweeps."""
    ordered = jacobi = 0
    w_ordered = w_jacobi = 0.0
    for seed in range(6):
        p = framework(7, q, seed=seed)
        scale = p.upper[p.measured].max()
        lo, hi, _ = smooth(p.lower / scale, p.upper / scale)
        plan = make_plan(p.n, q)
        lo_o, hi_o, k_o = _to_fixpoint(plan, lo, hi, True)
        lo_j, hi_j, k_j = _to_fixpoint(plan, lo, hi, False)
        ordered, jacobi = ordered + k_o, jacobi + k_j
        w_ordered, w_jacobi = w_ordered + (hi_o - lo_o).sum(), w_jacobi + (hi_j - lo_j).sum()
    assert ordered < jacobi, (ordered, jacobi)
    assert w_ordered <= 1.05 * w_jacobi, (w_ordered, w_jacobi)


@needs_kernel
def test_projection_of_one_axis_is_bitwise_numpy(monkeypatch):
    """newton.project_axis (the kernel's project) against numpy's project along that axis:
    child, t_i and the axis length, bit for bit, for every axis of random boxes (exact, tight,
    wide and unknown ranges; collinear points and axes near MIN_AXIS)."""
    for seed in range(40):
        q = 2 + seed % 2
        n, _, lo, hi, ok = draw(9000 + seed, q)
        if not ok:
            continue
        a_all, b_all, _ = axes_of(n)
        for ax, (a, b) in enumerate(zip(a_all, b_all)):
            got = project_axis(lo, hi, int(a), int(b))
            c1, c2, info = project(lo[None], hi[None], sel=np.array([ax]))
            want = (c1[0], c2[0], (info.T[0][0, 0], info.T[1][0, 0]),
                    (info.D[0][0, 0], info.D[1][0, 0]))
            for g, w, what in ((got[0], want[0], "child lo"), (got[1], want[1], "child hi"),
                               (got[2][0], want[2][0], "t lo"), (got[2][1], want[2][1], "t hi"),
                               (got[3][0], want[3][0], "D lo"), (got[3][1], want[3][1], "D hi")):
                g, w = np.asarray(g), np.asarray(w)
                same = (g == w) | (np.isnan(g) & np.isnan(w))
                assert same.all(), f"seed {seed} axis {a}-{b}: {what} differs"
    # and without the kernel, numpy's own
    monkeypatch.setattr(kernel, "compiled", None)
    n, _, lo, hi, _ = draw(9001, 3)
    got = project_axis(lo, hi, 0, 1)
    c1, _, info = project(lo[None], hi[None], sel=np.array([0]))
    assert np.array_equal(got[0], c1[0]) and np.array_equal(got[2][0], info.T[0][0, 0])


def _near_solution(q: int, n: int, seed: int, width: float):
    """An exact framework's box around its truth: measured pairs exact, the others widened by
    ``width`` (internal units) on both sides."""
    p = framework(n, q, seed=seed)
    scale = float(p.upper[p.measured].max())
    s = squared_distances(p.truth) / scale
    loose = ~p.measured
    np.fill_diagonal(loose, False)
    lo = np.where(loose, np.maximum(s - width, 0.0), p.lower / scale)
    hi = np.where(loose, s + width, p.upper / scale)
    np.fill_diagonal(lo, 0.0)
    np.fill_diagonal(hi, 0.0)
    return lo, hi, s


@pytest.mark.parametrize("q,n,seed", [(2, 7, 1), (2, 8, 3), (3, 7, 0), (3, 8, 1)])
def test_krawczyk_is_quadratic_near_an_exact_solution(q, n, seed):
    """With weights 1 / width^2 the unmeasured pairs' wide ranges do not enter the residual
    (weights 1 / width let them, and the step then contracts only linearly: 1e-8 -> 1e-8 on
    the 8-point framework of 64 embeddings), and the slopes halve the Jacobian's radius: one
    step takes a box 1e-8 wide around the truth below 1e-10, keeping the truth."""
    lo, hi, s = _near_solution(q, n, seed, 1e-8)
    step = krawczyk(lo, hi, q)
    assert step is not None and not step.empty
    assert inside(s, step.lower, step.upper, rtol=1e-12)
    assert (step.upper - step.lower).max() < 1e-10, (step.upper - step.lower).max()


@pytest.mark.parametrize("q", [2, 3])
def test_krawczyk_keeps_the_truth_on_wider_boxes(q):
    """Boxes around the truth of random frameworks from 1e-6 to 1e-2 wide: the step never
    cuts the truth, and it contracts most of the narrower ones."""
    contracted = 0
    for seed in range(12):
        for width in (1e-6, 1e-4, 1e-2):
            lo, hi, s = _near_solution(q, 6 + seed % 3, seed, width)
            box = coordinate_box(lo, hi, q)
            step = krawczyk(lo, hi, q)
            if box is None or step is None:
                continue
            assert not step.empty, (seed, width)
            assert inside(s, step.lower, step.upper, rtol=1e-12), (seed, width)
            contracted += width < 1e-3 and (step.upper - step.lower).max() < 0.5 * 2 * width
    assert contracted >= 12, contracted


def test_halves_inherit_the_newton_width():
    """A box where a Newton step gained nothing passes the halved width on: its halves, hardly
    narrower, do not try again in vain; the contraction says which width it ended with."""
    lo, hi, _ = _near_solution(3, 8, 1, 2e-3)
    plan = make_plan(8, 3)
    c = contract(plan, lo, hi, stall=0.05, max_sweeps=50, floor=1e-10, newton_slow=0.8)
    assert c.retry is not None and c.retry <= 0.1
    again = contract(plan, lo, hi, stall=0.05, max_sweeps=50, floor=1e-10, newton_slow=0.8,
                     newton_retry=0.0)
    assert again.newton == 0  # no box is narrower than 0: Newton never tried
    assert np.all(again.lower <= c.upper) and np.all(c.lower <= again.upper)


@pytest.mark.parametrize("jobs", [1, 2])
def test_split_search_equals_serial_with_inherited_newton_widths(jobs):
    """The search split over workers takes each pending box's Newton width along (the
    record's ``retry``): the same boxes, Newton steps and solutions as the serial search."""
    p = framework(8, 3, seed=0)
    serial = solve(p, certify=False)
    with executor(jobs=jobs) as ex:
        split = split_solve(p, ex, parts=4, certify=False)
    assert split.stats.boxes_total == serial.stats.boxes_total
    assert split.stats.newton == serial.stats.newton
    assert split.stats.reductions == serial.stats.reductions
    assert len(split.solutions) == len(serial.solutions)
    for a, b in zip(split.solutions, serial.solutions):
        assert np.array_equal(a.lower, b.lower) and np.array_equal(a.upper, b.upper)
