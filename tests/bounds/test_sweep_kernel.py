"""The compiled sweep (locsolve.bounds._sweep) against the numpy one (sweeps.sweep_numpy).

The kernel runs the numpy pipeline's floating-point operations in the same order, so the two
must agree bit for bit: bounds (NaN where numpy has NaN, in emptied boxes), emptiness, over
random boxes in 1-3 dimensions (exact, tight, wide and unknown ranges, orientation signs, a
subset of the axes per sweep, both projection modes), degenerate ones (collinear points, axes
shorter than MIN_AXIS or just above it, boxes that empty), boxes outside the kernel's fast path
(huge, infinite or NaN bounds), both row kernels of the line reduction (AVX2 and scalar), and
whole solves.  numpy's pipeline itself is checked against the plain loops of tests/reference.py
(test_projection_reference.py, test_bnp_kernels.py).  Every draw is seeded.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.bounds import contract, kernel
from locsolve.bounds.contract import make_plan, sweep_numpy
from locsolve.bounds.smoothing import smooth
from locsolve.embed import orientation_sign, squared_distances
from locsolve.io import load_problem
from locsolve.numerics import MIN_AXIS
from locsolve.problem import Orientation

try:
    from locsolve.bounds import _sweep
except ImportError:  # reported by test_kernel_is_built
    _sweep = None

BUILT = "locsolve.bounds._sweep was not built: is a C compiler installed? (see test_kernel_is_built)"


@pytest.fixture
def built():
    """The kernel's tests fail, not skip, where pip could not build it."""
    assert _sweep is not None, BUILT


needs_kernel = pytest.mark.usefixtures("built")


def test_kernel_is_built():
    """``pip install`` builds the kernel where a C compiler is found (setup.py); without it
    locsolve runs the numpy pipeline, about ten times slower on small problems."""
    assert _sweep is not None, "locsolve.bounds._sweep was not built: is a C compiler installed?"
    if os.environ.get("LOCSOLVE_KERNEL", "").lower() != "numpy":
        assert kernel.compiled is _sweep and kernel.name() == "compiled"


def isas():
    if _sweep is None:
        return []
    out = ["scalar"]
    prev = _sweep.isa()
    try:
        _sweep.set_isa("avx2")
        out.append("avx2")
    except ValueError:
        pass
    finally:
        _sweep.set_isa(prev)
    return out


@pytest.fixture(params=isas() or ["none"])
def isa(request):
    assert _sweep is not None, BUILT
    prev = _sweep.set_isa(request.param)
    yield request.param
    _sweep.set_isa(prev)


def compiled_sweep(plan, lo, hi, part, ordered: bool = False):
    ptr, ent = plan.sign_table()
    out_lo, out_hi = np.empty_like(lo), np.empty_like(hi)
    extra = (None, 1) if ordered else ()  # no chosen pivots, Gauss-Seidel order
    empty = _sweep.sweep(np.ascontiguousarray(lo), np.ascontiguousarray(hi), out_lo, out_hi,
                         plan.levels, plan.mode == "monotone", plan.axes(part), ptr, ent,
                         kernel.CONSTANTS, *extra)
    return out_lo, out_hi, empty


def compare_sweeps(plan, lo, hi, seed: int, steps: int, ordered: bool = False) -> int:
    """``steps`` sweeps from ``lo, hi``, compiled against numpy, each from numpy's result (an
    emptied box ends them), then three random sub-boxes of the last box (many empty somewhere
    inside): every result bit for bit the same.  Returns how many emptied."""
    emptied = 0
    rng = np.random.default_rng(seed)
    for step in range(steps):
        want = sweep_numpy(plan, lo, hi, part=step, ordered=ordered)
        assert_same(compiled_sweep(plan, lo, hi, step, ordered), want, f"seed {seed} step {step}")
        if want[2]:
            emptied += 1
            break
        lo, hi = want[0], want[1]
    for rep in range(3):
        u, v = rng.random(lo.shape), rng.random(lo.shape)
        u, v = np.triu(u, 1) + np.triu(u, 1).T, np.triu(v, 1) + np.triu(v, 1).T
        a, b = lo + (hi - lo) * np.minimum(u, v), lo + (hi - lo) * np.maximum(u, v)
        want = sweep_numpy(plan, a, b, part=rep, ordered=ordered)
        emptied += bool(want[2])
        assert_same(compiled_sweep(plan, a, b, rep, ordered), want, f"seed {seed} sub-box {rep}")
    return emptied


