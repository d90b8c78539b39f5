"""Measurement tables (CSV or TSV) -> a :class:`~locsolve.problem.Problem` (``locsolve convert``).

A measurements table has a header row naming its columns: ``a, b, distance`` with an optional
``sigma``, or ``a, b, lower, upper`` (distances, not squared; any order, names case-blind).
Lines whose first non-blank character is ``#`` and blank lines are skipped.  The delimiter is
a tab when the header line holds one, else a comma; cells are read by the :mod:`csv` module
(quotes allowed).  A ``distance`` without ``sigma`` is exact; with ``sigma`` it is the range
``distance +- K sigma`` (``K`` = ``--sigma``, default :data:`DEFAULT_K`), clipped at 0.  A pair
given twice (either order) keeps the intersection of its ranges; disjoint ranges are refused,
naming both lines.  An anchors table has columns ``name`` and ``x, y[, z]`` (as many as the
dimension; ``x1 ... xD`` above three).

A 2-D measurements table may also have a ``bearing`` column (:data:`BEARING_COLUMNS`): the
angle of arrival of ``b`` measured in the frame of ``a`` (a :class:`~locsolve.problem.Bearing`
of the pair ``(a, b)``; an empty cell: none), radians unless the row's ``unit`` cell (``rad``
or ``deg``) or ``--bearing-unit`` says ``deg``, with its standard deviation in the optional
``bearing_sigma`` column (same unit).  The same ordered pair with a bearing twice is refused.

Every malformed line raises one :class:`~locsolve.errors.TableError` subclass whose text is
``FILE:LINE:COL: column: what is wrong`` (1-based line and column of the offending cell).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from locsolve import errors
from locsolve.io.sections import UNITS
from locsolve.problem import Bearing, Problem

#: ``--sigma`` when the table has a sigma column and no K is given: three standard deviations,
#: as ``locsolve generate`` draws its ranges
DEFAULT_K = 3.0
MEASUREMENT_FORMS = ({"a", "b", "distance"}, {"a", "b", "distance", "sigma"},
                     {"a", "b", "lower", "upper"})
#: optional columns beside any measurement form (2-D only): a row's bearing, its standard
#: deviation and their unit
BEARING_COLUMNS = ("bearing", "bearing_sigma", "unit")


@dataclass
class _Cell:
    text: str
    line: int
    column: int


def _columns(raw: str, delimiter: str) -> list[int]:
    """1-based start column of each cell of one physical line (quotes respected)."""
    starts, i, n = [1], 0, len(raw)
    while i < n:
        if raw[i] == '"' and (i == 0 or raw[i - 1] == delimiter):
            i += 1
            while i < n:
                if raw[i] == '"':
                    if i + 1 < n and raw[i + 1] == '"':
                        i += 2
                        continue
                    break
                i += 1
        elif raw[i] == delimiter:
            starts.append(i + 2)
        i += 1
    return starts


def _read_text(path: str) -> str:
    p = Path(path)

    def fail(cls, what):
        return cls(what, path=path, line=1, column=1, field="file")

    if not p.exists():
        raise fail(errors.MissingFileError, "no such file")
    if not p.is_file():
        raise fail(errors.NotAFileError, "not a regular file")
    try:
        data = p.read_bytes()
    except OSError as err:
        raise fail(errors.UnreadableFileError, f"cannot read: {err.strerror or err}") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise fail(errors.BinaryFileError, f"not UTF-8 text (byte {err.start + 1})") from None
    if "\0" in text:
        raise fail(errors.BinaryFileError, "binary file (NUL byte)")
    return text


def read_rows(path: str) -> tuple[dict[str, _Cell], list[dict[str, _Cell]], int]:
    """The header (column name -> its cell) and the data rows (column name -> cell) of a
    table; also the header's line number."""
    text = _read_text(path)
    lines = text.splitlines()
    header_line = next((k for k, line in enumerate(lines, 1)
                        if line.strip() and not line.lstrip().startswith("#")), None)
    if header_line is None:
        raise errors.EmptyFileError("no header row (the table is empty)", path=path, line=1,
                                    column=1, field="file")
    raw = lines[header_line - 1]
    delimiter = "\t" if "\t" in raw else ","

    def cells(k: int, line: str) -> list[_Cell]:
        parsed = next(csv.reader([line], delimiter=delimiter, strict=True), [])
        starts = _columns(line, delimiter)
        return [_Cell(c.strip(), k, starts[j] if j < len(starts) else 1)
                for j, c in enumerate(parsed)]

    try:
        head = cells(header_line, raw)
    except csv.Error as err:
        raise errors.TableRowError(f"not a table row: {err}", path=path, line=header_line,
                                   column=1, field="header") from None
    header: dict[str, _Cell] = {}
    for c in head:
        name = c.text.lower()
        if not name:
            raise errors.TableHeaderError("empty column name", path=path, line=c.line,
                                          column=c.column, field="header")
        if name in header:
            raise errors.TableHeaderError(f"column {c.text!r} twice", path=path, line=c.line,
                                          column=c.column, field="header")
        header[name] = c
    names = list(header)
    rows = []
    for k in range(header_line + 1, len(lines) + 1):
        line = lines[k - 1]
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            row = cells(k, line)
        except csv.Error as err:
            raise errors.TableRowError(f"not a table row: {err}", path=path, line=k, column=1,
                                       field="row") from None
        if len(row) != len(names):
            at = row[len(names)] if len(row) > len(names) else None
            col = at.column if at else len(line) + 1
            raise errors.TableRowError(
                f"{len(row)} cells, the header names {len(names)} ({', '.join(names)})",
                path=path, line=k, column=col, field="row")
        rows.append(dict(zip(names, row)))
    return header, rows, header_line


