"""locsolve diagnose: networks with ranges made 20-50 % too long are repaired by removing the
injected ranges (or an equally small set, checked here to be a repair too), the repaired file
solves with the truth inside a solution box, the conflict is proven, and a feasible problem is
reported feasible."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from locsolve import generate
from locsolve.bnp import Status, solve
from locsolve.cli import main
from locsolve.diagnose import diagnose, keep_only
from locsolve.embed import realized_signs
from locsolve.io import load_problem, write_problem
from locsolve.problem import Orientation


def corrupt(p, count, seed):
    """``p`` with ``count`` measured ranges made 20-50 % too long (seeded); the pairs."""
    rng = np.random.default_rng(seed)
    pairs = p.measured_pairs()
    lo, hi = p.lower.copy(), p.upper.copy()
    bad = []
    for j in rng.choice(len(pairs), count, replace=False):
        i, k = pairs[j]
        f = rng.uniform(1.2, 1.5) ** 2
        lo[i, k] = lo[k, i] = lo[i, k] * f
        hi[i, k] = hi[k, i] = hi[i, k] * f
        bad.append((i, k))
    return replace(p, lower=lo, upper=hi), sorted(bad)


def truth_in_a_solution(result, truth) -> bool:
    d = truth[:, None, :] - truth[None, :, :]
    s = (d * d).sum(-1)
    eps = 1e-9 * float(result.problem.upper[result.problem.measured].max())
    return any(((sol.lower - eps <= s) & (s <= sol.upper + eps)).all() for sol in result.solutions)


SCENARIOS = [  # nodes, dimension, radius, outliers, seed
    (8, 2, None, 1, 1),
    (12, 2, 0.6, 2, 2),
    (16, 2, 0.55, 3, 8),
    (20, 2, 0.5, 3, 11),
    (30, 2, 0.4, 1, 7),
    (10, 3, 0.9, 1, 3),
]


@pytest.mark.parametrize("nodes,dim,radius,outliers,seed", SCENARIOS)
def test_the_injected_outliers_are_named_and_the_repair_solves(tmp_path, nodes, dim, radius,
                                                                outliers, seed):
    truth_problem = generate.network(nodes, dim, radius=radius, noise_distance=0.002, seed=seed)
    p, bad = corrupt(truth_problem, outliers, seed)
    assert solve(p, max_boxes=200).status == Status.INFEASIBLE
    d = diagnose(p)
    assert d.status == "repaired", d.as_dict()
    named = [sorted(d.constraints[j].pair for j in r) for r in d.repairs]
    size = len(named[0])
    assert all(len(r) == size for r in named) and size <= outliers
    # every repair is the injected set or an equally small set that is a repair too (an
    # outlier may be consistent with the rest: then a smaller repair exists)
    for j, r in enumerate(named):
        if r == bad:
            continue
        other = solve(d.repaired_problem(j), max_boxes=2000)
        assert other.status != Status.INFEASIBLE
        assert any(s.certified != "no" or s.residual == 0 for s in other.solutions), r
    if size == outliers:
        assert bad in named, (bad, named)
        which = named.index(bad)
    else:  # the injected set is not minimal: a subset of it repairs
        which = next(j for j, r in enumerate(named) if set(r) <= set(bad))
    path = tmp_path / "repaired.yaml"
    write_problem(d.repaired_problem(which), path)
    repaired = load_problem(path)
    r = solve(repaired, max_boxes=5000)
    assert r.status != Status.INFEASIBLE and r.solutions
    if set(named[which]) == set(bad):
        assert truth_in_a_solution(r, truth_problem.truth)
    # the conflict is proven: infeasible on its own, each one-smaller subset feasible
    assert d.irreducible
    conflict = keep_only(p, d.constraints, d.conflict)
    assert solve(conflict).status == Status.INFEASIBLE
    assert set(d.conflict) & {j for j, c in enumerate(d.constraints) if c.pair in bad} or \
        size < outliers


def test_a_feasible_problem_is_reported_feasible():
    p = generate.network(12, 2, radius=0.6, noise_distance=0.002, seed=2)
    d = diagnose(p)
    assert d.status == "feasible" and not d.repairs and d.subsolves == 1


def test_no_repair_within_max_drop_is_proven():
    p, _bad = corrupt(generate.network(12, 2, radius=0.6, noise_distance=0.002, seed=2), 2, 2)
    d = diagnose(p, max_drop=1)
    assert d.status == "no repair" and not d.repairs and not d.undecided
    assert d.subsolves > 1


def test_a_wrong_orientation_sign_is_named():
    truth_problem = generate.network(8, 2, noise_distance=0.002, seed=4)
    x = truth_problem.truth
    face, apexes = (0, 1), (2, 3)
    real = int(realized_signs(x, np.array([face]), np.array([apexes]))[0])
    assert real != 0
    wrong = Orientation(face, apexes, -real)
    p = replace(truth_problem, orientations=(wrong,))
    d = diagnose(p)
    assert d.status == "repaired"
    assert [[d.constraints[j].kind for j in r] for r in d.repairs] == [["sign"]]


def test_cli_writes_the_repair_and_json(tmp_path):
    truth_problem = generate.network(8, 2, noise_distance=0.002, seed=1)
    p, bad = corrupt(truth_problem, 1, 1)
    src = tmp_path / "bad.yaml"
    write_problem(p, src)
    runner = CliRunner()
    out, js = tmp_path / "fixed.yaml", tmp_path / "why.json"
    res = runner.invoke(main, ["diagnose", str(src), "-o", str(out), "--json", str(js)])
    assert res.exit_code == 0, res.output
    a, b = (p.labels[i] for i in bad[0])
    assert f"repair 1: distance {a}-{b}" in res.output and "conflict (irreducible)" in res.output
    data = json.loads(js.read_text())
    assert data["status"] == "repaired" and data["repairs"][0][0]["pair"] == [a, b]
    assert runner.invoke(main, ["validate", str(out)]).exit_code == 0
    assert not load_problem(out).measured[bad[0]]
    # the same on two worker processes, and nothing printed with -q
    res2 = runner.invoke(main, ["diagnose", str(src), "--jobs", "2", "-q", "--json", "-"])
    assert res2.exit_code == 0 and json.loads(res2.output)["repairs"] == data["repairs"]
    assert runner.invoke(main, ["diagnose", str(src), "-q"]).output == ""


def test_solve_points_an_infeasible_problem_to_diagnose(tmp_path):
    res = CliRunner().invoke(main, ["solve", "problems/infeasible-triangle.yaml", "-o",
                                    str(tmp_path / "t.h5")])
    assert res.exit_code == 0
    assert res.output.rstrip().splitlines()[-1] == (
        "which measurements cannot all be true: locsolve diagnose "
        "problems/infeasible-triangle.yaml")
