"""HDF5 result files (the layout of ``shared/design/results-format.md``), readable without locsolve.

Built in memory, then written to a temporary file in the target's folder and renamed into
place, so an interrupted write never leaves a half-written file under the final name, and a
full disk is an ordinary :class:`OSError` of Python's own write (HDF5 writing to a full disk
gives multi-line errors, warnings from finalizers and, at exit, a crash).
"""

from __future__ import annotations

import datetime as _dt
import io
import itertools
import json
import math
import os
from pathlib import Path

import h5py
import numpy as np
from h5py import h5f

from locsolve._version import __version__
from locsolve.errors import ResultFileError
from locsolve.io.atomic import atomic_path
from locsolve.io.h5write import Writer, core_file
from locsolve.io.problem_file import loads_problem
from locsolve.problem import Angle, Orientation, Problem
from locsolve.result import Component, Result, Solution, Stats, Status, TreeNode

FORMAT = "locsolve-result"
FORMAT_VERSION = 1
_STR = h5py.string_dtype("utf-8")


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def write_result(result, path: str | os.PathLike, option: str | None = None) -> Path:
    """Write ``result`` (a :class:`locsolve.bnp.Result`) atomically to ``path``; a write
    that fails (disk full...) raises :class:`~locsolve.errors.OutputError` naming ``path``
    (and ``option``, the flag it came from) and leaves ``path`` as it was."""
    return write_image(result_image(result), path, option)


#: the in-memory files made so far in this process (each its own name: HDF5 keeps a registry
#: of open files by name, and threads of a dask worker may build images at once)
_IMAGES = itertools.count()


#: up to this many points a result file is built by HDF5's in-memory driver (its image is
#: copied out once more: fine for small files, not for a 2000-point one's hundreds of MB)
CORE_POINTS = 200


def result_image(result) -> bytes | memoryview:
    """The bytes of ``result``'s file, built in memory (:func:`write_image` puts them on disk):
    for small problems by HDF5's own in-memory driver, no backing file (a quarter faster than
    h5py's driver for Python file objects, whose every small metadata write is a Python call),
    else through a Python buffer (no second copy)."""
    if result.problem.n <= CORE_POINTS:
        fid = core_file(f"locsolve-result-{os.getpid()}-{next(_IMAGES)}")
        try:
            _fill(Writer(fid), result)  # its groups' ids are closed as it returns
            h5f.flush(fid)
            return fid.get_file_image()
        finally:
            fid.close()
    image = io.BytesIO()
    with h5py.File(image, "w") as f:
        _fill(Writer(f), result)
    return image.getbuffer()


def write_image(image, path: str | os.PathLike, option: str | None = None) -> Path:
    """Put a file's bytes ``image`` at ``path`` atomically and durably (a temporary file
    beside it, flushed to the disk, renamed into place): errors as :func:`write_result`'s."""
    path = Path(path)
    with atomic_path(path, option) as tmp, open(tmp, "wb") as handle:
        handle.write(image)
        handle.flush()
        os.fsync(handle.fileno())
    return path


def _fill(f: Writer, result) -> None:
    """The whole result file, in its layout's order (the groups, datasets and attributes of
    ``docs/results-format.md``)."""
    p = result.problem
    n, q = p.n, p.dimension
    _write_attributes(f, result)
    _write_problem(f, p)
    _write_boxes(f, result, n)
    _write_solutions(f, result)
    _write_ambiguities(f, result)
    _write_stats(f, result.stats)

    if getattr(result, "components", None) is not None:
        _write_components(f, result, q)

    if result.tree is not None:
        _write_tree(f, result.tree, n)


def _write_attributes(f: Writer, result) -> None:
    """The root attributes: the format, the versions, the problem, the status and its
    reasons."""
    p = result.problem
    f.attrs["format"] = FORMAT
    f.attrs["format_version"] = FORMAT_VERSION
    f.attrs["locsolve_version"] = __version__
    f.attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    f.attrs["problem_name"] = p.name
    f.attrs["problem_sha256"] = p.sha256()
    f.attrs["method"] = "bnp"
    f.attrs["status"] = str(result.status)
    f.attrs["parameters"] = json.dumps(result.parameters, sort_keys=True, default=_json_default)
    f.attrs["stop_reason"] = result.stop_reason or ""
    f.attrs["infeasible_reason"] = result.infeasible_reason or ""
    f.attrs["infeasible_points"] = np.asarray(result.infeasible_points, dtype=np.int64)
    f.attrs["looks_continuous"] = bool(result.looks_continuous)
    f.attrs["continuum"] = result.continuum or ""


