"""``locsolve validate FILE...``: check problem files, one line per file."""

from __future__ import annotations

import click

from locsolve.angles import from_bearings
from locsolve.cli.common import EXIT_OK, EXIT_USER, load
from locsolve.errors import LocsolveError
from locsolve.problem import Problem
from locsolve.report import plural


def ok_line(path: str, problem: Problem) -> str:
    n = problem.n
    pairs = n * (n - 1) // 2
    measured = len(problem.measured_pairs())
    parts = [f"dimension {problem.dimension}", plural(n, "point"),
             plural(measured, "measured pair"), f"{pairs - measured} unknown"]
    derived = len(from_bearings(problem))
    angles = len(problem.angles) + derived
    for count, word in ((len(problem.orientations), "orientation"),
                        (len(problem.directions), "direction"),
                        (len(problem.bearings), "bearing"),
                        (angles, "angle"),
                        (len(problem.anchors), "anchor")):
        if count:
            parts.append(plural(count, word) + (f" ({derived} from bearings)"
                                                if word == "angle" and derived else ""))
    if problem.truth is not None:
        parts.append("truth")
    return f"{path}: ok ({', '.join(parts)})"


@click.command(
    epilog="""\b
Examples:
  locsolve validate problems/robots6.yaml
  locsolve validate problems/*.yaml
  locsolve validate mine.yaml 2> errors.txt || echo "fix the files listed in errors.txt"
""",
)
@click.argument("files", nargs=-1, required=True, metavar="FILE...")
@click.pass_context
def validate(ctx: click.Context, files: tuple[str, ...]) -> None:
    """Check problem files against the format (version 1).

    Prints one line per file: "FILE: ok (...)" on stdout, or the first error found as
    "FILE:LINE:COL: field: what is wrong" on stderr.  Exit status 0 when every file is
    valid, 2 otherwise.  Nothing is written.
    """
    failed = False
    for path in files:
        try:
            problem = load(path)
        except LocsolveError as err:
            click.echo(str(err), err=True)
            failed = True
        else:
            click.echo(ok_line(path, problem))
    ctx.exit(EXIT_USER if failed else EXIT_OK)
