"""The contractor interface (bounds/contractors.py): each contractor is sound on random boxes
around a known configuration, and contract() composes them: an extra contractor plugs in
without an edit of the loop, its emptiness empties the box, its reduction is kept."""

from __future__ import annotations

import numpy as np
import pytest

from locsolve.bounds.contract import Sweep, contract, make_plan, sweep
from locsolve.bounds.contractors import Contractor, Krawczyk, Smoothing, Step
from locsolve.bounds.newton import krawczyk
from locsolve.bounds.smoothing import smooth


def _box(seed: int, n: int, q: int, width: float):
    """A box of squared distances around a random configuration (scaled so the largest is 1)
    with every range padded by up to ``width``, and the configuration's squared distances."""
    rng = np.random.default_rng(seed)
    X = rng.standard_normal((n, q))
    S = ((X[:, None] - X[None]) ** 2).sum(-1)
    S /= S.max()
    pad = width * rng.random((n, n))
    pad = np.triu(pad, 1) + np.triu(pad, 1).T
    return np.maximum(S - pad, 0.0), S + pad, S


def _inside(lo, hi, S) -> bool:
    return bool((lo <= S + 1e-12).all() and (S <= hi + 1e-12).all())


@pytest.mark.parametrize("q", [2, 3])
@pytest.mark.parametrize("seed", range(8))
def test_every_contractor_keeps_the_configuration(q, seed):
    n = 6 if q == 2 else 7
    lo, hi, S = _box(seed, n, q, width=0.02 if seed % 2 else 0.2)
    plan = make_plan(n, q)
    contractors: list[Contractor] = [Smoothing(), Sweep(plan), Krawczyk(q)]
    for contractor in contractors:
        step = contractor(lo, hi)
        assert not step.empty, contractor.name
        if step.applied:
            assert _inside(step.lower, step.upper, S), contractor.name
        else:
            assert step.lower is lo and step.upper is hi


def test_the_contractors_are_the_functions_they_wrap():
    lo, hi, _ = _box(3, 7, 3, width=0.01)
    plan = make_plan(7, 3)
    slo, shi, conflict = smooth(lo, hi)
    step = Smoothing()(lo, hi)
    assert conflict is None and np.array_equal(step.lower, slo) and np.array_equal(step.upper, shi)
    wlo, whi, empty = sweep(plan, slo, shi)
    step = Sweep(plan)(slo, shi)
    assert not empty and np.array_equal(step.lower, wlo) and np.array_equal(step.upper, whi)
    k = krawczyk(wlo, whi, 3)
    step = Krawczyk(3)(wlo, whi)
    assert (k is None) == (not step.applied)
    if k is not None:
        assert np.array_equal(step.lower, k.lower) and step.steps == k.steps


def test_smoothing_names_the_triangle_that_empties_a_box():
    lo = np.array([[0.0, 1.0, 1.0], [1.0, 0.0, 16.0], [1.0, 16.0, 0.0]])
    step = Smoothing()(lo, lo.copy())  # 1 + 1 < 4: no triangle
    assert step.empty and step.conflict is not None


class _Recording:
    """An extra contractor: counts its calls, optionally pins one range to its truth."""

    name = "recording"

    def __init__(self, pin=None, empty_after=None):
        self.calls, self.pin, self.empty_after = 0, pin, empty_after

    def __call__(self, lower, upper) -> Step:
        self.calls += 1
        if self.empty_after is not None and self.calls >= self.empty_after:
            return Step(lower, upper, True)
        lo, hi = lower.copy(), upper.copy()
        if self.pin is not None:
            (i, k), value = self.pin
            lo[i, k] = lo[k, i] = max(lo[i, k], value - 1e-6)
            hi[i, k] = hi[k, i] = min(hi[i, k], value + 1e-6)
        return Step(lo, hi, False)


def test_an_extra_contractor_runs_after_every_sweep_and_its_reduction_is_kept():
    lo, hi, S = _box(5, 6, 2, width=0.1)
    plan = make_plan(6, 2)
    plain = contract(plan, lo, hi, stall=0.01, max_sweeps=50, floor=1e-12)
    pin = _Recording(pin=((0, 1), S[0, 1]))
    pinned = contract(plan, lo, hi, stall=0.01, max_sweeps=50, floor=1e-12, extra=[pin])
    assert pin.calls == pinned.sweeps >= 1
    assert pinned.upper[0, 1] - pinned.lower[0, 1] <= 2e-6 + 1e-15
    assert plain.upper[0, 1] - plain.lower[0, 1] > 1e-3  # the pin did it, not the sweep
    assert not pinned.empty and _inside(pinned.lower, pinned.upper, S)


def test_an_extra_contractor_that_empties_the_box_empties_the_contraction():
    lo, hi, _ = _box(6, 6, 2, width=0.1)
    plan = make_plan(6, 2)
    stopper = _Recording(empty_after=2)
    c = contract(plan, lo, hi, stall=0.0, max_sweeps=50, floor=1e-12, extra=[stopper])
    assert c.empty and stopper.calls == 2 and c.sweeps == 2