def _write_problem(f: Writer, p: Problem) -> None:
    """/problem: the points, the source, the bounds, the measured pairs, the orientations
    and the angles."""
    g = f.create_group("problem")
    g.attrs["dimension"] = p.dimension
    g.create_dataset("points", data=np.array(p.labels, dtype=object), dtype=_STR)
    g.create_dataset("source", data=p.source_text or "", dtype=_STR)
    g.create_dataset("lower", data=p.lower)
    g.create_dataset("upper", data=p.upper)
    g.create_dataset("measured", data=p.measured)
    if p.orientations:
        g.create_dataset("orientation_faces", data=np.array([o.face for o in p.orientations]))
        g.create_dataset("orientation_apexes", data=np.array([o.apexes for o in p.orientations]))
        g.create_dataset("orientation_signs", data=np.array([o.sign for o in p.orientations]))
    _write_angles(g, p)


def _write_boxes(f: Writer, result, n: int) -> None:
    """/smoothed and /reduced (NaN for a box emptied before), and /tolerances where the
    result has them."""
    for name, box in (("smoothed", result.smoothed), ("reduced", result.reduced)):
        g = f.create_group(name)
        if box is None:  # emptied before: store NaN so readers see "no box"
            box = (np.full((n, n), np.nan), np.full((n, n), np.nan))
        g.create_dataset("lower", data=box[0])
        g.create_dataset("upper", data=box[1])

    if getattr(result, "tolerances", None) is not None:  # an addition within format_version 1
        f.create_dataset("tolerances", data=np.asarray(result.tolerances, dtype=float))


def _write_solutions(f: Writer, result) -> None:
    """/solutions: each solution's box, coordinates, residual, signs, certificate, proof,
    spread, estimate and radius."""
    p = result.problem
    n, q = p.n, p.dimension
    k = len(result.solutions)
    g = f.create_group("solutions")
    sols = result.solutions
    g.create_dataset("lower", data=np.array([s.lower for s in sols]).reshape(k, n, n))
    g.create_dataset("upper", data=np.array([s.upper for s in sols]).reshape(k, n, n))
    g.create_dataset("coordinates", data=np.array([s.coordinates for s in sols]).reshape(k, n, q))
    g.create_dataset("residual", data=np.array([s.residual for s in sols], dtype=float))
    g.create_dataset("boxes", data=np.array([s.boxes for s in sols], dtype=np.int64))
    nsig = len(p.orientations)
    g.create_dataset("signs", data=np.array([s.signs for s in sols], dtype=np.int8).reshape(k, nsig))
    # certificates (certify/certificate.py): an addition within format_version 1
    g.create_dataset("certified", data=np.array([s.certified for s in sols], dtype=object),
                     shape=(k,), dtype=_STR)
    g.create_dataset("certified_reason",
                     data=np.array([s.certified_reason for s in sols], dtype=object),
                     shape=(k,), dtype=_STR)
    g.create_dataset("certified_radius",
                     data=np.array([s.certified_radius for s in sols], dtype=float))
    # why each is one solution ("unique", "narrow"; "": a region that may hold more)
    g.create_dataset("proof", data=np.array([s.proof for s in sols], dtype=object),
                     shape=(k,), dtype=_STR)
    # per point of a region: how far it can move in its box (NaN: not computed), and the
    # two points that fix the frame of that bound (-1: none)
    g.create_dataset("spread", data=np.array(
        [np.full(n, np.nan) if s.spread is None else s.spread for s in sols],
        dtype=float).reshape(k, n))
    g.create_dataset("spread_frame", data=np.array(
        [(-1, -1) if s.spread_frame is None else s.spread_frame for s in sols],
        dtype=np.int64).reshape(k, 2))
    # the best estimate and each point's uncertainty (locsolve/estimate.py,
    # locsolve/uncertainty.py): additions within format_version 1, NaN where not computed
    def stack(name, shape):
        return np.array([np.full(shape, np.nan) if getattr(s, name, None) is None
                         else getattr(s, name) for s in sols], dtype=float).reshape(k, *shape)

    g.create_dataset("estimate", data=stack("estimate", (n, q)))
    g.create_dataset("estimate_cost", data=np.array(
        [getattr(s, "estimate_cost", np.nan) for s in sols], dtype=float).reshape(k))
    g.create_dataset("radius", data=stack("radius", (n,)))
    g.create_dataset("radius_inner", data=stack("radius_inner", (n,)))
    # the frame of the radius: -2 the anchors' frame, else up to three points (-1: none)
    g.create_dataset("radius_frame", data=np.array(
        [_frame_row(getattr(s, "radius_frame", None)) for s in sols],
        dtype=np.int64).reshape(k, 3))


