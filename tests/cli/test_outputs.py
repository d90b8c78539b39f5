"""Every output (default or given; results, summary.json, --json, --plot, generated files) is
checked before any work and refused as one line with exit status 2; a write that still fails
later (a read-only or full disk) is one line naming the path, exit 2, and leaves nothing
half-written.

The tests run as root, who ignores permission bits, so a read-only folder is emulated by
``os.access`` (the check locsolve makes) and a failing disk by an OSError of the write itself.
"""

from __future__ import annotations

import errno
import importlib
import os
import tempfile
from pathlib import Path

import pytest
from click.testing import CliRunner

import locsolve.run
from conftest import PROBLEMS
from locsolve import compare as compare_lib
from locsolve.cli import main
from locsolve.errors import OutputError
from locsolve.io import load_problem
from locsolve.io.atomic import check_folder, check_writable, write_text

ROBOTS6 = str(PROBLEMS / "robots6.yaml")
LINE5 = str(PROBLEMS / "line5.yaml")


def cli(*args: str):
    return CliRunner().invoke(main, list(args))


def one_line(result, prefix: str) -> str:
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(prefix), lines[0]
    assert "internal error" not in result.stderr and "Traceback" not in result.output
    return lines[0]


@pytest.fixture
def read_only(monkeypatch):
    """``read_only(folder)``: os.access reports the folder as not writable."""
    folders: list[Path] = []
    real = os.access

    def access(path, mode, *args, **kwargs):
        if mode & os.W_OK and Path(path).resolve() in folders:
            return False
        return real(path, mode, *args, **kwargs)

    monkeypatch.setattr(os, "access", access)

    def add(folder) -> Path:
        folders.append(Path(folder).resolve())
        return Path(folder)

    return add


@pytest.fixture
def work(monkeypatch):
    """Records every start of real work: loading a problem to solve, compare, regress."""
    calls: list[str] = []
    load_checked = locsolve.run.load_checked
    monkeypatch.setattr(locsolve.run, "load_checked",
                        lambda *a, **k: calls.append("load") or load_checked(*a, **k))
    compare = compare_lib.compare
    monkeypatch.setattr(compare_lib, "compare", lambda *a, **k: calls.append("compare") or compare(*a, **k))
    regress_cli = importlib.import_module("locsolve.cli.regress")
    run_regress = regress_cli.run_regress
    monkeypatch.setattr(regress_cli, "run_regress",
                        lambda *a, **k: calls.append("regress") or run_regress(*a, **k))
    return calls


# ---- refused before any work ---------------------------------------------------------------


def test_default_output_in_a_read_only_folder_is_refused_before_any_work(tmp_path, monkeypatch,
                                                                        read_only, work):
    monkeypatch.chdir(read_only(tmp_path))
    line = one_line(cli("solve", ROBOTS6), f"{tmp_path / 'robots6.h5'}: -o: cannot write here: "
                                           f"folder {tmp_path} is not writable")
    assert "give -o FILE" in line
    assert work == [] and os.listdir(tmp_path) == []


@pytest.mark.parametrize("output, prefix", [
    ("ro/batch", "ro/batch: -o: cannot make the folder: ro is not writable"),
    ("ro", "ro: -o: cannot write here: the folder is not writable"),
    ("ro/a/b", "ro/a/b: -o: cannot make the folder: ro is not writable"),
    (None, "{cwd}: -o: cannot write here: the folder is not writable; the default is the "
           "current folder: give -o FOLDER"),
])
def test_batch_folder_that_cannot_be_written_is_refused_before_any_work(
        tmp_path, monkeypatch, read_only, work, output, prefix):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ro").mkdir()
    read_only(tmp_path / "ro")
    if output is None:
        monkeypatch.chdir(read_only(tmp_path / "ro"))
    args = ["solve", ROBOTS6, LINE5] + (["-o", output] if output else [])
    one_line(cli(*args), prefix.format(cwd=tmp_path / "ro"))
    assert work == [] and os.listdir(tmp_path / "ro") == []


def test_batch_summary_that_is_a_folder_is_refused_before_any_work(tmp_path, work):
    (tmp_path / "out" / "summary.json").mkdir(parents=True)
    one_line(cli("solve", ROBOTS6, LINE5, "-o", str(tmp_path / "out")),
             f"{tmp_path / 'out' / 'summary.json'}: -o: is a folder")
    assert work == []


@pytest.mark.parametrize("args, option, name", [
    (["solve", ROBOTS6, "-o", "{dir}/x.h5"], "-o", "x.h5"),
    (["solve", ROBOTS6, "-o", "{tmp}/x.h5", "--json", "{dir}/s.json"], "--json", "s.json"),
    (["compare", ROBOTS6, "--methods", "mds", "--json", "{dir}/c.json"], "--json", "c.json"),
    (["compare", ROBOTS6, "--methods", "mds", "--plot", "{dir}/c.png"], "--plot", "c.png"),
    (["regress", ROBOTS6, "--json", "{dir}/r.json"], "--json", "r.json"),
    (["generate", "network", "--nodes", "5", "--dim", "2", "-o", "{dir}/n.yaml"], "-o", "n.yaml"),
])
def test_given_output_in_a_read_only_folder_is_refused_before_any_work(
        tmp_path, read_only, work, args, option, name):
    ro = read_only(tmp_path / "ro")
    ro.mkdir()
    args = [a.format(dir=ro, tmp=tmp_path) for a in args]
    one_line(cli(*args), f"{ro / name}: {option}: cannot write here: folder {ro} is not writable")
    assert work == [] and os.listdir(ro) == []


