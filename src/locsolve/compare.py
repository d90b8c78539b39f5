"""``locsolve compare``: the methods of :mod:`locsolve.methods` on one footing.

:func:`compare` returns one row per (problem, noise level, trial, method) with the metrics
of :mod:`locsolve.evaluate` and the time of the method call alone:

* without ``trials``, each method runs once on the measured values of each problem (range
  midpoints; rmse is None for a problem without truth);
* with ``trials``, each problem is a scenario (its truth, which pairs are measured, its
  signs, which pairs have directions or bearings) and each trial draws new measurements with
  :func:`locsolve.generate.draw` (the measurement half of ``generate.redraw``): Gaussian noise
  of standard deviation ``noise_distance`` on each distance (range ``value +- 3 sigma``) and
  ``noise_angle`` (radians) on each direction and bearing.  A list of levels makes a sweep
  over their cartesian product.  The draw of trial t uses
  ``numpy.random.default_rng([seed, t])`` at every level and for every problem (common random
  numbers: the levels differ only in the noise scale), and every method call gets its own
  ``default_rng([seed, t, 1])``, so a row does not depend on which other methods were run.
  The baselines that take raw distances (``distances=``) get the noisy values themselves,
  as in the protocol of Baechler et al. (2018); bnp works on the ranges.

Row ``status``: the estimate's ``ok``, ``not_applicable`` or ``failed``; for bnp also
``incomplete`` (budget reached) or ``infeasible`` (no configuration satisfies the ranges).
Row ``certified`` (bnp; None for the baselines): how many of its solutions are ``unique``,
``feasible`` and ``no`` (:mod:`locsolve.certify.certificate`), e.g. ``{"unique": 6, "feasible": 0,
"no": 0}``.

:func:`aggregate` groups rows by (problem, noise level, method) with the mean and standard
deviation over trials; :func:`plot` draws the figure of ``--plot``.
"""

from __future__ import annotations

import inspect
import math
import os
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from locsolve import generate
from locsolve.errors import CompareError, LocsolveError
from locsolve.evaluate import evaluate
from locsolve.io import as_problems
from locsolve.io.atomic import atomic_path
from locsolve.methods import METHODS, run
from locsolve.methods.base import NOT_APPLICABLE, OK
from locsolve.problem import Problem
from locsolve.result import Status

#: the metrics of a row, in table order
METRICS = ("rmse", "in_range", "orientation_ok", "solutions", "seconds")
#: row keys, in JSON order
FIELDS = ("problem", "method", "trial", "noise_distance", "noise_angle", *METRICS, "status", "reason")

#: noise levels of ``--trials`` when none is given: the lowest cell of Baechler et al. (2018)
#: (sigma_d, sigma_alpha)
DEFAULT_NOISE_DISTANCE = (0.01,)
DEFAULT_NOISE_ANGLE = (0.108,)


def parse_methods(text: str | Iterable[str] | None) -> list[str]:
    """``"mds,cdm,bnp"`` -> ``["mds", "cdm", "bnp"]`` (duplicates dropped); None: every method."""
    if text is None:
        return list(METHODS)
    items = text.split(",") if isinstance(text, str) else list(text)
    names: list[str] = []
    for item in items:
        name = item.strip()
        if not name:
            raise CompareError("empty method name in the list", option="methods")
        if name not in METHODS:
            raise CompareError(f"unknown method {name!r}; choose from {', '.join(METHODS)}", option="methods")
        if name not in names:
            names.append(name)
    return names


def parse_levels(text: str | Sequence[float] | None, option: str) -> tuple[float, ...] | None:
    """``"0.01,0.06"`` -> ``(0.01, 0.06)``: finite standard deviations >= 0, duplicates dropped."""
    if text is None:
        return None
    items = text.split(",") if isinstance(text, str) else list(text)
    levels: list[float] = []
    for item in items:
        try:
            value = float(item.strip()) if isinstance(item, str) else float(item)
        except ValueError:
            raise CompareError(f"not a number: {str(item).strip()!r}", option=option) from None
        if not math.isfinite(value) or value < 0:
            raise CompareError(f"a standard deviation must be finite and >= 0, not {item!r}", option=option)
        if value not in levels:
            levels.append(value)
    if not levels:
        raise CompareError("no level given", option=option)
    return tuple(levels)


def label(problem: Problem) -> str:
    """How a problem is named in rows: its file path as given, else its name."""
    return problem.path or problem.name


def check_scenarios(problems: Sequence[Problem | str]) -> None:
    """Trials redraw measurements around the truth: every point needs one."""
    for problem in as_problems(problems):
        truth = problem.truth
        if truth is None or not np.isfinite(np.asarray(truth, dtype=np.float64)).all():
            what = "no truth" if truth is None else "truth for only some points"
            raise LocsolveError(
                f"trials draw new measurements around the truth, and this problem has {what}",
                path=label(problem), field="truth")