def _write_stats(f: Writer, st: Stats) -> None:
    """/stats: the search's counts and seconds, as attributes."""
    g = f.create_group("stats")
    for key in Stats.COUNTS:
        g.attrs[key] = int(getattr(st, key))
    g.attrs["seconds"] = float(st.seconds)


def _write_tree(f: Writer, t: list[TreeNode], n: int) -> None:
    """/tree: the search tree's parents, depths, kinds and boxes (gzip-compressed)."""
    g = f.create_group("tree")
    m = len(t)
    g.create_dataset("parent", data=np.array([x.parent for x in t], dtype=np.int64))
    g.create_dataset("depth", data=np.array([x.depth for x in t], dtype=np.int64))
    g.create_dataset("kind", data=np.array([x.kind for x in t], dtype=object), dtype=_STR)
    g.create_dataset("lower", data=np.array([x.lower for x in t]).reshape(m, n, n),
                     compression="gzip")
    g.create_dataset("upper", data=np.array([x.upper for x in t]).reshape(m, n, n),
                     compression="gzip")


def _points(attrs) -> tuple[int, ...]:
    """The ``infeasible_points`` attribute (absent in files of earlier versions: none)."""
    return tuple(int(i) for i in np.atleast_1d(attrs.get("infeasible_points", ())))


def _text(value) -> str:
    return value.decode("utf-8") if isinstance(value, bytes) else str(value)


def read_result(path: str | os.PathLike) -> Result:
    """Read a result file back into a :class:`~locsolve.result.Result` (its ``problem``
    rebuilt from the stored source, or from the stored arrays when there is none; the file's
    own attributes in ``Result.file``).

    Raises :class:`ResultFileError` (one line, naming the file) for anything that is not a
    readable locsolve result file.
    """
    path = str(path)
    if os.path.isdir(path):
        raise ResultFileError("is a folder, not a result file", path=path, field="file")
    if not os.path.exists(path):
        raise ResultFileError("no such file", path=path, field="file")
    if not os.path.isfile(path):  # a FIFO or a device: HDF5 would block or fail obscurely
        raise ResultFileError("not a regular file", path=path, field="file")
    if not os.access(path, os.R_OK):
        raise ResultFileError("permission denied", path=path, field="file")
    try:
        f = h5py.File(path, "r")
    except OSError:
        raise ResultFileError("not an HDF5 file", path=path, field="file") from None
    with f:
        if _text(f.attrs.get("format", "")) != FORMAT:
            raise ResultFileError("HDF5 file without format = locsolve-result", path=path,
                                  field="format")
        version = int(f.attrs.get("format_version", 0))
        if version > FORMAT_VERSION:
            raise ResultFileError(f"result format version {version} is newer than this "
                                  f"locsolve reads ({FORMAT_VERSION})", path=path,
                                  field="format_version")
        try:
            return _result(f)
        except KeyError as err:
            raise ResultFileError(f"missing part of a result file: {err}", path=path,
                                  field="layout") from None
        except (IndexError, ValueError, TypeError) as err:
            raise ResultFileError(f"damaged result file ({type(err).__name__}: {err})",
                                  path=path, field="layout") from None


