"""What the commands print: words in the singular for one, no ``-0.0000``; a closed stdout
ends quietly (141); off a terminal, tables and lines are whole."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest
from click.testing import CliRunner
from rich.console import Console

from conftest import PROBLEMS
from locsolve.cli import main
from locsolve.report import render


def invoke(args, cwd=None):
    old = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    finally:
        os.chdir(old)


# --- wording --------------------------------------------------------------------------------


def test_plural_and_fixed():
    from locsolve.report import fixed, plural

    assert [plural(k, "box", "boxes") for k in (0, 1, 2)] == ["0 boxes", "1 box", "2 boxes"]
    assert plural(1, "worker") == "1 worker" and plural(3, "worker") == "3 workers"
    assert [fixed(v) for v in (-0.0, -0.00004, 0.0, -0.00005001, -12.5, 3.14159)] == \
        ["0.0000", "0.0000", "0.0000", "-0.0001", "-12.5000", "3.1416"]


def test_validate_counts_one_orientation_in_the_singular():
    res = invoke(["validate", PROBLEMS / "line5-oriented.yaml"])
    assert res.exit_code == 0, res.output
    assert "1 orientation," in res.stdout and "1 orientations" not in res.stdout
    res = invoke(["validate", PROBLEMS / "robots6.yaml"])
    assert "3 orientations" in res.stdout


def test_info_counts_one_redundant_pair_in_the_singular():
    res = invoke(["info", PROBLEMS / "infeasible-planar-k4.yaml"])
    assert res.exit_code == 0, res.output
    assert "; 1 redundant pair;" in res.stdout


def test_coordinates_never_print_minus_zero(tmp_path):
    res = invoke(["solve", PROBLEMS / "robots6.yaml", "-o", tmp_path / "r.h5"])
    assert res.exit_code == 0, res.output
    assert "-0.0000" not in res.stdout and " 0.0000 " in res.stdout


def test_one_pending_box_and_one_file_worker_in_the_singular(tmp_path):
    s = {"problem": "p", "status": "incomplete", "stop_reason": "box budget reached (1 boxes)",
         "infeasible_reason": None, "looks_continuous": False, "solutions": [],
         "orientations": [], "output": None,
         "stats": {"boxes_total": 1, "boxes_solution": 0, "boxes_empty": 0,
                   "boxes_internal": 0, "boxes_pending": 1, "reductions": 1, "seconds": 0.1}}
    console = Console(record=True, width=200)
    render(s, console)
    assert "— 1 box still pending" in console.export_text()
    (tmp_path / "out").mkdir()
    res = invoke(["solve", PROBLEMS / "robots6.yaml", "-o", tmp_path / "out", "--jobs", "1"])
    assert res.exit_code == 0, res.output
    assert re.search(r"\b1 problem \(serial, 1 worker\)", res.stdout), res.stdout


# --- a closed stdout (`| head -1`) ------------------------------------------------------------


def _closed_stdout_run(args, cwd):
    """Run ``python -m locsolve ARGS`` with a stdout whose reader has already gone (what
    ``| head -1`` is once head has its line): every write meets EPIPE."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run([sys.executable, "-m", "locsolve", *map(str, args)], cwd=cwd,
                              stdout=write, stderr=subprocess.PIPE, text=True, timeout=120,
                              check=False)
    finally:
        os.close(write)


@pytest.mark.parametrize("args,written", [
    (["solve", PROBLEMS / "octahedral.yaml"], "octahedral.h5"),           # rich tables
    (["solve", PROBLEMS / "robots6.yaml", "--json", "-"], "robots6.h5"),  # click.echo
    (["solve", PROBLEMS / "robots6.yaml", PROBLEMS / "line5.yaml", "-o", "out", "--jobs", "1"],
     "out/summary.json"),                                                 # the batch table
    (["info", PROBLEMS / "octahedral.yaml"], None),
    (["validate", *sorted(PROBLEMS.glob("*.yaml"))], None),
])
def test_closed_stdout_ends_quietly_with_141(tmp_path, args, written):
    done = _closed_stdout_run(args, tmp_path)
    assert (done.returncode, done.stderr) == (141, "")
    if written:
        assert (tmp_path / written).is_file()  # the solve happened and was written


def test_closed_stdout_on_a_plain_rich_console_is_141_too(tmp_path):
    # a command printing on rich's own Console (rich exits 1 on EPIPE) ends the same way
    script = ("import click, rich.console\n"
              "from locsolve.cli import main\n"
              "@click.command()\n"
              "def plain():\n"
              "    rich.console.Console().print('x' * 100)\n"
              "main.add_command(plain)\n"
              "main(['plain'], prog_name='locsolve')\n")
    read, write = os.pipe()
    os.close(read)
    try:
        done = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, stdout=write,
                              stderr=subprocess.PIPE, text=True, timeout=120, check=False)
    finally:
        os.close(write)
    assert (done.returncode, done.stderr) == (141, "")


# --- tables off a terminal ----------------------------------------------------------------------


def test_batch_table_off_a_terminal_is_whole(tmp_path):
    # two names alike in their first 20 characters, results in a long folder: at 80 columns
    # both were cut to "ranges-directions-lo…" and "…/ranges-directions-…"
    names = ["ranges-directions-long-name-10", "ranges-directions-long-name-10b"]
    for name in names:
        (tmp_path / f"{name}.yaml").write_text((PROBLEMS / "robots6.yaml").read_text())
    out = tmp_path / "a-rather-long-folder-for-the-results" / "of-this-batch"
    res = invoke(["solve", *(f"{n}.yaml" for n in names), "-o", out, "--jobs", "1"], tmp_path)
    assert res.exit_code == 0, res.output
    assert "…" not in res.stdout
    lines = res.stdout.splitlines()
    for name in names:  # one table line each: its name, status and whole result path
        assert sum(f" {name} " in x and "complete" in x and f"{out / name}.h5" in x
                   for x in lines) == 1, res.stdout
    assert f"written: {out / 'summary.json'}" in lines


def test_single_solve_off_a_terminal_is_whole(tmp_path):
    out = tmp_path / "a-rather-long-folder-for-the-results" / "of-this-one-solve" / "r.h5"
    out.parent.mkdir(parents=True)
    res = invoke(["solve", PROBLEMS / "robots6.yaml", "-o", out, "--max-boxes", "1",
                  "--no-orientation"])
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert f"written: {out}" in lines
    assert any(x.startswith("stopped: box budget reached (1 boxes) — ") and
               x.endswith("still pending; the solutions below may not be all") for x in lines)


def test_info_off_a_terminal_is_whole():
    res = invoke(["info", PROBLEMS / "ranges-directions-10.yaml"])
    assert res.exit_code == 0, res.output
    assert any(x.startswith("rigid ") and x.rstrip().endswith("; generic, seed 0)")
               for x in res.stdout.splitlines()), res.stdout
    assert "…" not in res.stdout
