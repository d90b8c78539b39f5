"""``locsolve diagnose PROBLEM``: which measurements cannot all be true (logic in
:mod:`locsolve.diagnose`)."""

from __future__ import annotations

import json

import click
from rich.text import Text

from locsolve import diagnose as lib
from locsolve.cli.common import load
from locsolve.cli.validate import ok_line
from locsolve.io import write_problem
from locsolve.io.atomic import check_distinct, check_writable, write_text
from locsolve.report import console, plural


def _lines(d: lib.Diagnosis) -> list[tuple[str, str]]:
    """(text, style) lines of the report."""
    p, cons = d.problem, d.constraints
    out = []
    if d.status == lib.FEASIBLE:
        return [(f"{p.name}: feasible — nothing to remove (proof: {d.note})", "green")]
    if d.status == "repaired":
        k = len(d.repairs[0])
        out.append((f"{p.name}: infeasible — {plural(len(d.repairs), 'smallest repair')}: "
                    f"remove {plural(k, 'measurement')}", "bold"))
        for j, r in enumerate(d.repairs, 1):
            out.append((f"repair {j}: " + "; ".join(cons[c].text(p) for c in r), "green"))
    elif d.status == "no repair":
        out.append((f"{p.name}: infeasible — no repair of at most "
                    f"{plural(d.max_drop, 'measurement')}: {d.note}", "red"))
    else:
        out.append((f"{p.name}: undecided — {d.note or 'no repair proven'}", "yellow"))
    if d.conflict:
        how = "irreducible" if d.irreducible else (
            "proven infeasible; irreducible not proven without "
            + ", ".join(cons[c].text(p) for c in d.unproven))
        out.append((f"conflict ({how}): " + "; ".join(cons[c].text(p) for c in d.conflict),
                    "red"))
    for drop, why in d.undecided[:8]:
        what = "; ".join(cons[c].text(p) for c in drop) or "nothing"
        out.append((f"undecided without {what}: {why}", "yellow"))
    if len(d.undecided) > 8:
        out.append((f"... and {len(d.undecided) - 8} more undecided sets", "yellow"))
    return out


def _counts(d: lib.Diagnosis) -> str:
    whole = {k: v for k, v in d.counts.items() if not k.startswith("local ")}
    local = sum(v for k, v in d.counts.items() if k.startswith("local "))
    parts = ", ".join(f"{k} {v}" for k, v in sorted(whole.items()))
    return (f"{plural(d.subsolves, 'sub-solve')} ({parts}), {plural(local, 'local check')} "
            f"— {d.seconds:.1f} s")


@click.command(epilog="""\b
Examples:
  locsolve diagnose uwb.yaml -o uwb-repaired.yaml      # made by locsolve convert
  locsolve diagnose net.yaml --max-drop 2 --json why.json
  locsolve diagnose net.yaml --jobs 4 --time-limit 5   # 5 s per sub-solve, 4 workers

\b
A repair is reported only when the problem without it is proven feasible (a certified
configuration), a conflict only when it is proven infeasible; a sub-solve that proves
neither within --max-boxes / --time-limit is listed as undecided.
Exit status: 0 whatever the diagnosis; 2 for bad input (nothing written).
""")
@click.argument("problem", type=click.Path(dir_okay=True, path_type=str))
@click.option("--max-drop", type=click.IntRange(min=1), default=3, show_default=True,
              metavar="K", help="Largest number of measurements a repair may remove.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str),
              help="Write the problem without the first smallest repair here.")
@click.option("--json", "json_out", type=click.Path(dir_okay=False, path_type=str),
              help="Also write the diagnosis as JSON to this file ('-' for stdout).")
@click.option("--max-boxes", type=click.IntRange(min=1), default=lib.SUB_BOXES,
              show_default=True, help="Box budget of each sub-solve.")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True),
              default=lib.SUB_SECONDS, show_default=True, help="Seconds of each sub-solve.")
@click.option("-j", "--jobs", type=click.IntRange(min=1),
              help="Worker processes for the sub-solves (default 1: in this process).")
@click.option("--scheduler", metavar="ADDRESS",
              help="Run the sub-solves on a dask.distributed cluster: tcp://HOST:PORT or "
                   "'local'.")
@click.option("-q", "--quiet", is_flag=True, help="No progress bar and no report, only "
              "errors (and what --json asks for).")
def diagnose(problem, max_drop, output, json_out, max_boxes, time_limit, jobs, scheduler,
             quiet):
    """Name the measurements that cannot all be true in an infeasible PROBLEM.

    Finds the smallest sets (of at most --max-drop ranges and orientation signs) whose
    removal makes the problem feasible, and an irreducible conflicting subset, with proofs
    from sub-solves of the branch-and-prune solver.  A feasible problem is reported as such.
    """
    check_writable(output, "-o")
    check_writable(json_out, "--json")
    check_distinct({"-o": output, "--json": json_out}, inputs=[problem])
    p = load(problem)
    from locsolve.executors import executor

    err = console(stderr=True)
    with executor(jobs or 1, scheduler) as ex:
        if err.is_terminal and not quiet:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            with Progress(TextColumn("diagnosing"), BarColumn(), TextColumn(
                    "{task.description}"), TimeElapsedColumn(), console=err,
                    transient=True) as bar:
                task = bar.add_task("", total=None)
                d = lib.diagnose(p, max_drop=max_drop, max_boxes=max_boxes,
                                 time_limit=time_limit, executor=ex,
                                 progress=lambda s: bar.update(task, description=(
                                     f"{s['tried']} sub-solves, {s['cores']} conflicts, "
                                     f"{s['repairs']} repairs, size {s['size']}")))
        else:
            d = lib.diagnose(p, max_drop=max_drop, max_boxes=max_boxes, time_limit=time_limit,
                             executor=ex)
    data = d.as_dict()
    written = None
    if output and d.repairs:
        repaired = d.repaired_problem()
        write_problem(repaired, output, option="-o")
        written = "wrote " + ok_line(output, repaired).replace(": ok (", " (", 1)
    data["output"] = output if written else None
    if json_out == "-":
        click.echo(json.dumps(data, indent=2))
    elif json_out:
        write_text(json_out, json.dumps(data, indent=2) + "\n", option="--json")
    if quiet or json_out == "-":
        return
    out = console()
    for text, style in _lines(d):
        out.print(Text(text, style=style))
    out.print(Text(_counts(d), style="dim"))
    if written:
        out.print(written)
    elif output:
        out.print(Text(f"{output}: not written (no repair)", style="yellow"))