def _box(g) -> tuple[np.ndarray, np.ndarray] | None:
    lo, hi = g["lower"][()], g["upper"][()]
    return None if np.isnan(lo).all() else (lo, hi)


def _frame_row(frame) -> list[int]:
    if frame is None:
        return [-1, -1, -1]
    if len(frame) == 0:
        return [-2, -1, -1]
    return (list(frame) + [-1, -1, -1])[:3]


def _frame_of(row) -> tuple[int, ...] | None:
    if row[0] == -2:
        return ()
    if row[0] < 0:
        return None
    return tuple(int(x) for x in row if x >= 0)


def _nan_none(a):
    return None if np.isnan(a).all() else a


def _write_angles(g: Writer, p: Problem) -> None:
    """/problem/angle_*: every angle the solver read, the problem's and its bearings' (an
    addition within format_version 1; docs/results-format.md)."""
    from locsolve.angles import from_bearings

    own, made = tuple(p.angles), from_bearings(p)
    angles = own + made
    if not angles:
        return
    g.create_dataset("angle_points", data=np.array(
        [(a.at, *a.between) for a in angles], dtype=np.int64).reshape(len(angles), 3))
    g.create_dataset("angle_lower", data=np.array([a.lower for a in angles], dtype=float))
    g.create_dataset("angle_upper", data=np.array([a.upper for a in angles], dtype=float))
    g.create_dataset("angle_signed", data=np.array([a.signed for a in angles], dtype=bool))
    g.create_dataset("angle_from_bearings", data=np.array(
        [False] * len(own) + [True] * len(made), dtype=bool))


def _read_angles(g) -> tuple[Angle, ...]:
    """The problem's own angles of /problem/angle_* (those from bearings left out)."""
    if "angle_points" not in g:
        return ()
    pts, lo, hi = g["angle_points"][()], g["angle_lower"][()], g["angle_upper"][()]
    signed, made = g["angle_signed"][()], g["angle_from_bearings"][()]
    if not (len(pts) == len(lo) == len(hi) == len(signed) == len(made)):
        raise ValueError("the /problem/angle_* datasets differ in length")
    return tuple(Angle(int(p[0]), (int(p[1]), int(p[2])), float(a), float(b), bool(s))
                 for p, a, b, s, m in zip(pts, lo, hi, signed, made) if not m)


def _problem(f) -> Problem:
    g = f["problem"]
    source = _text(g["source"][()])
    if source:  # a file without a name key is named by its stem, which the text lacks
        p = loads_problem(source)
        p.name = _text(f.attrs.get("problem_name", p.name))
        return p
    labels = tuple(_text(x) for x in g["points"][()])
    lower, upper, measured = g["lower"][()], g["upper"][()], g["measured"][()]
    free = ~measured & ~np.eye(len(labels), dtype=bool)
    orientations: tuple[Orientation, ...] = ()
    if "orientation_faces" in g:
        if not (len(g["orientation_faces"]) == len(g["orientation_apexes"])
                == len(g["orientation_signs"])):
            raise ValueError("the /problem/orientation_* datasets differ in length")
        orientations = tuple(
            Orientation(tuple(int(i) for i in face), tuple(int(i) for i in apexes), int(sign))
            for face, apexes, sign in zip(g["orientation_faces"][()],
                                          g["orientation_apexes"][()],
                                          g["orientation_signs"][()]))
    return Problem(labels, int(g.attrs["dimension"]), lower, upper, measured,
                   math.sqrt(float(upper[free].max())) if free.any() else 0.0,
                   name=_text(f.attrs.get("problem_name", "problem")),
                   orientations=orientations, angles=_read_angles(g))


