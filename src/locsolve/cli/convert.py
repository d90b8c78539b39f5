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
  locsolve convert aoa.csv --dimension 2 --bearing-unit deg -o aoa.yaml

\b
  # aoa.csv: the bearing of b seen from a, in a's own frame (2-D only)
  a,b,distance,sigma,bearing,bearing_sigma
  R1,R2,7.61,0.01,24.1,0.5
  R1,R3,6.40,0.01,65.7,0.5
  R2,R3,5.10,0.01,,

\b
Tables: a header row naming the columns, a, b, distance[, sigma] or a, b, lower, upper
(distances, not squared), and in 2-D optionally bearing[, bearing_sigma, unit]; comma or
tab separated; lines starting with # are comments.  A bearing is the angle of arrival of b
measured in the frame of a (an empty cell: none), radians unless the row's unit cell (rad,
deg) or --bearing-unit says deg; bearing_sigma is in the same unit.  Two bearings taken at
one point give the solver a frame-free angle.
Anchors: name, x, y[, z].  A pair given twice keeps the intersection of its ranges.
Exit status: 0 written; 2 for a malformed line (FILE:LINE:COL: column: what), nothing written.
""")
@click.argument("measurements", type=click.Path(dir_okay=True, path_type=str))
@click.option("--anchors", type=click.Path(dir_okay=True, path_type=str),
              help="Table of known coordinates: name, x, y[, z].")
@click.option("--dimension", type=click.IntRange(1, MAX_DIMENSION), required=True,
              help="Dimension of the problem (2: plane, 3: space).")
@click.option("--sigma", "k", type=float, metavar="K",
              help="Ranges are distance +- K sigma, and two bearings' angle is within K times "
                   "the sum of their sigmas (the table needs a sigma or bearing_sigma column; "
                   "default 3).")
@click.option("--bearing-unit", type=click.Choice(["rad", "deg"]),
              help="Unit of the bearing column's cells (and bearing_sigma's) in rows without a "
                   "unit cell (the table needs a bearing column; default rad).")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=str),
              help="Problem file to write (atomically; it passes locsolve validate).")
def convert(measurements, anchors, dimension, k, bearing_unit, output):
    """Turn a table of measured distances (CSV or TSV), and bearings, into a problem file
    (version 1)."""
    check_writable(output, "-o")
    check_distinct({"-o": output}, inputs=[measurements, anchors])
    problem = table_problem(measurements, dimension=dimension, anchors=anchors, sigma=k,
                            bearing_unit=bearing_unit)
    write_problem(problem, output, option="-o")
    click.echo("wrote " + ok_line(output, problem).replace(": ok (", " (", 1))
