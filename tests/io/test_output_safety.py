"""Outputs never destroy inputs or each other (issue 24, items 1-3, 7, 8): an output on an input
or two outputs on one path are refused before any work; a read-only result is refused, a
replaced one keeps its mode, a symbolic link is written through; a batch's -o that names a
.h5 file is refused; a problem without a name keeps its file's stem in show."""

from __future__ import annotations

import json
import os
import shutil
import stat

import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.cli import main


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def refused(res, start: str, what: str) -> None:
    assert res.exit_code == 2, res.output
    lines = res.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(start) and what in lines[0], lines


@pytest.fixture
def r6(tmp_path):
    path = tmp_path / "r6.yaml"
    shutil.copy(PROBLEMS / "robots6.yaml", path)
    return path


def test_an_output_on_an_input_is_refused_and_the_input_kept(r6, tmp_path):
    before = r6.read_bytes()
    refused(cli("solve", r6, "-o", r6), f"{r6}: -o: is an input file", "replace it")
    table = tmp_path / "self.csv"
    shutil.copy(PROBLEMS / "uwb-ranges.csv", table)
    refused(cli("convert", table, "--dimension", "2", "-o", table), f"{table}: -o:",
            "input file")
    refused(cli("diagnose", r6, "-o", r6), f"{r6}: -o:", "input file")
    assert r6.read_bytes() == before and table.read_bytes() == (
        PROBLEMS / "uwb-ranges.csv").read_bytes()


def test_two_outputs_on_one_path_are_refused(r6, tmp_path):
    same = tmp_path / "same.json"
    refused(cli("solve", r6, "-o", same, "--json", same), f"{same}: --json:",
            "also the path of -o")
    png = tmp_path / "same.png"
    refused(cli("solve", r6, "-o", png, "--plot", png), f"{png}: --plot:", "also the path")
    assert not same.exists() and not png.exists()


def test_a_read_only_result_is_refused_and_a_replaced_one_keeps_its_mode(r6, tmp_path):
    out = tmp_path / "ro.h5"
    assert cli("solve", r6, "-o", out, "-q").exit_code == 0
    os.chmod(out, 0o444)
    before = out.read_bytes()
    refused(cli("solve", r6, "-o", out, "-q"), f"{out}: -o:", "read-only")
    assert out.read_bytes() == before
    os.chmod(out, 0o600)
    assert cli("solve", r6, "-o", out, "-q").exit_code == 0
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o600


def test_a_symbolic_link_is_written_through(r6, tmp_path):
    target, link = tmp_path / "real.h5", tmp_path / "link.h5"
    link.symlink_to(target.name)
    assert cli("solve", r6, "-o", link, "-q").exit_code == 0
    assert link.is_symlink() and target.is_file()
    assert cli("show", link).exit_code == 0


def test_a_batch_output_named_like_a_result_file_is_refused(r6, tmp_path):
    other = tmp_path / "line5.yaml"
    shutil.copy(PROBLEMS / "line5.yaml", other)
    out = tmp_path / "two.h5"
    refused(cli("solve", r6, other, "-o", out), f"{out}: -o:", "need a folder")
    assert not out.exists()


def test_a_problem_without_a_name_keeps_its_stem_in_show(tmp_path):
    text = (PROBLEMS / "robots6.yaml").read_text(encoding="utf-8")
    lines = [line for line in text.splitlines() if not line.startswith("name:")]
    path = tmp_path / "noname.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    out = tmp_path / "noname.h5"
    res = cli("solve", path, "-o", out)
    assert res.exit_code == 0 and res.stdout.startswith("noname: ")
    shown = cli("show", out)
    assert shown.stdout.startswith("noname: ")


def test_info_piped_lists_a_few_labels_not_every_one(tmp_path):
    """Issue 24, item 12: a 150-point file padded every line of info to 809 characters."""
    from locsolve import generate
    from locsolve.io import write_problem

    path = tmp_path / "net150.yaml"
    write_problem(generate.network(150, 2, radius=0.2, seed=1), path)
    res = cli("info", path)
    assert res.exit_code == 0
    widths = [len(line) for line in res.stdout.splitlines()]
    assert max(widths) < 200, max(widths)
    assert "more in --json" in res.stdout
    lines = res.stdout.splitlines()
    start = next(j for j, line in enumerate(lines) if line.startswith("dimension"))
    facts = lines[start:start + 11]  # dimension ... rigid: no padding to the widest value
    assert facts[-1].startswith("rigid") and all(line == line.rstrip() for line in facts), facts


