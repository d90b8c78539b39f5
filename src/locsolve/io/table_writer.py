""":class:`~locsolve.problem.Problem` -> the CSV tables that ``locsolve convert`` reads back
(:mod:`locsolve.io.table`): ranges with their sigmas, anchors and truth.

:func:`range_reads` recovers each range's read and sigma from the problem (the value it was
drawn around); :func:`tables` writes them, the anchors and the truth as CSV text and
:func:`write_tables` into a folder, each file atomically.  No table carries bearings,
orientation signs, directions or angles.  :func:`locsolve.campaign.campaign` sets its
``unknown_max`` from these reads, as ``locsolve convert`` sets it from the tables.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from locsolve.errors import OutputError
from locsolve.io.atomic import write_text
from locsolve.io.table import axis_names
from locsolve.problem import Problem


def range_reads(problem: Problem) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """The measured pairs that are ranges (not folded from the anchors), in index order, their
    reads and sigmas: the read is the range's upper end less ``sigma_factor`` sigma, the value
    the range was drawn around up to rounding wherever the upper end was not clipped at 0 (a
    read of at least -3 sigma: every campaign read is >= 0, every read of truncated noise is
    at least the distance less 3 sigma).  ValueError when a range has no sigma."""
    folded = problem.anchor_pairs
    pairs = [(i, k) for i, k in problem.measured_pairs()
             if folded is None or not folded[i, k]]
    if problem.sigma is None:
        raise ValueError("the ranges have no sigma")
    i = np.array([a for a, _ in pairs], dtype=np.intp)
    k = np.array([b for _, b in pairs], dtype=np.intp)
    sd = np.asarray(problem.sigma)[i, k]
    if np.isnan(sd).any():
        j = int(np.flatnonzero(np.isnan(sd))[0])
        a, b = pairs[j]
        raise ValueError(f"range {problem.labels[a]}-{problem.labels[b]} has no sigma")
    reads = np.sqrt(problem.upper[i, k]) - problem.sigma_factor * sd
    return pairs, np.maximum(reads, 0.0), sd


#: the files of :func:`tables`, in the order written
TABLES = ("ranges.csv", "anchors.csv", "truth.csv")


def _number(value: float) -> str:
    return repr(float(value))


def tables(problem: Problem) -> dict[str, str]:
    """The CSV tables of a problem whose ranges have sigmas (e.g. a campaign's,
    :func:`locsolve.campaign.campaign`), as ``locsolve convert`` reads them: ``ranges.csv``
    (``a,b,distance,sigma``: each range's read and sigma, :func:`range_reads`), ``anchors.csv``
    (``name,x,y[,z]`` and ``sigma`` when an anchor has one) and ``truth.csv``
    (``name,x,y[,z]``); floats with ``repr`` (17 digits).  The problem read back (``locsolve
    convert ranges.csv --anchors anchors.csv --dimension D``) has these ranges up to rounding
    (and its points in order of first appearance).  Nothing else is written: no table carries
    the problem's bearings (a campaign's ``bearings``), orientation signs, directions or
    angles."""
    labels = problem.labels
    pairs, reads, sds = range_reads(problem)
    out = {"ranges.csv": "a,b,distance,sigma\n" + "".join(
        f"{labels[i]},{labels[k]},{_number(d)},{_number(s)}\n"
        for (i, k), d, s in zip(pairs, reads, sds))}
    axes = axis_names(problem.dimension)
    if problem.anchors:
        with_sigma = bool(problem.anchor_sigma)
        rows = []
        for j in sorted(problem.anchors):
            cells = [labels[j], *(_number(v) for v in problem.anchors[j])]
            if with_sigma:
                cells.append(_number(problem.anchor_sigma[j]) if j in problem.anchor_sigma else "")
            rows.append(",".join(cells) + "\n")
        out["anchors.csv"] = ",".join(["name", *axes] + (["sigma"] if with_sigma else [])) \
            + "\n" + "".join(rows)
    if problem.truth is not None:
        out["truth.csv"] = ",".join(["name", *axes]) + "\n" + "".join(
            ",".join([labels[j], *(_number(v) for v in row)]) + "\n"
            for j, row in enumerate(np.asarray(problem.truth)) if not np.isnan(row).all())
    return out


def write_tables(problem: Problem, folder, option: str | None = "--csv") -> list[str]:
    """Write :func:`tables` into ``folder`` (made if missing), each file atomically; the
    paths written."""
    folder = Path(folder)
    texts = tables(problem)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"cannot make the folder: {err.strerror or err}", path=str(folder),
                          field=option) from None
    return [str(write_text(folder / name, text, option)) for name, text in texts.items()]
