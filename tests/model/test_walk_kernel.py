"""The compiled walks of the sampled radius (locsolve._walk) against the numpy ones
(sampling._walks_numpy, through sampling._farthest_all).

The kernel runs the numpy code's floating-point operations in the same order, so the two must
agree bit for bit: the same steps, the same configurations, the same draws.  Over random
estimates in 1-3 dimensions, random free points, random ranges of the moving pairs (tight,
wide, empty, unknown above: walks that fail at the first step, walks that pass every doubling
up to the scale), anchors within random reach (0 too), directions random, zero, non-finite,
tiny or huge, and first steps already past the scale; and whole sampled radii: those the solves
of the corpus problems and of bench_batch's snapshots make.  Every draw is seeded.
"""

from __future__ import annotations

import importlib
import importlib.util

import numpy as np
import pytest

from conftest import PROBLEMS, kernel_harness, same, script
from locsolve import sampling, solve, uncertainty
from locsolve.bounds import kernel as bounds_kernel
from locsolve.io import load_problem

_walk, built, test_kernel_is_built = kernel_harness("locsolve._walk", sampling)
needs_kernel = pytest.mark.usefixtures("built")


def both(monkeypatch, fn, *args, seed, **kwargs):
    """``fn(*args, rng, **kwargs)`` with the compiled walks and with numpy's (whatever
    ``LOCSOLVE_KERNEL`` says), each from a generator seeded ``seed``; their results and each
    generator's next draw (the same draws made)."""
    out = []
    for kernel in (_walk, None):
        monkeypatch.setattr(sampling, "compiled", kernel)
        rng = np.random.default_rng(seed)
        with np.errstate(all="ignore"):  # inf - inf, inf * 0: the steps past the floats
            out.append((fn(*args, rng, **kwargs), rng.random()))
    return out


def directions(rng, count: int, nf: int, q: int) -> list:
    """Random directions, some zero, non-finite, tiny (their first step past the scale or
    not finite), huge, or moving one point only."""
    hs = []
    for _ in range(count):
        h = rng.normal(size=(nf, q)) * 10.0 ** rng.integers(-3, 3)
        kind = rng.random()
        if kind < 0.06:
            h[:] = 0.0
        elif kind < 0.1:
            h[rng.integers(nf), rng.integers(q)] = rng.choice([np.nan, np.inf, -np.inf])
        elif kind < 0.14:
            h = h * 1e-300 * rng.choice([1.0, 1e-20])  # subnormal: steps past the scale
        elif kind < 0.18:
            h = h * 1e250
        elif kind < 0.3:
            h[np.arange(nf) != rng.integers(nf)] = 0.0
        hs.append(h)
    return hs


def box_test(rng, E, free, q: int) -> sampling._BoxTest:
    """A plain box test (pairs and anchors) of the pairs with a free point: ranges about E's
    squared distances, tight, wide, empty or unbounded above; some points anchored within a
    random reach of a place near E (0: exactly there)."""
    n = E.shape[0]
    move = np.zeros(n, dtype=bool)
    move[free] = True
    iu, ju = np.triu_indices(n, 1)
    keep = (move[iu] | move[ju]) & (rng.random(len(iu)) < rng.choice([0.3, 1.0]))
    iu, ju = iu[keep], ju[keep]
    s = ((E[iu] - E[ju]) ** 2).sum(axis=1)
    slack = rng.exponential(size=len(iu)) * rng.choice([0.0, 1e-9, 1e-3, 0.1, 10.0])
    L, U = np.maximum(s - slack, 0.0), s + slack[::-1]
    r = rng.random(len(iu))
    U[r > 0.9] = np.inf
    L[r < 0.03] = U[r < 0.03] + 1.0  # empty: every step fails
    held = np.flatnonzero(rng.random(n) < 0.3)
    at = E[held] + rng.normal(size=(len(held), q)) * rng.choice([0.0, 1e-3, 0.1])
    reaches = np.abs(rng.normal(size=len(held))) * rng.choice([0.0, 0.01, 1.0, 100.0])
    still = bool(rng.random() > 0.03)
    return sampling._BoxTest(None, q, still, iu, ju, L, U, held, at, reaches, False, None)


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_compiled_walks_are_numpys(q, monkeypatch):
    rng = np.random.default_rng(300 + q)
    failed_first = reached_scale = inside = none_drawn = 0
    for trial in range(150):
        n = int(rng.integers(2, 11))
        E = rng.normal(size=(n, q)) * rng.choice([0.01, 1.0, 100.0])
        free = np.sort(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False))
        meets = box_test(rng, E, free, q)
        hs = directions(rng, int(rng.integers(1, 12)), len(free), q)
        size = float(rng.choice([1e-3, 1.0, 50.0])) * float(np.abs(E).max() + 1.0)
        seed = int(rng.integers(2 ** 32))
        (got, g), (want, w) = both(monkeypatch, sampling._farthest_all, E, free, hs, meets,
                                   size, seed=seed)
        assert g == w, f"q {q} trial {trial}: other draws"
        for k, (a, b) in enumerate(zip(got, want)):
            assert (a is None) == (b is None), f"q {q} trial {trial} walk {k}"
            if a is not None:
                assert same(a, b), f"q {q} trial {trial} walk {k}: {a} != {b}"
        # what the walks did (from numpy's): the coverage of the draws
        for h, Y in zip(hs, want):
            top = float(np.abs(h).max())
            if not (np.isfinite(h).all() and top > 0):
                none_drawn += 1
            elif Y is None:
                failed_first += 1
            else:
                inside += 1
                step = float(np.abs(Y[free] - E[free]).max())
                reached_scale += step >= 0.5 * size and np.isfinite(step)
    assert failed_first > 30 and reached_scale > 20 and inside > 100 and none_drawn > 10


