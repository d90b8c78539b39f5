"""What every command shares: loading a problem and turning failures into one line.

``LocsolveGroup`` wraps each subcommand:

* a :class:`~locsolve.errors.LocsolveError` (the user's to fix) prints ``str(err)``, i.e.
  ``FILE:LINE:COL: field: what is wrong``, as one line on stderr and exits with status 2;
* any other exception prints ``internal error: ... (rerun with --debug)`` and exits with 1;
* under ``locsolve --debug`` the traceback is printed first (and the line asks for no rerun),
  the exit status is the same;
* a closed stdout (``locsolve info x.yaml | head -1``) ends quietly with status 141, as a tool
  killed by SIGPIPE does (128 + 13): nothing on stderr, the work already done (a result file)
  kept; what is still to print goes to the null device.

Commands therefore just call the library and let errors propagate.
"""

from __future__ import annotations

import os
import sys
import traceback
from typing import Any

import click

from locsolve import options as opts
from locsolve.errors import LocsolveError, OptionError
from locsolve.io import load_problem
from locsolve.problem import Problem

#: exit statuses
EXIT_OK, EXIT_INTERNAL, EXIT_USER = 0, 1, 2
#: after a closed stdout: 128 + SIGPIPE, what a shell reports for ``cat``, ``seq``, ... there
EXIT_PIPE = 141


def load(path: str) -> Problem:
    """Load a problem file; errors propagate to :class:`LocsolveGroup` (exit 2)."""
    return load_problem(path)


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _metavar(rule: opts.Rule) -> str:
    """``N``, ``X`` or the words a flag takes: N|all|auto, monotone|interval..."""
    number = {"whole": ("N",), "number": ("X",)}.get(rule.takes, ())
    return "|".join(number + rule.words)


def solver_flags(command):
    """Add a flag for every solver option marked ``cli`` in :mod:`locsolve.options`, with its
    help text.  Values arrive as text and are checked by :func:`solver_options`, so a bad
    one is one line ``--option: what is wrong`` (exit 2), as everywhere else."""
    for f in reversed(list(opts.SPECS.values())):
        if not f.metadata["cli"]:
            continue
        kind, help_text = f.metadata["kind"], f.metadata["help"]
        if f.default is not None and kind != "flag":
            help_text += f" [default: {f.default}]"
        if kind == "flag" and f.default is True:
            decl = click.option(f"{_flag(f.name)}/--no-{f.name.replace('_', '-')}", f.name,
                                default=None, help=help_text)
        elif kind == "flag":
            decl = click.option(_flag(f.name), f.name, is_flag=True, default=None, help=help_text)
        else:
            decl = click.option(_flag(f.name), f.name, metavar=_metavar(opts.RULES[f.name]),
                                help=help_text)
        command = decl(command)
    return command


def _parse(rule: opts.Rule, text):
    """A flag's text as a value of its rule's type (``int()`` for a whole number, ``float()``
    for a number; words and choices stay text, click gives flags as booleans), else
    :class:`~locsolve.options.RuleError`."""
    if not isinstance(text, str) or text in rule.words or rule.takes not in ("whole", "number"):
        return text
    try:
        return int(text) if rule.takes == "whole" else float(text)
    except ValueError:
        raise rule.broken(opts.TYPE) from None


def solver_options(flags: dict) -> dict:
    """The solver options given on the command line (None: not given), each checked by its
    rule (:data:`locsolve.options.RULES`); a bad one is an :class:`OptionError` of its flag,
    showing the text as given (or the number read from it: ``got -1.0``)."""
    out = {}
    for name, text in flags.items():
        if text is None:
            continue
        rule, value = opts.RULES[name], text
        try:
            value = _parse(rule, text)
            out[name] = rule.check(value)
        except opts.RuleError as err:
            raise OptionError(err.got(repr(value)), option=_flag(name)) from None
    return out


def say_now(text: str) -> None:
    """One line on stderr, safe inside a signal handler: written straight to the file
    descriptor (no buffered stream the interrupted code may be writing to); on a terminal
    over the progress bar's line, which is drawn again below it."""
    line = text + "\n"
    try:
        fd = sys.stderr.fileno()
        os.write(fd, (("\r\x1b[2K" if os.isatty(fd) else "") + line).encode(errors="replace"))
    except (AttributeError, OSError, ValueError):  # no descriptor (e.g. captured)
        try:
            sys.stderr.write(line)
        except (OSError, RuntimeError, ValueError):
            pass


def debug_enabled(ctx: click.Context | None = None) -> bool:
    ctx = ctx or click.get_current_context(silent=True)
    while ctx is not None:
        if isinstance(ctx.obj, dict) and "debug" in ctx.obj:
            return bool(ctx.obj["debug"])
        ctx = ctx.parent
    return False


def error_line(err: BaseException, debug: bool = False) -> str:
    """The one line printed for an error (``debug``: --debug was given, so no hint to give it)."""
    if isinstance(err, OptionError):  # the library names the parameter, here the flag
        return err.cli_line()
    if isinstance(err, LocsolveError):
        return str(err)
    text = str(err).replace("\n", " ").strip()
    what = f"{type(err).__name__}: {text}" if text else type(err).__name__
    return f"internal error: {what}" + ("" if debug else " (rerun with --debug)")


class LocsolveGroup(click.Group):
    """A click group whose subcommands fail with one line and a meaningful exit status."""

    def invoke(self, ctx: click.Context) -> Any:
        try:
            try:
                result = super().invoke(ctx)
            except click.exceptions.Exit:
                sys.stdout.flush()
                raise
            # what is still buffered meets a closed stdout here, inside this try, not at
            # interpreter exit (Python's docs, signal module: "Note on SIGPIPE")
            sys.stdout.flush()
            return result
        except BrokenPipeError:
            # e.g. `locsolve info x.yaml | head -1`: stop quietly
            _discard_stdout()
            ctx.exit(EXIT_PIPE)
        except SystemExit as exc:
            # a plain rich Console on a closed stdout sends it to the null device and exits 1
            if exc.code == 1 and _stdout_is_devnull():
                ctx.exit(EXIT_PIPE)
            raise
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            _flush_or_discard()
            raise
        except LocsolveError as err:
            self._report(ctx, err)
            _flush_or_discard()
            ctx.exit(EXIT_USER)
        except Exception as err:
            self._report(ctx, err)
            _flush_or_discard()
            ctx.exit(EXIT_INTERNAL)

    @staticmethod
    def _report(ctx: click.Context, err: BaseException) -> None:
        debug = debug_enabled(ctx)
        if debug:
            click.echo("".join(traceback.format_exception(err)), err=True, nl=False)
        click.echo(error_line(err, debug), err=True)


def _discard_stdout() -> None:
    """Send the rest of stdout (what is buffered too) to the null device."""
    if _has_fileno(sys.stdout):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _flush_or_discard() -> None:
    """Flush stdout; when it is closed, discard the rest (the status is the error's)."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        _discard_stdout()


def _stdout_is_devnull() -> bool:
    try:
        return os.path.samestat(os.fstat(sys.stdout.fileno()), os.stat(os.devnull))
    except (AttributeError, OSError, ValueError):
        return False


def _has_fileno(stream: Any) -> bool:
    try:
        stream.fileno()
    except (AttributeError, OSError, ValueError):
        return False
    return True
