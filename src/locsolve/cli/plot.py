"""``locsolve plot RESULT.h5``: a picture of every solution (drawing in :mod:`locsolve.plot`)."""

from __future__ import annotations

from pathlib import Path

import click

from locsolve import plot as lib
from locsolve.io.atomic import check_distinct, check_writable
from locsolve.io.hdf5 import read_result


@click.command(
    epilog="""\b
Examples:
  locsolve solve problems/robots6-free.yaml -o free.h5 && locsolve plot free.h5
  locsolve plot free.h5 -o free.svg --solutions 1,3
  locsolve solve problems/octahedral.yaml --plot octa.png    # straight after a solve

\b
One panel per solution, in the common frame of the result file: points, measured pairs as
edges, anchors as squares, the truth as faint crosses, each orientation sign on its face,
and for interval data a seeded cloud of configurations inside the solution box.
Exit status: 0 (also for an incomplete or infeasible result: the figure says so); 2 for a
file that is not a locsolve result, a bad --solutions or -o, or without matplotlib.""",
)
@click.argument("result", metavar="RESULT.h5", type=click.Path(path_type=str))
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str),
              help="Figure file; its suffix names the format: .png, .svg or .pdf (default: "
                   "RESULT's stem + .png in the current folder).")
@click.option("--solutions", "solutions_text", metavar="LIST",
              help="Comma-separated solution numbers to draw, as the summary numbers them "
                   "(default: all).")
def plot(result: str, output: str | None, solutions_text: str | None) -> None:
    """Draw every solution of a result file side by side (needs the plot extra)."""
    out = output or Path(result).with_suffix(".png").name
    option = "-o"
    lib.figure_format(out, option)
    check_writable(out, option, hint=None if output else "the default output; give -o")
    check_distinct({option: out}, inputs=[result])
    lib.require_matplotlib()
    data = read_result(result)
    chosen = lib.parse_solutions(solutions_text, len(data.solutions))
    panels = lib.write(data, out, solutions=chosen, option=option)
    click.echo(f"wrote {out} ({panels} panel{'s' if panels != 1 else ''})")
