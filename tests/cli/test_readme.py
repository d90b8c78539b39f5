"""What the README shows works: its quick start is the two lines CI reads, every command of it
runs in README order in a fresh copy of the repository's layout and prints the lines the README
shows with the exit status it states, its Python example reads the quick start's result, every
option of every command is documented in the command's section, the files it cites exist, and
its example problem means what its comments say."""

from __future__ import annotations

import contextlib
import fnmatch
import glob
import hashlib
import io
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS, ROOT
from locsolve.cli import main
from locsolve.io import loads_problem

README = (ROOT / "README.md").read_text(encoding="utf-8")

#: injected into a ``solve`` or ``compare`` whose output the README does not show, and only
#: there (a stopped search exits 0 too; the paper's examples are solved to the end in
#: tests/bnp/test_bnp_paper.py, the batch modes in tests/cli/test_batch.py): seconds and boxes per solve
BUDGET = ["--time-limit", "0.1", "--max-boxes", "20"]
#: the arguments of these commands name their input files
INPUTS = {"validate": "files", "info": "file", "solve": "problems", "show": "result",
          "plot": "result", "compare": "files", "regress": "paths", "convert": "measurements",
          "diagnose": "problem"}
#: ``# exit status N`` after a command: the status the README says it ends with (else 0)
STATUS = re.compile(r"#\s*exit status (\d+)")
#: ``$ cat > FILE <<'EOF'``: the README writes FILE from the lines up to EOF
HEREDOC = re.compile(r"cat > (\S+) <<'?(\w+)'?\s*$")
#: the quick start's setup commands: CI runs them (.ci/run), not this test
SETUP = ("python3", ".venv/bin/pip", ".venv/bin/python")


@dataclass
class Step:
    """One thing the README's fenced blocks do, in README order: a command (``argv``, the
    output lines the README shows with it, the exit status it states), a file written with a
    heredoc (``path`` and ``text``) or a Python example (``text``)."""
    section: str
    argv: list[str] = field(default_factory=list)
    shown: list[str] = field(default_factory=list)
    status: int = 0
    path: str = ""
    text: str = ""
    then: Step | None = None  # in ``a && b``, b for a: what the README shows after b follows from a

    def __str__(self) -> str:
        return shlex.join(self.argv) if self.argv else f"{self.path or 'python'} in {self.section}"


def fences() -> list[tuple[str, str, str]]:
    """Every fenced block of the README in order, as (heading above it, language, text)."""
    out, heading = [], ""
    for m in re.finditer(r"^(#{2,3} [^\n]*)$|^```(\w*)\n(.*?)^```", README, flags=re.M | re.S):
        if m.group(1):
            heading = m.group(1).lstrip("#").strip()
        else:
            out.append((heading, m.group(2), m.group(3)))
    return out


def section(title: str) -> str:
    """The text under the README heading that starts with ``title``, up to the next heading."""
    m = re.search(r"^#{2,3} " + re.escape(title) + r".*?\n(.*?)(?=^#{2,3} |\Z)", README,
                  flags=re.M | re.S)
    assert m, f"README: no section {title!r}"
    return m.group(1)


def steps() -> list[Step]:
    """What the README says to do, in its order: each line of a ``bash`` block and each ``$``
    line of a ``console`` block (a trailing ``\\`` continues it; ``a && b`` is two commands, the
    output shown and the status stated going with b; ``cat > F <<'EOF'`` writes F), the lines
    after a ``$`` line being its shown output (``...`` and blank lines aside); each ``python``
    block."""
    out: list[Step] = []
    for title, lang, text in fences():
        if lang == "python":
            out.append(Step(title, text=text))
        if lang not in ("bash", "console"):
            continue
        body, i, last = text.splitlines(), 0, None
        while i < len(body):
            line, i = body[i], i + 1
            if lang == "console" and not line.startswith("$ "):
                if last is not None and line.strip() not in ("", "..."):
                    last.shown.append(line)
                continue
            command = line[2:] if lang == "console" else line
            while command.endswith("\\"):
                command, i = command[:-1] + " " + body[i].strip(), i + 1
            if not command.strip():
                continue
            here = HEREDOC.match(command)
            if here:
                end = body.index(here.group(2), i)
                out.append(Step(title, path=here.group(1), text="\n".join(body[i:end]) + "\n"))
                i, last = end + 1, None
                continue
            stated = STATUS.search(command)
            words = shlex.split(command, comments=True)
            chain = []
            while "&&" in words:
                k = words.index("&&")
                chain.append(Step(title, words[:k]))
                words = words[k + 1:]
            last = Step(title, words, status=int(stated.group(1)) if stated else 0)
            for earlier in chain:
                earlier.then = last
            out += chain + [last]
    return out