def _write_components(f: Writer, result, q: int) -> None:
    """/components (docs/results-format.md): an addition within format_version 1."""
    g = f.create_group("components")
    g.attrs["count"] = len(result.components)
    g.create_dataset("determined", data=np.array(result.determined(), dtype=bool))
    for j, c in enumerate(result.components):
        h = g.create_group(str(j))
        h.attrs["status"] = str(c.status)
        h.attrs["stop_reason"] = c.stop_reason or ""
        h.attrs["infeasible_reason"] = c.infeasible_reason or ""
        h.attrs["infeasible_points"] = np.asarray(c.infeasible_points, dtype=np.int64)
        h.attrs["solved"] = bool(c.solved)
        h.attrs["twins_per_solution"] = int(getattr(c, "twins", 1))
        p, k = len(c.points), len(c.solutions)
        h.create_dataset("points", data=np.array(c.points, dtype=np.int64))
        h.create_dataset("lower", data=np.array([s.lower for s in c.solutions]).reshape(k, p, p))
        h.create_dataset("upper", data=np.array([s.upper for s in c.solutions]).reshape(k, p, p))
        h.create_dataset("coordinates",
                         data=np.array([s.coordinates for s in c.solutions]).reshape(k, p, q))
        h.create_dataset("residual", data=np.array([s.residual for s in c.solutions], dtype=float))
        st = h.create_group("stats")
        for key in Stats.COUNTS:
            st.attrs[key] = int(getattr(c.stats, key))
        st.attrs["seconds"] = float(c.stats.seconds)


def _read_components(f) -> list[Component] | None:
    if "components" not in f:
        return None
    g = f["components"]
    out = []
    for j in range(int(g.attrs["count"])):
        h = g[str(j)]
        sols = [Solution(lo, hi, x, float(r), ()) for lo, hi, x, r in zip(
            h["lower"][()], h["upper"][()], h["coordinates"][()], h["residual"][()])]
        st = h["stats"].attrs
        stats = Stats(**{k: int(st.get(k, 0)) for k in Stats.COUNTS},
                      seconds=float(st.get("seconds", 0.0)))
        out.append(Component(tuple(int(i) for i in h["points"][()]), Status(_text(h.attrs["status"])),
                             sols, stats, stop_reason=_text(h.attrs["stop_reason"]) or None,
                             infeasible_reason=_text(h.attrs["infeasible_reason"]) or None,
                             infeasible_points=_points(h.attrs),
                             solved=bool(h.attrs["solved"]),
                             twins=int(h.attrs.get("twins_per_solution", 1))))
    return out


def _write_ambiguities(f: Writer, result) -> None:
    """``/ambiguities/J/points`` and ``/ambiguities/J/hinge`` (labels), one group per flip;
    a pinned flip also ``/ambiguities/J/pin`` (its hinge, moving and rest point) with the
    attribute ``pin_proven``, and the group the attribute ``twins_per_solution``."""
    flips = getattr(result, "ambiguities", None) or []
    if not flips:
        return
    labels = result.problem.labels
    g = f.create_group("ambiguities")
    g.attrs["count"] = len(flips)
    g.attrs["twins_per_solution"] = int(getattr(result, "twins", 1))
    pins = {p.flip: (p, proven) for p, proven in
            zip(getattr(result, "pins", None) or [], getattr(result, "pins_proven", None) or [])}

    def labelled(h, name, idx) -> None:
        h.create_dataset(name, data=np.array([labels[i] for i in idx], dtype=object),
                         shape=(len(idx),), dtype=_STR)

    for j, fl in enumerate(flips):
        h = g.create_group(str(j))
        for name in ("points", "hinge"):
            labelled(h, name, getattr(fl, name))
        if j in pins:
            labelled(h, "pin", pins[j][0].points)
            h.attrs["pin_proven"] = bool(pins[j][1])


def _read_ambiguities(f, labels) -> list:
    from locsolve.flips import Flip
    if "ambiguities" not in f:
        return []
    g = f["ambiguities"]
    index = {name: i for i, name in enumerate(labels)}
    return [Flip(points=tuple(index[_text(x)] for x in g[str(j)]["points"][()]),
                 hinge=tuple(index[_text(x)] for x in g[str(j)]["hinge"][()]))
            for j in range(int(g.attrs["count"]))]


def _read_pins(f, labels) -> tuple[list, list[bool]]:
    """The pinned flips of ``/ambiguities`` (files without pins: none)."""
    from locsolve.flips import Pin
    if "ambiguities" not in f:
        return [], []
    g = f["ambiguities"]
    index = {name: i for i, name in enumerate(labels)}
    pins, proven = [], []
    for j in range(int(g.attrs["count"])):
        h = g[str(j)]
        if "pin" in h:
            pts = tuple(index[_text(x)] for x in h["pin"][()])
            pins.append(Pin(j, pts[:-2], pts[-2], pts[-1]))
            proven.append(bool(h.attrs["pin_proven"]))
    return pins, proven


