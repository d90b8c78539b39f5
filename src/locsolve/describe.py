"""What a problem holds, as plain JSON-ready data: its description (``locsolve info``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from locsolve.anchors import frame_fixed
from locsolve.angles import all_angles, from_bearings, triples
from locsolve.graph import connected_components, required_rank, rigidity
from locsolve.io import as_problem
from locsolve.problem import SIGN_WORDS, Problem


def truth_violation(problem: Problem) -> float | None:
    """Largest amount (squared-distance units) by which the truth leaves a measured range,
    over pairs whose two points have truth; 0 when inside, None without such pairs."""
    if problem.truth is None:
        return None
    truth = np.asarray(problem.truth, dtype=np.float64)
    known: np.ndarray = ~np.isnan(truth).any(axis=1)  # type: ignore[assignment]  # stubs: may be a scalar
    pairs = [(i, k) for i, k in problem.measured_pairs() if known[i] and known[k]]
    if not pairs:
        return None
    i, k = np.array(pairs).T
    s = ((truth[i] - truth[k]) ** 2).sum(axis=1)
    excess = np.maximum(problem.lower[i, k] - s, s - problem.upper[i, k])
    return float(max(0.0, excess.max()))


#: the rigidity rank test (a dense SVD of the m x q n rigidity matrix) runs by default up to
#: this many unknowns q n: 2000 take about 2.4 s here, 6000 (3000 points in 2-D) 99 s
RIGIDITY_UNKNOWNS = 2400


def describe(problem: Problem | str, *, seed: int = 0, rigidity_test: bool | None = None
             ) -> dict[str, Any]:
    """Counts, the measured ranges, orientations and the measurement graph of ``problem`` (a
    problem or the path of its file).  ``rigidity_test``: run the rank test (True), skip it
    (False) or run it up to :data:`RIGIDITY_UNKNOWNS` unknowns (None); a skipped test leaves
    the graph's ``rigid``, ``rigidity_rank``, ``flexes``, ``pairs_flexes`` and
    ``redundant_pairs`` None and says why in ``rigidity_skipped``.

    ``angles``: ``total`` angle constraints, ``listed`` in the problem's ``angles`` and
    ``from_bearings`` (two bearings taken at one point: :func:`locsolve.angles.from_bearings`).
    The rank test counts every one of them as the search does, so ``rigid``, ``flexes`` and
    ``redundant_pairs`` (measured pairs and angles beyond what rigidity needs) are those of
    the pairs and angles together; ``pairs_flexes``: the flexes of the measured pairs alone."""
    problem = as_problem(problem)
    labels = list(problem.labels)
    n, q = problem.n, problem.dimension
    measured = problem.measured_pairs()
    total = n * (n - 1) // 2
    components = connected_components(problem.measured)
    if rigidity_test is None:
        rigidity_test = q * n <= RIGIDITY_UNKNOWNS
    angles, derived = all_angles(problem), from_bearings(problem)
    rig = pairs_rig = None
    if rigidity_test:
        rig = rigidity(problem.measured, q, seed=seed, angles=triples(angles))
        pairs_rig = rigidity(problem.measured, q, seed=seed) if angles else rig
    truth_labels = None
    if problem.truth is not None:
        rows = ~np.isnan(np.asarray(problem.truth)).any(axis=1)
        truth_labels = [labels[i] for i in np.flatnonzero(rows)]
    return {
        "file": problem.path,
        "sha256": problem.sha256() if problem.source_text else None,
        "name": problem.name,
        "description": problem.description,
        "dimension": q,
        "points": labels,
        "pairs": {"total": total, "measured": len(measured), "unknown": total - len(measured)},
        "unknown_max": problem.unknown_max,
        "distances": [
            {"pair": [labels[i], labels[k]],
             "squared": [float(problem.lower[i, k]), float(problem.upper[i, k])],
             "range": [math.sqrt(problem.lower[i, k]), math.sqrt(problem.upper[i, k])]}
            for i, k in measured
        ],
        "orientations": [
            {"face": [labels[i] for i in o.face], "apexes": [labels[i] for i in o.apexes],
             "sign": o.sign, "meaning": SIGN_WORDS[o.sign]}
            for o in problem.orientations
        ],
        "directions": len(problem.directions),
        "bearings": len(problem.bearings),
        "angles": {"total": len(angles), "listed": len(problem.angles),
                   "from_bearings": len(derived)},
        "anchors": [labels[i] for i in sorted(problem.anchors)],
        # whether the anchors fix the frame, mirror included (dimension + 1 in general position)
        "anchors_fix_frame": frame_fixed(problem),
        # measured pairs that only the anchors' coordinates give (locsolve/anchors.py)
        "anchor_pairs": (0 if problem.anchor_pairs is None
                         else int(np.triu(problem.anchor_pairs, 1).sum())),
        "truth": truth_labels,
        "truth_violation": truth_violation(problem),
        "graph": {
            "connected": len(components) <= 1,
            "components": [[labels[i] for i in c] for c in components],
            "rigid": rig.rigid if rig else None,
            "rigidity_rank": rig.rank if rig else None,
            "required_rank": required_rank(n, q),
            "flexes": rig.flexes if rig else None,
            "pairs_flexes": pairs_rig.flexes if pairs_rig else None,
            "redundant_pairs": rig.redundant if rig else None,
            "rigidity_skipped": None if rig else (
                "not asked for" if q * n <= RIGIDITY_UNKNOWNS else
                f"{q * n} unknowns, above {RIGIDITY_UNKNOWNS}: the rank test is a dense SVD "
                f"of the {len(measured) + len(angles)} x {q * n} rigidity matrix"),
            "seed": seed,
        },
        "solver": dict(problem.solver),
        "expect": dict(problem.expect),
    }
