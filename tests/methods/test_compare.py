"""`locsolve compare` and locsolve.compare: rows, trials, sweeps, JSON, plot, errors."""

from __future__ import annotations

import json
import sys
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve import compare as lib
from locsolve import generate
from locsolve.cli import main
from locsolve.io import load_problem, write_problem
from locsolve.methods import run as run_method

ROBOTS6 = str(PROBLEMS / "robots6.yaml")
ROW_KEYS = {"problem", "method", "trial", "noise_distance", "noise_angle", "rmse", "in_range",
            "orientation_ok", "solutions", "seconds", "status", "reason", "certified"}


def cli(*args: str):
    return CliRunner().invoke(main, list(args))


def one_error_line(result, prefix: str) -> str:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(prefix), lines[0]
    assert "Traceback" not in result.output
    return lines[0]


def by_method(rows):
    out: dict[str, list[dict]] = {}
    for row in rows:
        out.setdefault(row["method"], []).append(row)
    return out


def without_seconds(rows):
    return [{k: v for k, v in row.items() if k != "seconds"} for row in rows]


@pytest.fixture(scope="module")
def scenario(tmp_path_factory) -> str:
    """A 6-point network with truth, directions and signs, written by `locsolve generate`."""
    path = tmp_path_factory.mktemp("scenario") / "net6.yaml"
    result = cli("generate", "network", "--nodes", "6", "--dim", "2", "--directions",
                 "--orient-fraction", "0.1", "--seed", "1", "-o", str(path))
    assert result.exit_code == 0, result.output
    return str(path)


# ---- without --trials: the files' measurements -----------------------------------------


def test_robots6_mds_and_bnp_table_and_json(tmp_path):
    out = tmp_path / "rows.json"
    result = cli("compare", ROBOTS6, "--methods", "mds,bnp", "--json", str(out))
    assert result.exit_code == 0, result.output
    assert result.stderr == ""  # no progress bar when stderr is not a terminal
    for word in ("method", "rmse", "in_range", "orientation_ok", "solutions", "seconds", "mds", "bnp"):
        assert word in result.stdout
    rows = json.loads(out.read_text())["rows"]
    assert [r["method"] for r in rows] == ["mds", "bnp"]
    assert all(set(r) == ROW_KEYS for r in rows)
    assert rows[0]["certified"] is None  # a baseline proves nothing
    assert rows[1]["certified"] == {"unique": 0, "feasible": 1, "no": 0}
    assert "certified" in result.stdout and "1 feasible" in result.stdout
    mds, bnp = rows
    assert bnp["solutions"] == 1 and bnp["in_range"] == 1.0 and bnp["orientation_ok"] == 1.0
    assert bnp["status"] == "ok" and bnp["seconds"] > 0
    assert mds["solutions"] == 1 and mds["in_range"] < 1.0
    # robots6 has no truth: no RMSE, and no trial or noise level without --trials
    assert mds["rmse"] is None and bnp["rmse"] is None
    assert all(r["trial"] is None and r["noise_distance"] is None for r in rows)
    assert all(r["problem"] == ROBOTS6 for r in rows)


def test_json_to_stdout_replaces_the_table():
    result = cli("compare", ROBOTS6, "--methods", "bnp", "--json", "-")
    assert result.exit_code == 0, result.output
    assert [r["solutions"] for r in json.loads(result.stdout)["rows"]] == [1]


def test_not_applicable_method_is_a_row_not_a_crash():
    result = cli("compare", ROBOTS6, "--methods", "cdm,orient,mds", "--json", "-")
    assert result.exit_code == 0, result.output
    rows = json.loads(result.stdout)["rows"]
    assert [r["status"] for r in rows] == ["not_applicable", "not_applicable", "ok"]
    assert "directions or bearings" in rows[0]["reason"] and rows[0]["solutions"] == 0
    table = cli("compare", ROBOTS6, "--methods", "cdm,mds")
    assert table.exit_code == 0 and "not_applicable" in table.stdout


