"""``locsolve compare FILES...``: the methods side by side (logic in :mod:`locsolve.compare`)."""

from __future__ import annotations

import json
from typing import TYPE_CHECKING, Any, cast

import click
from rich.console import Console
from rich.table import Table
from rich.text import Text

from locsolve import compare as lib
from locsolve.cli.common import load
from locsolve.io.atomic import check_distinct, check_writable, write_text
from locsolve.methods import METHODS

if TYPE_CHECKING:
    from rich.progress import TaskID


def _number(x: float | None) -> str:
    return "—" if x is None else f"{x:.3g}"


def _cell(stat: dict[str, Any]) -> str:
    if stat["mean"] is None:
        return "—"
    text = _number(stat["mean"])
    if stat["std"] is not None:
        text += f" ± {_number(stat['std'])}"
    return text


def _status(counts: dict[str, int]) -> Text:
    if len(counts) == 1:
        (status,) = counts
        return Text(status, style="green" if status == "ok" else "yellow")
    return Text(", ".join(f"{s} {c}" for s, c in counts.items()), style="yellow")


def _certified(counts: dict[str, int] | None) -> str:
    """bnp's certificates, e.g. "6 unique" or "4 unique, 3 no" ("" for the baselines)."""
    if counts is None:
        return ""
    parts = [f"{counts[k]} {k}" for k in ("unique", "feasible", "no") if counts.get(k)]
    return ", ".join(parts) or "-"


def render(groups: list[dict[str, Any]], console: Console, *, trials: int | None, seed: int) -> None:
    """One table per (problem, noise level): methods down, metrics across."""
    tables: dict[tuple, list[dict[str, Any]]] = {}
    for entry in groups:
        tables.setdefault((entry["problem"], entry["noise_distance"], entry["noise_angle"]), []).append(entry)
    spread = "mean ± std over trials" if trials and trials > 1 else None
    for (problem, sd, sa), entries in tables.items():
        title = Text(problem, style="bold")
        if trials is not None:
            title.append(f"  σ_d = {sd:g}, σ_α = {sa:g}, {trials} trial{'s' if trials != 1 else ''}, "
                         f"seed {seed}")
            if spread:
                title.append(f" ({spread})", style="dim")
        table = Table(title=title, title_justify="left", show_edge=False)
        table.add_column("method")
        for metric in lib.METRICS:
            table.add_column(metric, justify="right")
        table.add_column("status")
        certified = any(entry.get("certified") is not None for entry in entries)
        if certified:
            table.add_column("certified")
        notes = []
        for entry in entries:
            cells = [entry["method"], *(_cell(entry[m]) for m in lib.METRICS), _status(entry["statuses"])]
            if certified:
                cells.append(_certified(entry.get("certified")))
            table.add_row(*cells)
            notes += [f"{entry['method']}: {reason}" for reason in entry["reasons"][:3]]
        console.print(table)
        for note in notes:
            console.print(Text("  " + note, style="dim"))


class _Bar:
    """A rich progress bar over trials on stderr (the caller shows it only on a terminal)."""

    def __init__(self, console: Console, description: str):
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

        self._p = Progress(TextColumn(description), BarColumn(), MofNCompleteColumn(),
                           TimeRemainingColumn(), console=console, transient=True)
        self._task: TaskID | None = None

    def __enter__(self):
        self._p.__enter__()
        self._task = self._p.add_task("", total=None)
        return self

    def __call__(self, done: int, total: int) -> None:
        self._p.update(cast("TaskID", self._task), completed=done, total=total)  # set by __enter__

    def __exit__(self, *exc):
        self._p.__exit__(*exc)


@click.command(
    epilog="""\b
Examples:
  locsolve compare problems/robots6.yaml --methods mds,bnp
  locsolve generate network --nodes 6 --dim 2 --directions --seed 1 -o net6.yaml
  locsolve compare net6.yaml --methods mds,cdm,bnp --trials 100 --noise-distance 0.01
  locsolve compare net6.yaml --methods mds,emds,cdm --trials 200 \\
      --noise-distance 0.01,0.06,0.17 --noise-angle 0.108 --plot sweep.png --json sweep.json

\b
Without --trials each method runs once on each file's measurements (range midpoints).
With --trials each file is a scenario: its truth and which pairs are measured.  Trial t
draws new measurements with numpy.random.default_rng([SEED, t]): Gaussian noise of
standard deviation --noise-distance on each distance (the range is value +- 3 sigma)
and --noise-angle (radians) on each direction and bearing.  Lists of levels make a sweep
over every (distance, angle) combination; the default is 0.01 and 0.108 (Baechler et al. 2018).

\b
Exit status: 0 (also when a method is not applicable: its row says so); 2 for bad
input, an unknown method, or --plot without matplotlib.""",
)
@click.argument("files", nargs=-1, required=True, metavar="FILES...")
@click.option("--methods", "methods_text", metavar="LIST",
              help=f"Comma-separated methods (default: all of {','.join(METHODS)}).")
