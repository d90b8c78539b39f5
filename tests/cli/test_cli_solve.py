"""`locsolve solve` and the HDF5 result file, read back with plain h5py."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.cli import main
from locsolve.io.hdf5 import ResultFileError, read_result


def run(args, cwd):
    runner = CliRunner()
    old = os.getcwd()
    os.chdir(cwd)
    try:
        return runner.invoke(main, args, catch_exceptions=False)
    finally:
        os.chdir(old)


def test_solve_writes_default_result_with_every_part(tmp_path):
    res = run(["solve", str(PROBLEMS / "robots6.yaml"), "--save-tree"], tmp_path)
    assert res.exit_code == 0, res.output
    assert "complete" in res.output and "1 solution" in res.output
    out = tmp_path / "robots6.h5"
    assert sorted(os.listdir(tmp_path)) == ["robots6.h5"]  # no temporary file left
    with h5py.File(out, "r") as f:
        a = f.attrs
        assert a["format"] == "locsolve-result" and a["format_version"] == 1
        assert a["method"] == "bnp" and a["status"] == "complete"
        assert a["problem_name"] == "robots6"
        import hashlib
        assert a["problem_sha256"] == hashlib.sha256((PROBLEMS / "robots6.yaml").read_bytes()).hexdigest()
        for key in ("locsolve_version", "created"):
            assert key in a
        params = json.loads(a["parameters"])
        assert params["projection"] == "monotone" and params["tolerance"] > 0
        assert f["problem"].attrs["dimension"] == 2
        assert [x.decode() for x in f["problem/points"][()]] == [f"R{i}" for i in range(1, 7)]
        assert "R1" in f["problem/source"][()].decode()
        for grp in ("problem", "smoothed", "reduced"):
            assert f[f"{grp}/lower"].shape == (6, 6) and f[f"{grp}/upper"].shape == (6, 6)
        assert f["solutions/lower"].shape == (1, 6, 6)
        assert f["solutions/coordinates"].shape == (1, 6, 2)
        assert f["solutions/residual"].shape == (1,)
        st = f["stats"].attrs
        assert st["boxes_total"] == st["boxes_solution"] + st["boxes_empty"] + st["boxes_internal"]
        assert st["boxes_pending"] == 0 and st["seconds"] > 0 and st["reductions"] > 0
        assert list(f["tree/kind"].asstr()[()]) == ["solution"]
        assert f["tree/parent"][0] == -1
        # the reduced box lies inside the smoothed one, which lies inside the input
        assert (f["reduced/lower"][()] >= f["smoothed/lower"][()] - 1e-9).all()
        assert (f["smoothed/upper"][()] <= f["problem/upper"][()] + 1e-9).all()


def test_solve_json_and_output_option(tmp_path):
    res = run(["solve", str(PROBLEMS / "robots6-free.yaml"), "-o", "free.h5", "--json", "s.json",
               "--quiet"], tmp_path)
    assert res.exit_code == 0 and res.output == ""
    summary = json.loads((tmp_path / "s.json").read_text())
    assert summary["status"] == "complete" and len(summary["solutions"]) == 8
    assert summary["stats"]["boxes_empty"] == 0
    data = read_result(tmp_path / "free.h5")
    assert data.status == "complete" and len(data.solutions) == 8
    assert all(s.coordinates.shape == (6, 2) for s in data.solutions)


def test_no_orientation_flag(tmp_path):
    res = run(["solve", str(PROBLEMS / "robots6.yaml"), "--no-orientation", "--json", "-"], tmp_path)
    assert res.exit_code == 0
    assert len(json.loads(res.output)["solutions"]) == 8


def test_infeasible_is_a_result_not_a_crash(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("locsolve: 1\ndimension: 2\npoints: [A, B, C]\ndistances:\n"
                 "  - {pair: [A, B], value: 1}\n  - {pair: [B, C], value: 1}\n"
                 "  - {pair: [A, C], value: 3}\n")
    res = run(["solve", str(f)], tmp_path)
    assert res.exit_code == 0
    assert "infeasible" in res.output and "triangle" in res.output
    assert read_result(tmp_path / "bad.h5").status == "infeasible"


@pytest.mark.parametrize("text", ["", "locsolve: 1\ndimension: 2\npoints: [A, A]\n",
                                  "locsolve: 1\ndimension: 2\npoints: [A, B]\nbogus: 1\n"])
def test_bad_input_exit_2_one_line_nothing_written(tmp_path, text):
    f = tmp_path / "in.yaml"
    f.write_text(text)
    before = sorted(os.listdir(tmp_path))
    res = run(["solve", str(f)], tmp_path)
    assert res.exit_code == 2
    lines = [x for x in res.output.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith(str(f)) and "Traceback" not in res.output
    assert sorted(os.listdir(tmp_path)) == before


def test_folder_given_as_problem(tmp_path):
    res = run(["solve", str(tmp_path)], tmp_path)
    assert res.exit_code == 2 and "folder" in res.output


def _three_problems(folder: Path) -> None:
    folder.mkdir()
    for stem in ("b", "a", "c"):
        (folder / f"{stem}.yaml").write_text((PROBLEMS / "robots6.yaml").read_text())
    (folder / "notes.txt").write_text("not a problem\n")
    (folder / "sub").mkdir()  # not searched
    (folder / "sub" / "d.yaml").write_text((PROBLEMS / "robots6.yaml").read_text())


def test_a_folder_is_a_batch_of_its_problem_files(tmp_path):
    _three_problems(tmp_path / "probs")
    res = run(["solve", "probs/", "-o", "out/", "--jobs", "2"], tmp_path)
    assert res.exit_code == 0, res.output
    assert sorted(os.listdir(tmp_path / "out")) == ["a.h5", "b.h5", "c.h5", "summary.json"]
    rows = json.loads((tmp_path / "out" / "summary.json").read_text())["rows"]
    assert [r["problem"] for r in rows] == ["a", "b", "c"]  # sorted
    assert [(r["status"], r["solutions"]) for r in rows] == [("complete", 1)] * 3
    assert read_result(tmp_path / "out" / "b.h5").status == "complete"


def test_a_folder_of_one_file_is_still_a_batch(tmp_path):
    (tmp_path / "one").mkdir()
    (tmp_path / "one" / "r.yaml").write_text((PROBLEMS / "robots6.yaml").read_text())
    res = run(["solve", "one", "-q"], tmp_path)  # no -o: the current folder
    assert res.exit_code == 0, res.output
    assert sorted(os.listdir(tmp_path)) == ["one", "r.h5", "summary.json"]


def test_a_folder_and_a_file_together(tmp_path):
    _three_problems(tmp_path / "probs")
    res = run(["solve", "probs", str(PROBLEMS / "line5.yaml"), "-o", "out", "--json", "-"],
              tmp_path)
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)["rows"]
    assert [r["problem"] for r in rows] == ["a", "b", "c", "line5"]
    assert sorted(os.listdir(tmp_path / "out")) == ["a.h5", "b.h5", "c.h5", "line5.h5",
                                                     "summary.json"]


@pytest.mark.parametrize("extra", [[], [str(PROBLEMS / "robots6.yaml")]])
def test_a_folder_without_problem_files_exit_2_one_line_nothing_written(tmp_path, extra):
    (tmp_path / "empty").mkdir()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "readme.txt").write_text("no problems here\n")
    for folder in ("empty", "other"):
        res = run(["solve", *extra, folder + "/", "-o", "out"], tmp_path)
        assert res.exit_code == 2
        lines = [x for x in res.output.splitlines() if x.strip()]
        assert lines == [f"{folder}/: file: folder holds no problem files (*.yaml, *.yml)"]
        assert sorted(os.listdir(tmp_path)) == ["empty", "other"]  # no out/, no result


def test_a_folder_with_plot_is_refused(tmp_path):
    _three_problems(tmp_path / "probs")
    res = run(["solve", "probs", "--plot", "x.png"], tmp_path)
    assert res.exit_code == 2 and "--plot" in res.output
    assert sorted(os.listdir(tmp_path)) == ["probs"]


def test_help_shows_a_folder_example():
    res = CliRunner().invoke(main, ["solve", "--help"])
    assert "PROBLEM|DIR..." in res.output and "locsolve solve probs/ -o out" in res.output


def test_a_point_never_measured_is_solved_by_components(tmp_path):
    f = tmp_path / "four.yaml"
    f.write_text("locsolve: 1\ndimension: 2\npoints: [P1, P2, P3, P4]\nunknown_max: 10\n"
                 "distances:\n  - {pair: [P1, P2], value: 3, error: 0.1%}\n"
                 "  - {pair: [P2, P3], value: 4, error: 0.1%}\n"
                 "  - {pair: [P1, P3], value: 5, error: 0.1%}\n")
    res = run(["solve", str(f), "--json", "s.json"], tmp_path)
    assert res.exit_code == 0, res.output
    assert "not determined: P4" in res.output
    assert "runs to its budget" not in res.output  # no warning of a search that cannot end
    data = json.loads((tmp_path / "s.json").read_text())
    assert data["status"] == "complete" and data["stats"]["boxes_total"] < 100
    comps = [c for c in data["components"] if c["solved"]]
    assert [c["points"] for c in comps] == [["P1", "P2", "P3"]]


def test_budget_gives_incomplete_with_pending(tmp_path):
    f = tmp_path / "fourbar.yaml"
    f.write_text("locsolve: 1\ndimension: 2\npoints: [A, B, C, D]\nunknown_max: 10\ndistances:\n"
                 "  - {pair: [A, B], value: 2}\n  - {pair: [B, C], value: 3}\n"
                 "  - {pair: [C, D], value: 2.5}\n  - {pair: [D, A], value: 3.5}\n")
    res = run(["solve", str(f), "--max-boxes", "50"], tmp_path)
    assert res.exit_code == 0 and "incomplete" in res.output
    assert "not rigid in 2-D" in res.output  # the warning before a search that cannot end
    data = read_result(tmp_path / "fourbar.h5")
    assert data.status == "incomplete" and data.stats.boxes_pending > 0


def test_read_result_rejects_other_files(tmp_path):
    (tmp_path / "x.h5").write_bytes(b"not hdf5")
    with pytest.raises(ResultFileError, match="not an HDF5 file"):
        read_result(tmp_path / "x.h5")
    with h5py.File(tmp_path / "y.h5", "w") as f:
        f.attrs["format"] = "other"
    with pytest.raises(ResultFileError, match="format"):
        read_result(tmp_path / "y.h5")
    with pytest.raises(ResultFileError, match="folder"):
        read_result(tmp_path)


def test_python_m_locsolve_help():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "locsolve", "solve", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "Examples:" in out and "--max-boxes" in out


def test_size_limit_refused_unless_forced(tmp_path):
    pts = [f"P{i}" for i in range(180)]
    text = (f"locsolve: 1\ndimension: 3\npoints: [{', '.join(pts)}]\nunknown_max: 10\n"
            "distances:\n  - {pair: [P0, P1], value: 1}\n")
    f = tmp_path / "big.yaml"
    f.write_text(text)
    res = run(["solve", str(f)], tmp_path)
    assert res.exit_code == 2
    assert "big.yaml" in res.output and "points" in res.output and "--force" in res.output
    assert not (tmp_path / "big.h5").exists()


@pytest.mark.parametrize("args", [["-o", "/nonexistent-folder/x.h5"],
                                  ["--json", "/nonexistent-folder/x.json"]])
def test_unwritable_output_is_refused_before_any_work(tmp_path, args):
    res = run(["solve", str(PROBLEMS / "robots6.yaml"), *args], tmp_path)
    assert res.exit_code == 2
    assert "no folder" in res.output and "Traceback" not in res.output
    assert os.listdir(tmp_path) == []
