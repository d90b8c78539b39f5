"""Readers for the sections of a problem file, each from composed YAML nodes.

Every function takes the :class:`~locsolve.io.nodes.Reader` of the document, the node and
what it needs to know (point labels and their indices, the dimension) and returns model
values, raising the :mod:`locsolve.errors` class of the first rule the section breaks.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from locsolve import errors
from locsolve.io.nodes import Reader, join, kind, short
from locsolve.options import FINITE, RANGE, RULES, SPECS, TYPE, Rule, RuleError
from locsolve.problem import SIGN_WORDS, Angle, Bearing, Direction, Orientation
from locsolve.result import Status

DISTANCE_KEYS = ("pair", "squared", "range", "value", "tolerance", "error", "sigma")
#: text of a sign in a file -> sign: its word or, quoted, its number ("+1", "-1", "0")
SIGN_OF_TEXT = {text: sign for sign, word in SIGN_WORDS.items()
                for text in (word, f"{sign:+d}" if sign else "0")}
UNITS = {"rad": 1.0, "deg": math.pi / 180.0}


def points(r: Reader, node: Node) -> tuple[list[str], dict[str, int]]:
    items = r.sequence(node, "points", what="a list of point labels")
    if not items:
        r.fail(errors.InvalidValueError, node, "points", "at least one point is needed")
    labels: list[str] = []
    index: dict[str, int] = {}
    first: dict[str, Node] = {}
    for j, item in enumerate(items):
        label = r.label(item, join("points", j))
        if label in index:
            r.fail(errors.RepeatedPointError, item, join("points", j),
                   f"point {label} is listed twice (first at {r.where(first[label])})")
        index[label] = len(labels)
        first[label] = item
        labels.append(label)
    return labels, index


def _point(r: Reader, node: Node, field: str, index: dict[str, int], labels: list[str]) -> int:
    label = r.label(node, field)
    if label not in index:
        known = ", ".join(labels[:12]) + (", ..." if len(labels) > 12 else "")
        r.fail(errors.UnknownPointError, node, field,
               f"unknown point {label!r} (points are {known})")
    return index[label]


def _pair(r: Reader, node: Node, field: str, index: dict[str, int],
          labels: list[str]) -> tuple[int, int]:
    items = r.sequence(node, field, length=2, what="a pair [a, b] of point labels")
    i = _point(r, items[0], join(field, 0), index, labels)
    k = _point(r, items[1], join(field, 1), index, labels)
    if i == k:
        r.fail(errors.RepeatedPointError, node, field,
               f"a pair needs two different points, got {labels[i]} twice")
    return i, k


def _entries(r: Reader, node: Node, field: str) -> list[Node]:
    return r.sequence(node, field, what="a list of entries")


# --- distances ---------------------------------------------------------------------------


def _range(r: Reader, node: Node, field: str) -> tuple[float, float]:
    ends = r.sequence(node, field, length=2, what="a range [lower, upper]")
    lo = r.number(ends[0], join(field, 0), negative_error=errors.NegativeDistanceError)
    hi = r.number(ends[1], join(field, 1), negative_error=errors.NegativeDistanceError)
    if lo > hi:
        r.fail(errors.EmptyRangeError, node, field,
               f"empty range: lower end {short(ends[0])} is above upper end {short(ends[1])}")
    return lo, hi


def _percent(r: Reader, node: Node, field: str) -> float:
    text = node.value if isinstance(node, ScalarNode) and node.tag.endswith(":str") else None
    if text is None or not text.strip().endswith("%"):
        r.fail(errors.WrongTypeError, node, field,
               f"expected a percentage such as 3%, got {kind(node)}")
    try:
        percent = float(text.strip()[:-1])
    except ValueError:
        r.fail(errors.WrongTypeError, node, field, f"expected a percentage such as 3%, got {text!r}")
    if not math.isfinite(percent):
        r.fail(errors.NonFiniteError, node, field, f"must be a finite percentage, got {text}")
    if not 0.0 < percent < 100.0:
        r.fail(errors.ErrorPercentError, node, field,
               f"error percentage must be in (0%, 100%), got {text.strip()}")
    return percent / 100.0


def distance_list(r: Reader, node: Node, index: dict[str, int], labels: list[str],
                   lower: np.ndarray, upper: np.ndarray, measured: np.ndarray,
                   sigma: np.ndarray | None = None) -> None:
    """Fill the measured ranges (and ``sigma``, the standard deviation an entry gives, when
    an array is passed) from a ``distances`` list."""
    seen: dict[tuple[int, int], Node] = {}
    for j, entry in enumerate(_entries(r, node, "distances")):
        field = join("distances", j)
        keys = r.mapping(entry, field, allowed=DISTANCE_KEYS, required=("pair",))
        pair_node = keys["pair"][1]
        i, k = _pair(r, pair_node, join(field, "pair"), index, labels)
        key = (min(i, k), max(i, k))
        if key in seen:
            r.fail(errors.DuplicatePairError, pair_node, join(field, "pair"),
                   f"pair {labels[i]}-{labels[k]} is listed twice (first at {r.where(seen[key])})")
        seen[key] = pair_node
        forms = [name for name in ("squared", "range", "value") if name in keys]
        if len(forms) != 1:
            got = f", got {' and '.join(forms)}" if forms else ""
            r.fail(errors.DistanceFormError, entry, field,
                   f"give exactly one of squared, range, value{got}")
        for modifier in ("tolerance", "error"):
            if modifier in keys and forms[0] != "value":
                r.fail(errors.DistanceFormError, keys[modifier][0], join(field, modifier),
                       f"{modifier} goes with value, not with {forms[0]}")
        if "tolerance" in keys and "error" in keys:
            r.fail(errors.DistanceFormError, keys["error"][0], join(field, "error"),
                   "give tolerance or error, not both")
        form, value_node = forms[0], keys[forms[0]][1]
        if form == "squared":
            lo, hi = _range(r, value_node, join(field, "squared"))
        elif form == "range":
            d_lo, d_hi = _range(r, value_node, join(field, "range"))
            lo, hi = d_lo * d_lo, d_hi * d_hi
        else:
            v = r.number(value_node, join(field, "value"), negative_error=errors.NegativeDistanceError)
            d_lo = d_hi = v
            if "tolerance" in keys:
                t = r.number(keys["tolerance"][1], join(field, "tolerance"),
                             negative_error=errors.NegativeDistanceError)
                d_lo, d_hi = max(0.0, v - t), v + t
            elif "error" in keys:
                e = _percent(r, keys["error"][1], join(field, "error"))
                d_lo, d_hi = v * (1.0 - e), v * (1.0 + e)
            lo, hi = d_lo * d_lo, d_hi * d_hi
        if not math.isfinite(hi):
            r.fail(errors.NonFiniteError, value_node, join(field, form),
                   "the squared distance overflows")
        lower[i, k] = lower[k, i] = lo
        upper[i, k] = upper[k, i] = hi
        measured[i, k] = measured[k, i] = True
        if "sigma" in keys and sigma is not None:
            sigma[i, k] = sigma[k, i] = r.number(
                keys["sigma"][1], join(field, "sigma"), negative_error=errors.NegativeDistanceError)


def _matrix(r: Reader, node: Node, field: str, n: int) -> list[list[tuple[float | None, Node]]]:
    rows = r.sequence(node, field, what=f"a list of {n} rows")
    if len(rows) != n:
        r.fail(errors.MatrixShapeError, node, field, f"expected {n} rows (one per point), got {len(rows)}")
    out = []
    for i, row in enumerate(rows):
        cells = r.sequence(row, join(field, i), what=f"a row of {n} numbers")
        if len(cells) != n:
            r.fail(errors.MatrixShapeError, row, join(field, i),
                   f"expected {n} entries (one per point), got {len(cells)}")
        out_row: list[tuple[float | None, Node]] = []
        for k, cell in enumerate(cells):
            if isinstance(cell, ScalarNode) and cell.tag.endswith(":null"):
                out_row.append((None, cell))
            else:
                out_row.append((r.number(cell, f"{field}[{i}][{k}]",
                                         negative_error=errors.NegativeDistanceError), cell))
        out.append(out_row)
    return out


def squared_matrix(r: Reader, node: Node, field: str, n: int, unknown_max: float | None,
                    lower: np.ndarray, upper: np.ndarray, measured: np.ndarray) -> None:
    keys = r.mapping(node, field, allowed=("lower", "upper"), required=("lower", "upper"))
    mats = {name: _matrix(r, keys[name][1], join(field, name), n) for name in ("lower", "upper")}
    for name, mat in mats.items():
        for i in range(n):
            value, cell = mat[i][i]
            if value != 0.0:
                r.fail(errors.DiagonalError, cell, f"{field}.{name}[{i}][{i}]",
                       f"the diagonal must be 0, got {short(cell)}")
            for k in range(i + 1, n):
                (a, a_node), (b, b_node) = mat[i][k], mat[k][i]
                if a != b:
                    r.fail(errors.AsymmetricMatrixError, b_node, f"{field}.{name}[{k}][{i}]",
                           f"{short(b_node)} differs from [{i}][{k}] = {short(a_node)} "
                           f"({r.where(a_node)}); the matrix must be symmetric")
    for i in range(n):
        for k in range(i + 1, n):
            (lo, lo_node), (hi, hi_node) = mats["lower"][i][k], mats["upper"][i][k]
            if (lo is None) != (hi is None):
                null_node, name = (lo_node, "lower") if lo is None else (hi_node, "upper")
                r.fail(errors.DistanceFormError, null_node, f"{field}.{name}[{i}][{k}]",
                       "null (unknown) in one matrix only; an unknown pair is null in both")
            if lo is None or hi is None:
                continue
            if lo > hi:
                r.fail(errors.EmptyRangeError, hi_node, f"{field}.upper[{i}][{k}]",
                       f"empty range: lower {short(lo_node)} is above upper {short(hi_node)}")
            if (unknown_max is not None and lo == 0.0
                    and math.isclose(hi, unknown_max * unknown_max, rel_tol=1e-12)):
                continue
            lower[i, k] = lower[k, i] = lo
            upper[i, k] = upper[k, i] = hi
            measured[i, k] = measured[k, i] = True


# --- orientations, directions, bearings --------------------------------------------------


def _sign(r: Reader, node: Node, field: str) -> int:
    if isinstance(node, ScalarNode):
        if node.tag.endswith(":int"):
            value = r.integer(node, field)
            if value in (-1, 0, 1):
                return value
        elif node.tag.endswith(":str") and node.value.strip() in SIGN_OF_TEXT:
            return SIGN_OF_TEXT[node.value.strip()]
    r.fail(errors.SignError, node, field,
           f"expected opposite (+1), same (-1) or free (0), got {kind(node)}")


def orientations(r: Reader, node: Node, index: dict[str, int], labels: list[str],
                  dimension: int) -> tuple[Orientation, ...]:
    out = []
    seen: dict[tuple[frozenset[int], frozenset[int]], Node] = {}
    for j, entry in enumerate(_entries(r, node, "orientations")):
        field = join("orientations", j)
        keys = r.mapping(entry, field, allowed=("face", "apexes", "sign"),
                         required=("face", "apexes", "sign"))
        face_node, apex_node = keys["face"][1], keys["apexes"][1]
        face_items = r.sequence(face_node, join(field, "face"), what="a list of point labels")
        face = [_point(r, item, join(join(field, "face"), m), index, labels)
                for m, item in enumerate(face_items)]
        if len(face) != dimension:
            r.fail(errors.FaceSizeError, face_node, join(field, "face"),
                   f"a face in dimension {dimension} has {dimension} points, got {len(face)}")
        if len(set(face)) != len(face):
            twice = next(labels[i] for i in face if face.count(i) > 1)
            r.fail(errors.RepeatedPointError, face_node, join(field, "face"),
                   f"point {twice} appears twice in the face")
        apex_items = r.sequence(apex_node, join(field, "apexes"), what="a list of point labels")
        if len(apex_items) != 2:
            r.fail(errors.ApexError, apex_node, join(field, "apexes"),
                   f"expected two apexes, got {len(apex_items)}")
        apexes = [_point(r, item, join(join(field, "apexes"), m), index, labels)
                  for m, item in enumerate(apex_items)]
        if apexes[0] == apexes[1]:
            r.fail(errors.ApexError, apex_node, join(field, "apexes"),
                   f"the two apexes must differ, got {labels[apexes[0]]} twice")
        for m, apex in enumerate(apexes):
            if apex in face:
                r.fail(errors.ApexError, apex_items[m], join(join(field, "apexes"), m),
                       f"apex {labels[apex]} is a point of the face")
        sign = _sign(r, keys["sign"][1], join(field, "sign"))
        key = (frozenset(face), frozenset(apexes))
        if key in seen:
            r.fail(errors.DuplicateOrientationError, entry, field,
                   f"this face and these apexes are already given at {r.where(seen[key])}")
        seen[key] = entry
        out.append(Orientation(face=tuple(face), apexes=(apexes[0], apexes[1]), sign=sign))
    return tuple(out)


def _angle_unit(r: Reader, keys: dict[str, tuple[Node, Node]], field: str) -> float:
    if "unit" not in keys:
        return 1.0
    return UNITS[r.choice(keys["unit"][1], join(field, "unit"), UNITS)]


def _sigma(r: Reader, keys: dict[str, tuple[Node, Node]], field: str, scale: float) -> float | None:
    if "sigma" not in keys:
        return None
    return r.number(keys["sigma"][1], join(field, "sigma"), minimum=0.0) * scale


def directions(r: Reader, node: Node, index: dict[str, int], labels: list[str],
                dimension: int) -> tuple[Direction, ...]:
    if dimension not in (2, 3):
        r.fail(errors.DirectionFormError, node, "directions",
               f"directions are defined in dimension 2 and 3, not {dimension}")
    angles = ("angle",) if dimension == 2 else ("azimuth", "elevation")
    out = []
    seen: dict[tuple[int, int], Node] = {}
    for j, entry in enumerate(_entries(r, node, "directions")):
        field = join("directions", j)
        keys = r.mapping(entry, field,
                         allowed=("pair", "angle", "azimuth", "elevation", "unit", "sigma"),
                         required=("pair",))
        for name in ("angle", "azimuth", "elevation"):
            if name in keys and name not in angles:
                r.fail(errors.DirectionFormError, keys[name][0], join(field, name),
                       f"in dimension {dimension} a direction is given by {' and '.join(angles)}")
        for name in angles:
            if name not in keys:
                r.fail(errors.MissingKeyError, entry, join(field, name),
                       f"required key is missing (a {dimension}-D direction has "
                       f"{' and '.join(angles)})")
        pair = _directed_pair_once(r, keys["pair"][1], field, index, labels, seen, "direction")
        scale = _angle_unit(r, keys, field)
        values = {name: r.number(keys[name][1], join(field, name)) * scale for name in angles}
        out.append(Direction(pair=pair, sigma=_sigma(r, keys, field, scale), **values))
    return tuple(out)


def _directed_pair_once(r: Reader, pair_node: Node, field: str, index: dict[str, int],
                        labels: list[str], seen: dict, what: str) -> tuple[int, int]:
    """The (from, to) pair of a direction or bearing entry; each may be listed only once."""
    pair = _pair(r, pair_node, join(field, "pair"), index, labels)
    if pair in seen:
        r.fail(errors.DuplicatePairError, pair_node, join(field, "pair"),
               f"{what} {labels[pair[0]]}->{labels[pair[1]]} is listed twice "
               f"(first at {r.where(seen[pair])})")
    seen[pair] = pair_node
    return pair


def bearings(r: Reader, node: Node, index: dict[str, int], labels: list[str],
              dimension: int) -> tuple[Bearing, ...]:
    if dimension != 2:
        r.fail(errors.DirectionFormError, node, "bearings",
               f"bearings (angles of arrival) are defined in dimension 2, not {dimension}")
    out = []
    seen: dict[tuple[int, int], Node] = {}
    for j, entry in enumerate(_entries(r, node, "bearings")):
        field = join("bearings", j)
        keys = r.mapping(entry, field, allowed=("pair", "angle", "unit", "sigma"),
                         required=("pair", "angle"))
        pair = _directed_pair_once(r, keys["pair"][1], field, index, labels, seen, "bearing")
        scale = _angle_unit(r, keys, field)
        angle = r.number(keys["angle"][1], join(field, "angle")) * scale
        out.append(Bearing(pair=pair, angle=angle, sigma=_sigma(r, keys, field, scale)))
    return tuple(out)


ANGLE_KEYS = ("at", "between", "range", "value", "tolerance", "sigma", "unit", "signed")


def angles(r: Reader, node: Node, index: dict[str, int], labels: list[str],
           dimension: int) -> tuple[Angle, ...]:
    """The ``angles`` list: each the angle at ``at`` between the directions to the two points
    of ``between``, as ``range: [lo, hi]`` or ``value`` (``tolerance``: value +- it), radians
    unless ``unit: deg``; unsigned (in [0, pi]) unless ``signed: true`` (2-D: counterclockwise
    from between[0] to between[1])."""
    out = []
    seen: dict[tuple[int, frozenset[int]], Node] = {}
    for j, entry in enumerate(_entries(r, node, "angles")):
        field = join("angles", j)
        keys = r.mapping(entry, field, allowed=ANGLE_KEYS, required=("at", "between"))
        at = _point(r, keys["at"][1], join(field, "at"), index, labels)
        between = _pair(r, keys["between"][1], join(field, "between"), index, labels)
        if at in between:
            r.fail(errors.RepeatedPointError, keys["between"][1], join(field, "between"),
                   f"the angle at {labels[at]} is between two other points, got {labels[at]}")
        key = (at, frozenset(between))
        if key in seen:
            r.fail(errors.DuplicatePairError, entry, field,
                   f"the angle at {labels[at]} between {labels[between[0]]} and "
                   f"{labels[between[1]]} is listed twice (first at {r.where(seen[key])})")
        seen[key] = entry
        signed = r.boolean(keys["signed"][1], join(field, "signed")) if "signed" in keys else False
        if signed and dimension != 2:
            r.fail(errors.AngleError, keys["signed"][1], join(field, "signed"),
                   f"signed angles are defined in dimension 2, not {dimension}")
        forms = [name for name in ("range", "value") if name in keys]
        if len(forms) != 1:
            got = f", got {' and '.join(forms)}" if forms else ""
            r.fail(errors.AngleError, entry, field, f"give exactly one of range, value{got}")
        if "tolerance" in keys and forms[0] != "value":
            r.fail(errors.AngleError, keys["tolerance"][0], join(field, "tolerance"),
                   "tolerance goes with value, not with range")
        unit = _angle_unit(r, keys, field)
        word = "deg" if unit != 1.0 else "rad"
        full = math.pi / unit  # pi in the entry's unit, for the messages
        form, value_node = forms[0], keys[forms[0]][1]
        sub = join(field, form)
        if form == "range":
            ends = r.sequence(value_node, sub, length=2, what="a range [lower, upper]")
            lo, hi = (r.number(ends[m], join(sub, m)) for m in (0, 1))
            if lo > hi:
                r.fail(errors.EmptyRangeError, value_node, sub,
                       f"empty range: lower end {short(ends[0])} is above upper end "
                       f"{short(ends[1])}")
        else:
            lo = hi = r.number(value_node, sub)
            if "tolerance" in keys:
                t = r.number(keys["tolerance"][1], join(field, "tolerance"), minimum=0.0)
                lo, hi = lo - t, hi + t
        if signed:
            if not (-2 * full <= lo and hi <= 2 * full and hi - lo <= 2 * full):
                r.fail(errors.AngleError, value_node, sub,
                       f"a signed angle lies in [{-2 * full:g}, {2 * full:g}] {word} and spans "
                       f"at most {2 * full:g} {word}, got [{lo:g}, {hi:g}]")
        else:
            # a range must lie in [0, pi]; a value too, its tolerance may reach past the ends
            shown = (lo, hi) if form == "range" else (0.5 * (lo + hi),) * 2
            if not (0.0 <= shown[0] and shown[1] <= full):
                got = f"[{lo:g}, {hi:g}]" if form == "range" else f"{shown[0]:g}"
                r.fail(errors.AngleError, value_node, sub,
                       f"an unsigned angle lies in [0, {full:g}] {word}, got {got} "
                       "(signed: true for a signed one)")
        lo_r, hi_r = lo * unit, hi * unit
        if not signed:  # value +- tolerance past 0 or pi: an unsigned angle is never there
            lo_r, hi_r = max(lo_r, 0.0), min(hi_r, math.pi)
        else:  # degrees to radians may round past 2 pi (or a full turn's width) by an ulp
            lo_r, hi_r = max(lo_r, -2 * math.pi), min(hi_r, 2 * math.pi)
            if hi_r - lo_r > 2 * math.pi:  # a full turn (any angle): one from lo_r
                hi_r = lo_r + 2 * math.pi
                while hi_r - lo_r > 2 * math.pi:
                    hi_r = math.nextafter(hi_r, -math.inf)
        sigma = _sigma(r, keys, field, unit)
        out.append(Angle(at=at, between=between, lower=lo_r, upper=hi_r, signed=signed,
                         sigma=sigma))
    return tuple(out)


# --- coordinates and options -------------------------------------------------------------


def coordinates(r: Reader, node: Node, field: str, index: dict[str, int], labels: list[str],
                 dimension: int, *, sigma: dict[int, float] | None = None
                 ) -> list[tuple[int, np.ndarray]]:
    """``(index, coordinates)`` of a mapping of labels to coordinate lists; with ``sigma`` (a
    dict to fill) an entry may also be ``{at: [..], sigma: s}`` (an anchor's uncertainty)."""
    out = []
    for label, (key_node, value_node) in r.mapping(node, field).items():
        sub = join(field, label)
        i = _point(r, key_node, sub, index, labels)
        if sigma is not None and isinstance(value_node, MappingNode):
            keys = r.mapping(value_node, sub, allowed=("at", "sigma"), required=("at",))
            if "sigma" in keys:
                sigma[i] = r.number(keys["sigma"][1], join(sub, "sigma"),
                                    negative_error=errors.NegativeDistanceError)
            value_node = keys["at"][1]
            sub = join(sub, "at")
        if not isinstance(value_node, SequenceNode):
            r.fail(errors.WrongTypeError, value_node, sub,
                   f"expected a list of {dimension} coordinates, got {kind(value_node)}")
        if len(value_node.value) != dimension:
            r.fail(errors.CoordinateLengthError, value_node, sub,
                   f"expected {dimension} coordinates (dimension {dimension}), "
                   f"got {len(value_node.value)}")
        row = np.array([r.number(c, join(sub, m)) for m, c in enumerate(value_node.value)])
        out.append((i, row))
    return out


def _nonnegative_int(r: Reader, node: Node, field: str) -> int:
    return r.integer(node, field, minimum=0)


def _positive_int(r: Reader, node: Node, field: str) -> int:
    return r.integer(node, field, minimum=1)


def _choice(*options: str):
    return lambda r, node, field: r.choice(node, field, options)


def _rmse(r: Reader, node: Node, field: str) -> dict[str, float]:
    return {method: r.number(value, join(field, method), minimum=0.0)
            for method, (_, value) in r.mapping(node, field).items()}


def _methods(r: Reader, node: Node, field: str) -> list[str]:
    out: list[str] = []
    for m, item in enumerate(r.sequence(node, field, what="a list of method names")):
        name = r.string(item, join(field, m), nonempty=True)
        if name in out:
            r.fail(errors.InvalidValueError, item, join(field, m), f"method {name} is listed twice")
        out.append(name)
    return out


#: the error class of each way a value breaks its option's rule (locsolve.options.Rule)
_RULE_ERRORS = {TYPE: errors.WrongTypeError, FINITE: errors.NonFiniteError,
                RANGE: errors.InvalidValueError}
_YAML_TAG = "tag:yaml.org,2002:"


def _rule_value(r: Reader, node: Node, field: str, rule: Rule) -> Any:
    """What ``node`` holds as a value of the rule's type, for the rule to check: a choice
    is the text of any plain scalar (``on`` is a YAML boolean), a number may be plain text
    Python reads as one (``1e-3``, text to YAML 1.1), a whole number an integral float
    (``1e5``).  A node that holds no such value comes back as itself, which no rule takes."""
    if not isinstance(node, ScalarNode):
        return node
    tag = node.tag.removeprefix(_YAML_TAG)
    if rule.takes == "choice":
        return node.value if tag in ("str", "int", "float", "bool", "timestamp") else node
    if rule.takes == "flag":
        return r._construct(node, field) if tag == "bool" else node
    if tag == "str" and node.value in rule.words:
        return node.value
    value: Any = node
    if tag in ("int", "float"):
        value = r._construct(node, field)
    elif tag == "str" and not node.style:  # plain: None, or '' from libyaml
        try:
            value = float(node.value)
        except ValueError:
            pass
    if (rule.takes == "whole" and isinstance(value, float) and math.isfinite(value)
            and value == int(value)):
        return int(value)
    return value


def _solver_option(rule: Rule):
    """The reader of a ``solver:`` key: the node's value if its rule takes it, else the
    rule's message at the node, with the value as written (its kind for a TYPE failure)."""
    def read(r: Reader, node: Node, field: str) -> Any:
        value = _rule_value(r, node, field, rule)
        try:
            return rule.check(value)
        except RuleError as err:
            shown = (kind(node) if err.problem == TYPE
                     else repr(value) if isinstance(value, str) else short(node))
            r.fail(_RULE_ERRORS[err.problem], node, field, err.got(shown))
    return read


#: the ``solver:`` keys: exactly the options marked for problem files
SOLVER_OPTIONS = {name: _solver_option(RULES[name])
                  for name, f in SPECS.items() if f.metadata["file"]}
EXPECT_OPTIONS = {
    "status": _choice(Status.COMPLETE, Status.INCOMPLETE, Status.INFEASIBLE),
    "solutions": _nonnegative_int,
    "max_empty_boxes": _nonnegative_int,
    "max_boxes": _positive_int,
    "truth_in_solution": Reader.boolean,
    # every solution certified: all (unique or feasible), unique, or feasible (certify/certificate.py)
    "certified": _choice("all", "unique", "feasible"),
    "rmse": _rmse,
    "methods": _methods,
}


def options(r: Reader, node: Node, field: str, table: dict) -> dict:
    keys = r.mapping(node, field, allowed=table)
    return {name: table[name](r, value, join(field, name)) for name, (_, value) in keys.items()}
