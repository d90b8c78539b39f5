"""Problem files (YAML, format version 1, see ``design/problem-format.md``) -> :class:`Problem`.

``load_problem(path)`` reads and checks a file, ``loads_problem(text, path=...)`` the same from
text (``path`` only names it in errors).  The writer imports this module, never the other way
round; callers use the :mod:`locsolve.io` façade.

Every rule violation raises its own :class:`locsolve.errors.ProblemError` subclass whose
``str`` is ``FILE:LINE:COL: field: what is wrong``.

Conventions beyond the format page (documented in README):

* a missing ``unknown_max`` defaults to the sum of the measured upper distances (Porta et al. 2016,
  Sec. 5.1: "larger than the sum of all the measured distances"); a file whose unknown pairs
  cannot get a positive default this way must give it;
* ``error: 3%`` means the distance lies in ``[v (1 - 0.03), v (1 + 0.03)]``;
  ``tolerance: t`` means ``[max(0, v - t), v + t]``;
* in ``squared_matrix`` a pair is unknown when it is ``null`` in both matrices or equals
  ``[0, unknown_max**2]``; every other off-diagonal entry is a measured range;
* an optional section written as ``key:`` with nothing after it counts as absent.
"""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

import numpy as np
import yaml
from yaml.nodes import MappingNode, Node

from locsolve import errors
from locsolve.io import sections
from locsolve.io.nodes import Reader, kind
from locsolve.problem import Problem

__all__ = ["FORMAT_VERSION", "load_problem", "loads_problem", "read_text"]

FORMAT_VERSION = 1
MAX_FILE_BYTES = 64 * 1024 * 1024
MAX_DIMENSION = 1000

TOP_KEYS = ("locsolve", "name", "description", "dimension", "points", "unknown_max",
            "distances", "squared_matrix", "orientations", "directions", "bearings",
            "angles", "anchors", "truth", "solver", "expect", "sigma_factor")


# --- reading the file ------------------------------------------------------------------


def _access_error(cls: type[errors.FileAccessError], shown: str, message: str,
                  line: int = 1, column: int = 1) -> errors.FileAccessError:
    return cls(message, path=shown, line=line, column=column, field="file")


def _line_col(data: bytes, offset: int) -> tuple[int, int]:
    line = data.count(b"\n", 0, offset) + 1
    column = offset - (data.rfind(b"\n", 0, offset) + 1) + 1
    return line, column


