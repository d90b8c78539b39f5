"""The compiled sweeps of the uncertainty enclosure (locsolve._enclose) against the numpy ones
(uncertainty.sweep_numpy, uncertainty.cell_sweep_numpy).

The kernel runs the numpy code's floating-point operations in the same order, so the two must
agree bit for bit (NaN where numpy has NaN): over random boxes in 1-3 dimensions (wide, tight,
a point, infinite bounds), random ranges (exact, wide, unknown above, empty: lower above upper),
neighbour tables with padding, every grid the solver uses (``GRID``, ``ANGLE_GRID``) and odd
ones, the angles' cells masked in, and whole enclosures: the corpus problems (anchored at an
embedding of their ranges), the UWB table of problems/, bench_batch's snapshots and a campaign
with bearings.  The kernel's outward rounding is np.nextafter's on special values and random
bits.  Every draw is seeded.  (The enclosure's soundness: tests/model/test_uncertainty.py.)
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PROBLEMS, kernel_harness, same, script
from locsolve import solve, uncertainty
from locsolve.anchors import fold, reach
from locsolve.angles import all_angles, cos_table
from locsolve.bnp.finish import ANGLE_GRID
from locsolve.campaign import campaign
from locsolve.embed import embed_box
from locsolve.io import load_problem
from locsolve.io.table import table_problem
from locsolve.uncertainty import GRID, cell_sweep_numpy, neighbour_table, sweep_numpy

_enclose, built, test_kernel_is_built = kernel_harness("locsolve._enclose", uncertainty)
needs_kernel = pytest.mark.usefixtures("built")


def compiled_sweep(Xlo, Xhi, lower, upper):
    out_lo, out_hi = np.empty_like(Xlo), np.empty_like(Xhi)
    _enclose.sweep(Xlo, Xhi, lower, upper, out_lo, out_hi)
    return out_lo, out_hi


def compiled_cells(Xlo, Xhi, lower, upper, table, grid, mask=None):
    out_lo, out_hi = np.empty_like(Xlo), np.empty_like(Xhi)
    _enclose.cell_sweep(Xlo, Xhi, lower, upper, np.ascontiguousarray(table, dtype=np.int64),
                        grid, mask, out_lo, out_hi)
    return out_lo, out_hi


def assert_same(got, want, what):
    for g, w, side in zip(got, want, ("lower", "upper")):
        assert same(g, w), f"{what}: {side} differs: {g} != {w}"


def draw(rng, n: int, q: int):
    """Random boxes (wide, tight, a point, some bounds infinite: few or many) and ranges (about
    the squared distances of the boxes' centres; some 0 below, some unknown above, some
    empty)."""
    X = rng.normal(size=(n, q)) * rng.choice([0.1, 1.0, 10.0])
    w = rng.exponential(size=(n, q)) * rng.choice([1e-6, 0.01, 0.5, 5.0])
    Xlo, Xhi = X - w, X + w[::-1]
    point = rng.random(n) < 0.15
    Xlo[point], Xhi[point] = X[point], X[point]
    kind, infinite = rng.random((n, q)), rng.choice([0.04, 0.3])
    Xlo[kind < infinite] = -np.inf
    Xhi[kind > 1.0 - infinite] = np.inf
    D = ((X[:, None, :] - X[None, :, :]) ** 2).sum(axis=-1)
    slack = rng.exponential(size=(n, n)) * rng.choice([1e-3, 0.1, 1.0])
    lower, upper = np.maximum(D - slack, 0.0), D + slack.T
    r = rng.random((n, n))
    lower[r < 0.1] = 0.0
    upper[r > 0.95] = np.inf
    lower[(r > 0.9) & (r <= 0.95)] = 2.0 * upper[(r > 0.9) & (r <= 0.95)] + 1.0  # empty
    lower = np.triu(lower, 1) + np.triu(lower, 1).T
    upper = np.triu(upper, 1) + np.triu(upper, 1).T
    return Xlo, Xhi, lower, upper


def on_the_edge(rng, Xlo, Xhi, lower, upper, table, grid):
    """Ranges of some pairs of the table set to a cell's own distance bounds (numpy's): the
    tests ``s_lo <= U``, ``s_hi >= L`` decided by the last ulp."""
    lower, upper = lower.copy(), upper.copy()
    n, K = table.shape
    if K == 0:
        return lower, upper
    with np.errstate(all="ignore"):
        edges, _ = uncertainty._cell_edges(Xlo, Xhi, grid)
        for i in rng.choice(n, size=max(1, n // 2), replace=False):
            j = table[i, rng.integers(K)]
            if j < 0:
                continue
            s_lo, s_hi = uncertainty._cell_distances(edges[i:i + 1], grid, Xlo[None, [j]],
                                                     Xhi[None, [j]])
            c = rng.integers(s_lo.shape[2])
            if rng.random() < 0.5:
                upper[i, j] = s_lo[0, 0, c]
            else:
                lower[i, j] = s_hi[0, 0, c]
    return lower, upper


def table_of(rng, lower, upper):
    """A neighbour table of random fixed points, some with random padding (-1), some rows
    all padding (whose cells numpy still tests against point 0's box: NaN where that and the
    cell are unbounded alike)."""
    n = lower.shape[0]
    fixed = {int(i): None for i in rng.choice(n, size=int(rng.integers(0, n + 1)), replace=False)}
    table = neighbour_table(lower, upper, fixed, count=int(rng.integers(1, 6)))
    if table.size and rng.random() < 0.4:
        table = np.where(rng.random(table.shape) < 0.3, -1, table)
    if table.size and rng.random() < 0.3:
        table[rng.random(n) < 0.5] = -1
    return table


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_compiled_sweep_is_numpys(q):
    rng = np.random.default_rng(100 + q)
    changed = unbounded = 0
    for trial in range(300):
        n = int(rng.integers(1, 12))
        Xlo, Xhi, lower, upper = draw(rng, n, q)
        with np.errstate(all="ignore"):
            want = sweep_numpy(Xlo, Xhi, lower, upper)
        assert_same(compiled_sweep(Xlo, Xhi, lower, upper), want, f"q {q} trial {trial}")
        changed += bool((want[0] > Xlo).any() or (want[1] < Xhi).any())
        unbounded += bool(np.isinf(Xlo).any() or np.isinf(Xhi).any())
    assert changed > 100 and unbounded > 50  # the draws shrink boxes, some are unbounded


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_compiled_cell_sweep_is_numpys(q):
    rng = np.random.default_rng(200 + q)
    grids = sorted({GRID[q], ANGLE_GRID if q == 2 else GRID[q], 1, 3})
    cut = none_left = masked = 0
    for trial in range(120):
        n = int(rng.integers(1, 11))
        Xlo, Xhi, lower, upper = draw(rng, n, q)
        table = table_of(rng, lower, upper)
        grid = int(rng.choice(grids))
        with np.errstate(all="ignore"):  # inf - inf: NaN edges and distances
            if rng.random() < 0.5:  # from a sweep's boxes, as the enclosure runs it
                Xlo, Xhi = sweep_numpy(Xlo, Xhi, lower, upper)
        if rng.random() < 0.5:
            lower, upper = on_the_edge(rng, Xlo, Xhi, lower, upper, table, grid)
        with np.errstate(all="ignore"):
            want = cell_sweep_numpy(Xlo, Xhi, lower, upper, table, grid)
        got = compiled_cells(Xlo, Xhi, lower, upper, table, grid)
        assert_same(got, want, f"q {q} trial {trial} grid {grid}")
        cut += bool((want[0] > Xlo).any() or (want[1] < Xhi).any())
        if rng.random() < 0.3:  # the angles' cells: a random mask
            mask = rng.random((n, grid ** q)) < rng.choice([0.05, 0.5, 0.95])
            mask[rng.random(n) < 0.2] = False  # points with no cell left
            angle_cells = uncertainty.angle_cells
            uncertainty.angle_cells = lambda *args, cells=mask: cells
            try:
                with np.errstate(all="ignore"):
                    want = cell_sweep_numpy(Xlo, Xhi, lower, upper, table, grid, angles=())
            finally:
                uncertainty.angle_cells = angle_cells
            got = compiled_cells(Xlo, Xhi, lower, upper, table, grid, mask)
            assert_same(got, want, f"q {q} trial {trial} grid {grid}, masked")
            masked += 1
            none_left += int((~mask.any(axis=1)).sum())
    assert cut > 20 and masked > 10 and none_left > 0


@needs_kernel
def test_the_kernels_rounding_is_nextafter():
    rng = np.random.default_rng(7)
    tiny, big, least = 5e-324, np.finfo(float).max, np.finfo(float).tiny
    special = [0.0, -0.0, tiny, -tiny, 2 * tiny, -2 * tiny, least, -least, least - tiny,
               -(least - tiny), big, -big, np.inf, -np.inf, np.nan, 1.0, -1.0, 0.5, -2.0]
    x = np.concatenate([special, rng.normal(size=500) * 10.0 ** rng.integers(-300, 300, 500),
                        rng.integers(-2 ** 63, 2 ** 63 - 1, 500, dtype=np.int64).view(np.float64)])
    lo, hi = np.empty_like(x), np.empty_like(x)
    _enclose.outward(x, lo, hi)
    with np.errstate(all="ignore"):
        assert same(lo, np.nextafter(x, -np.inf)) and same(hi, np.nextafter(x, np.inf))


def both(monkeypatch, *args, **kwargs):
    """:func:`uncertainty.enclosure` with the compiled sweeps and with numpy's (whatever
    ``LOCSOLVE_KERNEL`` says; monkeypatch restores the module's choice)."""
    monkeypatch.setattr(uncertainty, "compiled", _enclose)
    got = uncertainty.enclosure(*args, **kwargs)
    monkeypatch.setattr(uncertainty, "compiled", None)
    want = uncertainty.enclosure(*args, **kwargs)
    return got, want


