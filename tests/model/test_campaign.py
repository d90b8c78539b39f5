"""Campaign-like scenarios (issue 23's must-holds): a room, landmarks as anchors, robots at poses,
ranges of sigma 0.05-0.2 m given as +-3 sigma.  The anchored problem is rigid and complete; the
truth lies within every point's radius of some solution's estimate; the estimate's weighted
least-squares cost is at most that of a Gauss-Newton fit started from the truth (to 1 %); and it
is closer to the truth than mds (median over seeds).  Time is measured in
scripts/bench_campaign.py, not asserted here."""

from __future__ import annotations

import numpy as np
import pytest

import locsolve
from locsolve import generate
from locsolve.describe import describe, truth_violation
from locsolve.estimate import cost
from locsolve.methods import run


def gauss_newton(problem, X, iterations=50):
    """Plain Gauss-Newton on the weighted range residuals, exact anchors fixed: the reference
    the estimate is held to, written one residual at a time."""
    from locsolve.estimate import range_sigma, range_value

    sd, value = range_sigma(problem), range_value(problem)
    n, q = X.shape
    fixed = {i for i in problem.anchors if not problem.anchor_sigma.get(i)}
    free = [i for i in range(n) if i not in fixed]
    col = {i: j for j, i in enumerate(free)}
    X = X.copy()
    for _ in range(iterations):
        rows, res = [], []
        for i in range(n):
            for k in range(i + 1, n):
                if not problem.measured[i, k] or (i in fixed and k in fixed):
                    continue
                if not sd[i, k] > 0:
                    continue
                d = X[i] - X[k]
                dist = float(np.linalg.norm(d))
                row = np.zeros(len(free) * q)
                u = d / max(dist, 1e-300) / sd[i, k]
                if i in col:
                    row[col[i] * q:(col[i] + 1) * q] = u
                if k in col:
                    row[col[k] * q:(col[k] + 1) * q] = -u
                rows.append(row)
                res.append((dist - value[i, k]) / sd[i, k])
        J, r = np.array(rows), np.array(res)
        step = np.linalg.lstsq(J, -r, rcond=None)[0]
        for i in free:
            X[i] += step[col[i] * q:(col[i] + 1) * q]
        if np.abs(step).max() < 1e-10:
            break
    return X


def rmse(X, T):
    return float(np.sqrt(((X - T) ** 2).sum(axis=1).mean()))


@pytest.mark.parametrize("dim,seeds", [(2, range(4)), (3, range(2))])
def test_campaigns_are_rigid_complete_and_the_truth_within_the_radius(dim, seeds):
    ours, theirs = [], []
    for seed in seeds:
        p = generate.campaign(dim=dim, robots=3, poses=10, seed=seed)
        facts = describe(p)
        assert facts["graph"]["connected"] and facts["graph"]["rigid"]
        assert facts["anchors_fix_frame"]
        assert truth_violation(p) in (None, 0.0)
        r = locsolve.solve(p, time_limit=120)
        assert r.status == "complete" and r.solutions
        T = np.asarray(p.truth)
        best = None
        for s in r.solutions:
            assert s.estimate is not None and s.radius is not None and s.radius_frame == ()
            dist = np.linalg.norm(s.estimate - T, axis=1)
            if (dist <= s.radius * (1 + 1e-9) + 1e-9).all():
                best = s
        assert best is not None, "the truth is not within the radius of any estimate"
        # as good as Gauss-Newton from the truth (which may leave the box: it is not held in)
        ref = gauss_newton(p, T)
        assert cost(p, best.estimate) <= 1.01 * cost(p, ref) + 1e-9
        assert best.radius_inner is None or (best.radius_inner <= best.radius + 1e-9).all()
        ours.append(rmse(best.estimate, T))
        mds = run("mds", p)
        from locsolve.embed import kabsch

        Y = mds.coordinates[0]
        R, t = kabsch(Y, T)
        theirs.append(rmse(Y @ R + t, T))
    assert np.median(ours) < np.median(theirs), (ours, theirs)


def test_a_campaign_with_an_anchor_survey_and_its_csv_route(tmp_path):
    from click.testing import CliRunner

    from locsolve.cli import main
    from locsolve.io import load_problem

    folder = tmp_path / "c"
    res = CliRunner().invoke(main, ["generate", "campaign", "--robots", "2", "--poses", "6",
                                    "--anchor-sigma", "0.01", "--seed", "3", "--csv",
                                    str(folder)])
    assert res.exit_code == 0, res.output
    snap = tmp_path / "snap.yaml"
    res = CliRunner().invoke(main, ["convert", str(folder / "ranges.csv"), "--anchors",
                                    str(folder / "anchors.csv"), "--dimension", "2", "-o",
                                    str(snap)])
    assert res.exit_code == 0, res.output
    p = load_problem(snap)
    assert p.anchor_sigma and all(v == 0.01 for v in p.anchor_sigma.values())
    r = locsolve.solve(p, time_limit=120)
    assert r.status == "complete" and len(r.solutions) >= 1
    s = r.solutions[0]
    assert s.radius is not None and np.isfinite(s.radius).all()