def _result(f) -> Result:
    problem = _problem(f)
    s = f["solutions"]
    k = s["coordinates"].shape[0]
    # files written before certificates: nothing recorded, so nothing proved
    certified = ([_text(x) for x in s["certified"][()]] if "certified" in s else ["no"] * k)
    reasons = ([_text(x) for x in s["certified_reason"][()]] if "certified_reason" in s
               else ["not recorded (a file written before certificates)"] * k)
    radii = (s["certified_radius"][()] if "certified_radius" in s else np.full(k, np.nan))
    # files written before proofs: nothing recorded, so each is a region that may hold more
    proofs = [_text(x) for x in s["proof"][()]] if "proof" in s else [""] * k
    spreads = s["spread"][()] if "spread" in s else np.full((k, problem.n), np.nan)
    frames = s["spread_frame"][()] if "spread_frame" in s else np.full((k, 2), -1)
    q = problem.dimension
    estimates = s["estimate"][()] if "estimate" in s else np.full((k, problem.n, q), np.nan)
    costs = s["estimate_cost"][()] if "estimate_cost" in s else np.full(k, np.nan)
    outer = s["radius"][()] if "radius" in s else np.full((k, problem.n), np.nan)
    inner = s["radius_inner"][()] if "radius_inner" in s else np.full((k, problem.n), np.nan)
    rframes = s["radius_frame"][()] if "radius_frame" in s else np.full((k, 3), -1)
    solutions = [
        Solution(s["lower"][j], s["upper"][j], s["coordinates"][j], float(s["residual"][j]),
                 tuple(int(x) for x in s["signs"][j]), int(s["boxes"][j]),
                 certified=certified[j], certified_reason=reasons[j],
                 certified_radius=float(radii[j]), proof=proofs[j],
                 spread=None if np.isnan(spreads[j]).all() else spreads[j],
                 spread_frame=None if frames[j][0] < 0 else (int(frames[j][0]),
                                                             int(frames[j][1])),
                 estimate=_nan_none(estimates[j]), estimate_cost=float(costs[j]),
                 radius=None if np.isnan(outer[j]).all() else outer[j],
                 radius_inner=_nan_none(inner[j]), radius_frame=_frame_of(rframes[j]))
        for j in range(k)
    ]
    stats = Stats(**{k: int(f["stats"].attrs.get(k, 0)) for k in Stats.COUNTS},
                  seconds=float(f["stats"].attrs["seconds"]))
    tree = None
    if "tree" in f:
        t = f["tree"]
        tree = [TreeNode(int(p), int(d), _text(k), lo, hi) for p, d, k, lo, hi in zip(
            t["parent"][()], t["depth"][()], t["kind"][()], t["lower"][()], t["upper"][()])]
    parameters = json.loads(_text(f.attrs.get("parameters", "{}")))
    attrs = {k: (_text(v) if isinstance(v, (str, bytes)) else v) for k, v in f.attrs.items()}
    pins, pins_proven = _read_pins(f, problem.labels)
    return Result(
        problem=problem,
        status=Status(_text(f.attrs["status"])),
        solutions=solutions,
        stats=stats,
        smoothed=_box(f["smoothed"]),
        reduced=_box(f["reduced"]),
        parameters=parameters,
        tree=tree,
        stop_reason=_text(f.attrs.get("stop_reason", "")) or None,
        infeasible_reason=_text(f.attrs.get("infeasible_reason", "")) or None,
        infeasible_points=_points(f.attrs),
        looks_continuous=bool(f.attrs.get("looks_continuous", False)),
        continuum=_text(f.attrs.get("continuum", "")) or None,
        tolerance=float(parameters.get("tolerance", 0.0)),
        tolerances=f["tolerances"][()] if "tolerances" in f else None,
        file=attrs,
        components=_read_components(f),
        ambiguities=_read_ambiguities(f, problem.labels),
        pins=pins,
        pins_proven=pins_proven,
    )
