"""`locsolve show`: the solve summary read back from a result file; clear errors otherwise."""

from __future__ import annotations

import json
import os
import re

import h5py
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.cli import main
from locsolve.io import load_problem
from locsolve.io.hdf5 import write_result
from locsolve.report import summary


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """robots6-free solved and written: 8 solutions; and line5-oriented with a sign."""
    folder = tmp_path_factory.mktemp("results")
    out = {}
    for name in ("robots6-free", "line5-oriented", "infeasible-triangle"):
        result = solve(load_problem(PROBLEMS / f"{name}.yaml"))
        out[name] = (write_result(result, folder / f"{name}.h5"), result)
    return out


def test_show_prints_the_summary_of_solve(written):
    path, result = written["robots6-free"]
    res = invoke("show", path)
    assert res.exit_code == 0, res.output
    assert "robots6-free: complete — 8 solutions" in res.output
    assert "solution 8: best estimate ± radius" in res.output
    st = result.stats
    counts = [st.boxes_total, st.boxes_solution, st.boxes_empty, st.boxes_internal, 0]
    assert re.search(r"│\s+" + r"\s+│\s+".join(map(str, counts)) + r"\s+│", res.output)


def test_show_json_is_the_summary_of_the_result(written):
    for name, (path, result) in written.items():
        res = invoke("show", path, "--json")
        assert res.exit_code == 0, res.output
        got = json.loads(res.output)
        want = json.loads(json.dumps(summary(result)))
        assert got["result"] == str(path)
        for key in ("problem", "status", "points", "dimension", "orientations",
                    "infeasible_reason", "stop_reason", "looks_continuous"):
            assert got[key] == want[key], (name, key)
        assert got["stats"] == want["stats"]
        assert len(got["solutions"]) == len(want["solutions"])
        for a, b in zip(got["solutions"], want["solutions"]):
            assert a["coordinates"] == b["coordinates"] and a["signs"] == b["signs"]
            assert a["signs_ok"] == b["signs_ok"] and a["boxes"] == b["boxes"]


def test_show_infeasible_names_the_constraint(written):
    path, _ = written["infeasible-triangle"]
    res = invoke("show", path)
    assert res.exit_code == 0
    assert "infeasible" in res.output and "no configuration fits" in res.output


def _other_hdf5(path):
    with h5py.File(path, "w") as f:
        f.create_dataset("x", data=[1, 2, 3])


def _damaged(path, source):
    with h5py.File(source, "r") as a, h5py.File(path, "w") as b:
        for key, value in a.attrs.items():
            b.attrs[key] = value
        a.copy("problem", b)


@pytest.mark.parametrize("case, make, message", [
    ("missing", None, "no such file"),
    ("folder", lambda p, src: p.mkdir(), "is a folder"),
    ("text", lambda p, src: p.write_text("locsolve: 1\n"), "not an HDF5 file"),
    ("empty", lambda p, src: p.write_bytes(b""), "not an HDF5 file"),
    ("other hdf5", lambda p, src: _other_hdf5(p), "without format = locsolve-result"),
    ("damaged", lambda p, src: _damaged(p, src), "missing part of a result file"),
    ("fifo", lambda p, src: os.mkfifo(p), "not a regular file"),
])
def test_not_a_result_file_is_one_line_and_exit_2(tmp_path, written, case, make, message):
    path = tmp_path / "thing.h5"
    if make is not None:
        make(path, written["robots6-free"][0])
    res = invoke("show", path)
    assert res.exit_code == 2, (case, res.output)
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and message in lines[0], lines
    assert "Traceback" not in res.output


def test_a_loose_radius_shows_how_far_sampling_reached():
    """The least certain points: the sound radius, and in brackets the farthest sampled
    configuration where the radius is over report.LOOSE_RADIUS times it (and only there)."""
    import io

    from rich.console import Console

    from locsolve import report

    s = {"points": ["A", "B", "C"]}
    sol = {"radius": [1.56, 0.02, 0.0], "radius_inner": [0.002, 0.01, 0.0],
           "radius_frame": [0, 1]}
    out = io.StringIO()
    report._uncertainty(s, 1, sol, Console(file=out, width=400))
    line = out.getvalue().strip()
    assert line.startswith("solution 1, least certain points: A ± 1.56 [0.002], B ± 0.02, C ± 0 ")
    assert "[ ]: the farthest sampled configuration, where the sound bound is over 10 times it" in line
    out = io.StringIO()
    report._uncertainty(s, 1, {**sol, "radius_inner": [0.5, 0.01, 0.0]},
                        Console(file=out, width=400))
    assert "[" not in out.getvalue()
