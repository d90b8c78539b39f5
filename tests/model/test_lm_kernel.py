"""The compiled rows and normal equations of small fits (locsolve._lm) against the numpy ones
(levenberg._Fit.rows, .system, .dense, .cost and levenberg._damping).

The kernel runs the numpy code's floating-point operations in the same order, so the two must
agree bit for bit (NaN where numpy has NaN): over random fits in 1-3 dimensions (fixed points,
priors on free and fixed points, coincident points, box penalties off, on and with unbounded
pairs, the box pairs' slack path of _Fit._box_pairs), whole Levenberg-Marquardt fits, and the
best estimates of the corpus problems and of bench_batch's snapshots.  Every draw is seeded.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import PROBLEMS, kernel_harness, same, script
from locsolve import estimate, levenberg, solve
from locsolve.embed import upper_pairs
from locsolve.io import load_problem
from locsolve.levenberg import _damping, _Fit, _levenberg_marquardt

_lm, built, test_kernel_is_built = kernel_harness("locsolve._lm", levenberg)
needs_kernel = pytest.mark.usefixtures("built")


def random_fit(rng, q, *, box: str, mu: float):
    """A random fit: n points, some fixed, a random subset of pairs, priors on some points
    (free or fixed), and the box ``box`` ("off", "on", "unbounded": some pairs without an
    upper bound; "loose": most pairs well inside), the penalty at mu; with a configuration
    X, a point on another sometimes."""
    n = int(rng.integers(2, 12))
    fixed = rng.random(n) < 0.4
    if rng.random() < 0.7:
        fixed[rng.integers(n)] = False
    pu, pv = upper_pairs(n)
    take = rng.random(len(pu)) < 0.6
    iu, ju = pu[take], pv[take]
    value = rng.uniform(0.1, 5.0, len(iu))
    weight = 1.0 / rng.choice([0.01, 0.1, 1.0, 1e-6], len(iu))
    prior = np.flatnonzero(rng.random(n) < 0.3)
    prior_at = rng.normal(0.0, 2.0, (len(prior), q))
    prior_weight = 1.0 / rng.uniform(0.05, 1.0, len(prior))
    X = rng.normal(0.0, 2.0, (n, q))
    if n > 2 and rng.random() < 0.3:
        X[1] = X[0]  # a pair at distance 0
    b = None
    if box != "off":
        D = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
        if box == "loose":
            lower = (D * rng.uniform(0.5, 0.95, (n, n))) ** 2
            upper = (D * rng.uniform(1.05, 1.5, (n, n)) + 1e-3) ** 2
            lower[0, 1] = (D[0, 1] + 0.1) ** 2  # one pair outside
        else:
            lower = (D * rng.uniform(0.5, 1.1, (n, n))) ** 2
            upper = (D * rng.uniform(0.9, 1.5, (n, n)) + 1e-3) ** 2
        if box == "unbounded":
            upper[rng.random((n, n)) < 0.2] = np.inf
        b = (np.minimum(lower, upper), upper)
    with np.errstate(invalid="ignore"):  # unbounded pairs: inf - inf in the shrunk box
        fit = _Fit(n, q, iu, ju, value, weight, prior, prior_at, prior_weight, fixed, box=b)
    fit.penalty_weight = float(rng.uniform(1.0, 20.0))
    fit.mu = mu
    return fit, X


def numpy_pieces(fit, X):
    cost, g, parts, blocks = fit.system(X)
    return cost, g, blocks, _damping(blocks), fit.dense(parts, blocks), fit.cost(X)


def compiled_pieces(fit, X):
    cost, g, parts, blocks, diag, A = fit.linearized(X)
    assert parts is None  # the compiled path ran
    return cost, g, blocks, diag, A, fit.cost(X)


def check(fit_c, fit_n, X, monkeypatch, what):
    monkeypatch.setattr(levenberg, "compiled", _lm)
    got = compiled_pieces(fit_c, X)
    r_c = fit_c._compiled_rows(X, False, False)[0]
    monkeypatch.setattr(levenberg, "compiled", None)
    with np.errstate(invalid="ignore"):  # unbounded pairs: NaN rows
        want = numpy_pieces(fit_n, X)
        r_n = fit_n.rows(X, jacobian=False)
    for name, g, w in zip(("cost", "g", "blocks", "diag", "A", "cost()"), got, want):
        assert same(g, w), f"{what}: {name} differs: {g} != {w}"
    assert same(r_c, r_n), f"{what}: residuals differ"


@needs_kernel
@pytest.mark.parametrize("q", [1, 2, 3])
def test_the_compiled_rows_are_numpys(q, monkeypatch):
    """Random fits, boxes off / on / unbounded, the penalty off and on; each at a second
    configuration a little away (the box pairs' slack path) and one far away (a new base)."""
    rng = np.random.default_rng(25 + q)
    for trial in range(150):
        box = ("off", "on", "unbounded", "loose")[trial % 4]
        mu = 0.0 if trial % 5 == 0 else float(rng.choice([1.0, 1e3]))
        state = rng.bit_generator.state
        fit_c, X = random_fit(rng, q, box=box, mu=mu)
        rng.bit_generator.state = state
        fit_n, _ = random_fit(rng, q, box=box, mu=mu)
        for step, scale in enumerate((0.0, 1e-6, 1e-3, 1.0)):
            Y = X + scale * rng.normal(size=X.shape)
            check(fit_c, fit_n, Y, monkeypatch, f"q={q} trial {trial} step {step} ({box})")


@needs_kernel
def test_the_slack_path_is_taken_and_agrees(monkeypatch):
    """A fit with many box pairs moved a little: _box_pairs returns a few of them (not all),
    and the compiled rows of those agree."""
    rng = np.random.default_rng(7)
    taken = 0
    for trial in range(30):
        state = rng.bit_generator.state
        fit_c, X = random_fit(rng, 2, box="loose", mu=10.0)
        rng.bit_generator.state = state
        fit_n, _ = random_fit(rng, 2, box="loose", mu=10.0)
        if fit_c.box is None or len(fit_c.box[0]) < 16:
            continue
        check(fit_c, fit_n, X, monkeypatch, f"trial {trial} base")
        Y = X + 1e-9 * rng.normal(size=X.shape)
        sub = fit_c._box_pairs(Y)
        assert same(fit_n._box_pairs(Y) if sub is not None else 0.0, 0.0 if sub is None else sub)
        taken += sub is not None
        check(fit_c, fit_n, Y, monkeypatch, f"trial {trial} near")
    assert taken > 3


@needs_kernel
@pytest.mark.parametrize("q", [2, 3])
def test_whole_fits_agree(q, monkeypatch):
    """Levenberg-Marquardt from random starts: the same configuration and steps."""
    rng = np.random.default_rng(100 + q)
    for trial in range(40):
        box = ("off", "on")[trial % 2]
        out = []
        state = rng.bit_generator.state
        for kernel in (_lm, None):
            rng.bit_generator.state = state
            fit, X = random_fit(rng, q, box=box, mu=1.0)
            monkeypatch.setattr(levenberg, "compiled", kernel)
            out.append(_levenberg_marquardt(fit, X + rng.normal(0.0, 0.3, X.shape), 30))
        (Xc, kc), (Xn, kn) = out
        assert same(Xc, Xn) and kc == kn, f"q={q} trial {trial}: {Xc} != {Xn} ({kc}, {kn})"


def solved_estimates(problems, monkeypatch):
    """The arguments of every best estimate the solves of ``problems`` make."""
    calls = []
    real = estimate.best_estimate

    def record(problem, starts, lower, upper, **kwargs):
        calls.append((problem, [np.array(s) for s in starts], lower.copy(), upper.copy()))
        return real(problem, starts, lower, upper, **kwargs)

    with monkeypatch.context() as m:
        m.setattr(estimate, "best_estimate", record)
        for p in problems:
            solve(p)
    return calls


def assert_estimates_agree(calls, monkeypatch, what):
    for problem, starts, lower, upper in calls:
        out = []
        for kernel in (_lm, None):
            monkeypatch.setattr(levenberg, "compiled", kernel)
            out.append(estimate.best_estimate(problem, starts, lower, upper))
        got, want = out
        assert same(got.coordinates, want.coordinates), f"{what} {problem.name}: coordinates"
        assert (same(got.cost, want.cost) and got.inside == want.inside
                and got.iterations == want.iterations), f"{what} {problem.name}: {got} != {want}"


CORPUS = sorted(path.stem for path in PROBLEMS.glob("*.yaml"))


@needs_kernel
def test_corpus_estimates_agree(monkeypatch):
    """Every best estimate of the corpus solves (those with angles run numpy's in both)."""
    calls = solved_estimates([load_problem(PROBLEMS / f"{name}.yaml") for name in CORPUS],
                             monkeypatch)
    assert len(calls) > 15
    assert_estimates_agree(calls, monkeypatch, "corpus")


@needs_kernel
def test_bench_batch_snapshots_estimates_agree(monkeypatch):
    """The snapshots of scripts/bench_batch.py (8 anchors and a tag), solved."""
    calls = solved_estimates(script("bench_batch").campaign(40, 0), monkeypatch)
    assert len(calls) >= 40
    assert_estimates_agree(calls, monkeypatch, "bench_batch snapshot")


@needs_kernel
@pytest.mark.parametrize("q", [2, 3])
def test_the_compiled_reseat_is_numpys(q, monkeypatch):
    """levenberg._reseat's moves compiled and numpy's: random fits (fixed points, priors),
    their neighbour tables (padded), measured distances perturbed (spheres that do not meet),
    coincident points (degenerate choices) and a NaN coordinate; the same moves bit for bit,
    and most trials move some point."""
    rng = np.random.default_rng(300 + q)
    moved = 0
    for trial in range(400):
        fit, X = random_fit(rng, q, box="off", mu=0.0)
        tables = levenberg._neighbours(fit)
        if trial % 3 == 0:
            nb, nv, nw = tables
            tables = (nb, nv * rng.uniform(0.0, 3.0, nv.shape), nw)
        if trial % 7 == 0:
            X[rng.integers(len(X)), rng.integers(q)] = np.nan
        out = []
        for kernel in (_lm, None):
            monkeypatch.setattr(levenberg, "compiled", kernel)
            with np.errstate(all="ignore"):  # degenerate choices: 0 / 0
                out.append(levenberg._reseat(fit, X, tables))
        got, want = out
        assert (got is None) == (want is None), f"q={q} trial {trial}: {got} != {want}"
        if got is not None:
            moved += 1
            assert same(got, want), f"q={q} trial {trial}: {got} != {want}"
    assert moved > 100