def test_default_is_every_method():
    rows = json.loads(cli("compare", ROBOTS6, "--json", "-").stdout)["rows"]
    assert [r["method"] for r in rows] == ["mds", "emds", "cemds", "cdm", "orient", "bnp"]


def test_file_with_truth_gets_an_rmse(scenario):
    rows = json.loads(cli("compare", scenario, "--methods", "mds,cdm,bnp", "--json", "-").stdout)["rows"]
    # the generated file is noiseless: every method recovers the truth
    assert all(r["status"] == "ok" and r["rmse"] < 1e-9 for r in rows), rows


def test_robots6_over_100_seeded_draws_bnp_always_inside_mds_never():
    # the other half of tests/methods/test_methods_mds.py (paper 000, Sec. 5.1: MDS-MAP with a
    # random distance inside each range met all ranges in 0 of 100 runs), through compare
    problem = load_problem(ROBOTS6)
    mds_in, bnp_in, bnp_solutions = [], [], []
    for seed in range(100):
        rows = by_method(lib.compare([problem], ["mds", "bnp"], seed=seed,
                                     options={"mds": {"sample": "random"}}))
        mds_in.append(rows["mds"][0]["in_range"])
        bnp_in.append(rows["bnp"][0]["in_range"])
        bnp_solutions.append(rows["bnp"][0]["solutions"])
    assert bnp_solutions == [1] * 100 and bnp_in == [1.0] * 100
    assert all(f < 1.0 for f in mds_in)
    # the seed reaches mds: the 100 draws are not one draw repeated
    draws = {tuple(run_method("mds", problem, rng=np.random.default_rng([s]), sample="random")
                   .coordinates[0].round(9).ravel()) for s in range(5)}
    assert len(draws) == 5


def test_robots6_as_a_scenario_100_trials(tmp_path):
    # robots6's own solution as truth, fresh ranges (+-3 sigma) in each of 100 seeded trials:
    # bnp finds one configuration inside every range each time, mds in none
    problem = load_problem(ROBOTS6)
    truth = run_method("bnp", problem).coordinates[0]
    path = tmp_path / "robots6-truth.yaml"
    write_problem(replace(problem, truth=truth, name="robots6-truth"), path)
    out = tmp_path / "rows.json"
    result = cli("compare", str(path), "--methods", "mds,bnp", "--trials", "100",
                 "--noise-distance", "0.0005", "--noise-angle", "0", "--json", str(out))
    assert result.exit_code == 0, result.output
    rows = by_method(json.loads(out.read_text())["rows"])
    assert [r["trial"] for r in rows["bnp"]] == list(range(100))
    assert all(r["status"] == "ok" and r["solutions"] == 1 and r["in_range"] == 1.0 for r in rows["bnp"])
    assert all(r["in_range"] < 1.0 for r in rows["mds"])
    assert max(r["rmse"] for r in rows["bnp"]) < 0.01 < min(r["rmse"] for r in rows["mds"])


# ---- with --trials: scenarios, sweeps, seeds --------------------------------------------


def test_sweep_json_and_plot(scenario, tmp_path):
    out, png = tmp_path / "sweep.json", tmp_path / "sweep.png"
    result = cli("compare", scenario, "--methods", "mds,cdm,bnp", "--trials", "3",
                 "--noise-distance", "0.01,0.05", "--noise-angle", "0.05", "--seed", "4",
                 "--json", str(out), "--plot", str(png))
    assert result.exit_code == 0, result.output
    assert result.stderr == ""
    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == 2 * 1 * 3 * 3
    assert all(set(r) == ROW_KEYS for r in rows)
    assert {(r["noise_distance"], r["noise_angle"]) for r in rows} == {(0.01, 0.05), (0.05, 0.05)}
    assert sorted({r["trial"] for r in rows}) == [0, 1, 2]
    assert all(r["status"] == "ok" and r["rmse"] is not None and r["rmse"] > 0 for r in rows)
    # more distance noise, larger error (mean over trials, for every method)
    for method, members in by_method(rows).items():
        low = np.mean([r["rmse"] for r in members if r["noise_distance"] == 0.01])
        high = np.mean([r["rmse"] for r in members if r["noise_distance"] == 0.05])
        assert high > low, method
    data = png.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 5000
    assert "σ_d = 0.01" in result.stdout and "σ_d = 0.05" in result.stdout
    assert f"wrote {png}" in result.stdout


