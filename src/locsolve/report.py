"""What a solve says: the JSON summary of a result, and its rich rendering (shared by ``solve``
and ``show``), and the table of a batch."""

from __future__ import annotations

import errno
import os
import time
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from rich.console import Console
from rich.table import Table
from rich.text import Text

from locsolve.result import Status

if TYPE_CHECKING:
    from rich.progress import TaskID

STATUS_STYLE = {Status.COMPLETE: "green", Status.INCOMPLETE: "yellow", Status.INFEASIBLE: "red",
                Status.ERROR: "red", Status.INTERRUPTED: "yellow"}
#: at most this many solutions get a coordinate table (the rest are in the file)
MAX_COORDINATE_TABLES = 8


class _Console(Console):
    """A rich console on which a closed stdout raises :class:`BrokenPipeError` (rich's own
    ``on_broken_pipe`` exits 1, the internal-error status), for the command group to end
    quietly with its own status."""

    def on_broken_pipe(self) -> None:
        self.quiet = True
        raise BrokenPipeError(errno.EPIPE, os.strerror(errno.EPIPE))


#: the width of a console off a terminal (a pipe, a file): wider than any line we print, so
#: no table cell is cut short ("ranges-directi…") and no line is wrapped
UNLIMITED_WIDTH = 10_000


def console(*, stderr: bool = False, **kwargs) -> Console:
    """The console a command prints on (stdout, or ``stderr``): on a terminal, as wide as the
    terminal; off one, :data:`UNLIMITED_WIDTH` (rich's default there is 80 columns, or
    ``COLUMNS``), so what is piped or redirected is whole."""
    out = _Console(stderr=stderr, **kwargs)
    if "width" not in kwargs and not out.is_terminal:
        out.width = UNLIMITED_WIDTH
    return out


def plural(count: int, word: str, many: str | None = None) -> str:
    """``"1 box"``, ``"2 boxes"``: ``count`` and ``word``, in the plural (``many``, default
    ``word + "s"``) unless the count is one."""
    return f"{count} {word if count == 1 else (many or word + 's')}"


def fixed(value: float, digits: int = 4) -> str:
    """``value`` with ``digits`` decimals; a value that rounds to zero prints ``0.0000``,
    never ``-0.0000``."""
    text = f"{value:.{digits}f}"
    return text[1:] if text.startswith("-") and not text.strip("-0.") else text


def summary(result, *, output: str | None = None) -> dict[str, Any]:
    """The JSON-ready summary of a :class:`locsolve.bnp.Result`, made by a solve or read
    back from a result file (``locsolve show``): the one summary of ``solve --json``."""
    p = result.problem
    return {
        "problem": p.name,
        "file": p.path,
        "output": output,
        "status": str(result.status),
        "stop_reason": result.stop_reason,
        "infeasible_reason": result.infeasible_reason,
        "looks_continuous": bool(result.looks_continuous),
        "continuum": result.continuum,
        "points": list(p.labels),
        "dimension": p.dimension,
        "tolerance": float(result.tolerance),
        # the widest per-pair solution width (= tolerance when every pair has that one)
        "tolerance_max": float(result.tolerance if getattr(result, "tolerances", None) is None
                               else np.max(result.tolerances)),
        "solutions": [
            {
                "coordinates": np.asarray(s.coordinates).tolist(),
                "residual": float(s.residual),
                "boxes": int(s.boxes),
                "signs": [int(x) for x in s.signs],
                "signs_ok": all(o.sign == 0 or o.sign == g
                                for o, g in zip(p.orientations, s.signs)),
                "max_width": float(np.max(s.upper - s.lower)),
                "certified": s.certified,
                "certified_reason": s.certified_reason or None,
                "certified_radius": (float(s.certified_radius)
                                     if np.isfinite(s.certified_radius) else None),
                "proof": s.proof or None,
                "single": s.single,
                "spread": (None if getattr(s, "spread", None) is None
                           else [float(x) for x in s.spread]),
                "spread_frame": (None if getattr(s, "spread_frame", None) is None
                                 else [p.labels[i] for i in s.spread_frame]),
                "estimate": _rows(getattr(s, "estimate", None)),
                "estimate_cost": _finite(getattr(s, "estimate_cost", float("nan"))),
                "radius": _values(getattr(s, "radius", None)),
                "radius_inner": _values(getattr(s, "radius_inner", None)),
                "radius_frame": (None if getattr(s, "radius_frame", None) is None
                                 else [p.labels[i] for i in s.radius_frame]),
            }
            for s in result.solutions
        ],
        "solutions_proven": sum(s.single for s in result.solutions),
        "ambiguities": [{"points": [p.labels[i] for i in f.points],
                         "hinge": [p.labels[i] for i in f.hinge],
                         "text": f.describe(p.labels)}
                        for f in getattr(result, "ambiguities", None) or []],
        "pins": _pins(result),
        "twins_per_solution": int(getattr(result, "twins", 1)),
        "orientations": [{"face": [p.labels[i] for i in o.face],
                          "apexes": [p.labels[i] for i in o.apexes], "sign": o.sign}
                         for o in p.orientations],
        "stats": result.stats.as_dict(),
        "components": _components(result),
    }


