"""``locsolve info FILE``: what a problem file holds, and whether its graph is rigid."""

from __future__ import annotations

import json
from typing import Any

import click
from rich.console import Console
from rich.table import Table
from rich.text import Text

from locsolve import report
from locsolve.cli.common import load
from locsolve.describe import RIGIDITY_UNKNOWNS, describe
from locsolve.report import plural

#: labels listed in a line of the facts (the rest: --json); a line as wide as 3000 labels pads
#: every row of the table to its width
SHOWN_LABELS = 16


def _some(labels: list[str]) -> str:
    """The first :data:`SHOWN_LABELS` labels, then how many more (all of them are in --json)."""
    if len(labels) <= SHOWN_LABELS:
        return ", ".join(labels)
    return (", ".join(labels[:SHOWN_LABELS - 1]) + f", ... {labels[-1]} "
            f"({len(labels) - SHOWN_LABELS} more in --json)")

#: rows of the measured pairs shown (the rest: --json); 16 773 rows took rich 13 s
SHOWN_PAIRS = 200


class _Facts:
    """Label-value lines, the labels in a column: a rich grid would pad every line to the
    widest value, which a pipe keeps as trailing blanks."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, Text]] = []

    def add_row(self, label: str, value: str | Text) -> None:
        self.rows.append((label, value if isinstance(value, Text) else Text(value)))

    def print(self, console: Console) -> None:
        width = max((len(label) for label, _ in self.rows), default=0) + 2
        for label, value in self.rows:
            console.print(Text(label.ljust(width), style="bold") + value, soft_wrap=True)


def _fmt(x: float) -> str:
    return f"{x:.6g}"


def _yes(flag: bool) -> Text:
    return Text("yes", style="green") if flag else Text("no", style="yellow")


def angle_count(angles: dict[str, int]) -> str:
    """``"3 (2 from bearings)"``: the ``angles`` counts of a description."""
    text = str(angles["total"])
    return text + (f" ({angles['from_bearings']} from bearings)" if angles["from_bearings"] else "")


def render(description: dict[str, Any], console: Console) -> None:
    """Print ``description`` (from :func:`locsolve.describe.describe`) as rich tables."""
    s = description
    _heading(s, console)
    _facts(s).print(console)
    if s["distances"]:
        _pairs_table(s, console)
    if s["orientations"]:
        _orientations_table(s, console)


def _heading(s: dict[str, Any], console: Console) -> None:
    """The problem's name (and file), then its description, its paragraphs each on a line."""
    title = Text(s["name"], style="bold")
    if s["file"]:
        title.append(f"  ({s['file']})", style="dim")
    console.print(title)
    if s["description"]:
        paragraphs = [" ".join(p.split()) for p in s["description"].split("\n\n")]
        console.print(Text("\n".join(p for p in paragraphs if p), style="italic"))


def _facts(s: dict[str, Any]) -> _Facts:
    """The facts of a description: its sizes, counts, anchors, truth, connectivity,
    rigidity and the solver and expect sections."""
    g, pairs = s["graph"], s["pairs"]
    facts = _Facts()
    facts.add_row("dimension", str(s["dimension"]))
    facts.add_row("points", Text(f"{len(s['points'])}: " + _some(s["points"])))
    facts.add_row("pairs", f"{pairs['total']}: {pairs['measured']} measured, "
                           f"{pairs['unknown']} unknown (distance in [0, {_fmt(s['unknown_max'])}])")
    facts.add_row("orientations", str(len(s["orientations"])))
    facts.add_row("directions", str(s["directions"]))
    facts.add_row("bearings", str(s["bearings"]))
    facts.add_row("angles", angle_count(s["angles"]))
    anchors = "none"
    if s["anchors"]:
        q = s["dimension"]
        anchors = _some(s["anchors"]) + (
            " (they fix the frame, mirror included" if s.get("anchors_fix_frame") else
            f" (they do not fix the frame: {q + 1} in general position would")
        anchors += (f"; {s['anchor_pairs']} pairs measured by their coordinates)"
                    if s.get("anchor_pairs") else ")")
    facts.add_row("anchors", Text(anchors))
    if s["truth"] is None:
        facts.add_row("truth", "none")
    else:
        violation = s["truth_violation"]
        inside = ("" if violation is None else
                  "; inside every measured range" if violation == 0 else
                  f"; leaves a measured range by {_fmt(violation)} (squared)")
        facts.add_row("truth", Text(f"{len(s['truth'])} of {plural(len(s['points']), 'point')}"
                                    f"{inside}"))
    connected = _yes(g["connected"])
    if not g["connected"]:
        connected.append(f" ({plural(len(g['components']), 'component')}: " + "; ".join(
            ", ".join(c) for c in g["components"]) + ")")
    facts.add_row("connected", connected)
    facts.add_row("rigid", _rigid(s))
    for section in ("solver", "expect"):
        if s[section]:
            facts.add_row(section, Text(", ".join(f"{k}={v}" for k, v in s[section].items())))
    return facts