def _number(cell: _Cell, path: str, column: str, *, negative=True) -> float:
    def fail(cls, what):
        return cls(what, path=path, line=cell.line, column=cell.column, field=column)

    if not cell.text:
        raise fail(errors.WrongTypeError, "empty cell: a number is needed")
    try:
        value = float(cell.text)
    except ValueError:
        raise fail(errors.WrongTypeError, f"not a number: {cell.text!r}") from None
    if not math.isfinite(value):
        raise fail(errors.NonFiniteError, f"must be finite, got {cell.text}")
    if not negative and value < 0:
        raise fail(errors.NegativeDistanceError, f"must be >= 0, got {cell.text}")
    return value


def _unit(row: dict[str, _Cell], path: str, default: float) -> float:
    """Radians per unit of a row's bearing: its ``unit`` cell, else ``default``."""
    c = row.get("unit")
    if c is None or not c.text:
        return default
    word = c.text.lower()
    if word not in UNITS:
        raise errors.InvalidValueError(f"expected rad or deg, got {c.text!r}", path=path,
                                       line=c.line, column=c.column, field="unit")
    return UNITS[word]


def read_measurements(path: str, *, dimension: int, k: float | None = None,
                      bearing_unit: str | None = None):
    """Point labels (in order of first appearance), ``{(i, k): (lo, hi, line)}``: distance
    ranges, repeated pairs intersected (see the module docstring), ``{(i, k): sigma}`` for
    the pairs a sigma column gives (repeated pairs: the combined standard deviation) and
    ``{(i, k): (angle, sigma, line)}``: the bearings of a bearing column (radians; ``sigma``
    None where not given), ``i`` the point whose frame measured ``k``."""
    header, rows, header_line = read_rows(path)
    names = set(header)
    _check_columns(header, path, dimension=dimension, k=k, bearing_unit=bearing_unit)
    default_unit = UNITS[bearing_unit or "rad"]
    k = DEFAULT_K if k is None else k
    labels: list[str] = []
    index: dict[str, int] = {}
    ranges: dict[tuple[int, int], tuple[float, float, int]] = {}
    #: standard deviations given by a sigma column (repeated pairs: the combined one)
    sigmas: dict[tuple[int, int], float] = {}
    bearings: dict[tuple[int, int], tuple[float, float | None, int]] = {}
    for row in rows:
        ends = _ends(row, path, labels, index)
        lo, hi = _row_range(row, path, names, k, ends, sigmas)
        _add_range(row, path, names, labels, ends, lo, hi, ranges)
        if "bearing" in names:
            _bearing(row, path, (ends[0], ends[1]), labels, bearings, default_unit)
    if not ranges:
        raise errors.EmptyFileError("no measurements below the header", path=path,
                                    line=header_line, column=1, field="file")
    return labels, ranges, sigmas, bearings


