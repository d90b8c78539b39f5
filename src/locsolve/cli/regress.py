"""``locsolve regress [DIR | FILES...]``: check the ``expect:`` blocks of a corpus."""

from __future__ import annotations

import json
import time
from pathlib import Path

import click
from rich.console import Console
from rich.table import Table
from rich.text import Text

from locsolve.io.atomic import check_writable, write_text
from locsolve.regress import FAIL, PASS, SKIP, all_passed, run_regress, tally

#: exit status when a check fails (bad input files exit 2 through LocsolveGroup)
EXIT_FAILED = 1
#: table width when the output is not a terminal
WIDE = 140
RESULT_STYLE = {PASS: ("PASS", "green"), FAIL: ("FAIL", "bold red"), SKIP: ("skip", "dim")}


def _cell(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def render_rows(rows, console: Console, seconds: float) -> None:
    table = Table(title="regression", header_style="bold")
    table.add_column("problem", no_wrap=True)
    table.add_column("check", no_wrap=True)
    table.add_column("expected", no_wrap=True)
    table.add_column("got", no_wrap=True)
    table.add_column("result", no_wrap=True)
    table.add_column("detail")
    for r in rows:
        word, style = RESULT_STYLE[r.result]
        table.add_row(Path(r.file).name, r.check, _cell(r.expected), _cell(r.got),
                      Text(word, style=style), r.detail)
    console.print(table)
    t = tally(rows)
    line = Text(f"{t['files']} files ({t['skipped']} without expect), {t['checks']} checks: ")
    line.append(f"{t['passed']} passed", style="green")
    line.append(", ")
    line.append(f"{t['failed']} failed", style="bold red" if t["failed"] else "")
    line.append(f" — {seconds:.1f} s")
    console.print(line)


@click.command(
    epilog="""\b
Examples:
  locsolve regress problems/                 # every *.yaml in the folder
  locsolve regress problems/robots6.yaml problems/line5.yaml
  locsolve regress problems/ --json rows.json

\b
Exit status: 0 when every check holds (files without expect are skipped, not failed);
1 when a check fails; 2 for a bad input file or a --json that cannot be written (nothing
is run).""",
)
@click.argument("paths", nargs=-1, metavar="[DIR | FILES...]",
                type=click.Path(path_type=str))
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=str),
              help="Also write the rows as JSON to this file ('-' for stdout, then no table).")
@click.option("-q", "--quiet", is_flag=True, help="No table; only the exit status (and --json).")
@click.pass_context
def regress(ctx: click.Context, paths: tuple[str, ...], json_out: str | None, quiet: bool) -> None:
    """Solve every problem with an expect: block and check what it states.

    Checks status, number of solutions, max_empty_boxes, max_boxes and truth_in_solution
    with one branch-and-prune solve using the file's solver: options, rmse {method: bound}
    (the method's RMSE against the truth must be below the bound) and that each listed
    method runs.  One table row per (problem, check), expected vs got.  Without paths,
    the problems/ folder of the current directory.
    """
    check_writable(json_out, "--json")
    start = time.perf_counter()
    err = Console(stderr=True)
    if err.is_terminal and not quiet:
        with err.status("loading") as status:
            rows = run_regress(paths or ("problems",), progress=lambda i, n, p: status.update(
                f"{i + 1}/{n}: {p.name}"))
    else:
        rows = run_regress(paths or ("problems",))
    seconds = time.perf_counter() - start
    if json_out:
        text = json.dumps({"rows": [r.as_dict() for r in rows]}, indent=2, default=str)
        if json_out == "-":
            click.echo(text)
        else:
            write_text(json_out, text + "\n", "--json")
    if not quiet and json_out != "-":
        out = Console()
        if not out.is_terminal:  # piped or captured: wide enough for one line per row
            out = Console(width=max(out.width, WIDE))
        render_rows(rows, out, seconds)
    ctx.exit(0 if all_passed(rows) else EXIT_FAILED)
