"""``locsolve convert MEASUREMENTS.csv``: a table of ranges to a problem file (logic in
:mod:`locsolve.io.table`)."""

from __future__ import annotations

import click

from locsolve.cli.validate import ok_line
from locsolve.io import write_problem
from locsolve.io.atomic import check_distinct, check_writable
from locsolve.io.problem_file import MAX_DIMENSION
from locsolve.io.table import table_problem


@click.command(epilog="""\b
Examples:
  locsolve convert problems/uwb-ranges.csv --anchors problems/uwb-anchors.csv \\
      --dimension 2 --sigma 3 -o uwb.yaml
  locsolve convert ranges.tsv --dimension 3 -o room.yaml    # a, b, lower, upper columns

\b
Tables: a header row naming the columns, a, b, distance[, sigma] or a, b, lower, upper
(distances, not squared); comma or tab separated; lines starting with # are comments.
Anchors: name, x, y[, z].  A pair given twice keeps the intersection of its ranges.
Exit status: 0 written; 2 for a malformed line (FILE:LINE:COL: column: what), nothing written.
""")
@click.argument("measurements", type=click.Path(dir_okay=True, path_type=str))
@click.option("--anchors", type=click.Path(dir_okay=True, path_type=str),
              help="Table of known coordinates: name, x, y[, z].")
@click.option("--dimension", type=click.IntRange(1, MAX_DIMENSION), required=True,
              help="Dimension of the problem (2: plane, 3: space).")
@click.option("--sigma", "k", type=float, metavar="K",
              help="Ranges are distance +- K sigma (the table needs a sigma column; default "
                   "3 when it has one).")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=str),
              help="Problem file to write (atomically; it passes locsolve validate).")
def convert(measurements, anchors, dimension, k, output):
    """Turn a table of measured distances (CSV or TSV) into a problem file (version 1)."""
    check_writable(output, "-o")
    check_distinct({"-o": output}, inputs=[measurements, anchors])
    problem = table_problem(measurements, dimension=dimension, anchors=anchors, sigma=k)
    write_problem(problem, output, option="-o")
    click.echo("wrote " + ok_line(output, problem).replace(": ok (", " (", 1))