def _rigid(s: dict[str, Any]) -> Text:
    """The rigid fact: not tested (and why), or yes or no with the rigidity rank, the
    flexes and the redundant pairs."""
    g = s["graph"]
    if g["rigid"] is None:
        return Text(f"not tested: {g['rigidity_skipped']}; --rigidity runs it", style="yellow")
    rigid = _yes(g["rigid"])
    angles = s["angles"]["total"]
    rigid.append(f" in {s['dimension']}-D (rigidity rank {g['rigidity_rank']} of "
                 f"{g['required_rank']}", style="")
    if angles:
        rigid.append(f" with {plural(angles, 'angle')}")
    if g["flexes"]:
        rigid.append(f"; {plural(g['flexes'], 'flex', 'flexes')}")
    if angles and g["pairs_flexes"] != g["flexes"]:
        rigid.append(f"; the measured pairs alone: "
                     f"{plural(g['pairs_flexes'], 'flex', 'flexes')}")
    if g["redundant_pairs"]:
        rigid.append(f"; {plural(g['redundant_pairs'], 'redundant pair')}" if not angles
                     else f"; {g['redundant_pairs']} redundant (pairs and angles)")
    rigid.append(f"; generic, seed {g['seed']})")
    return rigid


def _pairs_table(s: dict[str, Any], console: Console) -> None:
    """The table of the first :data:`SHOWN_PAIRS` measured pairs: each one's distance and
    squared distance (a value, or a range)."""
    table = Table(title="measured pairs", title_justify="left", show_edge=False)
    table.add_column("pair")
    table.add_column("distance", justify="right")
    table.add_column("squared distance", justify="right")
    for d in s["distances"][:SHOWN_PAIRS]:
        (lo, hi), (slo, shi) = d["range"], d["squared"]
        table.add_row(Text("-".join(d["pair"])),
                      _fmt(lo) if lo == hi else f"[{_fmt(lo)}, {_fmt(hi)}]",
                      _fmt(slo) if slo == shi else f"[{_fmt(slo)}, {_fmt(shi)}]")
    console.print(table)
    if len(s["distances"]) > SHOWN_PAIRS:
        console.print(f"... {len(s['distances']) - SHOWN_PAIRS} more measured pairs in --json")


def _orientations_table(s: dict[str, Any], console: Console) -> None:
    """The table of the orientations: each one's face, apexes and sign (and its meaning)."""
    table = Table(title="orientations (sigma_{F,i,k})", title_justify="left", show_edge=False)
    table.add_column("face F")
    table.add_column("apexes i, k")
    table.add_column("sign", justify="right")
    for o in s["orientations"]:
        table.add_row(Text(", ".join(o["face"])), Text(", ".join(o["apexes"])),
                      f"{o['sign']:+d} ({o['meaning']})")
    console.print(table)


@click.command(
    epilog="""\b
Examples:
  locsolve info problems/robots6.yaml
  locsolve info problems/octahedral.yaml --json
  locsolve info problems/robots6.yaml --json | python3 -c 'import json,sys; """
    """print(json.load(sys.stdin)["graph"])'
""",
)
@click.argument("file", metavar="FILE")
@click.option("--json", "as_json", is_flag=True, help="Print machine-readable JSON instead of tables.")
@click.option("--rigidity/--no-rigidity", "rigidity_test", default=None,
              help="Run (or skip) the rigidity rank test; by default it runs up to "
                   f"{RIGIDITY_UNKNOWNS} unknowns (dimension x points).")
def info(file: str, as_json: bool, rigidity_test: bool | None) -> None:
    """Summarize a problem file.

    Shows the points, measured and unknown pairs with their ranges (the first 200 measured
    pairs; all in --json), orientation signs, directions, bearings, angle constraints (those
    of the angles section and those two bearings taken at one point give), anchors and truth,
    whether the measurement graph is connected, and whether the measured pairs and angles
    are generically rigid in the problem's dimension (rank of the rigidity matrix, a row per
    pair and per angle, at a random realization drawn with numpy.random.default_rng(0); a
    dense SVD, so skipped above a size unless --rigidity).
    """
    description = describe(load(file), rigidity_test=rigidity_test)
    if as_json:
        click.echo(json.dumps(description, indent=2, allow_nan=False))
        return
    render(description, report.console(highlight=False, soft_wrap=False))