def test_trials_are_reproducible_and_follow_the_seed(scenario):
    problem = load_problem(scenario)
    kwargs = dict(trials=3, noise_distance=[0.02], noise_angle=[0.1])
    a = lib.compare([problem], ["mds", "emds"], seed=1, **kwargs)
    b = lib.compare([problem], ["mds", "emds"], seed=1, **kwargs)
    c = lib.compare([problem], ["mds", "emds"], seed=2, **kwargs)
    assert without_seconds(a) == without_seconds(b)
    assert [r["rmse"] for r in a] != [r["rmse"] for r in c]
    # a row does not depend on the other methods run, nor on the other levels of a sweep
    alone = lib.compare([problem], ["emds"], seed=1, **kwargs)
    assert without_seconds(alone) == without_seconds([r for r in a if r["method"] == "emds"])
    swept = lib.compare([problem], ["mds", "emds"], seed=1, trials=3, noise_distance=[0.05, 0.02],
                        noise_angle=[0.3, 0.1])
    assert without_seconds([r for r in swept if (r["noise_distance"], r["noise_angle"]) == (0.02, 0.1)]) \
        == without_seconds(a)
    assert len(swept) == 2 * 2 * 3 * 2


def test_trials_draw_new_measurements_with_the_stated_noise(scenario):
    # trial t uses default_rng([seed, t]) on generate.draw; the methods see that draw
    problem = load_problem(scenario)
    rows = lib.compare([problem], ["mds"], trials=2, noise_distance=[0.03], noise_angle=[0.0], seed=9)
    for trial in (0, 1):
        drawn = generate.draw(problem, noise_distance=0.03, noise_angle=0.0,
                              rng=np.random.default_rng([9, trial]))
        expected = run_method("mds", drawn.problem, distances=drawn.distances)
        from locsolve.evaluate import evaluate

        row = rows[trial]
        assert row["rmse"] == pytest.approx(evaluate(drawn.problem, expected)["rmse"], rel=1e-12)
        assert row["in_range"] == evaluate(drawn.problem, expected)["in_range"]


def test_progress_is_reported_per_trial(scenario):
    calls = []
    lib.compare([load_problem(scenario)], ["mds"], trials=4, noise_distance=[0.01, 0.02],
                progress=lambda done, total: calls.append((done, total)))
    assert calls == [(k, 8) for k in range(1, 9)]


def test_summary_mean_and_spread():
    rows = [
        {"problem": "p", "noise_distance": 0.1, "noise_angle": 0.0, "method": "m", "trial": t,
         "rmse": v, "in_range": 1.0, "orientation_ok": None, "solutions": 1, "seconds": 0.5,
         "status": s, "reason": ""}
        for t, (v, s) in enumerate([(1.0, "ok"), (2.0, "ok"), (4.0, "ok"), (None, "failed")])
    ]
    rows.append({**rows[0], "method": "n", "rmse": None, "in_range": None, "solutions": 0,
                 "status": "not_applicable", "reason": "needs directions"})
    (m, n) = lib.aggregate(rows)
    assert m["rows"] == 4 and m["statuses"] == {"ok": 3, "failed": 1}
    assert m["rmse"]["mean"] == pytest.approx(7 / 3)
    assert m["rmse"]["std"] == pytest.approx(np.std([1.0, 2.0, 4.0], ddof=1))
    assert m["rmse"]["count"] == 3 and m["solutions"]["mean"] == 1.0
    assert m["orientation_ok"] == {"mean": None, "std": None, "count": 0}
    assert n["statuses"] == {"not_applicable": 1} and n["reasons"] == ["needs directions"]
    assert n["seconds"]["mean"] is None  # a method that did not apply has no time


