"""`locsolve validate` and `locsolve info` through click's CliRunner."""

from __future__ import annotations

import builtins
import importlib
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import locsolve
from cases import CASES, Case
from conftest import PROBLEMS
from locsolve.cli import main

CORPUS = sorted(PROBLEMS.glob("*.yaml"))
GOOD = "locsolve: 1\ndimension: 2\npoints: [A, B, C]\ndistances:\n  - {pair: [A, B], value: 3}\n"


def run(*args: str):
    return CliRunner().invoke(main, list(args))


def listing(folder: Path) -> list[tuple[str, int, float]]:
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime)
                  for p in folder.rglob("*"))


def assert_one_error_line(result, prefix: str) -> str:
    assert result.exit_code == 2, (result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(prefix), (lines[0], prefix)
    assert "Traceback" not in result.output and "Traceback" not in result.stderr
    return lines[0]


# --- every malformed file: exit 2, one line FILE:LINE:COL: field: ..., nothing written -----------


@pytest.mark.parametrize("command", ["validate", "info"])
@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_file_gives_one_line_and_exit_2(tmp_path: Path, case: Case, command: str) -> None:
    text, line, column = case.expand()
    path = tmp_path / "bad.yaml"
    path.write_text(text, encoding="utf-8")
    before = listing(tmp_path)
    result = run(command, str(path))
    assert_one_error_line(result, f"{path}:{line}:{column}: {case.field}: ")
    assert result.stdout == ""
    assert listing(tmp_path) == before


def _access_cases(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (path, expected start of the error line)."""
    out = {}
    out["missing"] = tmp_path / "missing.yaml"
    out["folder"] = tmp_path / "folder.yaml"
    out["folder"].mkdir()
    out["fifo"] = tmp_path / "fifo.yaml"
    os.mkfifo(out["fifo"])
    out["empty"] = tmp_path / "empty.yaml"
    out["empty"].write_bytes(b"")
    out["blank"] = tmp_path / "blank.yaml"
    out["blank"].write_bytes(b"  \n\n\t\n")
    out["comments"] = tmp_path / "comments.yaml"
    out["comments"].write_bytes(b"# only a comment\n")
    out["binary"] = tmp_path / "binary.yaml"
    out["binary"].write_bytes(b"locsolve: 1\nab\x00\x01\x02")
    out["latin1"] = tmp_path / "latin1.yaml"
    out["latin1"].write_bytes("locsolve: 1\nname: caf\u00e9\n".encode("latin-1"))
    out["list"] = tmp_path / "list.yaml"
    out["list"].write_text("- 1\n- 2\n")
    out["future"] = tmp_path / "future.yaml"
    out["future"].write_text("locsolve: 3\nwhatever: new\n")
    out["syntax"] = tmp_path / "syntax.yaml"
    out["syntax"].write_text("locsolve: 1\npoints: [A, B\n")
    expected = {
        "missing": "1:1: file: no such file",
        "folder": "1:1: file: is a folder",
        "fifo": "1:1: file: is not a regular file",
        "empty": "1:1: file: file is empty",
        "blank": "1:1: file: file is empty",
        "comments": "1:1: file: no YAML document",
        "binary": "2:3: file: binary file",
        "latin1": "2:10: file: not UTF-8",
        "list": "1:1: document: a problem file is a mapping",
        "future": "1:11: locsolve: format version 3 is not supported",
        "syntax": "3:1: yaml: YAML syntax error",
    }
    return {name: (path, f"{path}:{expected[name]}") for name, path in out.items()}


@pytest.mark.parametrize("command", ["validate", "info"])
@pytest.mark.parametrize("name", ["missing", "folder", "fifo", "empty", "blank", "comments",
                                  "binary", "latin1", "list", "future", "syntax"])
def test_file_access_cases(tmp_path: Path, name: str, command: str) -> None:
    path, prefix = _access_cases(tmp_path)[name]
    before = listing(tmp_path)
    assert_one_error_line(run(command, str(path)), prefix)
    assert listing(tmp_path) == before


@pytest.mark.parametrize("command", ["validate", "info"])
def test_unreadable_file(tmp_path: Path, monkeypatch, command: str) -> None:
    path = tmp_path / "secret.yaml"
    path.write_text(GOOD)
    path.chmod(0)
    real_open = builtins.open

    def open_like_an_ordinary_user(file, mode="r", *args, **kwargs):
        # tests may run as root, who reads anything: honour the permission bits ourselves
        if not os.stat(file).st_mode & (stat.S_IRUSR | stat.S_IRGRP | stat.S_IROTH):
            raise PermissionError(13, "Permission denied", str(file))
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr("locsolve.io.problem_file.open", open_like_an_ordinary_user, raising=False)
    before = listing(tmp_path)
    try:
        assert_one_error_line(run(command, str(path)), f"{path}:1:1: file: permission denied")
    finally:
        path.chmod(0o644)
    assert listing(tmp_path) == before


# --- validate -----------------------------------------------------------------------------------


def test_validate_corpus_is_ok() -> None:
    result = run("validate", *map(str, CORPUS))
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert len(lines) == len(CORPUS) >= 4
    for path, line in zip(CORPUS, lines):
        assert line.startswith(f"{path}: ok (")
    assert result.stderr == ""


def test_validate_mixed_files_reports_each_and_exits_2(tmp_path: Path) -> None:
    good = tmp_path / "good.yaml"
    good.write_text(GOOD)
    bad = tmp_path / "bad.yaml"
    bad.write_text(GOOD + "  - {pair: [A, Z], value: 3}\n")
    result = run("validate", str(good), str(bad), str(tmp_path / "nope.yaml"), str(good))
    assert result.exit_code == 2
    assert result.stdout.splitlines() == [
        f"{good}: ok (dimension 2, 3 points, 1 measured pair, 2 unknown)"] * 2
    assert result.stderr.splitlines() == [
        f"{bad}:6:16: distances[1].pair[1]: unknown point 'Z' (points are A, B, C)",
        f"{tmp_path / 'nope.yaml'}:1:1: file: no such file",
    ]


def test_validate_needs_a_file() -> None:
    result = run("validate")
    assert result.exit_code == 2 and "Missing argument" in result.stderr


# --- info ---------------------------------------------------------------------------------------


def test_info_robots6_table() -> None:
    result = run("info", str(PROBLEMS / "robots6.yaml"))
    assert result.exit_code == 0, result.output
    out = result.stdout
    for needle in ("robots6", "6: R1, R2, R3, R4, R5, R6", "15: 9 measured, 6 unknown",
                   "connected     yes", "rigid         yes in 2-D (rigidity rank 9 of 9",
                   "R1-R2", "[57.99, 58.01]", "+1 (opposite)"):
        assert needle in out, needle


def test_info_json() -> None:
    result = run("info", str(PROBLEMS / "octahedral-oriented.yaml"), "--json")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["name"] == "octahedral-oriented" and data["dimension"] == 3
    assert data["pairs"] == {"total": 15, "measured": 12, "unknown": 3}
    assert data["graph"]["connected"] and data["graph"]["rigid"]
    assert data["graph"]["rigidity_rank"] == data["graph"]["required_rank"] == 12
    assert len(data["orientations"]) == 6 and {o["sign"] for o in data["orientations"]} == {-1}
    assert data["truth"] is None and data["anchors"] == []
    assert len(data["sha256"]) == 64


def test_info_flexible_disconnected_with_truth(tmp_path: Path) -> None:
    path = tmp_path / "parts.yaml"
    path.write_text("""locsolve: 1
dimension: 2
points: [A, B, C, D, E]
unknown_max: 10
distances:
  - {pair: [A, B], value: 1}
  - {pair: [B, C], value: 1}
  - {pair: [D, E], value: 2, tolerance: 0.1}
truth: {A: [0, 0], B: [1, 0], C: [1, 1.5]}
anchors: {A: [0, 0]}
""")
    data = json.loads(run("info", str(path), "--json").stdout)
    assert data["graph"]["components"] == [["A", "B", "C"], ["D", "E"]]
    assert not data["graph"]["connected"] and not data["graph"]["rigid"]
    assert data["graph"]["flexes"] == 7 - 3
    assert data["truth"] == ["A", "B", "C"] and data["anchors"] == ["A"]
    assert data["truth_violation"] == pytest.approx(1.5**2 - 1.0)
    table = run("info", str(path)).stdout
    assert "2 components: A, B, C; D, E" in table and "rigid         no" in table
    assert "leaves a measured range by 1.25" in table


# --- the group: help, version, debug, internal errors --------------------------------------------


@pytest.mark.parametrize("args", [["--help"], ["validate", "--help"], ["info", "--help"]])
def test_help_has_examples(args: list[str]) -> None:
    result = run(*args)
    assert result.exit_code == 0 and "Examples:" in result.stdout and "locsolve " in result.stdout


def test_version() -> None:
    result = run("--version")
    assert result.exit_code == 0 and result.stdout.strip() == f"locsolve, version {locsolve.__version__}"


def test_python_dash_m() -> None:
    done = subprocess.run([sys.executable, "-m", "locsolve", "validate",
                           str(PROBLEMS / "robots6.yaml")],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0 and ": ok (" in done.stdout, done.stderr


def test_debug_shows_traceback_for_user_errors(tmp_path: Path) -> None:
    result = run("--debug", "info", str(tmp_path / "missing.yaml"))
    assert result.exit_code == 2
    assert "Traceback" in result.stderr and "MissingFileError" in result.stderr
    assert result.stderr.splitlines()[-1] == f"{tmp_path / 'missing.yaml'}:1:1: file: no such file"


def test_internal_error_is_one_line_exit_1(monkeypatch) -> None:
    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    # (the name locsolve.cli.info is the click command; the module is in sys.modules)
    monkeypatch.setattr(importlib.import_module("locsolve.cli.info"), "describe", broken)
    path = str(PROBLEMS / "robots6.yaml")
    result = run("info", path)
    assert result.exit_code == 1
    assert result.stderr.splitlines() == ["internal error: RuntimeError: boom (rerun with --debug)"]
    result = run("--debug", "info", path)
    assert result.exit_code == 1
    assert "Traceback" in result.stderr and result.stderr.splitlines()[-1].startswith("internal error")
