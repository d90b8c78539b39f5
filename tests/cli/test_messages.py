"""Wording of the messages a new user meets: the size limit states the figures of the problem's
dimension, install hints use the README's form for a clone, a missing dask names --scheduler,
a bad solver option reads the same from Python, a problem file and the command line."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.bnp.limits import MAX_POINTS, MAX_SWEEP_ENTRIES, max_points, sweep_entries
from locsolve.cli import main
from locsolve.errors import OptionError
from locsolve.options import Options, check


def cli(*args: str):
    return CliRunner().invoke(main, list(args))


def points_file(tmp_path: Path, n: int, q: int) -> str:
    labels = ", ".join(f"P{i}" for i in range(n))
    path = tmp_path / f"big{q}d.yaml"
    path.write_text(f"locsolve: 1\ndimension: {q}\npoints: [{labels}]\nunknown_max: 10\n"
                    "distances:\n  - {pair: [P0, P1], value: 1}\n", encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("n, q, flags, tail", [
    (180, 3, [], "at most 172 points in 3-D with axes_per_sweep auto, pivots auto; pass --force "
                 "to solve anyway"),
    (29, 3, ["--pivots", "all"], "at most 28 points in 3-D with axes_per_sweep auto, pivots all; "
                                 "pass --force to solve anyway"),
    (150, 2, ["--pivots", "all"], "at most 119 points in 2-D with axes_per_sweep auto, pivots "
                                  "all; pass --force to solve anyway"),
    (80, 2, ["--axes-per-sweep", "all", "--pivots", "all"],
     "at most 60 points in 2-D with axes_per_sweep all, pivots all; pass --force to solve anyway"),
    (250, 1, [], "at most 200 points in any dimension; pass --force to solve anyway"),
])
def test_size_limit_states_the_limits_of_the_dimension(tmp_path, n, q, flags, tail):
    path = points_file(tmp_path, n, q)
    result = cli("solve", path, "-o", str(tmp_path / "x.h5"), *flags)
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"{path}: points: {n} points in {q}-D: ") and line.endswith(tail), line
    if q > 1:
        assert f"(limit {MAX_SWEEP_ENTRIES:,})" in line and str(MAX_POINTS) not in line
    assert not (tmp_path / "x.h5").exists()


def test_max_points_is_the_largest_size_within_the_limits():
    for q in (1, 2, 3, 4):
        for options in (Options(), Options(axes_per_sweep="all"), Options(axes_per_sweep=7),
                        Options(pivots="all"), Options(axes_per_sweep="all", pivots=3)):
            most = max_points(q, options)
            assert most <= MAX_POINTS

            def work(n, q=q, options=options):
                return sweep_entries(n, q, options.axes(n), options.pivot_count(n))

            assert all(work(n) <= MAX_SWEEP_ENTRIES for n in range(2, most + 1))
            if most < MAX_POINTS:
                assert work(most + 1) > MAX_SWEEP_ENTRIES


def test_missing_dask_is_an_option_error_of_scheduler(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    result = cli("solve", str(PROBLEMS / "robots6.yaml"), "-o", str(tmp_path / "x.h5"),
                 "--scheduler", "local")
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("--scheduler: needs dask.distributed: pip install ")
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.parametrize("name, text, flag, message", [
    ("max_boxes", "0", "--max-boxes", "must be at least 1, got 0"),
    ("stall", "1.5", "--stall", "must be > 0 and < 1, got 1.5"),
    ("pivots", "some", "--pivots", "must be a whole number, all or auto, got "),
    ("projection", "cubic", "--projection", "must be one of monotone, interval, got 'cubic'"),
    ("time_limit", "nan", "--time-limit", "must be a finite number, got nan"),
])
def test_a_bad_solver_option_reads_the_same_in_every_layer(tmp_path, name, text, flag, message):
    """One rule per option (locsolve.options.RULES): only the location differs, the parameter
    for Python, FILE:LINE:COL: solver.name for a file, the flag on the command line."""
    value = {"0": 0, "1.5": 1.5, "nan": float("nan")}.get(text, text)
    with pytest.raises(OptionError) as lib:
        check(name, value)
    assert str(lib.value).startswith(f"{name}: {message}")
    path = tmp_path / "bad.yaml"
    path.write_text("locsolve: 1\ndimension: 1\npoints: [A, B]\n"
                    f"distances: [{{pair: [A, B], value: 1}}]\nsolver:\n  {name}: {text}\n",
                    encoding="utf-8")
    result = cli("solve", str(path), "-o", str(tmp_path / "x.h5"))
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith(f"{path}:6:{len(name) + 5}: solver.{name}: {message}"), line
    if name in ("max_boxes", "pivots", "projection", "time_limit"):  # the flags of solve
        result = cli("solve", str(path), "-o", str(tmp_path / "x.h5"), flag, text)
        assert result.exit_code == 2
        (line,) = result.stderr.splitlines()
        assert line.startswith(f"{flag}: {message}"), line
    assert not (tmp_path / "x.h5").exists()