def _grid(n: int) -> str:
    """A 2-D problem file of n points on a line of unit steps (pairs i, i+1 and i, i+2):
    generically rigid, n x 2 unknowns, 2n - 3 measured pairs."""
    labels = [f"P{i}" for i in range(n)]
    rows = [f"  - {{pair: [P{i}, P{k}], range: [{k - i - 0.01}, {k - i + 0.01}]}}"
            for i in range(n) for k in (i + 1, i + 2) if k < n]
    return ("locsolve: 1\ndimension: 2\npoints: [" + ", ".join(labels) + "]\ndistances:\n"
            + "\n".join(rows) + "\n")


def test_info_of_a_large_file_skips_the_rigidity_test_and_says_so(tmp_path, monkeypatch):
    """Issue 24, item 12: info on 3000 points took 112 s (99 s the dense SVD of the rigidity
    matrix, 13 s a rich table of 16 773 rows, 13 s the pure-Python YAML composer)."""
    import locsolve.describe

    path = tmp_path / "line.yaml"
    path.write_text(_grid(300))
    monkeypatch.setattr(locsolve.describe, "RIGIDITY_UNKNOWNS", 500)  # 600 unknowns: above
    res = cli("info", path)
    assert res.exit_code == 0, res.output
    assert ("rigid         not tested: 600 unknowns, above 500: the rank test is a dense SVD of "
            "the 597 x 600 rigidity matrix; --rigidity runs it") in res.stdout
    assert "... 397 more measured pairs in --json" in res.stdout  # 200 rows shown
    assert res.stdout.count("│") == 2 * 200
    data = json.loads(cli("info", path, "--json").stdout)
    assert data["graph"]["rigid"] is None and data["graph"]["rigidity_rank"] is None
    assert len(data["distances"]) == 597 and "600 unknowns" in data["graph"]["rigidity_skipped"]
    forced = json.loads(cli("info", path, "--json", "--rigidity").stdout)["graph"]
    assert forced["rigid"] is True and forced["rigidity_rank"] == 597
    assert forced["rigidity_skipped"] is None
    small = json.loads(cli("info", path, "--json", "--no-rigidity").stdout)["graph"]
    assert small["rigid"] is None
    monkeypatch.setattr(locsolve.describe, "RIGIDITY_UNKNOWNS", 2400)  # 600: below
    asked = cli("info", path, "--no-rigidity")
    assert "rigid         not tested: not asked for; --rigidity runs it" in asked.stdout


@pytest.mark.parametrize("flag", ["--noise-distance", "--square"])
def test_a_nan_option_of_generate_is_named_as_such(flag, tmp_path):
    """Issue 24, item 9: "--noise-distance nan" said "nan: above 1e+100"."""
    out = tmp_path / "n.yaml"
    res = cli("generate", "network", "--nodes", "5", "--dim", "2", flag, "nan", "-o", out)
    refused(res, f"{flag}: must be a finite number, got nan", "")
    assert not out.exists()


@pytest.mark.parametrize("command", [
    ["solve", "{r6}", "-o", "{d}/o.h5", "--plot", "{d}/o.png", "--json", "{d}/o.json"],
    ["compare", "{r6}", "--methods", "mds", "--plot", "{d}/o.png", "--json", "{d}/o.json"],
], ids=["solve", "compare"])
def test_every_requested_file_is_written_when_stdout_closes_early(command, r6, tmp_path):
    """Issue 24, item 6: `... --plot o.png --json o.json | head -1` wrote the .h5 and the .json
    but not the picture; now every file is written before the first line is printed."""
    import subprocess
    import sys

    args = [a.format(r6=r6, d=tmp_path) for a in command]
    with subprocess.Popen([sys.executable, "-m", "locsolve", *args], stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE) as proc:
        proc.stdout.close()  # as `| head -0`: the first print meets a closed pipe
        err = proc.stderr.read().decode()
        assert proc.wait(timeout=120) in (0, 141), err
    assert "Traceback" not in err
    for name in ("o.png", "o.json") + (("o.h5",) if command[0] == "solve" else ()):
        assert (tmp_path / name).stat().st_size > 0, name