def _pins(result) -> list[dict[str, Any]]:
    """The flips pinned to one side (``Result.pins``): which flip, the hinge, the two
    points held on one side of it, and whether the search proved it kept everywhere."""
    labels = result.problem.labels
    proven = list(getattr(result, "pins_proven", None) or [])
    return [{"flip": int(x.flip), "hinge": [labels[i] for i in x.hinge],
             "moving": labels[x.moving], "rest": labels[x.rest],
             "proven": bool(proven[j]) if j < len(proven) else False}
            for j, x in enumerate(getattr(result, "pins", None) or [])]


def _rows(X) -> list | None:
    return None if X is None else np.asarray(X, dtype=float).tolist()


def _values(v) -> list | None:
    return None if v is None else [_finite(x) for x in np.asarray(v, dtype=float)]


def _finite(x: float) -> float | None:
    """JSON has no NaN or infinity: None stands for "not computed" or unbounded."""
    x = float(x)
    return x if np.isfinite(x) else None


def _components(result) -> list[dict[str, Any]] | None:
    """The rigid components of a result solved by components (None otherwise)."""
    comps = getattr(result, "components", None)
    if comps is None:
        return None
    labels = result.problem.labels
    return [{"points": [labels[i] for i in c.points], "status": str(c.status),
             "solved": bool(c.solved), "solutions": len(c.solutions),
             "twins_per_solution": int(getattr(c, "twins", 1)),
             "boxes": int(c.stats.boxes_total), "stop_reason": c.stop_reason,
             # each solution of the component, in its own frame (the order of its points)
             "coordinates": [np.asarray(x.coordinates).tolist() for x in c.solutions],
             "estimate": [_rows(getattr(x, "estimate", None)) for x in c.solutions],
             "radius": [_values(getattr(x, "radius", None)) for x in c.solutions]}
            for c in comps]


def count_phrase(s: dict[str, Any]) -> str:
    """What the count of a summary (:func:`summary`) claims: ``3 solutions`` when each is
    proven one (``proof``), else ``at least 3 solutions (1 proven single, 2 regions that
    may hold more)``."""
    sols = s["solutions"]
    comps = s.get("components")
    if comps is not None and not sols:
        return components_phrase(s)
    regions = sum(not x.get("proof") for x in sols)
    if s.get("pins"):
        return pinned_phrase(s, regions)
    if not regions:
        return plural(len(sols), "solution")
    return (f"at least {plural(len(sols), 'solution')} ({len(sols) - regions} proven single, "
            f"{plural(regions, 'region')} that may hold more)")


