"""The ``locsolve`` command line: a click group with one module per command."""

from __future__ import annotations

import click

from locsolve._version import __version__
from locsolve.cli.common import LocsolveGroup
from locsolve.cli.compare import compare
from locsolve.cli.generate import generate
from locsolve.cli.info import info
from locsolve.cli.regress import regress
from locsolve.cli.show import show
from locsolve.cli.solve import solve
from locsolve.cli.validate import validate


@click.group(
    cls=LocsolveGroup,
    context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100},
    epilog="""\b
Examples:
  locsolve validate problems/*.yaml
  locsolve info problems/robots6.yaml
  locsolve info problems/octahedral.yaml --json
  locsolve --debug info broken.yaml     # show the traceback of a failure

\b
Exit status: 0 success, 2 invalid input (one line FILE:LINE:COL: field: what is wrong
on stderr), 1 internal error, 141 when stdout closes early (e.g. | head -1).""",
)
@click.version_option(__version__, "-V", "--version", prog_name="locsolve")
@click.option("--debug", is_flag=True, help="Show the full traceback when a command fails.")
@click.pass_context
def main(ctx: click.Context, debug: bool) -> None:
    """locsolve: every configuration that bounded-error distances and orientation signs allow.

    Problem files are YAML (format version 1): points, ranges of their distances, orientation
    signs, optional directions, bearings, anchors and truth.
    """
    ctx.ensure_object(dict)["debug"] = debug


for command in (validate, info, solve, show, regress, compare, generate):
    main.add_command(command)

__all__ = ["main"]