@needs_kernel
def test_only_plain_box_tests_walk_compiled(monkeypatch):
    """The kernel tests pairs and anchors only: a box test with orientation signs or angles
    (tested in Python), or any other ``meets``, walks in numpy."""
    rng = np.random.default_rng(5)
    E = rng.normal(size=(5, 2))
    free = np.arange(5)
    plain = box_test(rng, E, free, 2)
    parts = (plain.iu, plain.ju, plain.L, plain.U, plain.held, plain.at_anchor, plain.reaches)
    signed = sampling._BoxTest(None, 2, True, *parts, True, None)
    angled = sampling._BoxTest(None, 2, True, *parts, False, (None, None, None))
    assert plain.plain and not signed.plain and not angled.plain
    taken = []

    def walks(name):
        return lambda E, free, H, top, first, meets, size: taken.append(name) or (
            np.zeros(len(H)), None)

    monkeypatch.setattr(sampling, "compiled", _walk)
    monkeypatch.setattr(sampling, "_walks_compiled", walks("compiled"))
    monkeypatch.setattr(sampling, "_walks_numpy", walks("numpy"))
    hs = [rng.normal(size=(5, 2))]
    for meets in (plain, signed, angled, plain.__call__):
        assert sampling._farthest_all(E, free, hs, meets, 1.0, rng) == [None]
    assert taken == ["compiled", "numpy", "numpy", "numpy"]


def solved_radii(problems, monkeypatch):
    """The arguments of every sampled radius the solves of ``problems`` make (the generator
    as its seed's state; the solves with the other compiled kernels where built, whatever
    ``LOCSOLVE_KERNEL`` says: they only make the arguments)."""
    calls = []
    real = sampling.sampled_radius

    def record(problem, lower, upper, estimate, rng, samples=32, *, frame=None, terms=None,
               views=None):
        calls.append((problem, lower, upper, np.array(estimate), rng.bit_generator.state,
                      samples, frame, terms))
        return real(problem, lower, upper, estimate, rng, samples, frame=frame, terms=terms,
                    views=views)

    with monkeypatch.context() as m:
        m.setattr(sampling, "sampled_radius", record)
        for module, name in ((bounds_kernel, "locsolve.bounds._sweep"),
                             (uncertainty, "locsolve._enclose")):
            if importlib.util.find_spec(name) is not None:  # the solves' other kernels: built
                m.setattr(module, "compiled", importlib.import_module(name))  # ones are faster
        for p in problems:
            solve(p)
    return calls


def assert_radii_agree(calls, monkeypatch, what):
    for problem, lower, upper, E, state, samples, frame, terms in calls:
        out = []
        for kernel in (_walk, None):
            monkeypatch.setattr(sampling, "compiled", kernel)
            rng = np.random.default_rng()
            rng.bit_generator.state = state
            out.append((sampling.sampled_radius(problem, lower, upper, E, rng, samples,
                                                frame=frame, terms=terms), rng.random()))
        (got, g), (want, w) = out
        assert same(got, want) and g == w, f"{what} {problem.name}: {got} != {want}"


CORPUS = sorted(path.stem for path in PROBLEMS.glob("*.yaml"))


@needs_kernel
def test_corpus_sampled_radii_agree(monkeypatch):
    """Every sampled radius of the corpus solves (no anchors: the gauge frame; with signs
    the numpy walks in both)."""
    calls = solved_radii([load_problem(PROBLEMS / f"{name}.yaml") for name in CORPUS],
                         monkeypatch)
    assert len(calls) > 50
    assert_radii_agree(calls, monkeypatch, "corpus")


@needs_kernel
def test_bench_batch_snapshots_sampled_radii_agree(monkeypatch):
    """The snapshots of scripts/bench_batch.py (8 anchors and a tag), solved."""
    calls = solved_radii(script("bench_batch").campaign(40, 0), monkeypatch)
    assert len(calls) >= 40
    assert_radii_agree(calls, monkeypatch, "bench_batch snapshot")