def pinned_phrase(s: dict[str, Any], regions: int) -> str:
    """The count of a search with pinned flips: each solution found stands for itself and
    its ``twins_per_solution`` flip twins (exact reflections, proven apart), e.g. ``at least
    1024 solutions (2 found with 9 flips pinned, x 512 flip twins each; 2 regions that may
    hold more)``; exactly that many where every solution and every pin is proven."""
    n, twins, k = len(s["solutions"]), int(s.get("twins_per_solution") or 1), len(s["pins"])
    proven = sum(bool(x.get("proven")) for x in s["pins"])
    parts = [f"{n} found with {plural(k, 'flip')} pinned, x {twins} flip twins each"]
    if proven < k:
        parts.append(f"{plural(k - proven, 'pin')} not proven kept: "
                     "those twins may be one region with theirs")
    if regions:
        parts.append(f"{plural(regions, 'region')} that may hold more")
    exact = not regions and proven == k
    return (f"{'' if exact else 'at least '}{plural(n * twins, 'solution')} "
            f"({'; '.join(parts)})")


def components_phrase(s: dict[str, Any]) -> str:
    """What a result solved by rigid components holds: ``2 rigid components, 1 solution
    each; L09 not determined`` (each solved component's count; the points in no solved
    component, which move freely against the rest)."""
    solved = [c for c in s["components"] if c["solved"]]
    # with pinned flips a component's solutions stand for their twins too
    solved = [dict(c, solutions=c["solutions"] * (c.get("twins_per_solution") or 1))
              for c in solved]
    counts = sorted({c["solutions"] for c in solved})
    if len(counts) == 1:
        each = plural(counts[0], "solution") + (" each" if len(solved) > 1 else "")
    else:
        each = "solutions " + ", ".join(str(c["solutions"]) for c in solved)
    text = f"{plural(len(solved), 'rigid component')}, {each}"
    inside = {p for c in solved for p in c["points"]}
    loose = [p for p in s["points"] if p not in inside]
    if loose:
        shown = ", ".join(loose[:6]) + (f" and {len(loose) - 6} more" if len(loose) > 6 else "")
        text += f"; {shown} not determined"
    return text


def render(s: dict[str, Any], console: Console) -> None:
    """The summary of one solve (:func:`summary`) on ``console``."""
    st = s["stats"]
    nsol = len(s["solutions"])
    _headline(s, console)
    if s.get("components") is not None:
        _components_table(s, console)
    _search_table(st, console)
    if not nsol:  # solved by components: their flips
        _ambiguities(s, console)

    if nsol:
        _solutions_table(s, console)
        _unproved(s, console)
        _ambiguities(s, console)
        _widest(s, console)
        _coordinates(s, console)
        if nsol > MAX_COORDINATE_TABLES:
            console.print(f"... coordinates of the other {nsol - MAX_COORDINATE_TABLES} "
                          "solutions are in the result file")
    if s.get("output"):
        console.print(Text(f"written: {s['output']}", style="dim"))
    if s["status"] == Status.INFEASIBLE:
        console.print(Text("which measurements cannot all be true: locsolve diagnose "
                           + (s.get("file") or "PROBLEM.yaml"), style="bold"))


def _headline(s: dict[str, Any], console: Console) -> None:
    """The title (problem, status, count) and what qualifies it: a search stopped early, no
    configuration fitting, a solution set that looks continuous."""
    st = s["stats"]
    title = Text(f"{s['problem']}: ", style="bold")
    title.append(s["status"], style=f"bold {STATUS_STYLE.get(s['status'], '')}")
    title.append(f" — {count_phrase(s)}")
    console.print(title)
    if s.get("stop_reason"):
        pending = plural(st["boxes_pending"], "box", "boxes")
        console.print(Text(f"stopped: {s['stop_reason']} — {pending} still pending; the "
                           "solutions below may not be all", style="yellow"))
    if s.get("infeasible_reason"):
        console.print(Text(f"no configuration fits: {s['infeasible_reason']}", style="red"))
    if s.get("looks_continuous"):
        why = s.get("continuum") or "solution boxes touch each other in chains"
        console.print(Text(f"the solution set looks continuous, {why}", style="yellow"))