def solved_enclosures(problems, monkeypatch):
    """The arguments of every enclosure the solves of ``problems`` make."""
    calls = []
    real = uncertainty.enclosure

    def record(*args, **kwargs):
        calls.append((args, kwargs))
        return real(*args, **kwargs)

    with monkeypatch.context() as m:
        m.setattr(uncertainty, "enclosure", record)
        for p in problems:
            solve(p)
    return calls


CORPUS = sorted(path.stem for path in PROBLEMS.glob("*.yaml"))


@needs_kernel
@pytest.mark.parametrize("name", CORPUS)
def test_corpus_enclosures_agree(name, monkeypatch):
    """The corpus has no anchors: each problem's ranges with its first q + 1 points fixed at
    an embedding of them (exact, and within a reach), the default grid and a finer one."""
    p = load_problem(PROBLEMS / f"{name}.yaml")
    q = p.dimension
    X, _ = embed_box(p.lower, p.upper, q, input_lower=p.lower, input_upper=p.upper)
    scale = float(np.sqrt(np.max(p.upper)))
    fine = ANGLE_GRID if q < 3 else GRID[q] + 2
    for r, grid in ((0.0, None), (0.01 * scale, None), (0.05 * scale, fine)):
        fixed = {i: (X[i], r) for i in range(min(q + 1, p.n))}
        got, want = both(monkeypatch, p.lower, p.upper, q, fixed, grid=grid)
        assert_same(got, want, f"{name} reach {r} grid {grid}")


