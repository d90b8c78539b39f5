"""Many files on every executor: the same results, bad files reported, summary.json."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.batch import BatchStop, solve_files
from locsolve.cli import main
from locsolve.executors import ExecutorError, executor
from locsolve.io.hdf5 import read_result

BAD = "locsolve: 1\ndimension: 2\npoints: [A, B]\ndistances:\n  - {pair: [A, C], value: 1}\n"
INFEASIBLE = ("locsolve: 1\ndimension: 2\npoints: [A, B, C]\ndistances:\n"
              "  - {pair: [A, B], value: 1}\n  - {pair: [B, C], value: 1}\n"
              "  - {pair: [A, C], value: 3}\n")


@pytest.fixture
def files(tmp_path):
    (tmp_path / "in").mkdir()
    bad = tmp_path / "in" / "bad.yaml"
    bad.write_text(BAD)
    inf = tmp_path / "in" / "infeasible.yaml"
    inf.write_text(INFEASIBLE)
    return [PROBLEMS / "robots6.yaml", PROBLEMS / "robots6-free.yaml", bad, inf]


def _key(rows):
    return [(r["problem"], r["status"], r["solutions"], r["boxes"], r["error"]) for r in rows]


def test_same_results_on_every_executor(tmp_path, files):
    results = {}
    for name, kw in (("serial", {"jobs": 1}), ("pool", {"jobs": 2}),
                     ("dask", {"scheduler": "local", "jobs": 2})):
        out = tmp_path / name
        out.mkdir()
        with executor(**kw) as ex:
            rows = solve_files(files, out, {}, ex)
        results[name] = _key(rows)
        coords = np.array([s.coordinates for s in read_result(out / "robots6-free.h5").solutions])
        results[name + "-coords"] = coords.round(9).tolist()
    assert results["serial"] == results["pool"] == results["dask"]
    assert results["serial-coords"] == results["pool-coords"] == results["dask-coords"]
    status = {r[0]: r[1] for r in results["serial"]}
    assert status == {"robots6": "complete", "robots6-free": "complete", "bad": "error",
                      "infeasible": "infeasible"}


def test_cli_batch_reports_bad_file_and_writes_the_others(tmp_path, files):
    runner = CliRunner()
    out = tmp_path / "out"
    res = runner.invoke(main, ["solve", *map(str, files), "-o", str(out), "--jobs", "2"])
    assert res.exit_code == 2
    error_lines = [x for x in res.stderr.splitlines() if "bad.yaml:5:" in x]
    assert len(error_lines) == 1 and "distances[0].pair" in error_lines[0]
    assert error_lines == res.stderr.splitlines()  # one line on stderr, the table on stdout
    assert any(" bad " in x and error_lines[0] in x for x in res.stdout.splitlines())
    assert sorted(os.listdir(out)) == ["infeasible.h5", "robots6-free.h5", "robots6.h5",
                                       "summary.json"]
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["complete", "complete", "error", "infeasible"]
    for r in rows:
        assert set(r) == {"file", "problem", "status", "solutions", "solutions_proven",
                          "twins_per_solution", "components", "boxes", "seconds", "result",
                          "error"}
    assert rows[1]["solutions"] == 8 and rows[2]["result"] is None
    assert rows[1]["solutions_proven"] == 8  # robots6-free: 8 boxes within their widths


def test_interrupt_keeps_finished_rows(tmp_path, files):
    with executor(jobs=1) as ex:
        rows = solve_files(files, tmp_path, {}, ex, should_stop=lambda: True)
    assert rows[0]["status"] == "complete"
    assert all(r["status"] == "interrupted" for r in rows[1:])


def test_bad_executor_settings():
    with pytest.raises(ExecutorError):
        with executor(jobs=0):
            pass
    with pytest.raises(ExecutorError, match="cannot reach"):
        with executor(scheduler="tcp://127.0.0.1:9"):
            pass


def test_split_solve_of_the_octahedral_manipulator_matches_serial():
    from locsolve.bnp import solve
    from locsolve.bnp.split import split_solve
    from locsolve.io import load_problem

    p = load_problem(PROBLEMS / "octahedral.yaml")
    serial = solve(p)
    with executor(jobs=2) as ex:
        split = split_solve(p, ex, parts=4)
    assert split.status == serial.status == "complete"
    assert split.stats.boxes_pending == 0
    assert split.parameters["split_parts"] >= 2

    def keys(r):
        return sorted(tuple(round(x, 4) for x in (s.lower[0, 4], s.lower[1, 5], s.lower[2, 3]))
                      for s in r.solutions)

    assert len(split.solutions) == 6 and keys(split) == keys(serial)


def test_files_with_one_stem_get_distinct_results(tmp_path):
    with executor(jobs=1) as ex:
        rows = solve_files([PROBLEMS / "robots6.yaml"] * 2, tmp_path, {}, ex)
    assert [Path(r["result"]).name for r in rows] == ["robots6.h5", "robots6-2.h5"]


def test_every_row_is_named_by_its_file_stem(tmp_path):
    # finished and interrupted rows alike (not the problem's name for some: two copies of one
    # problem could not be told apart)
    for stem in ("first", "second"):
        (tmp_path / f"{stem}.yaml").write_text((PROBLEMS / "robots6.yaml").read_text())
    with executor(jobs=1) as ex:
        rows = solve_files([tmp_path / "first.yaml", tmp_path / "second.yaml"], tmp_path, {}, ex,
                           should_stop=lambda: True)
    assert [(r["problem"], r["status"]) for r in rows] == [("first", "complete"),
                                                          ("second", "interrupted")]


# a four-bar that runs until stopped (bounded by a time limit, should stopping fail)
ENDLESS = ("locsolve: 1\ndimension: 2\npoints: [A, B, C, D]\nunknown_max: 10\ndistances:\n"
           "  - {pair: [A, B], value: 2}\n  - {pair: [B, C], value: 3}\n"
           "  - {pair: [C, D], value: 2.5}\n  - {pair: [D, A], value: 3.5}\n"
           "solver:\n  tolerance: 1.0e-12\n  max_boxes: 10000000\n  time_limit: 120\n")


@pytest.mark.parametrize("jobs", [1, 2])
def test_a_halted_batch_writes_what_its_running_solves_found(tmp_path, jobs):
    files = []
    (tmp_path / "out").mkdir()
    for name in ("a", "b", "c"):
        (tmp_path / f"{name}.yaml").write_text(ENDLESS)
        files.append(tmp_path / f"{name}.yaml")
    with BatchStop() as stop, executor(jobs=jobs) as ex:
        timer = threading.Timer(1.0 + jobs, stop.halt, args=("halted by the test",))
        timer.start()
        try:
            rows = solve_files(files, tmp_path / "out", {}, ex, stop=stop)
        finally:
            timer.cancel()
    running = rows[:jobs]
    assert [r["status"] for r in rows] == ["incomplete"] * jobs + ["interrupted"] * (3 - jobs)
    for row in running:
        data = read_result(row["result"])
        assert data.stop_reason == "halted by the test" and data.stats.boxes_pending > 0
    assert all(r["error"] == "not started: the batch was halted by the test" for r in rows[jobs:])
    assert not os.path.exists(stop.flag.path)  # its folder went with the context


def test_executors_take_items_only_when_a_worker_is_free(tmp_path):
    taken = []

    def items():
        for k in range(6):
            taken.append(k)
            yield k

    with executor(jobs=2) as ex:
        it = ex.imap(abs, items())
        first = next(it)
        assert len(taken) <= 3 and first[0] in (0, 1)  # two handed out, a third once one came
        it.close()


def test_solve_batch_takes_a_folder_and_refuses_one_without_problem_files(tmp_path):
    from locsolve.batch import problem_files
    from locsolve.errors import FileAccessError
    from locsolve.run import problem_paths, solve_batch

    probs = tmp_path / "probs"
    probs.mkdir()
    for stem in ("z", "y"):
        (probs / f"{stem}.yml").write_text((PROBLEMS / "robots6.yaml").read_text())
    (probs / "x.txt").write_text("")
    assert problem_paths([probs]) == ([str(probs / "y.yml"), str(probs / "z.yml")], True)
    assert problem_paths([PROBLEMS / "robots6.yaml"]) == ([str(PROBLEMS / "robots6.yaml")],
                                                           False)
    # files are left to the loader (a batch row), unless checked as regress does
    assert problem_files([tmp_path / "missing.yaml"]) == [str(tmp_path / "missing.yaml")]
    with pytest.raises(FileAccessError, match="no such file"):
        problem_files([tmp_path / "missing.yaml"], check=True)
    batch = solve_batch([probs], tmp_path / "out", jobs=1)
    assert [r["problem"] for r in batch.rows] == ["y", "z"]
    assert sorted(os.listdir(tmp_path / "out")) == ["summary.json", "y.h5", "z.h5"]
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileAccessError, match="folder holds no problem files"):
        solve_batch([tmp_path / "empty"], tmp_path / "out2", jobs=1)
    assert not (tmp_path / "out2").exists()


def test_a_failed_write_is_that_files_error_row(tmp_path, files, monkeypatch):
    # a result file that cannot be written (a full disk) is that file's error row, reported
    # once; the others are written and reported with their files in place
    import locsolve.io.hdf5 as hdf5
    from locsolve.errors import OutputError

    real = hdf5.write_image

    def failing(image, path, option=None):
        if Path(path).stem == "robots6":
            raise OutputError("cannot write: No space left on device", path=str(path),
                              field=option)
        return real(image, path, option)

    monkeypatch.setattr(hdf5, "write_image", failing)
    seen = []

    def progress(row):
        seen.append((row["problem"], row["result"] is not None
                     and Path(row["result"]).is_file()))

    with executor(jobs=1) as ex:
        rows = solve_files(files, tmp_path, {}, ex, progress=progress)
    assert [r["problem"] for r in rows] == ["robots6", "robots6-free", "bad", "infeasible"]
    assert rows[0]["status"] == "error" and "No space left" in rows[0]["error"]
    assert not (tmp_path / "robots6.h5").exists()
    assert [r["status"] for r in rows[1:]] == ["complete", "error", "infeasible"]
    assert seen == [("robots6", False), ("robots6-free", True), ("bad", False),
                    ("infeasible", True)]


def test_a_ctrl_c_during_a_solve_keeps_the_files_written_before(tmp_path, files, monkeypatch):
    import locsolve.batch as batch

    real = batch.solve_one
    calls = []

    def interrupted(task):
        calls.append(task)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(batch, "solve_one", interrupted)
    with executor(jobs=1) as ex:
        rows = solve_files(files, tmp_path, {}, ex)
    assert rows[0]["status"] == "complete" and (tmp_path / "robots6.h5").is_file()
    assert read_result(tmp_path / "robots6.h5").status == "complete"
    assert [r["status"] for r in rows[1:]] == ["interrupted"] * 3