def _components_table(s: dict[str, Any], console: Console) -> None:
    """The table of the solved rigid components, and a line for the unsolved ones."""
    comps = s["components"]
    t = Table(title=f"rigid components ({len(comps)})", header_style="bold")
    for col in ("#", "points", "status", "solutions", "boxes"):
        t.add_column(col, justify="right" if col != "points" else "left")
    shown = [c for c in comps if c["solved"]][:MAX_COORDINATE_TABLES * 4]
    for j, c in enumerate(shown, 1):
        pts = ", ".join(c["points"][:6]) + (f" ... ({len(c['points'])})"
                                            if len(c["points"]) > 6 else "")
        t.add_row(str(j), pts, c["status"], str(c["solutions"]), str(c["boxes"]))
    console.print(t)
    bars = sum(not c["solved"] for c in comps)
    if bars:
        console.print(f"{plural(bars, 'component')} of fewer than {s['dimension'] + 1} points "
                      "(their measured ranges only) not listed")


def _search_table(st: dict[str, Any], console: Console) -> None:
    """The table of the search's box counts and seconds (``st``: the summary's stats)."""
    boxes = Table(title="search", show_header=True, header_style="bold")
    # "local": solution boxes by the local solution test, shown where there are any
    local = st.get("boxes_local", 0)
    cols = ("boxes", "solution") + (("local",) if local else ()) + (
        "empty", "internal", "pending", "reductions", "seconds")
    for col in cols:
        boxes.add_column(col, justify="right")
    boxes.add_row(str(st["boxes_total"]), str(st["boxes_solution"]),
                  *((str(local),) if local else ()), str(st["boxes_empty"]),
                  str(st["boxes_internal"]), str(st["boxes_pending"]), str(st["reductions"]),
                  f"{st['seconds']:.3f}")
    console.print(boxes)


def _solutions_table(s: dict[str, Any], console: Console) -> None:
    """The table of the solutions: residual, width, boxes, certified, one solution, and the
    signs where the problem has orientations."""
    t = Table(title="solutions", header_style="bold")
    t.add_column("#", justify="right")
    t.add_column("residual", justify="right")
    t.add_column("width", justify="right")
    t.add_column("boxes", justify="right")
    t.add_column("certified")
    t.add_column("one solution")
    if s["orientations"]:
        t.add_column("signs")
    for j, sol in enumerate(s["solutions"], 1):
        row: list[str | Text]
        row = [str(j), f"{sol['residual']:.3g}", f"{sol['max_width']:.3g}", str(sol["boxes"]),
               Text(sol.get("certified", "no"),
                    style="green" if sol.get("certified", "no") != "no" else "yellow"),
               Text(sol.get("proof") or "not proven (a region)",
                    style="green" if sol.get("proof") else "yellow")]
        if s["orientations"]:
            sig = " ".join({1: "+", -1: "-", 0: "0"}[x] for x in sol["signs"])
            row.append(Text(sig + (" ok" if sol["signs_ok"] else " (differs)"),
                            style="green" if sol["signs_ok"] else "yellow"))
        t.add_row(*row)
    console.print(t)


def _unproved(s: dict[str, Any], console: Console) -> None:
    """A line per reason some solutions are not certified, with their numbers."""
    unproved: dict[str, list[int]] = {}
    for j, sol in enumerate(s["solutions"], 1):
        if sol.get("certified", "no") == "no":
            unproved.setdefault(sol.get("certified_reason") or "", []).append(j)
    for why, which in unproved.items():
        some = ", ".join(map(str, which[:8])) + (" ..." if len(which) > 8 else "")
        console.print(Text(f"not certified ({some}): {why or 'no reason recorded'}",
                           style="yellow"))


