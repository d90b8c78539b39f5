"""``locsolve solve PROBLEM...``: every solution, written to an HDF5 result file.

A folder stands for its problem files (``*.yaml``, ``*.yml``, sorted), as for ``locsolve
regress``; several files, or any folder, make a batch.  Parses and prints; loading, dispatch,
signals and writing are :mod:`locsolve.run`'s, the batch is :mod:`locsolve.batch`'s, and the
solver flags come from :mod:`locsolve.options`.
"""

from __future__ import annotations

import json
from pathlib import Path

import click

from locsolve import run
from locsolve.cli.common import say_now, solver_flags, solver_options
from locsolve.io.atomic import check_distinct, check_writable, write_text
from locsolve.report import SearchProgress, console, render, render_batch, summary


def _emit_json(data, json_out: str | None) -> None:
    if json_out == "-":
        click.echo(json.dumps(data, indent=2))
    elif json_out:
        write_text(json_out, json.dumps(data, indent=2) + "\n")


@click.command(
    epilog="""\b
Examples:
  locsolve solve problems/robots6.yaml                 # writes ./robots6.h5
  locsolve solve problems/octahedral.yaml -o octa.h5 --save-tree
  locsolve solve problems/robots6.yaml --no-orientation -o mirrors.h5 --json mirrors.json
  locsolve solve net30.yaml --time-limit 60 --max-boxes 20000   # made by locsolve generate
  locsolve solve problems/octahedral.yaml --projection interval   # the ablation
  locsolve solve problems/network-12.yaml --jobs 2      # one problem over two workers
  locsolve solve problems/*.yaml -o out --jobs 2        # one result each + out/summary.json
  locsolve solve probs/ -o out --jobs 2                 # every *.yaml in probs/, a batch
  locsolve solve problems/*.yaml -o out --scheduler local   # on a dask LocalCluster
  locsolve solve problems/octahedral.yaml --plot octa.png   # and a picture of the 6 modes

\b
Options given here override the problem file's solver: section.
A folder stands for its *.yaml and *.yml files (sorted, not its subfolders); one with none
is refused before any work.
Exit status: 0 for complete, incomplete and infeasible results; 2 for bad input;
130 / 143 after Ctrl-C / SIGTERM (the partial result is written, status incomplete).
Several files: Ctrl-C once lets the running solves finish and starts no more; twice (or
SIGTERM) stops them, each writing what it found (incomplete); three times abandons them.""",
)
@click.argument("problems", nargs=-1, required=True, metavar="PROBLEM|DIR...",
                type=click.Path(dir_okay=True, path_type=str))
@click.option("-o", "--output", type=click.Path(path_type=str),
              help="Result file (HDF5) for one problem; a folder for several or for a DIR "
                   "(default: the current folder; one PROBLEM-STEM.h5 each, plus "
                   "summary.json).")
@click.option("-j", "--jobs", type=click.IntRange(min=1),
              help="Worker processes: for several files, one file each; for one file, its "
                   "search split over them (default: the number of cores for several files, "
                   "1 for one).")
@click.option("--scheduler", metavar="ADDRESS",
              help="Run on a dask.distributed cluster: tcp://HOST:PORT, or 'local' for a "
                   "LocalCluster (extra: pip install 'locsolve[dask]').")
@solver_flags
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=str),
              help="Also write the JSON summary to this file ('-' for stdout).")
@click.option("--plot", "plot_out", type=click.Path(dir_okay=False, path_type=str),
              help="Also draw the solutions to this figure, as locsolve plot does (one "
                   "problem; needs matplotlib): .png, .svg or .pdf.")
@click.option("--force", is_flag=True, help="Solve problems above the size limit too.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing but errors.")
@click.pass_context
def solve(ctx, problems, output, jobs, scheduler, json_out, plot_out, force, quiet, **flags):
    """Find every configuration allowed by each PROBLEM's ranges and orientation signs.

    Runs the branch-and-prune solver of Porta, Rull & Thomas (2016): bound smoothing,
    projection range reduction, bisection, Cholesky embedding of every solution box.
    Several files, or a folder of them (DIR: its *.yaml files), are solved in parallel
    (--jobs, --scheduler), one result each.
    """
    options = solver_options(flags)
    check_writable(json_out, "--json")
    files, several = run.problem_paths(problems)
    several = several or bool(output and Path(output).is_dir())
    check_distinct({"-o": None if several else output, "--json": json_out, "--plot": plot_out},
                   inputs=files)
    if plot_out:
        _check_plot(plot_out, several)
    if several:
        return _batch(ctx, files, output, jobs, scheduler, dict(options, force=force),
                      json_out, quiet)
    err = console(stderr=True)
    warn = None if quiet else (lambda text: click.echo("warning: " + text, err=True))
    with run.Interrupts() as stop:
        with SearchProgress(err, enabled=err.is_terminal and not quiet) as progress:
            result, out = run.solve_file(problems[0], output, options, force=force, jobs=jobs,
                                         scheduler=scheduler, should_stop=stop,
                                         progress=progress, warn=warn)
    data = summary(result, output=str(out))
    # every requested file before anything is printed: a stdout closed early (| head -1)
    # ends the command at the first print, and must not cost a file
    if json_out != "-":
        _emit_json(data, json_out)
    if plot_out:
        from locsolve import plot

        plot.write(result, plot_out, option="--plot")
    if json_out == "-":
        _emit_json(data, json_out)
    elif not quiet:
        render(data, console())
        if plot_out:
            console().print(f"[dim]plotted: {plot_out}[/]")
    if stop.exit_status is not None:
        ctx.exit(stop.exit_status)


def _check_plot(path: str, several: bool) -> None:
    """--plot is refused before any work: several problems, a suffix matplotlib cannot
    write, an unwritable path, no matplotlib."""
    from locsolve import plot
    from locsolve.errors import OptionError

    if several:
        raise OptionError("draws one problem's result; for several, run locsolve plot on each "
                          "result file", option="--plot")
    plot.figure_format(path, "--plot")
    check_writable(path, "--plot")
    plot.require_matplotlib("--plot")


def _batch(ctx, problems, output, jobs, scheduler, options, json_out, quiet):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

    err = console(stderr=True)
    notify = None if quiet else say_now
    if err.is_terminal and not quiet:
        with Progress(TextColumn("solving"), BarColumn(), MofNCompleteColumn(),
                      TextColumn("{task.description}"), console=err, transient=True) as bar:
            task = bar.add_task("", total=len(problems))
            batch = run.solve_batch(problems, output, options, jobs=jobs, scheduler=scheduler,
                                    notify=notify, progress=lambda row: bar.update(
                                        task, advance=1, description=row["problem"]))
    else:
        batch = run.solve_batch(problems, output, options, jobs=jobs, scheduler=scheduler,
                                notify=notify)
    for line in batch.errors:
        click.echo(line, err=True)
    _emit_json({"rows": batch.rows}, json_out)
    if not quiet and json_out != "-":
        render_batch(batch.rows, console(), title=batch.title)
        console().print(f"[dim]written: {batch.summary}[/]")
    if batch.exit_status is not None:
        ctx.exit(batch.exit_status)
    if batch.errors:
        ctx.exit(2)
