"""``locsolve show RESULT.h5``: the solve summary, read back from a result file."""

from __future__ import annotations

import json

import click

from locsolve.io.hdf5 import read_result
from locsolve.report import console, render, summary


@click.command(
    epilog="""\b
Examples:
  locsolve solve problems/robots6.yaml -o robots6.h5
  locsolve show robots6.h5
  locsolve show robots6.h5 --json | jq .status

\b
Exit status: 0; 2 for a file that is not a locsolve result (missing, a folder, not HDF5,
another HDF5 file), reported as one line.""",
)
@click.argument("result", metavar="RESULT.h5", type=click.Path(path_type=str))
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON instead.")
def show(result: str, as_json: bool) -> None:
    """Show the summary of a solve (status, solutions, box counts) from its result file."""
    data = dict(summary(read_result(result)), result=result)
    if as_json:
        click.echo(json.dumps(data, indent=2))
    else:
        render(data, console())