def _coordinates(s: dict[str, Any], console: Console) -> None:
    """For each of the first :data:`MAX_COORDINATE_TABLES` solutions: its least certain
    points and its coordinate table (the best estimate ± radius, or the coordinates)."""
    q = s["dimension"]
    axes = list("xyzw"[:q]) if q <= 4 else [f"x{i}" for i in range(q)]
    for j, sol in enumerate(s["solutions"][:MAX_COORDINATE_TABLES], 1):
        _uncertainty(s, j, sol, console)
        est, radius = sol.get("estimate"), sol.get("radius")
        # ±: a sound bound on the point's distance from the estimate over the solution
        heading = (f"solution {j}: best estimate ± radius" if est is not None
                   else f"solution {j}: coordinates")
        c = Table(title=heading, header_style="bold")
        c.add_column("point")
        for axis in axes:
            c.add_column(axis, justify="right")
        # the feasible configuration beside the estimate, where the two differ (the
        # certificate starts from the estimate and often proves it)
        apart = est is not None and float(np.max(np.abs(
            np.asarray(est) - np.asarray(sol["coordinates"])), initial=0.0)) > 1e-9
        if est is not None:
            c.add_column("±", justify="right")
        if apart:
            for axis in axes:
                c.add_column(f"feasible {axis}", justify="right", style="dim")
        rows = est if est is not None else sol["coordinates"]
        for i, (label, xyz) in enumerate(zip(s["points"], rows)):
            cells = [fixed(v) for v in xyz]
            if est is not None:
                cells.append(_pm(radius[i] if radius is not None else None))
            if apart:
                cells += [fixed(v) for v in sol["coordinates"][i]]
            c.add_row(label, *cells)
        console.print(c)


def _pm(r: float | None) -> str:
    """A radius as the summary shows it: 3 digits, 0 for the rounding an exact anchor keeps,
    ``inf`` for an unbounded point, ``?`` where none was computed."""
    if r is None:
        return "?"
    if r < 1e-12:
        return "0"
    return f"{r:.3g}"


#: the least certain points show how far sampled configurations reached beside a sound radius
#: this many times larger (a region's box is often far wider than its configurations: 3-D, 40
#: points, sigma 1e-3: P33 ± 1.56 where sampling reached 0.002)
LOOSE_RADIUS = 10.0


def _uncertainty(s: dict[str, Any], j: int, sol: dict[str, Any], console: Console) -> None:
    """The least certain points of a solution first: ``P08 ± 9.8, R3 ± 0.41, ...`` (the
    sound outer bound ``radius``, in its frame), and in brackets the farthest sampled
    configuration (``radius_inner``) where the bound is :data:`LOOSE_RADIUS` times it."""
    radius = sol.get("radius")
    if not radius:
        return
    big = [r if r is not None else np.inf for r in radius]
    order = sorted(range(len(big)), key=lambda i: -big[i])[:8]
    frame = sol.get("radius_frame")
    where = ("the anchors' frame" if frame == [] else
             f"{frame[0]} at the origin, {frame[1]} on +x" if frame else "its frame")
    inner = sol.get("radius_inner") or [None] * len(big)

    def seen(i: int) -> str:
        r = inner[i]
        if r is None or not r > 0 or not big[i] > LOOSE_RADIUS * r:
            return ""
        return f" [{r:.2g}]"

    marks = [seen(i) for i in order]
    text = ", ".join(f"{s['points'][i]} ± {_pm(big[i])}{m}" for i, m in zip(order, marks))
    if any(marks):
        where += ("; [ ]: the farthest sampled configuration, where the sound bound is over "
                  f"{LOOSE_RADIUS:g} times it")
    console.print(Text(f"solution {j}, least certain points: {text} ({where})"))


def _widest(s: dict[str, Any], console: Console) -> None:
    """For each region that may hold more (at most 8): its widest points, the most a point
    can move between configurations of the box (``spread``), largest first."""
    shown = 0
    for j, sol in enumerate(s["solutions"], 1):
        spread = sol.get("spread")
        if sol.get("proof") or not spread or shown >= MAX_COORDINATE_TABLES:
            continue
        shown += 1
        order = sorted(range(len(spread)), key=lambda i: -spread[i])[:6]
        frame = sol.get("spread_frame") or ["?", "?"]
        widest = ", ".join(f"{s['points'][i]} {spread[i]:.3g}" for i in order)
        console.print(Text(f"region {j}, widest points: {widest} (how far each can move in "
                           f"the box, {frame[0]} at the origin, {frame[1]} on +x)",
                           style="yellow"))


