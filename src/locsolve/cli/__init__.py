"""The ``locsolve`` command line: a click group with one module per command.

Commands are imported when they are run (or listed by ``--help``), so that ``locsolve solve``
does not load what ``compare`` needs (the methods) and a process starts fast.
"""

from __future__ import annotations

from locsolve._threads import single_blas_thread

# before numpy is imported (``import locsolve`` does not import it): see locsolve._threads
single_blas_thread()

from importlib import import_module  # noqa: E402

import click  # noqa: E402

from locsolve._version import __version__  # noqa: E402
from locsolve.cli.common import LocsolveGroup  # noqa: E402

#: command name -> module of locsolve.cli defining a click command of that name
COMMANDS = {name: name for name in
            ("validate", "info", "solve", "show", "plot", "regress", "compare", "generate",
             "convert", "diagnose")}


class Commands(LocsolveGroup):
    """The group: its commands, loaded on first use."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(COMMANDS))

    def get_command(self, ctx: click.Context, name: str):
        if name in COMMANDS:
            return getattr(import_module(f"locsolve.cli.{COMMANDS[name]}"), name)
        return super().get_command(ctx, name)


@click.group(
    cls=Commands,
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


__all__ = ["main"]