def is_locsolve(step: Step) -> bool:
    return bool(step.argv) and Path(step.argv[0]).name == "locsolve"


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


def words(step: Step) -> list[str]:
    return [w for a in step.argv[1:] for w in expand(a)]


def kind(step: Step) -> str:
    """``locsolve`` (run here), ``file`` (a heredoc, written here), ``python`` (run here),
    ``setup`` (the quick start's install and test commands: CI runs them), ``cluster`` (needs
    a running dask scheduler: only parsed) or ``unknown`` (the README asks for something this
    test cannot do: it fails)."""
    if step.path:
        return "file"
    if not step.argv:
        return "python"
    if step.argv[0] == "dask":
        return "cluster"
    if is_locsolve(step):
        scheduler = parse(words(step)).params.get("scheduler")
        return "cluster" if scheduler not in (None, "local") else "locsolve"
    if step.section == "Quick start" and step.argv[0] in SETUP:
        return "setup"
    return "unknown"


def same(line: str) -> str:
    """A printed line up to its timings (decimal numbers), the spacing of table columns and the
    width of table rules."""
    line = re.sub(r"\d+\.\d+", "#", line)
    return " ".join(re.sub(r"([━─═])\1+", r"\1", line).split())


def shows(printed: str, shown: list[str]) -> str | None:
    """The first shown line that is not printed (in the order shown), or None."""
    lines, k = [same(line) for line in printed.splitlines()], 0
    for line in shown:
        try:
            k = lines.index(same(line), k) + 1
        except ValueError:
            return line
    return None


def files(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in folder.rglob("*") if p.is_file()}


def test_every_locsolve_command_parses() -> None:
    commands = [s for s in steps() if is_locsolve(s)]
    assert len(commands) > 20  # the extraction found the README's commands
    for step in commands:
        try:
            parse(words(step))
        except click.ClickException as error:
            pytest.fail(f"README: {step}: {error.format_message()}")


def test_readme_runs_in_order_and_prints_what_it_shows(tmp_path, monkeypatch) -> None:
    """In README order, in a fresh folder holding a copy of problems/ (as a clone's top folder):
    every ``locsolve`` command runs, finds its input files (the repository's, or made by an
    earlier step), exits with the status the README states (0 unless ``# exit status N``) and
    prints the lines the README shows with it, in that order; invalid input (status 2) is one
    line on stderr and nothing on stdout. Only a ``solve`` or ``compare`` the README shows no
    output for (nor for the rest of its ``&&`` chain) gets BUDGET. The Python example reads the
    file the quick start's command wrote, not a later overwrite."""
    shutil.copytree(PROBLEMS, tmp_path / "problems")
    monkeypatch.chdir(tmp_path)
    runner, writer, before, quick, ran = CliRunner(), {}, files(tmp_path), None, 0
    for step in steps():
        what = kind(step)
        assert what != "unknown", f"README: {step}: not a command this test can run"
        if what in ("setup", "cluster"):
            continue
        if what == "python":
            for name in re.findall(r"""h5py\.File\(["']([^"']+)["']""", step.text):
                assert writer.get(name) == quick, (
                    f"README: the Python example reads {name}, last written by "
                    f"locsolve {shlex.join(writer.get(name) or ['(nothing)'])}, "
                    f"not by the quick start's locsolve {shlex.join(quick or [])}")
            with contextlib.redirect_stdout(io.StringIO()) as printed:
                exec(compile(step.text, "README.md", "exec"), {})
            assert printed.getvalue().startswith("complete"), printed.getvalue()
            continue
        if what == "file":
            Path(step.path).write_text(step.text, encoding="utf-8")
        else:
            args = words(step)
            ctx = parse(args)
            given = ctx.params.get(INPUTS.get(ctx.info_name, ""), ()) or ()
            inputs = [given] if isinstance(given, str) else list(given)
            missing = [p for p in inputs if not Path(p).exists()]
            assert not missing, f"README: {step}: {missing} made by no earlier command"
            shown = step.shown or (step.then.shown if step.then else [])
            if ctx.info_name in ("solve", "compare") and not shown:
                args += BUDGET
            res = runner.invoke(main, args)
            assert res.exit_code == step.status, (
                f"README: {step}: exit status {res.exit_code}, the README states {step.status}",
                res.output, res.exception)
            lost = shows(res.stderr if step.status else res.output, step.shown)
            assert lost is None, (f"README: {step}: does not print (in this order): {lost}",
                                  res.output)
            if step.status == 2:
                one_line = res.stdout == "" and len(res.stderr.splitlines()) == 1
                assert one_line, (str(step), res.output)
            ran += 1
            if quick is None and step.section == "Quick start":
                quick = step.argv[1:]
        after = files(tmp_path)
        for name in after:
            if after[name] != before.get(name):
                writer[name] = step.argv[1:] if step.argv else ["(heredoc)"]
        before = after
    assert quick is not None, "the quick start runs no locsolve command"
    assert ran > 20, ran  # the extraction found the README's commands