def read_text(path: str | os.PathLike[str]) -> str:
    """The file's text; raises a :class:`FileAccessError` subclass for anything but a readable,
    non-empty UTF-8 text file.  Decoding is lossless: ``text.encode() == file bytes``."""
    shown = os.fspath(path)
    try:
        info = os.stat(shown)
    except FileNotFoundError:
        raise _access_error(errors.MissingFileError, shown, "no such file") from None
    except PermissionError:
        raise _access_error(errors.UnreadableFileError, shown, "permission denied") from None
    except OSError as exc:
        raise _access_error(errors.FileAccessError, shown, f"cannot read: {exc.strerror}") from None
    if stat.S_ISDIR(info.st_mode):
        raise _access_error(errors.NotAFileError, shown, "is a folder, not a problem file")
    if not stat.S_ISREG(info.st_mode):
        raise _access_error(errors.NotAFileError, shown, "is not a regular file")
    if info.st_size > MAX_FILE_BYTES:
        raise _access_error(errors.FileAccessError, shown,
                            f"file is too large ({info.st_size} bytes; at most {MAX_FILE_BYTES})")
    try:
        with open(shown, "rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except PermissionError:
        raise _access_error(errors.UnreadableFileError, shown, "permission denied") from None
    except OSError as exc:
        raise _access_error(errors.FileAccessError, shown, f"cannot read: {exc.strerror}") from None
    if b"\x00" in data:
        raise _access_error(errors.BinaryFileError, shown, "binary file (NUL byte), not YAML text",
                            *_line_col(data, data.index(b"\x00")))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _access_error(errors.BinaryFileError, shown, "not UTF-8 text (binary file?)",
                            *_line_col(data, exc.start)) from None
    if not text.strip():
        raise _access_error(errors.EmptyFileError, shown, "file is empty")
    return text


def load_problem(path: str | os.PathLike[str]) -> Problem:
    """Read and check one problem file."""
    shown = os.fspath(path)
    return _parse(read_text(shown), shown, keep_path=True)


def as_problem(problem_or_path: Problem | str | os.PathLike[str]) -> Problem:
    """``problem_or_path`` itself when it is a :class:`Problem`, else the problem file it
    names, loaded with :func:`load_problem` (so its errors are the loader's, one line each).
    What every public entry point calls on its problem argument; a problem built in code has
    its anchors folded in as a loaded one has (:func:`locsolve.anchors.fold`)."""
    if isinstance(problem_or_path, Problem):
        from locsolve.anchors import fold

        return fold(problem_or_path)
    if isinstance(problem_or_path, (str, os.PathLike)):
        return load_problem(problem_or_path)
    raise TypeError("expected a locsolve Problem or the path of a problem file, not "
                    f"{type(problem_or_path).__name__}")


def as_problems(items) -> list[Problem]:
    """:func:`as_problem` of each item; a single problem or path stands for a list of one."""
    if isinstance(items, (Problem, str, os.PathLike)):
        items = [items]
    return [as_problem(item) for item in items]


def loads_problem(text: str, path: str = "<string>") -> Problem:
    """Parse problem-file text; ``path`` names the source in errors and the default name."""
    return _parse(text, path, keep_path=path != "<string>")


#: libyaml's composer where PyYAML was built with it: ten times faster on a large file (3000
#: points, 16 773 pairs: 13 s -> 1 s) and on a batch's small ones (a 1.2 KB snapshot: 5.1 ->
#: 0.3 ms).  Not for a text with a tab or a block scalar's header followed by ``#`` (``>#``):
#: libyaml is laxer there (a tab after ``key:`` or in a flow list, ``>#``, which the pure
#: composer refuses); anything it fails on, errors and characters it cannot encode alike, is
#: recomposed by the pure-Python composer, whose messages and marks the tests pin
_FAST_LOADER = getattr(yaml, "CSafeLoader", None)
_FAST_MIN_CHARS = 0
_LAX = re.compile(r"[|>][-+0-9]*#")


def _compose(text: str, shown: str) -> Node:
    if (_FAST_LOADER is not None and len(text) >= _FAST_MIN_CHARS and "\t" not in text
            and not _LAX.search(text)):
        try:
            root = yaml.compose(text, Loader=_FAST_LOADER)
        except (yaml.YAMLError, UnicodeError, ValueError):
            pass  # recomposed below for the message
        else:
            if root is not None:
                return root
    return _compose_pure(text, shown)


def _compose_pure(text: str, shown: str) -> Node:
    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        what = " ".join(str(part) for part in (exc.context, exc.problem) if part)
        line, column = (mark.line + 1, mark.column + 1) if mark else (None, None)
        raise errors.YamlSyntaxError(f"YAML syntax error: {what}", path=shown, line=line,
                                     column=column, field="yaml") from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        column = exc.position - (text.rfind("\n", 0, exc.position) + 1) + 1
        raise errors.YamlSyntaxError(f"YAML syntax error: {exc.reason} (character #x{exc.character:04x})"
                                     if isinstance(exc.character, int) else
                                     f"YAML syntax error: {exc.reason}",
                                     path=shown, line=line, column=column, field="yaml") from None
    except yaml.YAMLError as exc:  # a PyYAML error without a mark: report the document start
        raise errors.YamlSyntaxError(f"YAML syntax error: {exc}", path=shown, line=1, column=1,
                                     field="yaml") from None
    if root is None:
        raise errors.EmptyFileError("no YAML document (only blanks or comments)", path=shown,
                                    line=1, column=1, field="file")
    return root


# --- the document ------------------------------------------------------------------------


def _parse(text: str, shown: str, *, keep_path: bool) -> Problem:
    """The problem of a file's text: its header keys, dimension, points and distances, then
    its other sections, then the defaults, then its anchors folded in (each error reported
    in that order)."""
    root = _compose(text, shown)
    r = Reader(shown)
    top, get = _header(r, root)

    dimension = r.integer(get["dimension"], "dimension", minimum=1)
    if dimension > MAX_DIMENSION:
        r.fail(errors.InvalidValueError, get["dimension"], "dimension",
               f"dimension {dimension} is not supported (at most {MAX_DIMENSION})")
    labels, index = sections.points(r, get["points"])

    unknown_max = None
    if "unknown_max" in get:
        unknown_max = r.number(get["unknown_max"], "unknown_max",
                               negative_error=errors.NegativeDistanceError)

    lower, upper, measured, sigma = _distances(r, top, get, index, labels, unknown_max)

    problem = Problem(
        labels=tuple(labels), dimension=dimension, lower=lower, upper=upper, measured=measured,
        unknown_max=0.0 if unknown_max is None else unknown_max,
        name=(r.string(get["name"], "name", nonempty=True) if "name" in get
              else _default_name(shown)),
        description=r.string(get["description"], "description") if "description" in get else "",
        source_text=text, path=shown if keep_path else None,
        sigma=sigma if not np.isnan(sigma).all() else None,
    )
    _sections(r, problem, get, index, labels)
    # last, so that every other error in the file is reported before this one
    _defaults(r, problem, root, get, unknown_max)
    return _fold_anchors(r, problem, get)


def _header(r: Reader, root: Node) -> tuple[dict[str, tuple[Node, Node]], dict[str, Node]]:
    """The top-level keys, once the document is a mapping with a supported ``locsolve``
    format version: key text -> (key node, value node), and key text -> value node."""
    if not isinstance(root, MappingNode):
        r.fail(errors.NotAMappingError, root, "document",
               f"a problem file is a mapping (locsolve: 1, dimension: ..., points: ...), "
               f"got {kind(root)}")
    top = r.mapping(root, "")
    if "locsolve" not in top:
        r.fail(errors.MissingKeyError, root, "locsolve",
               f"required key is missing (the format version: 'locsolve: {FORMAT_VERSION}')")
    version_node = top["locsolve"][1]
    version = r.integer(version_node, "locsolve")
    if version != FORMAT_VERSION:
        r.fail(errors.FormatVersionError, version_node, "locsolve",
               f"format version {version} is not supported (this locsolve reads version "
               f"{FORMAT_VERSION}; a newer locsolve may read it)")
    top = r.mapping(root, "", allowed=TOP_KEYS, required=("locsolve", "dimension", "points"))
    get = {key: value for key, (_, value) in top.items()}
    return top, get


def _distances(r: Reader, top: dict[str, tuple[Node, Node]], get: dict[str, Node],
               index: dict[str, int], labels: list[str], unknown_max: float | None,
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The measured ranges, from ``squared_matrix`` (at the top or under ``distances``) or
    the ``distances`` list: the lower and upper bounds, the measured pairs and each pair's
    sigma (NaN where none)."""
    n = len(labels)
    lower = np.zeros((n, n))
    upper = np.zeros((n, n))
    measured = np.zeros((n, n), dtype=bool)
    matrix_node = get.get("squared_matrix")
    matrix_field = "squared_matrix"
    distances = get.get("distances")
    if r.optional_section(distances) and isinstance(distances, MappingNode):
        sub = r.mapping(distances, "distances", allowed=("squared_matrix",),
                        required=("squared_matrix",))
        if r.optional_section(matrix_node):
            r.fail(errors.ConflictingKeysError, top["squared_matrix"][0], "squared_matrix",
                   "give squared_matrix either at the top or under distances, not both")
        matrix_node, matrix_field, distances = sub["squared_matrix"][1], "distances.squared_matrix", None
    if r.optional_section(matrix_node):
        if r.optional_section(distances):
            r.fail(errors.ConflictingKeysError, top["squared_matrix"][0], "squared_matrix",
                   "give distances either as a list or as squared_matrix, not both")
        sections.squared_matrix(r, matrix_node, matrix_field, n, unknown_max, lower, upper, measured)
    sigma = np.full((n, n), np.nan)
    if not r.optional_section(matrix_node) and r.optional_section(distances):
        sections.distance_list(r, distances, index, labels, lower, upper, measured, sigma)
    return lower, upper, measured, sigma


def _sections(r: Reader, problem: Problem, get: dict[str, Node], index: dict[str, int],
              labels: list[str]) -> None:
    """The optional sections onto ``problem``: sigma_factor, orientations, directions,
    bearings, angles, anchors, truth, solver and expect."""
    n, dimension = len(labels), problem.dimension
    if "sigma_factor" in get:
        problem.sigma_factor = r.number(get["sigma_factor"], "sigma_factor", positive=True)
    if r.optional_section(get.get("orientations")):
        problem.orientations = sections.orientations(r, get["orientations"], index, labels, dimension)
    if r.optional_section(get.get("directions")):
        problem.directions = sections.directions(r, get["directions"], index, labels, dimension)
    if r.optional_section(get.get("bearings")):
        problem.bearings = sections.bearings(r, get["bearings"], index, labels, dimension)
    if r.optional_section(get.get("angles")):
        problem.angles = sections.angles(r, get["angles"], index, labels, dimension)
    if r.optional_section(get.get("anchors")):
        problem.anchor_sigma = {}
        problem.anchors = {i: row for i, row in sections.coordinates(
            r, get["anchors"], "anchors", index, labels, dimension, sigma=problem.anchor_sigma)}
    if r.optional_section(get.get("truth")):
        truth = np.full((n, dimension), np.nan)
        for i, row in sections.coordinates(r, get["truth"], "truth", index, labels, dimension):
            truth[i] = row
        problem.truth = truth
    if r.optional_section(get.get("solver")):
        problem.solver = sections.options(r, get["solver"], "solver", sections.SOLVER_OPTIONS)
    if r.optional_section(get.get("expect")):
        problem.expect = sections.options(r, get["expect"], "expect", sections.EXPECT_OPTIONS)


def _defaults(r: Reader, problem: Problem, root: Node, get: dict[str, Node],
              unknown_max: float | None) -> None:
    """``unknown_max`` (the given one, or by default the sum of the measured distances) and
    the bounds of the unknown pairs, ``[0, unknown_max**2]``."""
    n = problem.n
    if unknown_max is None:
        iu = np.triu_indices(n, 1)
        unknown_max = float(np.sqrt(problem.upper[iu][problem.measured[iu]]).sum())
        if unknown_max == 0.0 and not problem.measured[iu].all():
            r.fail(errors.MissingKeyError, root, "unknown_max",
                   "required here: no measured distance is positive, so it cannot default to "
                   "the sum of the measured distances")
    if not math.isfinite(unknown_max * unknown_max):
        where = get.get("unknown_max", root)
        r.fail(errors.NonFiniteError, where, "unknown_max",
               "unknown_max squared overflows" + ("" if "unknown_max" in get else
                                                  " (the default, the sum of the measured distances)"))
    problem.unknown_max = float(unknown_max)
    unknown = ~problem.measured & ~np.eye(n, dtype=bool)
    problem.upper[unknown] = unknown_max * unknown_max
    problem.lower[unknown] = 0.0


def _fold_anchors(r: Reader, problem: Problem, get: dict) -> Problem:
    """The problem with the anchors' distances folded in (:func:`locsolve.anchors.fold`); a
    measured pair the anchors contradict is an error at the later anchor's line."""
    from locsolve.anchors import conflicts, fold

    bad = conflicts(problem)
    if bad:
        i, k, lo, hi = bad[0]
        labels = problem.labels
        node = next(key for key, _ in r.mapping(get["anchors"], "anchors").values()
                    if key.value == labels[k])
        r.fail(errors.InvalidValueError, node, f"anchors.{labels[k]}",
               f"{labels[i]}-{labels[k]} is measured [{math.sqrt(problem.lower[i, k]):.6g}, "
               f"{math.sqrt(problem.upper[i, k]):.6g}] but the anchors put them "
               f"[{math.sqrt(lo):.6g}, {math.sqrt(hi):.6g}] apart")
    return fold(problem)


def _default_name(shown: str) -> str:
    if shown.startswith("<"):
        return "problem"
    return Path(shown).stem or "problem"


