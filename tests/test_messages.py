"""Wording of the messages a new user meets: the size limit states the figures of the problem's
dimension, install hints use the README's form for a clone, a missing dask names --scheduler."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from locsolve.bnp.limits import MAX_POINTS, MAX_SWEEP_ENTRIES, max_points, sweep_entries
from locsolve.cli import main
from locsolve.options import Options

ROOT = Path(__file__).resolve().parent.parent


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
    result = cli("solve", str(ROOT / "problems" / "robots6.yaml"), "-o", str(tmp_path / "x.h5"),
                 "--scheduler", "local")
    assert result.exit_code == 2
    (line,) = result.stderr.splitlines()
    assert line.startswith("--scheduler: needs dask.distributed: pip install ")
    assert not (tmp_path / "x.h5").exists()
