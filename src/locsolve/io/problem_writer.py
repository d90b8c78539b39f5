""":class:`Problem` -> canonical problem-file YAML, and atomic writing.

The canonical form lists every measured pair as ``{pair: [a, b], squared: [lo, hi]}`` (floats
are written with ``repr``, so they load back bit for bit), angles in radians, signs as words.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
import yaml

from locsolve.io.atomic import atomic_path
from locsolve.io.problem_file import loads_problem
from locsolve.problem import SIGN_WORDS, Problem, check_problem


class _Flow(list):
    """A list written on one line: [a, b]."""


class _FlowMap(dict):
    """A mapping written on one line: {pair: [a, b], squared: [..]}."""


class _Dumper(yaml.SafeDumper):
    def ignore_aliases(self, data: Any) -> bool:
        return True


_ODD_BREAKS = ("\r", "\x85", "\u2028", "\u2029")


def _represent_str(dumper: yaml.SafeDumper, value: str) -> yaml.Node:
    # PyYAML folds \x85 and friends inside plain or single-quoted text into spaces (they are
    # YAML line breaks); double quotes escape them, so the text loads back unchanged
    style: str | None
    if any(ch in value for ch in _ODD_BREAKS):
        style = '"'
    else:
        style = "|" if "\n" in value else None
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(_Flow, lambda d, v: d.represent_sequence(
    "tag:yaml.org,2002:seq", list(v), flow_style=True))
_Dumper.add_representer(_FlowMap, lambda d, v: d.represent_mapping(
    "tag:yaml.org,2002:map", dict(v), flow_style=True))
_Dumper.add_representer(str, _represent_str)


def _plain(value: Any) -> Any:
    """numpy scalars and containers -> plain Python for the YAML writer."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return _Flow(_plain(v) for v in value)
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def _floats(values: Any) -> _Flow:
    return _Flow(float(v) for v in values)


def dump_problem(problem: Problem) -> str:
    """Canonical YAML for ``problem``; ``loads_problem(dump_problem(p))`` equals ``p``."""
    check_problem(problem)
    from locsolve.anchors import fold

    problem = fold(problem)  # canonical: the anchors' pairs as a file reads them back
    labels = list(problem.labels)
    doc: dict[str, Any] = {"locsolve": 1, "name": problem.name}
    if problem.description:
        doc["description"] = problem.description
    doc["dimension"] = int(problem.dimension)
    doc["points"] = _Flow(labels)
    doc["unknown_max"] = float(problem.unknown_max)
    if problem.sigma_factor != 3.0:
        doc["sigma_factor"] = float(problem.sigma_factor)
    added = problem.anchor_pairs
    doc["distances"] = []
    for i, k in problem.measured_pairs():
        if added is not None and added[i, k]:
            continue  # folded from the anchors: they come back from the anchors
        entry = _FlowMap(pair=_Flow([labels[i], labels[k]]),
                         squared=_floats([problem.lower[i, k], problem.upper[i, k]]))
        if problem.sigma is not None and not np.isnan(problem.sigma[i, k]):
            entry["sigma"] = float(problem.sigma[i, k])
        doc["distances"].append(entry)
    if problem.orientations:
        doc["orientations"] = [
            _FlowMap(face=_Flow(labels[i] for i in o.face),
                     apexes=_Flow(labels[i] for i in o.apexes), sign=SIGN_WORDS[o.sign])
            for o in problem.orientations
        ]
    if problem.directions:
        doc["directions"] = []
        for d in problem.directions:
            entry = _FlowMap(pair=_Flow(labels[i] for i in d.pair))
            if problem.dimension == 3:
                assert d.azimuth is not None and d.elevation is not None  # check_problem above
                entry.update(azimuth=float(d.azimuth), elevation=float(d.elevation))
            else:
                assert d.angle is not None  # check_problem above: a 2-D direction has an angle
                entry.update(angle=float(d.angle))
            entry["unit"] = "rad"
            if d.sigma is not None:
                entry["sigma"] = float(d.sigma)
            doc["directions"].append(entry)
    if problem.bearings:
        doc["bearings"] = []
        for b in problem.bearings:
            entry = _FlowMap(pair=_Flow(labels[i] for i in b.pair), angle=float(b.angle), unit="rad")
            if b.sigma is not None:
                entry["sigma"] = float(b.sigma)
            doc["bearings"].append(entry)
    if problem.angles:
        doc["angles"] = []
        for a in problem.angles:
            entry = _FlowMap(at=labels[a.at], between=_Flow(labels[i] for i in a.between),
                             range=_Flow([float(a.lower), float(a.upper)]), unit="rad")
            if a.signed:
                entry["signed"] = True
            if a.sigma is not None:
                entry["sigma"] = float(a.sigma)
            doc["angles"].append(entry)
    if problem.anchors:
        doc["anchors"] = {
            labels[i]: (_FlowMap(at=_floats(problem.anchors[i]),
                                 sigma=float(problem.anchor_sigma[i]))
                        if i in problem.anchor_sigma else _floats(problem.anchors[i]))
            for i in sorted(problem.anchors)}
    if problem.truth is not None:
        doc["truth"] = {labels[i]: _floats(row) for i, row in enumerate(np.asarray(problem.truth))
                        if not np.isnan(row).all()}
    if problem.solver:
        doc["solver"] = _plain(problem.solver)
    if problem.expect:
        doc["expect"] = _plain(problem.expect)
    if not doc["distances"]:
        del doc["distances"]
    return yaml.dump(doc, Dumper=_Dumper, sort_keys=False, default_flow_style=False,
                     allow_unicode=True, width=100)


def write_problem(problem: Problem, path: str | os.PathLike[str], option: str | None = None) -> None:
    """Write ``problem`` to ``path`` atomically: a temporary file in the same folder, renamed
    over ``path`` once complete, so ``path`` never holds a half-written file (a failed write
    raises :class:`~locsolve.errors.OutputError` naming ``path`` and ``option``).  The text
    is loaded back before writing, so an invalid problem never reaches the disk."""
    target = os.fspath(path)
    text = dump_problem(problem)
    loads_problem(text, target)
    with atomic_path(target, option) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="\n") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