def test_quick_start_is_two_command_lines_and_ci_runs_the_second() -> None:
    """The quick start is one ``bash`` block of exactly two command lines: the first installs
    and solves, the second installs the test extras and runs the suite, and .ci/run (CI)
    reads that second line and runs it verbatim."""
    fenced = re.findall(r"^```(\w*)\n(.*?)^```", section("Quick start"), flags=re.M | re.S)
    assert [lang for lang, _ in fenced] == ["bash"], fenced
    lines = fenced[0][1].splitlines()
    assert len(lines) == 2, lines
    assert all(line.strip() and not line.endswith("\\") for line in lines), lines
    install, tests = lines
    assert "locsolve solve " in install and ".venv/bin/python -m pytest" in tests, lines
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert tests in ci, f".ci/run does not run the quick start's second line verbatim: {tests}"


def test_setup_commands_are_what_the_package_provides() -> None:
    """``pip install -e .`` gives ``.venv/bin/locsolve`` (the entry point is this command
    line); the ``dask`` commands come with the test extra."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["scripts"]["locsolve"] == "locsolve.cli:main"
    for step in steps():
        if step.argv and step.argv[0] == "dask":
            assert (Path(sys.executable).parent / "dask").exists(), str(step)


def commands(group: click.Group = main, path: tuple[str, ...] = ()):
    """Every command of the command line, with its path of names (``()`` for ``locsolve``)."""
    yield path, group
    if isinstance(group, click.Group):
        ctx = click.Context(group)
        for name in group.list_commands(ctx):  # the group loads its commands lazily
            yield from commands(group.get_command(ctx, name), path + (name,))


def test_every_option_is_documented_in_its_commands_section() -> None:
    """Each flag ``locsolve ... --help`` lists (every spelling: ``-q`` and ``--quiet``) is in
    the README section of that command; ``locsolve``'s own flags in the one on commands."""
    missing = []
    for path, command in commands():
        names = [o for p in command.params if isinstance(p, click.Option)
                 for o in p.opts + p.secondary_opts if path == () or o not in ("-h", "--help")]
        if isinstance(command, click.Group) and path and not names:
            continue  # a group only of subcommands (generate)
        text = section("Commands" if not path else "`locsolve " + " ".join(path))
        missing += [" ".join(("locsolve",) + path + (o,)) for o in names
                    if not re.search(r"(?<![\w-])" + re.escape(o) + r"(?![\w-])", text)]
    assert not missing, missing


def tracked() -> set[str] | None:
    """The files git tracks (what a clone has), or None outside a git checkout (CI's copy)."""
    try:
        out = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True,
                             text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return set(out.split("\0")) - {""}


def cited_paths() -> set[str]:
    """Repository paths the README names: with a folder of the repository in front
    (``docs/...``, ``problems/*.yaml``; links too), and the files of the corpus table."""
    tops = "|".join(re.escape(p.name) for p in ROOT.iterdir()
                    if p.is_dir() and not p.name.startswith("."))
    paths = set(re.findall(rf"(?<![\w./-])((?:{tops}|shared)/[\w./*-]*[\w*])", README))
    table = README.split("| file | what |", 1)[1].split("\n\n", 1)[0]
    for row in table.splitlines()[2:]:
        paths |= {f"problems/{name}" for name in re.findall(r"`([\w.-]+\.yaml)`", row.split("|")[1])}
    return paths


def test_every_file_the_readme_cites_exists() -> None:
    paths = cited_paths()
    assert "docs/problem-format.md" in paths and "problems/network-12b.yaml" in paths
    missing = sorted(p for p in paths if not glob.glob(str(ROOT / p)))
    assert not missing, missing
    clone = tracked()
    if clone is not None:  # in a clone, not just in this working tree
        untracked = sorted(p for p in paths if not fnmatch.filter(clone, p))
        assert not untracked, untracked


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