def test_plot_kinds(tmp_path, scenario):
    # matplotlib comes with the test extra (pyproject.toml)
    problem = load_problem(scenario)
    bars = lib.compare([problem], ["mds", "cdm"], trials=2, noise_distance=[0.01])
    lines = lib.compare([problem], ["mds", "cdm"], trials=2, noise_distance=[0.01, 0.03],
                        noise_angle=[0.1, 0.2])
    assert lib.plot(bars, str(tmp_path / "bars.png")) == "bars"
    assert lib.plot(lines, str(tmp_path / "lines.png")) == "lines"
    for name in ("bars.png", "lines.png"):
        assert (tmp_path / name).read_bytes().startswith(b"\x89PNG")
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, no temporary left


# ---- errors: one line, exit status 2, before any work ------------------------------------


def test_unknown_method_is_a_usage_error(tmp_path):
    out = tmp_path / "rows.json"
    result = cli("compare", ROBOTS6, "--methods", "mds,nope", "--json", str(out))
    line = one_error_line(result, "--methods: unknown method 'nope'")
    assert "bnp" in line and not out.exists()
    one_error_line(cli("compare", ROBOTS6, "--methods", "mds,,bnp"), "--methods: empty method name")
    with pytest.raises(lib.CompareError):
        lib.compare([load_problem(ROBOTS6)], ["mds", "nope"])


def test_trials_need_truth():
    one_error_line(cli("compare", ROBOTS6, "--trials", "2"),
                   f"{ROBOTS6}: truth: trials draw new measurements")


def test_noise_levels_need_trials_and_must_be_numbers(scenario):
    one_error_line(cli("compare", scenario, "--noise-distance", "0.1"),
                   "--noise-distance: noise levels need --trials")
    one_error_line(cli("compare", scenario, "--trials", "2", "--noise-angle", "0.1,abc"),
                   "--noise-angle: not a number")
    one_error_line(cli("compare", scenario, "--trials", "2", "--noise-distance", "-0.1"),
                   "--noise-distance: a standard")
    one_error_line(cli("compare", scenario, "--trials", "2", "--noise-distance", "nan"),
                   "--noise-distance: a standard")


def test_bad_problem_file_is_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("locsolve: 1\ndimension: 2\npoints: [A, B]\ndistances:\n  - {pair: [A, C], value: 1}\n")
    one_error_line(cli("compare", ROBOTS6, str(bad)), f"{bad}:5:")


def test_unwritable_output_fails_before_any_work(tmp_path):
    # the output error names the output path first, then the option
    for option, name in (("--json", "rows.json"), ("--plot", "fig.png")):
        target = str(tmp_path / "no" / name)
        one_error_line(cli("compare", ROBOTS6, option, target), f"{target}: {option}: cannot write")
    folder = cli("compare", ROBOTS6, "--plot", str(tmp_path))  # click's own check: usage error
    assert folder.exit_code == 2 and "is a directory" in folder.stderr


def test_plot_without_matplotlib_is_one_line_before_any_work(tmp_path, monkeypatch, scenario):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    calls = []
    monkeypatch.setattr(lib, "compare", lambda *a, **k: calls.append(a) or [])
    out, png = tmp_path / "rows.json", tmp_path / "fig.png"
    result = cli("compare", scenario, "--trials", "2", "--json", str(out), "--plot", str(png))
    line = one_error_line(result, "--plot: needs matplotlib")
    assert "pip install -e '.[plot]'" in line  # the README's form, for a clone
    assert calls == [] and not out.exists() and not png.exists()
    with pytest.raises(lib.CompareError):
        lib.plot([], str(png))