def _check_columns(header: dict[str, _Cell], path: str, *, dimension: int, k: float | None,
                   bearing_unit: str | None) -> None:
    """Refuse a header that is no measurement form (:data:`MEASUREMENT_FORMS`, with the
    optional :data:`BEARING_COLUMNS`), a bearing column outside 2-D, and a ``--sigma`` or
    ``--bearing-unit`` the table has no column for."""
    names = set(header)
    if names - set(BEARING_COLUMNS) not in MEASUREMENT_FORMS:
        unknown = [header[c] for c in header if c not in {"a", "b", "distance", "sigma",
                                                         "lower", "upper", *BEARING_COLUMNS}]
        at = unknown[0] if unknown else next(iter(header.values()))
        what = (f"unknown column {at.text!r}; " if unknown else "")
        raise errors.TableHeaderError(
            what + "the columns are a, b, distance[, sigma] or a, b, lower, upper, and "
            "optionally bearing[, bearing_sigma, unit] (got "
            + ", ".join(c.text for c in header.values()) + ")",
            path=path, line=at.line, column=at.column, field="header")
    for col in ("bearing_sigma", "unit"):
        if col in names and "bearing" not in names:
            c = header[col]
            raise errors.TableHeaderError(f"column {c.text!r} goes with a bearing column",
                                          path=path, line=c.line, column=c.column,
                                          field="header")
    if "bearing" in names and dimension != 2:
        c = header["bearing"]
        raise errors.TableHeaderError(
            f"column {c.text!r}: bearings (angles of arrival) are defined in dimension 2, not "
            f"{dimension}", path=path, line=c.line, column=c.column, field="header")
    if "sigma" not in names and "bearing_sigma" not in names and k is not None:
        raise errors.OptionError("the table has no sigma column"
                                 + (" nor a bearing_sigma column" if "bearing" in names else ""),
                                 option="sigma")
    if "bearing" not in names and bearing_unit is not None:
        raise errors.OptionError("the table has no bearing column", option="bearing_unit")


def _ends(row: dict[str, _Cell], path: str, labels: list[str], index: dict[str, int]) -> list[int]:
    """The indices of a row's two points (``a``, ``b``), each new name added to ``labels``
    and ``index``; refused where a name is empty or the two are the same point."""
    ends = []
    for col in ("a", "b"):
        c = row[col]
        if not c.text:
            raise errors.WrongTypeError("empty cell: a point name is needed", path=path,
                                        line=c.line, column=c.column, field=col)
        if c.text not in index:
            index[c.text] = len(labels)
            labels.append(c.text)
        ends.append(index[c.text])
    if ends[0] == ends[1]:
        c = row["b"]
        raise errors.RepeatedPointError(f"pair {c.text}-{c.text}: the same point twice",
                                        path=path, line=c.line, column=c.column, field="b")
    return ends


def _row_range(row: dict[str, _Cell], path: str, names: set[str], k: float, ends: list[int],
               sigmas: dict[tuple[int, int], float]) -> tuple[float, float]:
    """A row's distance range ``(lo, hi)``: ``distance +- k sigma`` clipped at 0 (the sigma
    added to ``sigmas``), or ``lower, upper``; refused where it is empty or its square
    overflows."""
    if "distance" in names:
        d = _number(row["distance"], path, "distance", negative=False)
        s = _number(row["sigma"], path, "sigma", negative=False) if (
            "sigma" in names and row["sigma"].text) else 0.0
        lo, hi = max(0.0, d - k * s), d + k * s
        if "sigma" in names and row["sigma"].text:
            key = (min(ends), max(ends))
            old = sigmas.get(key)
            sigmas[key] = s if old is None or s == 0 or old == 0 else (
                min(s, old) if min(s, old) == 0 else (s ** -2 + old ** -2) ** -0.5)
    else:
        lo = _number(row["lower"], path, "lower", negative=False)
        hi = _number(row["upper"], path, "upper", negative=False)
        if lo > hi:
            c = row["upper"]
            raise errors.EmptyRangeError(f"empty range: lower {lo:g} is above upper {hi:g}",
                                         path=path, line=c.line, column=c.column,
                                         field="upper")
    if not math.isfinite(hi * hi):
        c = row["distance" if "distance" in names else "upper"]
        raise errors.NonFiniteError("the squared distance overflows", path=path,
                                    line=c.line, column=c.column, field="distance")
    return lo, hi


