"""``locsolve generate network`` and ``locsolve generate campaign``: scenarios with truth (logic in
:mod:`locsolve.generate`)."""

from __future__ import annotations

from pathlib import Path

import click

from locsolve import generate as lib
from locsolve.cli.validate import ok_line
from locsolve.errors import OptionError, OutputError
from locsolve.io import dump_problem, write_problem
from locsolve.io.atomic import check_distinct, check_folder, check_writable
from locsolve.report import plural


def _noise_options(unit: str, scale_of: str):
    """--noise, --outliers and --outlier-scale, as every generator takes them (``unit``: the
    scale's metavar, ``scale_of``: what its default is a fraction of)."""
    def add(f):
        for option in reversed((
            click.option("--noise", type=click.Choice(lib.NOISE_MODELS), default="truncated",
                         show_default=True,
                         help="truncated: the Gaussian noise redrawn beyond 3 sigma, so the "
                              "truth meets every range; untruncated: the plain Gaussian (the "
                              "description says so)."),
            click.option("--outliers", type=click.FloatRange(0, 1), default=0.0,
                         show_default=True, metavar="FRACTION",
                         help="Fraction of the ranges misread by a heavy-tailed (Laplace) "
                              "error beyond 3 sigma; the description names them."),
            click.option("--outlier-scale", type=click.FloatRange(min=0, min_open=True),
                         metavar=unit,
                         help=f"Scale of the outliers' Laplace error (default "
                              f"{lib.OUTLIER_SCALE:g} x {scale_of})."))):
            f = option(f)
        return f
    return add


@click.group(epilog="""\b
Examples:
  locsolve generate network --nodes 6 --dim 2 --seed 1 -o net6.yaml
  locsolve generate network --nodes 12 --dim 3 --radius 0.8 --orient-fraction 0.01 -o net12.yaml
  locsolve generate campaign --seed 1 -o campaign.yaml --csv campaign/
""")
def generate():
    """Write problem files with truth, e.g. for locsolve compare --trials."""