@needs_kernel
@pytest.mark.parametrize("sigma", [3, 40])
def test_the_uwb_tables_enclosures_agree(sigma, monkeypatch):
    """problems/uwb-ranges.csv with its anchors, as ``locsolve convert`` makes it: its ranges
    (at 3 sigma the non-line-of-sight reading leaves them infeasible: sweeps that empty)."""
    p = fold(table_problem(PROBLEMS / "uwb-ranges.csv", dimension=2,
                           anchors=PROBLEMS / "uwb-anchors.csv", sigma=sigma))
    fixed = {i: (np.asarray(x, dtype=float), reach(p, i)) for i, x in p.anchors.items()}
    for grid in (None, ANGLE_GRID):
        got, want = both(monkeypatch, p.lower, p.upper, 2, fixed, grid=grid)
        assert_same(got, want, f"uwb table sigma {sigma} grid {grid}")


@needs_kernel
def test_bench_batch_snapshots_enclosures_agree(monkeypatch):
    """The snapshots of scripts/bench_batch.py (8 anchors and a tag), solved."""
    calls = solved_enclosures(script("bench_batch").campaign(40, 0), monkeypatch)
    assert len(calls) >= 40
    for args, kwargs in calls:
        assert_same(*both(monkeypatch, *args, **kwargs), "bench_batch snapshot")


@needs_kernel
@pytest.mark.parametrize("sigma", [None, 0.05])
def test_a_campaign_with_bearings_agrees(sigma, monkeypatch):
    """The angles' cells (numpy's in both) masked into the compiled cell sweep, as the solver
    runs it (ANGLE_GRID), on a campaign's ranges with bearings, anchors exact or surveyed."""
    p = fold(campaign(landmarks=6, robots=2, poses=3, bearings=True, anchor_sigma=sigma, seed=3))
    angles = all_angles(p)
    assert angles
    fixed = {i: (np.asarray(x, dtype=float), reach(p, i)) for i, x in p.anchors.items()}
    for grid in (ANGLE_GRID, GRID[2]):
        got, want = both(monkeypatch, p.lower, p.upper, 2, fixed, grid=grid,
                         angles=cos_table(angles))
        assert_same(got, want, f"campaign grid {grid}")
        assert np.isfinite(got[0]).all()
