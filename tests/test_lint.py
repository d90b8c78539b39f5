"""The code stays clean under the linter and the type checker configured in pyproject.toml
([tool.ruff], [tool.mypy]); both are pinned in the ``test`` extra so that a new release's new
rules cannot turn CI red by themselves."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, capture_output=True,
                          text=True, check=False)


def test_ruff_finds_nothing(tmp_path):
    res = _run("ruff", "check", "--cache-dir", str(tmp_path / "ruff"), "src", "tests", "scripts")
    assert res.returncode == 0, res.stdout + res.stderr


def test_mypy_finds_nothing(tmp_path):
    res = _run("mypy", "--cache-dir", str(tmp_path / "mypy"))
    assert res.returncode == 0, res.stdout + res.stderr
    assert "Success" in res.stdout