@generate.command(epilog="""\b
Examples:
  locsolve generate network --nodes 6 --dim 2 -o net6.yaml
  locsolve generate network --nodes 6 --dim 2 --directions --bearings --seed 3 -o net6d.yaml
  locsolve generate network --nodes 12 --dim 2 --radius 0.5 --noise-distance 0.01 -o sparse.yaml
  locsolve generate network --nodes 8 --dim 3 --orient-fraction 0.05 -o - | less
  locsolve generate network --nodes 12 --dim 2 --radius 0.6 --noise-distance 0.002 \\
      --outliers 0.05 -o outliers.yaml          # then: locsolve diagnose outliers.yaml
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
@click.option("--bearings", is_flag=True,
              help="Bearings in random local frames, both ends of each measured pair (2-D).")
@click.option("--directions", is_flag=True, help="A common-frame direction per measured pair (2-D or 3-D).")
@click.option("--noise-distance", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Standard deviation of the distance noise; ranges are value +- 3 sigma (0: exact).")
@_noise_options("LENGTH", "--square")
@click.option("--noise-angle", type=click.FloatRange(min=0), default=0.0, show_default=True,
              help="Standard deviation of the direction and bearing noise (radians).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of numpy.random.default_rng for points, signs, frames and noise.")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=str),
              help="Problem file to write (atomically), or '-' for stdout.")
def network(nodes, dim, radius, square, orient_fraction, bearings, directions, noise_distance, noise,
            outliers, outlier_scale, noise_angle, seed, output):
    """A random network with truth: N points uniform in a square or cube.

    As in Baechler et al. 2018, Sec. 5: the pairs of a random geometric graph (sensing radius) are
    measured; orientation signs, bearings and directions are derived from the truth.

    Unmeasured pairs get [0, unknown_max] with unknown_max the diagonal of the square.
    The file holds the truth, so it can serve as a scenario for locsolve compare --trials;
    the truth meets every range it writes (--noise truncated, the default), except the
    --outliers, which the description names.
    """
    check_writable(output, "-o")
    try:
        problem = lib.network(nodes, dim, radius=radius, square=square, orient_fraction=orient_fraction,
                              bearings=bearings, directions=directions, noise_distance=noise_distance,
                              noise_angle=noise_angle, noise=noise, outliers=outliers,
                              outlier_scale=outlier_scale, seed=seed)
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


def parse_room(text: str | None, dim: int) -> tuple[float, ...] | None:
    """``15x8`` or ``15x8x3`` (metres; ``,`` or ``x`` between the sides) -> the sides."""
    if text is None:
        return None
    cells = [c.strip() for c in text.replace(",", "x").replace("X", "x").split("x")]
    try:
        sides = tuple(float(c) for c in cells)
    except ValueError:
        raise OptionError(f"{text!r}: the sides in metres, e.g. "
                          f"{'x'.join(f'{v:g}' for v in lib.ROOMS.get(dim, (15, 8)))}",
                          option="--room") from None
    return sides


@generate.command(epilog="""\b
Examples:
  locsolve generate campaign --seed 1 -o campaign.yaml
  locsolve generate campaign --dim 3 --robots 3 --poses 15 --seed 2 -o room3d.yaml
  locsolve generate campaign --room 20x10 --landmarks 16 --outliers 0.02 --seed 3 -o nlos.yaml
  locsolve generate campaign --bearings --bearing-sigma 0.01 --seed 4 -o bearings.yaml
  locsolve generate campaign --seed 1 --csv snap/ && \\
      locsolve convert snap/ranges.csv --anchors snap/anchors.csv --dimension 2 -o snap.yaml

\b
Points: landmarks L01, L02, ... (the anchors), poses R1.01, R1.02, ... (robot 1), R2.01, ...
--csv FOLDER writes ranges.csv (a,b,distance,sigma), anchors.csv (name,x,y[,z][,sigma]) and
truth.csv (name,x,y[,z]), the tables locsolve convert reads back into this problem (less
its --bearings: no table carries them; only the problem file of -o has them).
""")
@click.option("--dim", type=click.IntRange(2, 3), default=2, show_default=True,
              help="Dimension: 2 (a floor plan) or 3 (a room with a height).")
@click.option("--room", metavar="WxD[xH]",
              help="Sides of the room in metres (default 15x8; 15x8x3 in 3-D).")
@click.option("--landmarks", type=click.IntRange(min=1), default=12, show_default=True,
              help="Landmarks on the walls, corners first: the anchors (at least dim + 1).")
@click.option("--robots", type=click.IntRange(min=1), default=4, show_default=True,
              help="Robots, each ranging the others at the same time step.")
@click.option("--poses", type=click.IntRange(min=1), default=20, show_default=True,
              help=f"Poses per robot, a smooth random walk (landmarks + robots x poses at most "
                   f"{lib.MAX_NODES}).")
@click.option("--step", type=click.FloatRange(min=0, min_open=True), default=0.3, show_default=True,
              help="Metres a robot moves between two poses.")
@click.option("--radius", type=click.FloatRange(min=0, min_open=True), default=8.0, show_default=True,
              help="Sensing radius in metres (each pose ranges at least the dim + 1 nearest "
                   "landmarks).")
@click.option("--sigma-min", type=click.FloatRange(min=0, min_open=True), default=0.05,
              show_default=True, help="Smallest standard deviation of a range (metres).")
@click.option("--sigma-max", type=click.FloatRange(min=0, min_open=True), default=0.2,
              show_default=True, help="Largest standard deviation of a range (metres); each "
              "range's is uniform in between, its range read +- 3 sigma.")
@click.option("--anchor-sigma", type=click.FloatRange(min=0), metavar="METRES",
              help="Standard deviation of the landmarks' surveyed positions (default: exact).")
@_noise_options("METRES", "the longest side")
@click.option("--bearings", is_flag=True,
              help="Each pose also takes a bearing of every point it ranges (landmarks and "
                   "robots), in its own frame (a random heading), with the noise of the "
                   "ranges (--noise; no outliers).  2-D only.")
@click.option("--bearing-sigma", type=click.FloatRange(min=0, min_open=True),
              default=lib.BEARING_SIGMA, show_default=True, metavar="RADIANS",
              help="Standard deviation of a bearing (at most pi).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True,
              help="Seed of numpy.random.default_rng for everything drawn (the headings and "
                   "bearings last: --bearings adds them to the same campaign).")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str),
              help="Problem file to write (atomically), or '-' for stdout.")
@click.option("--csv", "folder", type=click.Path(path_type=str), metavar="FOLDER",
              help="Also write ranges.csv, anchors.csv and truth.csv into FOLDER (made if missing).")
def campaign(dim, room, landmarks, robots, poses, step, radius, sigma_min, sigma_max, anchor_sigma,
             noise, outliers, outlier_scale, bearings, bearing_sigma, seed, output, folder):
    """A measurement campaign with truth: robots in a room ranging landmarks and each other.

    A room (default 15 x 8 m; 15 x 8 x 3 m in 3-D) with landmarks on its walls, whose
    positions are the anchors; robots on smooth random walks, each pose ranging the landmarks
    within the sensing radius (at least the dim + 1 nearest) and the other robots at the same
    time step.  Each range has its own sigma (in the file: distances[].sigma) and is read +- 3
    sigma; the truth meets every range (--noise truncated, the default) except the --outliers,
    which the description names.  With --bearings (2-D) each pose also takes bearings of what
    it ranges in its own frame; the truth meets them up to the pose's heading.  Give -o,
    --csv or both.
    """
    if output is None and folder is None:
        raise OptionError("nothing to write: give -o FILE.yaml, --csv FOLDER or both",
                          option="-o")
    check_writable(output, "-o")
    if folder is not None:
        if Path(folder).exists() and not Path(folder).is_dir():
            raise OutputError("is a file; give a folder", path=folder, field="--csv")
        check_folder(folder, "--csv")
        for name in lib.TABLES:  # -o inside FOLDER, named as a table: one would replace the other
            check_distinct({"-o": output, "--csv": str(Path(folder) / name)})
    problem = lib.campaign(dim=dim, room=parse_room(room, dim), landmarks=landmarks,
                           robots=robots, poses=poses, step=step, radius=radius,
                           sigma_min=sigma_min, sigma_max=sigma_max, anchor_sigma=anchor_sigma,
                           noise=noise, outliers=outliers, outlier_scale=outlier_scale,
                           bearings=bearings, bearing_sigma=bearing_sigma, seed=seed)
    if output == "-":
        click.echo(dump_problem(problem), nl=False)
    elif output is not None:
        write_problem(problem, output, option="-o")
        click.echo("wrote " + ok_line(output, problem).replace(": ok (", " (", 1))
    if folder is not None:
        written = lib.write_tables(problem, folder, option="--csv")
        counts = {"ranges.csv": plural(len(lib.range_reads(problem)[0]), "range"),
                  "anchors.csv": plural(len(problem.anchors), "anchor"),
                  "truth.csv": plural(problem.n, "point")}
        # the one report line goes to stderr when the problem went to stdout
        click.echo("wrote " + ", ".join(f"{path} ({counts[Path(path).name]})" for path in written),
                   err=output == "-")
        if problem.bearings:  # the tables hold ranges, anchors and truth only
            where = "give -o to write them" if output is None else "only the problem file has them"
            click.echo(f"warning: --csv: the tables carry no bearings "
                       f"({plural(len(problem.bearings), 'bearing')} left out; {where})", err=True)