def test_a_device_or_a_folder_is_not_an_output(tmp_path):
    with pytest.raises(OutputError, match="^/dev/null: --json: is not a regular file"):
        check_writable("/dev/null", "--json")
    with pytest.raises(OutputError, match="is a folder"):
        check_writable(tmp_path, "-o")
    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputError, match="is a file; several problems need a folder"):
        check_folder(tmp_path / "f", "-o")
    with pytest.raises(OutputError, match="cannot make the folder: .* is not a folder"):
        check_folder(tmp_path / "f" / "sub", "-o")
    check_writable(None, "-o"), check_writable("-", "--json"), check_folder(tmp_path / "new", "-o")


# ---- a write that fails later ---------------------------------------------------------------


def fail_writes(monkeypatch, name: str, code: int) -> None:
    """Make the write of the file called ``name`` fail with ``code``: EROFS when its temporary
    is created (the folder turned read-only after the check), ENOSPC when its data reach the
    disk (fsync: a full disk)."""
    if code == errno.EROFS:
        mkstemp = tempfile.mkstemp

        def refuse(*args, prefix=None, **kwargs):
            if prefix == f".{name}.":
                raise OSError(code, os.strerror(code), kwargs.get("dir"))
            return mkstemp(*args, prefix=prefix, **kwargs)

        monkeypatch.setattr(tempfile, "mkstemp", refuse)
    else:
        fsync = os.fsync

        def full(fd):
            if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).startswith(f".{name}."):
                raise OSError(code, os.strerror(code))
            return fsync(fd)

        monkeypatch.setattr(os, "fsync", full)


@pytest.mark.parametrize("code", [errno.EROFS, errno.ENOSPC], ids=["read-only", "disk-full"])
@pytest.mark.parametrize("args, option, target", [
    (["solve", ROBOTS6, "-o", "{out}/robots6.h5"], "-o", "robots6.h5"),
    (["solve", ROBOTS6, LINE5, "-q", "-o", "{out}"], "-o", "summary.json"),
    (["solve", ROBOTS6, "-o", "{out}/robots6.h5", "--json", "{out}/s.json"], None, "s.json"),
    (["compare", ROBOTS6, "--methods", "mds", "--json", "{out}/c.json"], "--json", "c.json"),
    (["compare", ROBOTS6, "--methods", "mds", "--plot", "{out}/c.png"], "--plot", "c.png"),
    (["regress", ROBOTS6, "-q", "--json", "{out}/r.json"], "--json", "r.json"),
    (["generate", "network", "--nodes", "5", "--dim", "2", "-o", "{out}/n.yaml"], "-o", "n.yaml"),
], ids=["result", "summary", "solve-json", "compare-json", "plot", "regress-json", "generate"])
def test_a_write_that_fails_later_is_one_line_and_leaves_the_old_file(tmp_path, monkeypatch,
                                                                      args, option, target, code):
    out = tmp_path / "out"
    out.mkdir()
    (out / target).write_bytes(b"old")
    fail_writes(monkeypatch, target, code)
    result = cli(*[a.format(out=out) for a in args])
    flag = f"{option}: " if option else ""
    assert result.stderr.splitlines()[-1] == f"{out / target}: {flag}cannot write: {os.strerror(code)}"
    one_line(result, str(out / target))
    assert (out / target).read_bytes() == b"old"  # the old file is intact
    assert not [p for p in os.listdir(out) if p.endswith(".tmp")]  # no temporary left


def test_library_writes_raise_output_error_naming_the_path(tmp_path, monkeypatch):
    fail_writes(monkeypatch, "x.txt", errno.ENOSPC)
    with pytest.raises(OutputError) as caught:
        write_text(tmp_path / "x.txt", "text")
    assert str(caught.value) == f"{tmp_path / 'x.txt'}: cannot write: {os.strerror(errno.ENOSPC)}"
    assert os.listdir(tmp_path) == []


# ---- --plot: the suffix names the format -----------------------------------------------------


@pytest.mark.parametrize("name, prefix", [("out.txt", "suffix '.txt'"), ("out", "no suffix"),
                                          ("out.jpeg", "suffix '.jpeg'")])
def test_plot_suffix_other_than_png_svg_pdf_is_refused_before_any_work(tmp_path, work, name, prefix):
    target = tmp_path / name
    line = one_line(cli("compare", ROBOTS6, "--methods", "mds", "--plot", str(target)),
                    f"{target}: --plot: {prefix}")
    assert ".png, .svg or .pdf" in line
    assert work == [] and not target.exists()


@pytest.mark.parametrize("name, magic", [("fig.png", b"\x89PNG"), ("fig.PNG", b"\x89PNG"),
                                         ("fig.svg", b"<svg"), ("fig.pdf", b"%PDF")])
def test_plot_writes_the_format_its_suffix_names(tmp_path, name, magic):
    rows = compare_lib.compare([load_problem(ROBOTS6)], ["mds"])
    assert compare_lib.plot(rows, str(tmp_path / name)) == "bars"
    data = (tmp_path / name).read_bytes()
    assert (magic in data[:400]) if magic == b"<svg" else data.startswith(magic)
    result = cli("compare", ROBOTS6, "--methods", "mds", "--plot", str(tmp_path / ("cli-" + name)))
    assert result.exit_code == 0, result.output
    assert (tmp_path / ("cli-" + name)).read_bytes()[:4] == data[:4]
