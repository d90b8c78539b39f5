"""Pictures of a result: every solution side by side, in the common frame (locsolve/certify/gauge.py).

:func:`figure` draws a :class:`~locsolve.result.Result` (made by a solve or read back
from its file) as a matplotlib figure, one panel per solution in a grid, titled with its
number, certified state, residual and box count; :func:`write` saves it atomically (PNG, SVG or
PDF by the file's suffix).  What a panel shows:

* the points with their labels, the measured pairs as edges, anchors as squares, the truth (when
  the problem has one) as faint crosses moved onto the solution by the best rigid motion;
* each orientation sign on its face: 2-D a dashed segment, 3-D a shaded triangle, 1-D a tick,
  with ``=`` (same side) or ``≠`` (opposite sides) at its centre;
* interval data: a seeded cloud of other configurations inside the solution box (the
  solution fitted to measured squared distances drawn in their ranges, kept only when every
  pair lands in the box and the problem's ranges, moved onto the solution by the best rigid
  motion), so loose points show as spread dots and pinned ones do not;
* 2-D in equal axes, 3-D in 3-D axes seen from above the xy-plane (which holds the first three
  points: the base of a manipulator), 1-D on a line with the edges as arcs.

An incomplete result shows what was found and says so in the title; an infeasible one is a
figure that says infeasible and why.  matplotlib (the ``plot`` extra) is imported only here and
only when drawing; its Agg canvas is used directly, so no global backend is changed.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from locsolve.errors import LocsolveError, OptionError, OutputError
from locsolve.io.atomic import atomic_path
from locsolve.result import Status

#: the figure formats, by file suffix: those matplotlib writes with no package beyond itself
FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}
#: configurations tried per solution for the cloud of interval data (seeded), and the seed
CLOUD_TRIALS = 48
CLOUD_SEED = 0
#: panels per row
COLUMNS = 4
#: inches per panel
PANEL = (3.6, 3.4)
#: above this many points a panel grows (to 2.5 times at 150) and only anchors are labelled
MANY_POINTS = 40


def figure_format(path: str | os.PathLike, option: str) -> str:
    """The format a figure file's suffix names (``.png``, ``.svg``, ``.pdf``, any case);
    another suffix, or none, raises :class:`OutputError` (``PATH: OPTION: ...``)."""
    suffix = os.path.splitext(os.fspath(path))[1]
    try:
        return FORMATS[suffix.lower()]
    except KeyError:
        what = f"suffix {suffix!r}" if suffix else "no suffix"
        raise OutputError(f"{what}: name the figure file .png, .svg or .pdf (its format)",
                          path=os.fspath(path), field=option) from None


def require_matplotlib(option: str | None = None,
                       error: type[OptionError] = OptionError) -> None:
    """Raise ``error`` (one line, ``OPTION: needs matplotlib ...``; without ``option`` a
    :class:`LocsolveError` ``locsolve plot: needs matplotlib ...``) when matplotlib cannot
    be imported."""
    try:
        import matplotlib  # noqa: F401
        from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    except ImportError as err:
        what = f"needs matplotlib ({err}); install the plot extra: pip install -e '.[plot]'"
        if option is None:
            raise LocsolveError(what, path="locsolve plot") from None
        raise error(what, option=option) from None


def parse_solutions(text: str | None, count: int, option: str = "--solutions") -> list[int]:
    """``"1,3"`` -> ``[0, 2]`` (0-based indices into the result's solutions, in the order
    given, duplicates dropped); None: every solution."""
    if text is None:
        return list(range(count))
    out: list[int] = []
    for item in str(text).split(","):
        item = item.strip()
        if not item.isdigit():
            raise OptionError(f"not a solution number: {item!r} (give numbers such as 1,3)",
                              option=option)
        k = int(item)
        if not 1 <= k <= count:
            holds = f"the result holds {count} solution{'s' if count != 1 else ''}"
            raise OptionError(f"no solution {k}: {holds}", option=option)
        if k - 1 not in out:
            out.append(k - 1)
    return out


def write(result, path: str | os.PathLike, *, solutions: Sequence[int] | None = None,
          option: str = "-o", title: str | None = None) -> int:
    """Draw ``result`` (:func:`figure`) and write it atomically to ``path`` (format by its
    suffix); returns the number of panels.  Errors are one line (:class:`OutputError`,
    :class:`OptionError`), raised before anything is drawn where possible."""
    fmt = figure_format(path, option)
    require_matplotlib(None if option == "-o" else option)
    fig = figure(result, solutions=solutions, title=title)
    with atomic_path(path, option) as tmp:
        with open(tmp, "wb") as handle:
            fig.savefig(handle, format=fmt, dpi=100)
            handle.flush()
            os.fsync(handle.fileno())
    return len(panels(fig))


def panels(fig) -> list:
    """The axes of ``fig`` that show a solution (or the message of a result without one)."""
    return [ax for ax in fig.axes if getattr(ax, "_locsolve_panel", False)]


# ---- drawing ------------------------------------------------------------------------------

def _headline(result, shown: int) -> str:
    p, k = result.problem, len(result.solutions)
    if not k and _parts(result):  # solved by rigid components: the summary's count
        from locsolve.report import components_phrase, summary

        return f"{p.name}: {result.status}, {components_phrase(summary(result))}"
    regions = sum(not s.single for s in result.solutions)
    count = f"{k} solution{'s' if k != 1 else ''}"
    if regions:  # the count's claim, as the summary words it (report.count_phrase)
        count = (f"at least {count} ({k - regions} proven single, {regions} region"
                 f"{'s' if regions != 1 else ''} that may hold more)")
    head = f"{p.name}: {result.status}, {count}"
    if shown != k:
        head += f" ({shown} shown)"
    if result.status == Status.INCOMPLETE:
        pending = result.stats.boxes_pending
        head += (f"\nincomplete ({result.stop_reason or 'stopped'}; {pending} box"
                 f"{'es' if pending != 1 else ''} pending): more solutions may exist")
    if result.continuum:
        head += f"\nlooks continuous: {result.continuum}"
    return head


def figure(result, *, solutions: Sequence[int] | None = None, title: str | None = None):
    """A matplotlib :class:`~matplotlib.figure.Figure` of ``result``: one panel per solution
    (``solutions``: 0-based indices, default all), or one panel saying why there is none."""
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    p = result.problem
    chosen = list(range(len(result.solutions))) if solutions is None else list(solutions)
    q = p.dimension
    count = max(len(chosen), 1)
    cols = 3 if count in (5, 6, 9) else min(COLUMNS, count)
    rows = math.ceil(count / cols)
    grow = 1.0 if p.n <= MANY_POINTS else min(1.0 + (p.n - MANY_POINTS) / 73.0, 2.5)
    width = max(PANEL[0] * grow * cols, 5.0)
    headline = _wrap(_headline(result, len(chosen)), int(width * 11))
    head = 0.35 + 0.2 * headline.count("\n") + (0.2 if title else 0)
    fig = Figure(figsize=(width, PANEL[1] * grow * rows + head), dpi=100)
    FigureCanvasAgg(fig)
    fig.suptitle(headline if title is None else f"{title}\n{headline}", fontsize=11)
    parts = _parts(result) if not result.solutions else []
    if parts:  # solved by rigid components: a panel per solved one, in its own frame
        return _component_figure(result, parts, title, headline)
    if not chosen:
        ax = fig.add_subplot(1, 1, 1)
        cast(Any, ax)._locsolve_panel = True  # our tag on matplotlib's Axes (panels())
        ax.set_axis_off()
        if result.status == Status.INFEASIBLE:
            why = result.infeasible_reason or "no configuration fits"
            text = f"infeasible: no configuration fits\n{why}"
        else:
            text = f"no solution found before the search stopped\n{result.stop_reason or ''}"
        shown = ax.text(0.5, 0.5, _wrap(text, 70), ha="center", va="center", fontsize=10,
                        transform=ax.transAxes, color="firebrick")
        _fit_width(fig, shown, text, 70)
        return fig
    if q == 3:
        import mpl_toolkits.mplot3d  # noqa: F401 - registers the 3d projection
    interval = bool((p.measured & (p.upper > p.lower)).any())
    for slot, j in enumerate(chosen):
        s = result.solutions[j]
        ax = fig.add_subplot(rows, cols, slot + 1, **({"projection": "3d"} if q == 3 else {}))
        cast(Any, ax)._locsolve_panel = True  # our tags on matplotlib's Axes (panels())
        cast(Any, ax)._locsolve_solution = j
        # the best estimate first (the summary's), with each point's radius as a disc
        X = np.asarray(s.coordinates if s.estimate is None else s.estimate, dtype=np.float64)
        cloud = _cloud(p, s, j) if interval else None
        _draw(ax, p, X, cloud)
        if s.estimate is not None and s.radius is not None and q == 2:
            _discs(ax, X, s.radius)
        kind = s.certified
        what = "best estimate ± radius" if s.estimate is not None else "coordinates"
        ax.set_title(f"solution {j + 1}: {'certified ' + kind if kind != 'no' else 'not certified'}"
                     f"\n{what}; residual {s.residual:.2g}, "
                     f"{s.boxes} box{'es' if s.boxes != 1 else ''}", fontsize=9)
    # fixed margins, not tight_layout: that draws the whole figure once more
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.06 / cols * 4 if q != 3 else 0.01, right=0.98, bottom=0.35 / height,
                        top=1 - (head + 0.45) / height, wspace=0.3 if q != 3 else 0.05,
                        hspace=0.55 * 3.4 / PANEL[1])
    return fig


def _discs(ax, X: np.ndarray, radius) -> None:
    """Each point's uncertainty (a sound outer bound on its distance from the estimate) as an
    unfilled circle around it (gid "radius"); unbounded ones are left out."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    r = np.asarray(radius, dtype=float)
    ok = np.isfinite(r)
    circles = PatchCollection([Circle(tuple(X[i]), r[i]) for i in np.flatnonzero(ok)],
                              facecolors="none", edgecolors=[f"C{i % 10}" for i in
                                                             np.flatnonzero(ok)],
                              linewidths=0.8, linestyles="--", alpha=0.7, zorder=2)
    circles.set_gid("radius")
    ax.add_collection(circles)


