"""What the README shows works: its commands run (or at least parse against the real command
line), the output lines it shows are what they print, the files it cites exist, and CI runs
its test command."""

from __future__ import annotations

import contextlib
import glob
import io
import re
import shlex
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from locsolve.cli import main
from locsolve.io import loads_problem

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")

#: a command that solves more problems than this (a whole folder, ``--trials N``) is only
#: parsed here: the corpus runs in tests/test_regress.py, the batch modes in tests/test_batch.py
MAX_SOLVES = 3
#: seconds for a solve whose output the README does not show (an incomplete search exits 0
#: too; the paper's examples are solved to the end in tests/test_bnp_paper.py)
TIME_LIMIT = 0.5
#: the arguments of these commands name their input files
INPUTS = {"validate": "files", "info": "file", "solve": "problems", "show": "result",
          "compare": "files", "regress": "paths"}


@dataclass
class Command:
    argv: list[str]
    shown: list[str] = field(default_factory=list)  # the output lines the README shows

    def __str__(self) -> str:
        return shlex.join(self.argv)


def blocks(lang: str) -> list[str]:
    return re.findall(r"```" + lang + r"\n(.*?)```", README, flags=re.S)


def readme_commands() -> list[Command]:
    """Every command of the README's ``bash`` blocks and ``$`` lines of its ``console``
    blocks, in README order, ``a && b`` as two commands (the shown output goes with b)."""
    lines: list[list] = [[line, []] for b in blocks("bash") for line in b.splitlines()]
    for b in blocks("console"):
        current = None
        for line in b.splitlines():
            if line.startswith("$ "):
                current = [line[2:], []]
                lines.append(current)
            elif current is not None and current[0].endswith("\\"):
                current[0] = current[0][:-1] + " " + line.strip()
            elif current is not None and line.strip() not in ("", "..."):
                current[1].append(line)
    out = []
    for text, shown in lines:
        words = shlex.split(text, comments=True)
        while "&&" in words:
            k = words.index("&&")
            out.append(Command(words[:k]))
            words = words[k + 1:]
        out.append(Command(words, shown))
    return out


def is_locsolve(cmd: Command) -> bool:
    return Path(cmd.argv[0]).name == "locsolve"


def parse(argv: list[str]) -> click.Context:
    """The context the real ``locsolve`` command line builds for ``argv`` (subcommands
    resolved, every option and value checked), without running anything."""
    command: click.Command = main
    args, parent, name = list(argv), None, "locsolve"
    while isinstance(command, click.Group):
        k = next(i for i, a in enumerate(args) if not a.startswith("-"))
        parent = command.make_context(name, args[:k + 1], parent=parent)  # its options
        name, args = args[k], args[k + 1:]
        command = command.get_command(parent, name)
        assert command is not None, f"unknown command {name!r}"
    return command.make_context(name, args, parent=parent)


def expand(arg: str) -> list[str]:
    """What the shell passes for ``arg`` (sorted glob matches; the word itself otherwise)."""
    if any(c in arg for c in "*?["):
        return sorted(glob.glob(arg)) or [arg]
    return [arg]


def solves(ctx: click.Context, inputs: list[str]) -> int:
    """How many problems the command solves (0 for the ones that only read files)."""
    if ctx.info_name not in ("solve", "compare", "regress"):
        return 0
    paths = inputs or ["problems"]  # regress without arguments: problems/
    files = [f for p in paths for f in (sorted(Path(p).glob("*.yaml")) if Path(p).is_dir() else [p])]
    return len(files) * (ctx.params.get("trials") or 1)


def same(line: str) -> str:
    """A printed line up to its timings (decimal numbers), the spacing of table columns and the
    width of table rules (which follows the width of the timings)."""
    return " ".join(re.sub(r"━+", "━", re.sub(r"\d+\.\d+", "#", line)).split())


def test_every_locsolve_command_parses() -> None:
    commands = [c for c in readme_commands() if is_locsolve(c)]
    assert len(commands) > 10  # the extraction found the README's commands
    for cmd in commands:
        try:
            parse([w for a in cmd.argv[1:] for w in expand(a)])
        except click.ClickException as error:
            pytest.fail(f"README: {cmd}: {error.format_message()}")