def _takes_distances(name: str) -> bool:
    return "distances" in inspect.signature(METHODS[name].estimate).parameters


def _clean(value: Any) -> Any:
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


def _row(problem: Problem, method: str, estimate, **where: Any) -> dict[str, Any]:
    metrics = evaluate(problem, estimate)
    status = metrics["status"]
    detail = estimate.info.get("status")
    if status == OK and detail in (Status.INCOMPLETE, Status.INFEASIBLE):
        status = detail
    row = {
        "problem": where["name"],
        "method": method,
        "trial": where.get("trial"),
        "noise_distance": where.get("noise_distance"),
        "noise_angle": where.get("noise_angle"),
        "rmse": metrics["rmse"],
        "in_range": metrics["in_range"],
        "orientation_ok": metrics["orientation_ok"],
        "solutions": metrics["solutions"],
        "seconds": estimate.info.get("seconds"),
        "status": status,
        "reason": estimate.reason,
    }
    row = {k: _clean(v) for k, v in row.items()}
    certified = estimate.info.get("certified")
    row["certified"] = None if certified is None else {k: int(v) for k, v in certified.items()}
    return row


def compare(
    problems: Sequence[Problem | str] | Problem | str,
    methods: Sequence[str],
    *,
    trials: int | None = None,
    noise_distance: Sequence[float] | None = None,
    noise_angle: Sequence[float] | None = None,
    seed: int = 0,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Rows of metrics (see the module docstring); ``options[method]`` goes to that method.

    ``problems``: problems or paths of problem files (loaded first; a single one may be given
    as is).  ``methods``: names, or one comma-separated string as for ``--methods``.

    ``progress(done, total)`` is called after each problem (without trials) or each trial.
    Raises :class:`CompareError` for an unknown method, noise levels without trials, or
    trials on a problem without truth, before any method runs.
    """
    problems = as_problems(problems)
    methods = parse_methods(methods)
    unknown = set(options or {}) - set(METHODS)
    if unknown:
        raise CompareError(f"options for unknown method(s) {', '.join(sorted(unknown))}", option="methods")
    options = {name: dict((options or {}).get(name, {})) for name in methods}
    rows: list[dict[str, Any]] = []
    if trials is None:
        if noise_distance is not None or noise_angle is not None:
            raise CompareError("noise levels need a number of trials (without them the files' "
                               "measurements are used)",
                               option="noise_distance" if noise_distance is not None else "noise_angle")
        for done, problem in enumerate(problems, 1):
            for name in methods:
                estimate = run(name, problem, rng=np.random.default_rng([seed]), **options[name])
                rows.append(_row(problem, name, estimate, name=label(problem)))
            if progress is not None:
                progress(done, len(problems))
        return rows

    if trials < 1:
        raise CompareError(f"the number of trials must be at least 1, not {trials}", option="trials")
    check_scenarios(problems)
    sigmas_d = tuple(noise_distance) if noise_distance is not None else DEFAULT_NOISE_DISTANCE
    sigmas_a = tuple(noise_angle) if noise_angle is not None else DEFAULT_NOISE_ANGLE
    raw = {name: _takes_distances(name) for name in methods}
    total = len(problems) * len(sigmas_d) * len(sigmas_a) * trials
    done = 0
    for problem in problems:
        for sd in sigmas_d:
            for sa in sigmas_a:
                for trial in range(trials):
                    drawn = generate.draw(problem, noise_distance=sd, noise_angle=sa,
                                          rng=np.random.default_rng([seed, trial]))
                    for name in methods:
                        kwargs = dict(options[name])
                        if raw[name]:
                            kwargs.setdefault("distances", drawn.distances)
                        estimate = run(name, drawn.problem, rng=np.random.default_rng([seed, trial, 1]),
                                       **kwargs)
                        rows.append(_row(drawn.problem, name, estimate, name=label(problem),
                                         trial=trial, noise_distance=sd, noise_angle=sa))
                    done += 1
                    if progress is not None:
                        progress(done, total)
    return rows


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    a = np.asarray(values, dtype=np.float64)
    return float(a.mean()), (float(a.std(ddof=1)) if len(a) > 1 else None)


def aggregate(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One entry per (problem, noise_distance, noise_angle, method), in first-seen order.

    Each metric has ``{"mean", "std", "count"}`` over the rows where it is defined and the
    method was applicable (std is the sample standard deviation, None for fewer than two
    values); ``statuses`` counts the
    rows' statuses; ``reasons`` lists the distinct reasons given; ``certified`` sums the rows'
    certificate counts (None where no row has them).
    """
    groups: dict[tuple, list[Mapping[str, Any]]] = {}
    for row in rows:
        key = (row["problem"], row.get("noise_distance"), row.get("noise_angle"), row["method"])
        groups.setdefault(key, []).append(row)
    out = []
    for (problem, sd, sa, method), members in groups.items():
        entry: dict[str, Any] = {
            "problem": problem,
            "noise_distance": sd,
            "noise_angle": sa,
            "method": method,
            "rows": len(members),
            "statuses": dict(Counter(m["status"] for m in members)),
            "reasons": list(dict.fromkeys(m["reason"] for m in members if m.get("reason"))),
            # bnp: solutions of each certificate kind, summed over the rows
            "certified": (None if all(m.get("certified") is None for m in members) else
                          dict(sum((Counter(m.get("certified") or {}) for m in members),
                                   Counter()))),
        }
        ran = [m for m in members if m["status"] != NOT_APPLICABLE]
        for metric in METRICS:
            values = [m[metric] for m in ran if m.get(metric) is not None]
            mean, std = _stats(values)
            entry[metric] = {"mean": mean, "std": std, "count": len(values)}
        out.append(entry)
    return out


# ---- the figure -----------------------------------------------------------------------

#: the figure formats of ``--plot``, by file suffix (those of :mod:`locsolve.plot`)
PLOT_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}
#: the spread drawn around a mean: these percentiles of the trials' RMSEs (about one
#: standard deviation each side for a normal law, and never below zero: a log axis holds them)
SPREAD = (16, 84)


