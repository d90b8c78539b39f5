"""Certificates everywhere a solution is shown: the result file (and files written before
certificates), the summary, ``render``, ``show``, ``solve --json``, bnp's info in ``compare``
and ``regress`` (``expect: certified``)."""

from __future__ import annotations

import json
import math

import h5py
import pytest
from click.testing import CliRunner
from rich.console import Console

from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.certify import algebraic
from locsolve.cli import main
from locsolve.io import load_problem
from locsolve.io.hdf5 import read_result, write_result
from locsolve.methods import run
from locsolve.regress import FAIL, PASS, run_regress
from locsolve.report import render, summary


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def results():
    """Solves with every kind of certificate: unique with an exact witness (line5-oriented),
    feasible (robots6), no with a reason and unique (network-08: over-determined exact data, some
    solutions irrational, with no square roots allowed to the exact witness)."""
    out = {name: solve(load_problem(PROBLEMS / f"{name}.yaml"))
           for name in ("line5-oriented", "robots6")}
    with pytest.MonkeyPatch.context() as m:
        m.setattr(algebraic, "MAX_ROOTS", 0)
        out["network-08"] = solve(load_problem(PROBLEMS / "network-08.yaml"))
    return out


def test_kinds_of_the_fixture(results):
    assert [s.certified for s in results["line5-oriented"].solutions] == ["unique"] * 2
    assert [s.certified for s in results["robots6"].solutions] == ["feasible"]
    assert {s.certified for s in results["network-08"].solutions} == {"no", "unique"}
    assert all("more than 0 square roots" in s.certified_reason
               for s in results["network-08"].solutions if s.certified == "no")


def test_result_file_round_trip_and_layout(results, tmp_path):
    for name, r in results.items():
        path = write_result(r, tmp_path / f"{name}.h5")
        back = read_result(path)
        for a, b in zip(r.solutions, back.solutions):
            assert (a.certified, a.certified_reason) == (b.certified, b.certified_reason)
            assert (a.certified_radius == b.certified_radius
                    or (math.isnan(a.certified_radius) and math.isnan(b.certified_radius)))
        with h5py.File(path, "r") as f:  # readable without locsolve
            k = len(r.solutions)
            assert f["solutions/certified"].shape == (k,)
            assert f["solutions/certified_reason"].shape == (k,)
            assert f["solutions/certified_radius"].dtype.kind == "f"
            kinds = [x.decode() if isinstance(x, bytes) else x
                     for x in f["solutions/certified"][()]]
            assert kinds == [s.certified for s in r.solutions]


def test_a_file_without_certificates_reads_as_not_certified(results, tmp_path):
    path = write_result(results["robots6"], tmp_path / "old.h5")
    with h5py.File(path, "a") as f:
        for name in ("certified", "certified_reason", "certified_radius"):
            del f["solutions"][name]
    (s,) = read_result(path).solutions
    assert s.certified == "no" and "not recorded" in s.certified_reason
    assert math.isnan(s.certified_radius)


def test_an_infeasible_result_writes_empty_certificates(tmp_path):
    r = solve(load_problem(PROBLEMS / "infeasible-triangle.yaml"))
    path = write_result(r, tmp_path / "none.h5")
    with h5py.File(path, "r") as f:
        assert f["solutions/certified"].shape == (0,)
    assert read_result(path).solutions == []


def test_summary_and_render(results):
    s = summary(results["network-08"])
    json.dumps(s, allow_nan=False)  # NaN radius is null
    sol = s["solutions"][0]
    assert sol["certified"] == "no" and sol["certified_radius"] is None
    assert sol["certified_reason"].startswith("at most one")
    s2 = summary(results["line5-oriented"])
    assert [x["certified"] for x in s2["solutions"]] == ["unique", "unique"]
    assert s2["solutions"][0]["certified_reason"] is None
    assert s2["solutions"][0]["certified_radius"] == 0.0
    console = Console(record=True, width=200)
    render(s, console)
    text = console.export_text()
    assert "certified" in text and "not certified (1, 6, 7): at most one" in text
    console = Console(record=True, width=200)
    render(summary(results["robots6"]), console)
    text = console.export_text()
    assert "feasible" in text and "not certified" not in text


def test_show_and_solve_json(tmp_path):
    out, js = tmp_path / "r.h5", tmp_path / "r.json"
    res = invoke("solve", PROBLEMS / "robots6.yaml", "-o", out, "--json", js, "-q")
    assert res.exit_code == 0, res.output
    (sol,) = json.loads(js.read_text())["solutions"]
    assert sol["certified"] == "feasible" and sol["residual"] == 0.0
    res = invoke("show", out, "--json")
    assert res.exit_code == 0, res.output
    (shown,) = json.loads(res.output)["solutions"]
    assert shown["certified"] == "feasible" and shown["certified_radius"] == 0.0
    res = invoke("show", out)
    assert "certified" in res.output and "feasible" in res.output


def test_no_certify_says_why(tmp_path):
    r = solve(load_problem(PROBLEMS / "robots6.yaml"), certify=False)
    (s,) = r.solutions
    assert s.certified == "no" and "not attempted" in s.certified_reason


def test_bnp_info_counts_the_certificates():
    est = run("bnp", load_problem(PROBLEMS / "robots6-free.yaml"))
    assert est.info["certified"] == {"unique": 0, "feasible": 8, "no": 0}


def _with_expect(name: str, block: str) -> str:
    text = (PROBLEMS / f"{name}.yaml").read_text(encoding="utf-8")
    return text[: text.index("\nexpect:")] + "\n" + block


def test_regress_certified_passes_and_fails(tmp_path, monkeypatch):
    cases = [("robots6", "all", PASS), ("robots6", "feasible", PASS),
             ("robots6", "unique", FAIL), ("line5", "unique", PASS),
             ("network-08", "unique", PASS), ("network-08", "all", FAIL)]
    for j, (name, want, result) in enumerate(cases):
        if j == len(cases) - 1:  # no square roots allowed: the irrational solutions say no
            monkeypatch.setattr(algebraic, "MAX_ROOTS", 0)
        path = tmp_path / f"c{j}.yaml"
        path.write_text(_with_expect(name, f"expect:\n  certified: {want}\n"), encoding="utf-8")
        (row,) = run_regress([path])
        assert (row.check, row.result) == ("certified", result), row
        if name == "network-08" and result == FAIL:
            assert row.got == "4 unique, 3 no" and "at most one" in row.detail


def test_regress_rejects_a_bad_certified_value(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(_with_expect("robots6", "expect:\n  certified: some\n"), encoding="utf-8")
    res = invoke("regress", path)
    assert res.exit_code == 2, res.output
    assert "expect.certified" in res.output and "Traceback" not in res.output