def test_readme_commands_run_and_print_what_it_shows(tmp_path, monkeypatch) -> None:
    """In README order, in an empty folder holding problems/: every ``locsolve`` command whose
    input files are there (the repository's, or written by an earlier command) and that solves
    at most MAX_SOLVES problems runs and exits 0 (with a TIME_LIMIT when the README shows no
    output for it), and prints the output lines the README shows with it; the Python example
    reads the result file the first of them wrote."""
    (tmp_path / "problems").symlink_to(ROOT / "problems")
    monkeypatch.chdir(tmp_path)
    ran, runner = [], CliRunner()
    for cmd in readme_commands():
        if not is_locsolve(cmd):
            continue
        args = [w for a in cmd.argv[1:] for w in expand(a)]
        ctx = parse(args)
        given = ctx.params.get(INPUTS.get(ctx.info_name, ""), ()) or ()
        inputs = [given] if isinstance(given, str) else list(given)
        if not all(Path(p).exists() for p in inputs) or solves(ctx, inputs) > MAX_SOLVES:
            continue
        if ctx.info_name in ("solve", "compare") and not cmd.shown:
            args += ["--time-limit", str(TIME_LIMIT)]
        res = runner.invoke(main, args)
        assert res.exit_code == 0, (str(cmd), res.output, res.exception)
        printed = [same(line) for line in res.output.splitlines()]
        for line in cmd.shown:
            assert same(line) in printed, (str(cmd), line, res.output)
        ran.append(str(cmd))
    assert len(ran) >= 8, ran
    example = next(b for b in blocks("python") if "h5py" in b)
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        exec(compile(example, "README.md", "exec"), {})
    assert printed.getvalue().startswith("complete")


def test_setup_commands_are_what_ci_and_the_package_provide() -> None:
    """The quick start's other commands: its test line is a line of .ci/run (CI runs it
    verbatim), and ``pip install -e .`` gives ``.venv/bin/locsolve`` (the entry point is
    this command line); the ``dask`` commands come with the test extra."""
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    quick = blocks("bash")[0].splitlines()
    assert any(".venv/bin/python -m pytest" in line for line in quick)
    for line in quick:
        if "pytest" in line:
            assert line in ci, line
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["scripts"]["locsolve"] == "locsolve.cli:main"
    for cmd in readme_commands():
        if cmd.argv[0] == "dask":
            assert (Path(sys.executable).parent / "dask").exists(), str(cmd)


def cited_paths() -> set[str]:
    """Repository paths the README names: with a folder of the repository in front
    (``docs/...``, ``problems/*.yaml``; links too), and the files of the corpus table."""
    tops = "|".join(re.escape(p.name) for p in ROOT.iterdir() if p.is_dir() and p.name != ".git")
    paths = set(re.findall(r"(?<![\w./-])((?:%s|shared)/[\w./*-]*[\w*])" % tops, README))
    table = README.split("| file | what |", 1)[1].split("\n\n", 1)[0]
    for row in table.splitlines()[2:]:
        paths |= {f"problems/{name}" for name in re.findall(r"`([\w.-]+\.yaml)`", row.split("|")[1])}
    return paths


def test_every_file_the_readme_cites_exists() -> None:
    paths = cited_paths()
    assert "docs/problem-format.md" in paths and "problems/network-12b.yaml" in paths
    missing = sorted(p for p in paths if not glob.glob(str(ROOT / p)))
    assert not missing, missing


def test_readme_example_problem_means_what_its_comments_say() -> None:
    """The example problem file is valid, and the distance ranges its comments state
    (``# [a, b]``, with products like ``7.6 * 0.97``) are what the loader reads."""
    block = README.split("## Problem files", 1)[1]
    yaml_text = re.search(r"```yaml\n(.*?)```", block, flags=re.S).group(1)
    p = loads_problem(yaml_text, "README.md")
    checked = 0
    for line in yaml_text.splitlines():
        stated = re.search(r"pair: \[(\w+), (\w+)\].*#\s*\[([\d.* ]+), ([\d.* ]+)\]", line)
        if stated:
            i, k = p.index(stated.group(1)), p.index(stated.group(2))
            lo, hi = (eval(stated.group(g), {"__builtins__": {}}) for g in (3, 4))  # digits, '*'
            assert p.lower[i, k] == pytest.approx(lo**2) and p.upper[i, k] == pytest.approx(hi**2), line
            checked += 1
    assert checked >= 2