def _add_range(row: dict[str, _Cell], path: str, names: set[str], labels: list[str],
               ends: list[int], lo: float, hi: float,
               ranges: dict[tuple[int, int], tuple[float, float, int]]) -> None:
    """Add a row's range of its pair to ``ranges``: a pair given before keeps the
    intersection and its first line; refused where the two ranges do not meet."""
    key = (min(ends), max(ends))
    line = row["a"].line
    if key in ranges:
        plo, phi, pline = ranges[key]
        if max(lo, plo) > min(hi, phi):
            c = row["distance" if "distance" in names else "lower"]
            a, b = labels[key[0]], labels[key[1]]
            raise errors.DisjointRangesError(
                f"pair {a}-{b}: range [{lo:g}, {hi:g}] does not meet [{plo:g}, {phi:g}] "
                f"of line {pline}", path=path, line=c.line, column=c.column,
                field="distance" if "distance" in names else "lower")
        lo, hi, line = max(lo, plo), min(hi, phi), pline
    ranges[key] = (lo, hi, line)


def _bearing(row: dict[str, _Cell], path: str, pair: tuple[int, int], labels: list[str],
             bearings: dict[tuple[int, int], tuple[float, float | None, int]],
             default_unit: float) -> None:
    """Add a row's bearing (its ``bearing`` cell, unless empty) to ``bearings``."""
    scale = _unit(row, path, default_unit)
    c, s = row["bearing"], row.get("bearing_sigma")
    if not c.text:
        if s is not None and s.text:
            raise errors.InvalidValueError("a bearing_sigma needs a bearing in the same row",
                                           path=path, line=s.line, column=s.column,
                                           field="bearing_sigma")
        return
    angle = _number(c, path, "bearing") * scale
    sigma = (_number(s, path, "bearing_sigma", negative=False) * scale
             if s is not None and s.text else None)
    if pair in bearings:
        a, b = labels[pair[0]], labels[pair[1]]
        raise errors.DuplicatePairError(
            f"bearing {a}->{b} given twice (first on line {bearings[pair][2]})", path=path,
            line=c.line, column=c.column, field="bearing")
    bearings[pair] = (angle, sigma, c.line)


def axis_names(dimension: int) -> list[str]:
    return ["x", "y", "z"][:dimension] if dimension <= 3 else [f"x{i + 1}" for i in range(dimension)]


def read_anchors(path: str, dimension: int, index: dict[str, int]
                 ) -> tuple[dict[int, np.ndarray], dict[int, float], dict[int, int]]:
    """``{point index: coordinates}``, ``{point index: sigma}`` (an optional ``sigma``
    column: the standard deviation of the position) and ``{point index: line}`` from an
    anchors table (``name``, the axes and ``sigma``)."""
    header, rows, _ = read_rows(path)
    want = ["name"] + axis_names(dimension)
    if set(header) - {"sigma"} != set(want):
        extra = [header[c] for c in header if c not in want]
        at = extra[0] if extra else next(iter(header.values()))
        raise errors.TableHeaderError(
            f"the columns of a {dimension}-D anchors table are {', '.join(want)}[, sigma] (got "
            + ", ".join(c.text for c in header.values()) + ")",
            path=path, line=at.line, column=at.column, field="header")
    anchors: dict[int, np.ndarray] = {}
    sigma: dict[int, float] = {}
    lines: dict[int, int] = {}
    for row in rows:
        c = row["name"]
        if c.text not in index:
            raise errors.UnknownPointError(
                f"unknown point {c.text!r} (not in the measurements)", path=path,
                line=c.line, column=c.column, field="name")
        i = index[c.text]
        if i in anchors:
            raise errors.DuplicatePairError(f"anchor {c.text} given twice (first on line "
                                            f"{lines[i]})", path=path, line=c.line,
                                            column=c.column, field="name")
        anchors[i] = np.array([_number(row[a], path, a) for a in axis_names(dimension)])
        if "sigma" in header and row["sigma"].text:
            sigma[i] = _number(row["sigma"], path, "sigma", negative=False)
        lines[i] = c.line
    return anchors, sigma, lines