def _ambiguities(s: dict[str, Any], console: Console) -> None:
    """The flips of the measured graph, a line each (at most 8), and what they multiply to."""
    flips = s.get("ambiguities") or []
    if not flips:
        return
    console.print(Text(f"{plural(len(flips), 'flip')} in the measured graph (each twin meets "
                       f"every measured range: up to {2 ** min(len(flips), 62)} "
                       "configurations unless a path joins the twins or the ranges of the "
                       "other pairs part them):", style="yellow"))
    pinned = {x["flip"]: x for x in s.get("pins") or []}
    for j, f in enumerate(flips[:MAX_COORDINATE_TABLES]):
        pin = pinned.get(j)
        console.print(f"  {f['text']}" + ("" if pin is None else
                      f"; pinned: {pin['moving']} on {pin['rest']}'s side"
                      + ("" if pin["proven"] else " (not proven kept)")))
    if len(flips) > MAX_COORDINATE_TABLES:
        console.print(f"  ... {len(flips) - MAX_COORDINATE_TABLES} more in --json")
    if pinned:
        console.print(Text(f"the solutions keep every pin; each of them and its flip twins "
                           f"(the moving points reflected through the hinge) are "
                           f"{s.get('twins_per_solution', 1)} configurations "
                           "(--flip-limit: more than this many flip twins are not searched)",
                           style="yellow"))


def _batch_count(row: dict[str, Any]) -> str:
    """A batch row's count: ``3``, or ``>=3`` where some solution is a region that may hold
    more (``solutions_proven`` below the count); ``1 x 512 twins`` with pinned flips."""
    n = row.get("solutions")
    if n is None:
        return ""
    parts = row.get("components")
    if parts and not n:  # solved by rigid components: each one's count
        return f"{len(parts)} parts: " + "+".join(map(str, parts))
    proven = row.get("solutions_proven")
    text = f">={n}" if proven is not None and proven < n else str(n)
    twins = row.get("twins_per_solution") or 1
    return text if twins == 1 else f"{text} x {twins} twins"


def render_batch(rows: list[dict[str, Any]], console: Console, *, title: str) -> None:
    """The table of a batch solve: one row per file, named by the file's stem (its
    ``problem``, as in ``summary.json``)."""
    t = Table(title=title, header_style="bold")
    for col in ("problem", "status", "solutions", "boxes", "seconds", "result"):
        t.add_column(col, justify="right" if col in ("solutions", "boxes", "seconds") else "left")
    for row in rows:
        style = STATUS_STYLE.get(row["status"], "")
        t.add_row(row["problem"], f"[{style}]{row['status']}[/]",
                  _batch_count(row),
                  "" if row["boxes"] is None else str(row["boxes"]),
                  "" if row["seconds"] is None else f"{row['seconds']:.3f}",
                  row["result"] or row["error"] or "")
    console.print(t)


class SearchProgress:
    """A live display of a search on ``console`` (a no-op unless ``enabled``); called as the
    search's ``progress(done, pending, solution_boxes)``."""

    def __init__(self, console: Console, *, enabled: bool = True):
        self._p = None
        if enabled:
            from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

            self._p = Progress(SpinnerColumn(), TextColumn("{task.description}"),
                               TimeElapsedColumn(), console=console, transient=True)
        self._task: TaskID | None = None
        self._last = 0.0

    def __enter__(self) -> SearchProgress:
        if self._p is not None:
            self._p.__enter__()
            self._task = self._p.add_task("searching")
        return self

    def __call__(self, done: int, pending: int, solutions: int) -> None:
        now = time.monotonic()
        if self._p is not None and now - self._last >= 0.1:
            self._last = now
            self._p.update(cast("TaskID", self._task), description=(  # set by __enter__
                f"boxes done {done}, pending {pending}, solution boxes {solutions}"))

    def __exit__(self, *exc) -> None:
        if self._p is not None:
            self._p.__exit__(*exc)