def plot_format(path: str | os.PathLike) -> str:
    """The format a figure file's suffix names (``.png``, ``.svg``, ``.pdf``, any case);
    another suffix, or none, raises :class:`OutputError` (``PATH: --plot: ...``)."""
    from locsolve.plot import figure_format

    return figure_format(path, "--plot")


def require_matplotlib() -> None:
    """Raise :class:`CompareError` (one line) when matplotlib cannot be imported."""
    from locsolve.plot import require_matplotlib as require

    require("--plot", CompareError)


def _rmse_stats(rows: Sequence[Mapping[str, Any]], method: str, **where: Any):
    """(mean, low, high, count) of the RMSEs of ``method``'s rows matching ``where``: low and
    high the :data:`SPREAD` percentiles (NaN without any RMSE)."""
    values = [r["rmse"] for r in rows if r["method"] == method and r["rmse"] is not None
              and all(r.get(k) == v for k, v in where.items())]
    if not values:
        return math.nan, math.nan, math.nan, 0
    a = np.asarray(values, dtype=np.float64)
    low, high = np.percentile(a, SPREAD)
    return float(a.mean()), float(low), float(high), len(a)


def _levels(rows, key: str) -> list[float]:
    return sorted({r[key] for r in rows if r.get(key) is not None})


def _trials(rows) -> int | None:
    trials = {r["trial"] for r in rows if r.get("trial") is not None}
    return len(trials) if trials else None