def table_problem(measurements: str | os.PathLike, *, dimension: int,
                  anchors: str | os.PathLike | None = None, sigma: float | None = None,
                  name: str | None = None, bearing_unit: str | None = None) -> Problem:
    """The problem of a measurements table (and an anchors table): every listed pair measured
    (squared bounds, as the loader squares a ``range:``), the others unknown with
    ``unknown_max`` the sum of the measured upper distances (the format's default), and the
    bearings of a bearing column (``bearing_unit``: ``rad`` or ``deg``, the unit of rows
    without a ``unit`` cell; default ``rad``)."""
    path = os.fspath(measurements)
    if sigma is not None and not (math.isfinite(sigma) and sigma > 0):
        raise errors.OptionError(f"must be a finite number > 0, got {sigma!r}", option="sigma")
    if bearing_unit is not None and bearing_unit not in UNITS:
        raise errors.OptionError(f"expected rad or deg, got {bearing_unit!r}",
                                 option="bearing_unit")
    labels, ranges, sigmas, bearings = read_measurements(path, dimension=dimension, k=sigma,
                                                         bearing_unit=bearing_unit)
    n = len(labels)
    unknown_max = float(sum(hi for _, hi, _ in ranges.values()))
    if not math.isfinite(unknown_max * unknown_max):
        raise errors.NonFiniteError("unknown_max (the sum of the upper distances) squared "
                                    "overflows", path=path, line=1, column=1, field="file")
    lower, upper = np.zeros((n, n)), np.full((n, n), unknown_max * unknown_max)
    np.fill_diagonal(upper, 0.0)
    measured = np.zeros((n, n), dtype=bool)
    for (i, k), (lo, hi, _) in ranges.items():
        lower[i, k] = lower[k, i] = lo * lo
        upper[i, k] = upper[k, i] = hi * hi
        measured[i, k] = measured[k, i] = True
    index = {label: i for i, label in enumerate(labels)}
    fixed, fixed_sigma, lines = (read_anchors(os.fspath(anchors), dimension, index)
                                 if anchors is not None else ({}, {}, {}))
    source = Path(path).name + (f" and {Path(anchors).name}" if anchors is not None else "")
    sd = None
    if sigmas:
        sd = np.full((n, n), np.nan)
        for (i, k), s in sigmas.items():
            sd[i, k] = sd[k, i] = s
    problem = Problem(labels=tuple(labels), dimension=dimension, lower=lower, upper=upper,
                      measured=measured, unknown_max=unknown_max, name=name or Path(path).stem,
                      description=f"converted from {source} by locsolve convert"
                      + (f" (ranges distance +- {sigma or DEFAULT_K:g} sigma)"
                         if sigma is not None else ""),
                      anchors=fixed, anchor_sigma=fixed_sigma, sigma=sd,
                      sigma_factor=sigma or DEFAULT_K,
                      bearings=tuple(Bearing(pair=pair, angle=angle, sigma=s)
                                     for pair, (angle, s, _) in bearings.items()))
    from locsolve.anchors import conflicts, fold

    bad = conflicts(problem)
    if bad:
        assert anchors is not None  # a conflict needs anchors, and they come from that table
        i, k, lo, hi = bad[0]
        line = ranges[(min(i, k), max(i, k))][2]
        raise errors.DisjointRangesError(
            f"pair {labels[i]}-{labels[k]}: the range of line {line} "
            f"[{math.sqrt(problem.lower[i, k]):g}, {math.sqrt(problem.upper[i, k]):g}] misses "
            f"what the anchors allow [{math.sqrt(lo):g}, {math.sqrt(hi):g}]",
            path=os.fspath(anchors), line=lines[k], column=1, field="name")
    return fold(problem)
