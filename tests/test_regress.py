"""`locsolve regress`: the corpus passes (this is how CI runs it), and wrong expectations fail."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.cli import main
from locsolve.errors import LocsolveError
from locsolve.regress import FAIL, PASS, SKIP, all_passed, run_regress, tally

LINE5 = (PROBLEMS / "line5.yaml").read_text(encoding="utf-8")


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def with_expect(text: str, block: str) -> str:
    """``text`` with its expect: block (the file's last section) replaced by ``block``."""
    head = text[: text.index("\nexpect:")]
    return head + "\n" + block


def test_regress_over_the_corpus_passes(tmp_path):
    """CI runs the README's pytest command, so this is CI's `locsolve regress problems/`."""
    out = tmp_path / "rows.json"
    res = invoke("regress", PROBLEMS, "--json", out)
    assert res.exit_code == 0, res.output
    rows = json.loads(out.read_text())["rows"]  # one shape with compare and summary.json
    files = {Path(r["file"]).name for r in rows}
    assert files == {p.name for p in PROBLEMS.glob("*.yaml")}
    checked = {Path(r["file"]).name for r in rows if r["result"] == PASS}
    assert len(checked) >= 15
    assert all(r["result"] == PASS for r in rows), [r for r in rows if r["result"] != PASS]
    checks = {(Path(r["file"]).stem, r["check"]) for r in rows}
    # every kind of check is exercised by the corpus
    assert {c for _, c in checks} >= {"status", "solutions", "max_empty_boxes", "max_boxes",
                                      "truth_in_solution", "rmse cdm", "rmse cemds"}
    assert ("fourbar-flex", "status") in checks and ("infeasible-triangle", "status") in checks
    assert re.search(r"\d+ files \(0 without expect\), \d+ checks: \d+ passed, 0 failed", res.output)
    solve_seconds = sum(r["seconds"] for r in rows if r["check"] == "status")
    assert solve_seconds < 60, solve_seconds


def test_wrong_solution_count_fails_and_the_table_shows_it(tmp_path):
    path = write(tmp_path, "line5-wrong.yaml", with_expect(
        LINE5, "expect:\n  status: complete\n  solutions: 3\n  truth_in_solution: true\n"))
    res = invoke("regress", path)
    assert res.exit_code == 1, res.output
    row = next(line for line in res.output.splitlines() if "solutions" in line and "│" in line)
    assert re.search(r"solutions\s+│\s+3\s+│\s+4\s+│\s+FAIL", row), row
    assert re.search(r"status\s+│\s+complete\s+│\s+complete\s+│\s+PASS", res.output)
    assert "1 failed" in res.output


def test_every_kind_of_check_can_fail(tmp_path):
    triangle = (PROBLEMS / "infeasible-triangle.yaml").read_text(encoding="utf-8")
    cases = [
        (LINE5, "status: infeasible", "status", "complete"),
        (LINE5, "max_boxes: 2", "max_boxes", 7),
        (triangle, "max_empty_boxes: 0", "max_empty_boxes", 1),
        (triangle, "solutions: 1", "solutions", 0),
    ]
    for j, (text, line, check, got) in enumerate(cases):
        path = write(tmp_path, f"case{j}.yaml", with_expect(text, f"expect:\n  {line}\n"))
        (row,) = run_regress([path])
        assert (row.check, row.result, row.got) == (check, FAIL, got), row


def test_truth_outside_every_solution_fails(tmp_path):
    moved = LINE5.replace("truth: {A: [0], B: [2], C: [5], D: [9], E: [10]}",
                          "truth: {A: [0], B: [2], C: [5], D: [9], E: [10.5]}")
    assert moved != LINE5
    path = write(tmp_path, "moved.yaml", moved)
    (row,) = [r for r in run_regress([path]) if r.check == "truth_in_solution"]
    assert row.result == FAIL and row.got is False
    assert "outside every box" in row.detail
    # and the opposite expectation then holds
    path = write(tmp_path, "moved-false.yaml", with_expect(moved, "expect:\n  truth_in_solution: false\n"))
    (row,) = run_regress([path])
    assert row.result == PASS


def test_rmse_bound_below_the_error_fails(tmp_path):
    text = (PROBLEMS / "ranges-directions-06.yaml").read_text(encoding="utf-8")
    path = write(tmp_path, "tight.yaml", with_expect(
        text, "expect:\n  rmse: {cdm: 0.001, cemds: 1.0}\n  methods: [mds]\n"))
    res = invoke("regress", path, "--json", "-")
    assert res.exit_code == 1
    rows = {r["check"]: r for r in json.loads(res.output)["rows"]}
    assert rows["rmse cdm"]["result"] == FAIL and rows["rmse cdm"]["got"] > 0.001
    assert rows["rmse cemds"]["result"] == PASS
    assert rows["runs mds"]["result"] == PASS and rows["runs mds"]["got"] == "ok"


def test_method_that_cannot_run_fails(tmp_path):
    # cdm needs directions or bearings: line5 has none
    path = write(tmp_path, "nodir.yaml", with_expect(LINE5, "expect:\n  methods: [cdm]\n"))
    (row,) = run_regress([path])
    assert row.check == "runs cdm" and row.result == FAIL and row.got == "not_applicable"


def test_file_without_expect_is_skipped_not_failed(tmp_path):
    path = write(tmp_path, "plain.yaml", LINE5[: LINE5.index("\n# Established")] + "\n")
    res = invoke("regress", path, PROBLEMS / "robots6.yaml")
    assert res.exit_code == 0, res.output
    assert re.search(r"plain\.yaml\s+│\s+-\s+│\s+-\s+│\s+no expect block\s+│\s+skip", res.output)
    assert "2 files (1 without expect)" in res.output
    rows = run_regress([path])
    assert [r.result for r in rows] == [SKIP] and all_passed(rows)
    assert tally(rows) == {"files": 1, "skipped": 1, "checks": 0, "passed": 0, "failed": 0}


@pytest.mark.parametrize("case, text, message", [
    ("syntax", "locsolve: 1\ndimension: [2\n", "bad.yaml:"),
    ("unknown method",
     LINE5.replace("truth_in_solution: true", "truth_in_solution: true\n  rmse: {magic: 1}"),
     "expect.rmse: unknown method 'magic'"),
    ("rmse without truth", (PROBLEMS / "robots6.yaml").read_text().replace(
        "max_boxes: 1", "max_boxes: 1\n  rmse: {mds: 1}"), "expect.rmse needs a truth"),
])
def test_bad_input_exits_2_with_one_line_and_runs_nothing(tmp_path, case, text, message):
    bad = write(tmp_path, "bad.yaml", text)
    out = tmp_path / "rows.json"
    res = CliRunner().invoke(main, ["regress", str(PROBLEMS / "robots6.yaml"), str(bad),
                                    "--json", str(out)])
    assert res.exit_code == 2, (case, res.output)
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in res.output
    assert not out.exists()


def test_missing_path_and_empty_folder(tmp_path):
    res = CliRunner().invoke(main, ["regress", str(tmp_path / "nope")])
    assert res.exit_code == 2 and "no such file or folder" in res.output
    res = CliRunner().invoke(main, ["regress", str(tmp_path)])
    assert res.exit_code == 2 and "holds no problem files" in res.output
    with pytest.raises(LocsolveError):
        run_regress([])


def test_solver_options_come_from_the_file(tmp_path):
    """fourbar-flex stops at its solver.max_boxes; without that budget it would run on."""
    text = (PROBLEMS / "fourbar-flex.yaml").read_text(encoding="utf-8")
    small = write(tmp_path, "small.yaml", text.replace("max_boxes: 200\n\n", "max_boxes: 50\n\n", 1))
    rows = {r.check: r for r in run_regress([small])}
    assert rows["max_boxes"].got == 50 and rows["status"].got == "incomplete"


def test_help_states_the_exit_statuses():
    res = invoke("regress", "--help")
    assert res.exit_code == 0
    text = " ".join(res.output.split())
    assert "0 when every check holds" in text and "1 when a check fails" in text
    assert "2 for a bad input file" in text


def test_every_table_in_json_is_one_shape(tmp_path):
    """Issue 24, item 11: regress --json, compare --json and a batch's summary.json (and its
    --json) are all {"rows": [...]}, one object per table row."""
    robots6 = str(PROBLEMS / "robots6.yaml")
    docs = {}
    res = invoke("regress", robots6, "--json", "-")
    docs["regress"] = json.loads(res.output)
    res = invoke("compare", robots6, "--methods", "mds", "--json", "-")
    assert res.exit_code == 0, res.output
    docs["compare"] = json.loads(res.output)
    res = invoke("solve", robots6, str(PROBLEMS / "line5.yaml"), "-o", str(tmp_path / "out"),
                 "--jobs", "1", "--json", str(tmp_path / "batch.json"), "-q")
    assert res.exit_code == 0, res.output
    docs["summary.json"] = json.loads((tmp_path / "out" / "summary.json").read_text())
    docs["solve --json"] = json.loads((tmp_path / "batch.json").read_text())
    for name, doc in docs.items():
        assert isinstance(doc, dict) and list(doc) == ["rows"], name
        assert doc["rows"] and all(isinstance(r, dict) for r in doc["rows"]), name