def plot(rows: Sequence[Mapping[str, Any]], path: str, *, title: str | None = None) -> str:
    """Write a figure (atomically) of the RMSE of each method and return its kind; one panel
    per file compared (files may differ in units: their RMSEs are never averaged together).
    The format is the one ``path``'s suffix names (:func:`plot_format`: PNG, SVG or PDF);
    another suffix raises :class:`OutputError` before anything is drawn.

    ``"bars"``: one bar per method (the mean over trials), its error bar from the 16th to the
    84th percentile of the trials (never below zero), when there is one noise level (or no
    trials); ``"lines"``: mean RMSE against distance noise, one line per method (and angle
    level, unless the method's curve is the same at every angle level) with the same
    percentiles as a band, when several distance levels were run, like Fig. 2 of Baechler et
    al. (2018) (against angle noise when only the angle varies).  A log axis when the values
    span more than a factor 20.  The title names the file(s), the noise levels held fixed and
    the number of trials; methods without any RMSE (no truth, not applicable) are named in
    their panel's title.  Uses matplotlib's Agg canvas directly, so no global backend is
    changed.
    """
    fmt = plot_format(path)
    require_matplotlib()
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    files = list(dict.fromkeys(r["problem"] for r in rows)) or ["(no rows)"]
    sigmas_d, sigmas_a = _levels(rows, "noise_distance"), _levels(rows, "noise_angle")
    kind = "lines" if len(sigmas_d) > 1 or len(sigmas_a) > 1 else "bars"
    cols = min(len(files), 3)
    nrows = math.ceil(len(files) / cols)
    figure = Figure(figsize=(6.4 if cols == 1 else 4.6 * cols, 4.4 * nrows + 0.3), dpi=100)
    FigureCanvasAgg(figure)
    for k, name in enumerate(files):
        axes = figure.add_subplot(nrows, cols, k + 1)
        mine = [r for r in rows if r["problem"] == name]
        _panel(axes, mine, kind, sigmas_d, sigmas_a)
        missing = [m for m in dict.fromkeys(r["method"] for r in mine)
                   if _rmse_stats(mine, m)[3] == 0]
        label = os.path.basename(name) if len(files) > 1 else name
        axes.set_title(label + (f"\nno RMSE: {', '.join(missing)}" if missing else ""),
                       fontsize=9)
    parts = [title] if title else []
    parts.append(", ".join(files) if len(files) <= 3 else f"{len(files)} files")
    fixed = []
    if kind == "bars" or len(sigmas_d) == 1:
        fixed += [f"σ_d = {sigmas_d[0]:g}"] if len(sigmas_d) == 1 else []
    if kind == "bars" or len(sigmas_a) == 1:
        fixed += [f"σ_α = {sigmas_a[0]:g}"] if len(sigmas_a) == 1 else []
    trials = _trials(rows)
    fixed.append(f"{trials} trial{'s' if trials != 1 else ''}" if trials else "the files' "
                 "measurements (no trials)")
    if trials and trials > 1:
        fixed.append(f"{'bars' if kind == 'bars' else 'bands'}: {SPREAD[0]}th-{SPREAD[1]}th "
                     "percentile of the trials")
    parts.append(", ".join(fixed))
    figure.suptitle("\n".join(parts), fontsize=10)
    figure.tight_layout()
    with atomic_path(path, "--plot") as tmp:
        with open(tmp, "wb") as handle:
            figure.savefig(handle, format=fmt)
            handle.flush()
            os.fsync(handle.fileno())
    return kind


def _log_if_wide(axes, values) -> None:
    positive = [v for v in values if np.isfinite(v) and v > 0]
    if positive and max(positive) / min(positive) > 20:
        axes.set_yscale("log")


def _panel(axes, rows, kind: str, sigmas_d, sigmas_a) -> None:
    methods = list(dict.fromkeys(r["method"] for r in rows))
    shown = [m for m in methods if _rmse_stats(rows, m)[3] > 0]
    if kind == "lines":
        along, x, other, others = (
            ("noise_distance", sigmas_d, "noise_angle", sigmas_a) if len(sigmas_d) > 1
            else ("noise_angle", sigmas_a, "noise_distance", sigmas_d))
        others = others or [None]
        symbol = {"noise_distance": "σ_d", "noise_angle": "σ_α"}
        styles = ["-", "--", ":", "-."]
        values = []
        for m_index, method in enumerate(shown):
            curves = [[_rmse_stats(rows, method,
                                   **{along: v, **({other: level} if level is not None else {})})
                       for v in x] for level in others]
            curve_means = [[c[0] for c in curve] for curve in curves]
            if all(np.allclose(c, curve_means[0], rtol=1e-12, atol=0, equal_nan=True) for c in curve_means):
                # the method ignores the other noise (e.g. mds and bnp the angle noise): one line
                curves, levels = curves[:1], [None]
            else:
                levels = list(others)
            for o_index, (curve, level) in enumerate(zip(curves, levels)):
                name = method if level is None else f"{method}, {symbol[other]} = {level:g}"
                mean, low, high = (np.array([c[i] for c in curve]) for i in range(3))
                axes.plot(x, mean, marker="o", linestyle=styles[o_index % len(styles)],
                          color=f"C{m_index}", label=name)
                axes.fill_between(x, low, high, color=f"C{m_index}", alpha=0.15, linewidth=0)
                values += list(mean) + list(low) + list(high)
        axes.set_xlabel(f"{symbol[along]} ({'distance units' if along == 'noise_distance' else 'rad'})")
        axes.set_ylabel("mean RMSE")
        _log_if_wide(axes, values)
        axes.grid(True, alpha=0.3)
        if shown:
            axes.legend(fontsize=8)
        return
    stats = [_rmse_stats(rows, m) for m in shown]
    means = np.array([s[0] for s in stats])
    # asymmetric bars from the percentiles: a spread that never reaches below zero
    below = np.maximum(means - np.array([s[1] for s in stats]), 0.0)
    above = np.maximum(np.array([s[2] for s in stats]) - means, 0.0)
    axes.bar(range(len(shown)), means, yerr=[below, above],
             color=[f"C{i}" for i in range(len(shown))], capsize=4)
    axes.set_xticks(range(len(shown)), shown)
    axes.set_ylabel("mean RMSE")
    _log_if_wide(axes, list(means - below) + list(means + above))
    axes.grid(True, axis="y", alpha=0.3)