def _parts(result) -> list:
    """The solved rigid components with a solution, of a result solved by components."""
    return [c for c in (getattr(result, "components", None) or [])
            if c.solved and c.solutions][:COLUMNS * 2]


def _component_figure(result, parts, title, headline):
    """One panel per solved rigid component (its first solution, in its own frame)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from locsolve.bnp.components import subproblem

    p = result.problem
    q = p.dimension
    count = len(parts)
    cols = min(COLUMNS, count)
    rows = math.ceil(count / cols)
    width = max(PANEL[0] * cols, 5.0)
    head = 0.35 + 0.2 * headline.count("\n") + (0.2 if title else 0)
    fig = Figure(figsize=(width, PANEL[1] * rows + head), dpi=100)
    FigureCanvasAgg(fig)
    fig.suptitle(headline if title is None else f"{title}\n{headline}", fontsize=11)
    if q == 3:
        import mpl_toolkits.mplot3d  # noqa: F401 - registers the 3d projection
    for slot, c in enumerate(parts):
        sub = subproblem(p, list(c.points), slot)
        s = c.solutions[0]
        ax = fig.add_subplot(rows, cols, slot + 1, **({"projection": "3d"} if q == 3 else {}))
        cast(Any, ax)._locsolve_panel = True  # our tag on matplotlib's Axes (panels())
        X = np.asarray(s.coordinates if s.estimate is None else s.estimate, dtype=np.float64)
        _draw(ax, sub, X, None)
        if s.estimate is not None and s.radius is not None and q == 2:
            _discs(ax, X, s.radius)
        more = f" (1 of {len(c.solutions)})" if len(c.solutions) > 1 else ""
        ax.set_title(f"component {slot + 1}: {len(c.points)} points, {c.status}{more}",
                     fontsize=9)
    height = fig.get_figheight()
    fig.subplots_adjust(left=0.06 / cols * 4 if q != 3 else 0.01, right=0.98,
                        bottom=0.35 / height, top=1 - (head + 0.45) / height,
                        wspace=0.3 if q != 3 else 0.05, hspace=0.55 * 3.4 / PANEL[1])
    return fig


def _wrap(text: str, width: int) -> str:
    import textwrap

    return "\n".join(textwrap.fill(line, width) for line in text.splitlines())


def _fit_width(fig, shown, text: str, width: int, margin: float = 0.04) -> None:
    """Wrap ``shown`` (a text of ``fig``) at fewer characters until it lies inside the figure,
    ``margin`` of its width from each edge: a reason of symbols and labels is wider per
    character than a guess from the font size."""
    renderer = fig.canvas.get_renderer()
    left, right = margin * fig.bbox.width, (1 - margin) * fig.bbox.width
    while width > 20:
        box = shown.get_window_extent(renderer)
        if box.x0 >= left and box.x1 <= right:
            return
        width = int(width * 0.9)
        shown.set_text(_wrap(text, width))


def _fit_onto(Y: np.ndarray, X: np.ndarray) -> np.ndarray:
    """Y moved onto X by the rigid motion (a reflection allowed: distances and signs cannot
    tell) that fits best (Kabsch)."""
    from locsolve.embed import kabsch

    R, t = kabsch(Y, X)
    return Y @ R + t


def _cloud(problem, solution, index: int) -> np.ndarray | None:
    """(m, n, q) configurations inside ``solution``'s box and the problem's ranges, moved onto
    the solution; None when none fits.  Each is the solution's coordinates fitted (a few
    Gauss-Newton steps) to squared distances of the measured pairs drawn uniformly in their
    ranges, kept when every pair lands in the box.  Seeded by the solution's number, so a picture
    repeats."""
    from locsolve.embed import refine, squared_distances

    lo = np.maximum(solution.lower, problem.lower)
    hi = np.minimum(solution.upper, problem.upper)
    if (lo > hi).any():
        return None
    n, _q = problem.n, problem.dimension
    rng = np.random.default_rng([CLOUD_SEED, index])
    iu = np.triu_indices(n, 1)
    # targets for the measured pairs only, fitted from the solution itself: the fit stays on
    # the solution's branch (a target set far from it could land on a flipped one)
    weight = np.where(problem.measured, 1.0, 0.0) / max(float(hi.max()), np.finfo(float).tiny)
    X = np.asarray(solution.coordinates, dtype=np.float64)
    out = []
    d0 = squared_distances(X)[iu]
    for t in range(CLOUD_TRIALS):
        # every third draw over the whole ranges, the others nearer the solution (a draw
        # over the whole ranges often fits no configuration of a tightly reduced box)
        f = (1.0, 0.5, 0.25)[t % 3]
        s = np.zeros((n, n))
        s[iu] = rng.uniform(d0 + f * (lo[iu] - d0), d0 + f * (hi[iu] - d0))
        s = s + s.T
        Y = refine(X, s, weight, iterations=6)
        d = squared_distances(Y)
        if ((d >= lo) & (d <= hi)).all():
            out.append(_fit_onto(Y, X))
    return np.array(out) if out else None


def _draw(ax, p, X: np.ndarray, cloud: np.ndarray | None) -> None:
    """One panel: the measured pairs, the orientations, the cloud, the truth, the points
    (anchors marked) and their labels, in limits that hold them all."""
    q = p.dimension
    n = p.n
    pairs = p.measured_pairs()
    anchors = sorted(p.anchors)
    plain = [i for i in range(n) if i not in p.anchors]
    if q == 1:
        P = np.column_stack([X[:, 0], np.zeros(n)])
    elif q == 2:
        P = X
    else:
        P = X
    # edges first, points on top
    _edges(ax, X, P, pairs, q)
    _orientations(ax, p, X)
    if cloud is not None:
        _cloud_dots(ax, cloud, q, n)
    if p.truth is not None:
        _truth(ax, p, X)
    _points(ax, P, q, n, anchors)
    _labels(ax, p, P)
    _limits(ax, P, q, cloud)
    del plain


def _edges(ax, X: np.ndarray, P: np.ndarray, pairs, q: int) -> None:
    """The measured pairs: 1-D arcs above the line, 2-D segments (a light web when dense),
    3-D segments."""
    if q == 1:
        from matplotlib.collections import LineCollection

        arcs = []
        for a, b in pairs:
            t = np.linspace(0, np.pi, 24)
            c, r = (X[a, 0] + X[b, 0]) / 2, abs(X[a, 0] - X[b, 0]) / 2
            arcs.append(np.column_stack([c + r * np.cos(t), r * 0.5 * np.sin(t)]))
        ax.add_collection(LineCollection(arcs, colors="0.55", linewidths=1, zorder=1))
    elif q == 2:
        from matplotlib.collections import LineCollection

        many = len(pairs) > 4 * MANY_POINTS  # a dense graph: the edges as a light web
        ax.add_collection(LineCollection([P[[a, b]] for a, b in pairs], colors="0.55",
                                         linewidths=0.4 if many else 1,
                                         alpha=0.35 if many else 1.0, zorder=1))
    else:
        from mpl_toolkits.mplot3d.art3d import Line3DCollection

        ax.add_collection3d(Line3DCollection([P[[a, b]] for a, b in pairs], colors="0.55",
                                             linewidths=1))


def _cloud_dots(ax, cloud: np.ndarray, q: int, n: int) -> None:
    """The cloud of other configurations (:func:`_cloud`) as faint dots, each point's in its
    colour."""
    C = cloud.reshape(-1, q)
    cloud_colors = np.tile([f"C{i % 10}" for i in range(n)], len(cloud))
    if q == 1:
        ax.scatter(C[:, 0], np.zeros(len(C)), s=4, c=cloud_colors, alpha=0.25, zorder=2,
                   linewidths=0)
    elif q == 2:
        ax.scatter(C[:, 0], C[:, 1], s=4, c=cloud_colors, alpha=0.25, zorder=2, linewidths=0)
    else:
        ax.scatter(C[:, 0], C[:, 1], C[:, 2], s=3, c=cloud_colors, alpha=0.25, linewidths=0)


def _truth(ax, p, X: np.ndarray) -> None:
    """The truth's known points as faint crosses: as given where there are anchors, else
    moved onto the solution ``X`` by the best rigid motion."""
    q = p.dimension
    T = np.asarray(p.truth, dtype=np.float64)
    known = np.isfinite(T).all(axis=1)
    if known.sum() >= 1:
        if p.anchors:
            Tm = T[known]
        else:  # the truth's own frame is arbitrary: shown where it fits the solution best
            Tm = _fit_onto(T[known], X[known]) if known.sum() > 1 else (
                T[known] - T[known][0] + X[known][0])
        if q == 1:
            ax.scatter(Tm[:, 0], np.zeros(len(Tm)), marker="x", s=40, c="0.5", alpha=0.5,
                       zorder=2, label="truth")
        elif q == 2:
            ax.scatter(Tm[:, 0], Tm[:, 1], marker="x", s=40, c="0.5", alpha=0.5, zorder=2,
                       label="truth")
        else:
            ax.scatter(Tm[:, 0], Tm[:, 1], Tm[:, 2], marker="x", s=40, c="0.5", alpha=0.5,
                       label="truth")


def _points(ax, P: np.ndarray, q: int, n: int, anchors: list[int]) -> None:
    """The points, each in its colour, and the anchors marked."""
    colors = [f"C{i % 10}" for i in range(n)]
    # the points: one collection (gid "points") in point order, anchors as squares on top
    if q == 3:
        pts = ax.scatter(P[:, 0], P[:, 1], P[:, 2], s=30, c=colors, depthshade=False,
                         edgecolors="k", linewidths=0.5)
    else:
        pts = ax.scatter(P[:, 0], P[:, 1], s=30, c=colors, zorder=3, edgecolors="k",
                         linewidths=0.5)
    pts.set_gid("points")
    if anchors:
        A = P[anchors]
        if q == 3:
            mark = ax.scatter(A[:, 0], A[:, 1], A[:, 2], s=90, marker="s", facecolors="none",
                              edgecolors="k", linewidths=1.2, depthshade=False)
        else:
            mark = ax.scatter(A[:, 0], A[:, 1], s=90, marker="s", facecolors="none",
                              edgecolors="k", linewidths=1.2, zorder=4)
        mark.set_gid("anchors")


def _labels(ax, p, P: np.ndarray) -> None:
    """Each point's label beside it; above :data:`MANY_POINTS` points only the anchors'."""
    q = p.dimension
    n = p.n
    size = float(np.ptp(P, axis=0).max()) if n > 1 else 1.0
    size = size if size > 0 else 1.0
    for i, label in enumerate(p.labels):
        if n > MANY_POINTS and i not in p.anchors:
            continue  # many points: the anchors named, the rest by colour
        if q == 3:
            ax.text(P[i, 0], P[i, 1], P[i, 2] + 0.03 * size, label, fontsize=8)
        else:
            ax.annotate(label, P[i], xytext=(3, 3), textcoords="offset points", fontsize=8,
                        zorder=5)


def _orientations(ax, p, X: np.ndarray) -> None:
    q = p.dimension
    mark = {1: "≠", -1: "=", 0: "?"}
    for o in p.orientations:
        F = X[list(o.face)]
        centre = F.mean(axis=0)
        if q == 1:
            ax.plot([F[0, 0], F[0, 0]], [-0.15, 0.15], color="tab:purple", lw=1.5, zorder=2)
            ax.text(F[0, 0], -0.3, mark[o.sign], color="tab:purple", ha="center", fontsize=9)
        elif q == 2:
            ax.plot(F[:, 0], F[:, 1], color="tab:purple", lw=2.5, ls="--", alpha=0.6, zorder=2)
            ax.text(centre[0], centre[1], mark[o.sign], color="tab:purple", ha="center",
                    va="center", fontsize=10, zorder=5)
        else:
            from mpl_toolkits.mplot3d.art3d import Poly3DCollection

            ax.add_collection3d(Poly3DCollection([F], facecolors="tab:purple", alpha=0.12,
                                                 edgecolors="tab:purple", linewidths=0.5))
            ax.text(centre[0], centre[1], centre[2], mark[o.sign], color="tab:purple",
                    fontsize=9)


def _limits(ax, P: np.ndarray, q: int, cloud) -> None:
    pts = P if cloud is None or q == 1 else np.concatenate([P, cloud.reshape(-1, q)])
    if q == 1:
        lo, hi = float(pts[:, 0].min()), float(pts[:, 0].max())
        pad = 0.1 * max(hi - lo, 1e-9)
        ax.set_xlim(lo - pad, hi + pad)
        ax.set_ylim(-0.5, max(0.3 * (hi - lo), 0.5))
        ax.set_yticks([])
        ax.set_aspect("equal", adjustable="box")
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = max(float((hi - lo).max()), 1e-9)
    mid = (lo + hi) / 2
    if q == 2:
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlim(mid[0] - 0.6 * span, mid[0] + 0.6 * span)
        ax.set_ylim(mid[1] - 0.6 * span, mid[1] + 0.6 * span)
        ax.tick_params(labelsize=7)
        return
    for axis, m in zip("xyz", mid):
        getattr(ax, f"set_{axis}lim")(m - 0.55 * span, m + 0.55 * span)
    ax.set_box_aspect((1, 1, 1))
    # from above the xy-plane (the first three points: a manipulator's base), obliquely
    ax.view_init(elev=22, azim=-65)
    ax.tick_params(labelsize=6, pad=0)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_pane_color((1, 1, 1, 0))
        axis._axinfo["grid"]["color"] = (0.85, 0.85, 0.85, 1)