@click.option("--trials", type=click.IntRange(min=1),
              help="Draw new noisy measurements this many times per file.")
@click.option("--noise-distance", "noise_distance_text", metavar="S[,S...]",
              help="Standard deviation(s) of the distance noise, in the files' units (needs --trials).")
@click.option("--noise-angle", "noise_angle_text", metavar="S[,S...]",
              help="Standard deviation(s) of the angle noise in radians (needs --trials).")
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Seed of every draw.")
@click.option("--max-boxes", type=click.IntRange(min=1), help="bnp's box budget per call (default 20000).")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True),
              help="bnp's time limit per call in seconds (default 60).")
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=str),
              help="Write every row as JSON to this file ('-' for stdout, instead of the table).")
@click.option("--plot", "plot_out", type=click.Path(dir_okay=False, path_type=str),
              help="Write a figure of mean RMSE per method, or against noise for a sweep (needs "
                   "matplotlib); its suffix names the format: .png, .svg or .pdf.")
def compare(files, methods_text, trials, noise_distance_text, noise_angle_text, seed, max_boxes, time_limit,
            json_out, plot_out):
    """Run localization methods on problem files and compare RMSE, ranges met, signs met,
    solutions and time.

    Methods: mds (MDS-MAP), emds (edge-kernel MDS), cemds (constrained E-MDS), cdm
    (coordinate difference matrices), orient (orientation localization from bearings) and
    bnp (branch and prune, every solution).  A method whose inputs are missing is reported
    as not_applicable.  rmse is measured against the file's truth after the alignment the
    method allows (none without truth); in_range and orientation_ok are the fractions of
    measured ranges and of signs the estimate satisfies (bnp: its worst solution).
    """
    methods = lib.parse_methods(methods_text)
    noise_distance = lib.parse_levels(noise_distance_text, "noise_distance")
    noise_angle = lib.parse_levels(noise_angle_text, "noise_angle")
    check_writable(json_out, "--json")
    check_writable(plot_out, "--plot")
    check_distinct({"--json": json_out, "--plot": plot_out})
    if plot_out:
        lib.plot_format(plot_out)
        lib.require_matplotlib()
    problems = [load(path) for path in files]
    options = {"bnp": {"max_boxes": max_boxes, "time_limit": time_limit}} if "bnp" in methods else {}
    arguments = dict(trials=trials, noise_distance=noise_distance, noise_angle=noise_angle, seed=seed,
                     options=options)
    if trials is not None:
        lib.check_scenarios(problems)
    elif noise_distance is not None or noise_angle is not None:
        raise lib.CompareError("noise levels need --trials (without it the files' measurements are used)",
                               option="--noise-distance" if noise_distance is not None else "--noise-angle")
    err = Console(stderr=True)
    if err.is_terminal and trials is not None:
        with _Bar(err, "trials") as bar:
            rows = lib.compare(problems, methods, progress=bar, **arguments)
    else:
        rows = lib.compare(problems, methods, **arguments)
    document = json.dumps({"rows": rows}, indent=2, allow_nan=False)
    # every requested file before anything is printed (a stdout closed early must not cost one)
    if json_out and json_out != "-":
        write_text(json_out, document + "\n", "--json")
    kind = lib.plot(rows, plot_out) if plot_out else None
    if json_out == "-":
        click.echo(document)
        return
    out = Console(highlight=False)
    if not out.is_terminal:
        out = Console(highlight=False, width=120)
    render(lib.aggregate(rows), out, trials=trials, seed=seed)
    if json_out:
        click.echo(f"wrote {len(rows)} rows to {json_out}")
    if plot_out:
        what = "mean RMSE per method" if kind == "bars" else "mean RMSE against noise, one line per method"
        click.echo(f"wrote {plot_out} ({what})")
