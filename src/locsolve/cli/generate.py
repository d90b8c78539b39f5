"""``locsolve generate network``: random scenarios with truth (logic in :mod:`locsolve.generate`)."""

from __future__ import annotations

import click

from locsolve import generate as lib
from locsolve.cli.validate import ok_line
from locsolve.errors import OptionError
from locsolve.io import dump_problem, write_problem
from locsolve.io.atomic import check_writable


@click.group(epilog="""\b
Examples:
  locsolve generate network --nodes 6 --dim 2 --seed 1 -o net6.yaml
  locsolve generate network --nodes 12 --dim 3 --radius 0.8 --orient-fraction 0.01 -o net12.yaml
""")
def generate():
    """Write problem files with truth, e.g. for locsolve compare --trials."""


@generate.command(epilog="""\b
Examples:
  locsolve generate network --nodes 6 --dim 2 -o net6.yaml
  locsolve generate network --nodes 6 --dim 2 --directions --bearings --seed 3 -o net6d.yaml
  locsolve generate network --nodes 12 --dim 2 --radius 0.5 --noise-distance 0.01 -o sparse.yaml
  locsolve generate network --nodes 8 --dim 3 --orient-fraction 0.05 -o - | less
""")
@click.option("--nodes", type=click.IntRange(min=2), required=True,
              help=f"Number of points N (at most {lib.MAX_NODES}, the solver's limit).")
@click.option("--dim", type=click.IntRange(min=1), required=True,
              help=f"Dimension (2: square, 3: cube; at most {lib.MAX_DIMENSION}).")
@click.option("--radius", type=click.FloatRange(min=0, min_open=True),
              help="Sensing radius: measure the pairs closer than this (default: every pair).")
@click.option("--square", type=click.FloatRange(min=0, min_open=True), default=1.0, show_default=True,
              help="Side of the square or cube the points are drawn in.")
@click.option("--orient-fraction", type=click.FloatRange(0, 1), default=0.0, show_default=True,
              help="Fraction of all (face, apex pair) choices given an orientation sign from the truth "
                   f"(at most {lib.MAX_ORIENTATIONS:,} signs).")
@click.option("--bearings", is_flag=True, help="Bearings in random local frames, both ends of each measured pair (2-D).")
@click.option("--directions", is_flag=True, help="A common-frame direction per measured pair (2-D or 3-D).")
@click.option("--noise-distance", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Standard deviation of the distance noise; ranges are value +- 3 sigma (0: exact).")
@click.option("--noise-angle", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Standard deviation of the direction and bearing noise (radians).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of numpy.random.default_rng for points, signs, frames and noise.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=str),
              help="Problem file to write (atomically), or '-' for stdout.")
def network(nodes, dim, radius, square, orient_fraction, bearings, directions, noise_distance, noise_angle,
            seed, output):
    """A random network with truth: N points uniform in a square or cube.

    As in Baechler et al. 2018, Sec. 5: the pairs of a random geometric graph (sensing radius) are
    measured; orientation signs, bearings and directions are derived from the truth.

    Unmeasured pairs get [0, unknown_max] with unknown_max the diagonal of the square.
    The file holds the truth, so it can serve as a scenario for locsolve compare --trials.
    """
    check_writable(output, "-o")
    try:
        problem = lib.network(nodes, dim, radius=radius, square=square, orient_fraction=orient_fraction,
                              bearings=bearings, directions=directions, noise_distance=noise_distance,
                              noise_angle=noise_angle, seed=seed)
    except ValueError as error:
        text = str(error)  # the generator's rules, each about one option
        option = next((flag for word, flag in (("bearings", "--bearings"), ("directions",
                       "--directions"), ("dimension", "--dim")) if word in text), "--nodes")
        raise OptionError(text, option=option) from None
    if output == "-":
        click.echo(dump_problem(problem), nl=False)
        return
    write_problem(problem, output, option="-o")
    click.echo("wrote " + ok_line(output, problem).replace(": ok (", " (", 1))