def assert_same(got, want, what):
    g_lo, g_hi, g_empty = got
    w_lo, w_hi, w_empty = want
    assert g_empty == w_empty, f"{what}: empty {g_empty} != {w_empty}"
    for g, w, side in ((g_lo, w_lo, "lower"), (g_hi, w_hi, "upper")):
        same = (g == w) | (np.isnan(g) & np.isnan(w))
        assert same.all(), (f"{what}: {side} differs at {np.argwhere(~same)[:3].tolist()}: "
                            f"{g[~same][:3]} != {w[~same][:3]}")


def draw(seed, q):
    """A random problem around a configuration and its smoothed root box (internal units)."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(q + 2, q + 6))
    X = rng.uniform(-1, 1, (n, q))
    shape = rng.choice(["generic", "collinear", "short", "near-short"])
    if shape == "collinear":
        X = X[:1] + rng.uniform(-1, 1, (n, 1)) * rng.normal(size=(1, q))
    elif shape in ("short", "near-short"):
        i, k = rng.choice(n, 2, replace=False)
        v = rng.normal(size=q)
        X[k] = X[i] + (0.3 if shape == "short" else 3.0) * MIN_AXIS * v / np.linalg.norm(v)
    s = squared_distances(X)
    kind = rng.choice(["exact", "tight", "wide"])
    width = {"exact": 0.0, "tight": 1e-3, "wide": 0.05}[kind]
    w = width * (s + s.max() * 0.01) * rng.random((n, n))
    meas = np.triu(rng.random((n, n)) < 0.75, 1)
    meas = meas | meas.T
    umax = 2.0 * np.sqrt(s.max()) + 1.0
    lo = np.where(meas, np.maximum(s - w * rng.random((n, n)), 0.0), 0.0)
    hi = np.where(meas, s + w * rng.random((n, n)), umax**2)
    lo, hi = np.triu(lo, 1) + np.triu(lo, 1).T, np.triu(hi, 1) + np.triu(hi, 1).T
    orientations = []
    for _ in range(int(rng.integers(0, 4))):
        pts = [int(x) for x in rng.permutation(n)[: q + 2]]
        sign = orientation_sign(X, pts[:q], pts[q:])
        if rng.random() < 0.2:
            sign = -sign  # a wrong sign: boxes that empty
        orientations.append(Orientation(tuple(pts[:q]), (pts[q], pts[q + 1]), sign))
    scale = hi[meas].max() if meas.any() else 1.0
    lo, hi, conflict = smooth(lo / scale, hi / scale)
    return n, orientations, lo, hi, conflict is None


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
@pytest.mark.parametrize("mode,subset", [("monotone", None), ("interval", None), ("monotone", 3)])
def test_compiled_sweep_is_bitwise_numpy(q, mode, subset, isa):
    """Eight sweeps from each smoothed root, each compared, the next from numpy's result (an
    emptied box ends the draw); then random sub-boxes, which mostly empty."""
    emptied = 0
    for seed in range(25):
        n, orientations, lo, hi, ok = draw(100 * q + seed, q)
        if not ok:
            continue
        plan = make_plan(n, q, orientations, mode=mode, axes_per_sweep=subset, seed=seed)
        emptied += compare_sweeps(plan, lo, hi, seed, steps=8)
    assert emptied >= 5, emptied  # the emptiness paths ran too


@needs_kernel
@pytest.mark.parametrize("q", [2, 3])
@pytest.mark.parametrize("mode", ["monotone", "interval"])
@pytest.mark.parametrize("bad", ["huge", "inf", "nan"])
def test_boxes_outside_the_fast_path(q, mode, bad, isa):
    """Bounds above 1e30, infinite or NaN: the kernel runs NaN-exact throughout (no fast path)
    and still agrees with numpy bit for bit, NaN for NaN."""
    for seed in range(6):
        n, orientations, lo, hi, ok = draw(7000 + 10 * q + seed, q)
        if not ok:
            continue
        rng = np.random.default_rng(seed)
        i, k = rng.choice(n, 2, replace=False)
        value = {"huge": 1e31, "inf": np.inf, "nan": np.nan}[bad]
        hi = hi.copy()
        hi[i, k] = hi[k, i] = value
        if bad == "nan" and seed % 2:
            lo = lo.copy()
            lo[k, i] = np.nan
        plan = make_plan(n, q, orientations, mode=mode, seed=seed)
        with np.errstate(all="ignore"):
            want = sweep_numpy(plan, lo, hi)
        assert_same(compiled_sweep(plan, lo, hi, 0), want, f"{bad} seed {seed}")


@needs_kernel
def test_sweep_dispatches_to_the_kernel(monkeypatch):
    n, orientations, lo, hi, _ = draw(3, 3)
    plan = make_plan(n, 3, orientations)
    calls = []
    real = kernel.sweep
    monkeypatch.setattr(kernel, "compiled", _sweep)
    monkeypatch.setattr(kernel, "sweep", lambda *a: calls.append(1) or real(*a))
    assert_same(contract.sweep(plan, lo, hi), sweep_numpy(plan, lo, hi), "dispatch")
    assert calls == [1]
    monkeypatch.setattr(kernel, "compiled", None)
    contract.sweep(plan, lo, hi)
    assert calls == [1]


@needs_kernel
@pytest.mark.parametrize("name", ["robots6", "robots6-free", "line5-oriented", "fourbar-flex"])
def test_whole_solves_agree(name, monkeypatch):
    """The same tree, counts and solution boxes with either sweep (both projection modes)."""
    p = load_problem(PROBLEMS / f"{name}.yaml")
    for mode in ("monotone", "interval"):
        monkeypatch.setattr(kernel, "compiled", _sweep)
        a = solve(p, projection=mode, max_boxes=200, save_tree=True)
        monkeypatch.setattr(kernel, "compiled", None)
        b = solve(p, projection=mode, max_boxes=200, save_tree=True)
        for key in a.stats.COUNTS:
            assert getattr(a.stats, key) == getattr(b.stats, key), (mode, key)
        assert a.status == b.status
        assert len(a.tree) == len(b.tree)
        for x, y in zip(a.tree, b.tree):
            assert (x.parent, x.depth, x.kind) == (y.parent, y.depth, y.kind)
            np.testing.assert_array_equal(x.lower, y.lower)
            np.testing.assert_array_equal(x.upper, y.upper)


@needs_kernel
def test_bad_arguments_raise():
    lo = np.zeros((4, 4))
    hi = np.ones((4, 4))
    out = np.empty((4, 4))
    c = kernel.CONSTANTS
    with pytest.raises(ValueError):
        _sweep.sweep(lo, hi, out, np.empty((3, 3)), 1, True, None, None, None, c)
    with pytest.raises(ValueError):
        _sweep.sweep(lo, hi, out, out.copy(), 1, True, np.array([6]), None, None, c)
    with pytest.raises(TypeError):
        _sweep.sweep(lo.astype(np.float32), hi, out, out.copy(), 1, True, None, None, None, c)
    with pytest.raises(ValueError):
        _sweep.sweep(lo, hi, out, out.copy(), 1, True, None, np.array([0, 1]),
                     np.array([[0, 0, 1, 0]], dtype=np.int32), c)  # 6 leaves, not 1
