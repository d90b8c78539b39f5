"""Scenarios with truth: random networks (Baechler et al. 2018, Sec. 5), measurement campaigns
in a room, and fresh noisy draws of them.

:func:`network` places N points uniformly in a square or cube of side ``square``, measures the
pairs of a random geometric graph (sensing ``radius``; every pair when None) and derives from
the truth: ranges ``value +- 3 sigma`` (as squared bounds, the lower end clipped at 0),
orientation signs for a fraction of random (face, apex pair) choices, bearings in random local
frames (2-D, both ends of each measured pair) and common-frame directions.  Unmeasured pairs
get ``[0, unknown_max^2]`` with ``unknown_max`` the diagonal of the square.  Each measured
range is rounded outward by one unit in the last place, and a range that contains the truth
in exact arithmetic (the noise is within 3 sigma) is stretched to the truth's squared distance
as computed from the coordinates, so that the written file, read back, has its truth inside
its ranges (``locsolve info`` says so).  Without distance noise the truth is put on a
power-of-2 grid (:func:`on_grid`, a move of at most 2^-21 of the square) and the ranges have
zero width: every squared distance of the truth exactly, however it is computed (consistent
exact data, which the solver can certify).

Distance noise and outliers (:func:`noisy_reads`, :func:`misread`: a truncated Gaussian by
default, and Laplace misreads of a fraction of the ranges) are drawn by :mod:`locsolve.noise`.

:func:`campaign` is a measurement campaign: robots moving in a room range the landmarks on its
walls (the anchors) and each other, and in 2-D may take bearings of what they range in their own
frames (:mod:`locsolve.campaign`, see its docstring); :func:`tables` gives the CSV tables
``locsolve convert`` reads back (ranges, anchors and truth: no bearings;
:mod:`locsolve.io.table_writer`).

Requests above :func:`check_request`'s limits are refused (:class:`OptionError`) before
anything is allocated (:mod:`locsolve.scenario_limits`).

:func:`redraw` keeps a problem's truth, measured pairs, orientation signs and which pairs have
bearings or directions, and draws new noisy measurements (``compare --trials``), truncated or
not and with outliers as :func:`network` draws them (pairs folded from anchors keep their
ranges: they are no measurements); :func:`draw` does the same and also returns the raw noisy
distances, whose range midpoint differs from the value when the range was clipped at 0 (the
protocol of Baechler et al. 2018 uses the values), and the misread pairs.

This module is the façade of scenario generation: every name above (and the limits, noise
models and campaign steps of those modules) is importable as ``locsolve.generate.NAME``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np

from locsolve.angles import wrap
from locsolve.campaign import (
    BEARING_SIGMA,
    ROOMS,
    TURN,
    WALL_MARGIN,
    campaign,
    check_campaign,
    landmark_positions,
    pose_bearings,
    robot_walk,
)
from locsolve.embed import realized_signs
from locsolve.errors import OptionError
from locsolve.io.problem_file import MAX_DIMENSION, as_problem
from locsolve.io.table_writer import TABLES, range_reads, tables, write_tables
from locsolve.noise import (
    MISREAD_TRIES,
    NOISE_MODELS,
    OUTLIER_SCALE,
    RANGE_SIGMAS,
    _measure,
    _squared,
    check_noise,
    misread,
    misread_count,
    misread_pairs,
    misread_text,
    noise_text,
    noisy_reads,
)
from locsolve.problem import Bearing, Direction, Orientation, Problem
from locsolve.scenario_limits import (
    MAX_NODES,
    MAX_ORIENTATIONS,
    MAX_SPAN,
    check_request,
    orientation_choices,
)

__all__ = [
    "BEARING_SIGMA", "GRID_BITS", "MAX_DIMENSION", "MAX_NODES", "MAX_ORIENTATIONS", "MAX_SPAN",
    "MISREAD_TRIES", "NOISE_MODELS", "OUTLIER_SCALE", "RANGE_SIGMAS", "ROOMS", "TABLES", "TURN",
    "WALL_MARGIN", "Draw", "OptionError", "campaign", "check_campaign", "check_noise",
    "check_request", "draw", "framework", "henneberg", "landmark_positions", "misread",
    "misread_count", "misread_pairs", "misread_text", "network", "noise_text", "noisy_reads",
    "on_grid", "orientation_choices", "orientation_signs", "pose_bearings", "range_reads",
    "redraw", "robot_walk", "tables", "write_tables",
]


#: bits of a coordinate on the grid of exact data (squares and Gram products stay exact)
GRID_BITS = 20


def on_grid(x: np.ndarray, span: float) -> np.ndarray:
    """``x`` rounded to a power-of-2 grid of about ``span * 2**-GRID_BITS``: coordinates of at
    most 21 bits, so every squared distance, computed from differences or from Gram products,
    is a float exactly and exact data (zero-width ranges) hold the truth whichever way it is
    evaluated."""
    grid = 2.0 ** (math.floor(math.log2(span)) - GRID_BITS)
    return np.round(x / grid) * grid


@dataclass(frozen=True)
class Draw:
    """A problem with fresh noisy measurements, and the raw noisy distances behind its ranges."""

    problem: Problem
    #: (n, n) noisy distances for measured pairs (may be negative for large noise), NaN elsewhere
    distances: np.ndarray
    #: the misread pairs ``(i, k)``, ``i < k`` (outliers; empty without)
    misread: tuple[tuple[int, int], ...] = ()


def draw(
    problem: Problem | str,
    *,
    noise_distance: float,
    noise_angle: float,
    rng: np.random.Generator,
    noise: str = "truncated",
    outliers: float = 0.0,
    outlier_scale: float | None = None,
) -> Draw:
    """New measurements for the same truth and measured pairs (see the module docstring);
    ``problem``: a problem or the path of its file.  ``noise``: one of :data:`NOISE_MODELS`;
    ``outliers``: the fraction of the ranges misread (:func:`misread`, reads in ``[0,
    unknown_max]``), by an error of scale ``outlier_scale`` (needed when ``outliers`` > 0).
    Each range's sigma (``noise_distance``; none for exact data) is in ``Problem.sigma``."""
    problem = as_problem(problem)
    if problem.truth is None:
        raise ValueError("redrawing measurements needs a problem with truth")
    check_noise(noise, outliers, outlier_scale)
    x = np.asarray(problem.truth, dtype=np.float64)
    n, q = x.shape
    folded = problem.anchor_pairs
    ranged = problem.measured if folded is None else problem.measured & ~folded
    i, k = np.nonzero(np.triu(ranged, 1))
    true_s = _squared(x, i, k)
    sd = np.full(len(i), float(noise_distance))
    noisy, low, high, bad = _measure(true_s, sd, rng, noise=noise, nonnegative=False,
                                     outliers=outliers, outlier_scale=outlier_scale,
                                     span=problem.unknown_max)
    unknown = problem.unknown_max**2
    lower = np.zeros((n, n))
    upper = np.full((n, n), unknown)
    np.fill_diagonal(upper, 0.0)
    if folded is not None:  # the anchors' pairs are no measurements: they keep their ranges
        lower[folded], upper[folded] = problem.lower[folded], problem.upper[folded]
    lower[i, k] = lower[k, i] = low
    upper[i, k] = upper[k, i] = high
    distances = np.full((n, n), np.nan)
    distances[i, k] = distances[k, i] = noisy
    sigma_d = None
    if noise_distance > 0:
        sigma_d = np.full((n, n), np.nan)
        sigma_d[i, k] = sigma_d[k, i] = noise_distance
    sigma = noise_angle if noise_angle > 0 else None

    directions = problem.directions
    if directions:
        pairs = np.array([d.pair for d in directions], dtype=np.intp)
        v = x[pairs[:, 1]] - x[pairs[:, 0]]
        if q == 2:
            angle = wrap(np.arctan2(v[:, 1], v[:, 0]) + noise_angle * rng.standard_normal(len(pairs)))
            directions = tuple(Direction(pair=tuple(p), angle=float(a), sigma=sigma)
                               for p, a in zip(pairs.tolist(), angle))
        else:
            jitter = noise_angle * rng.standard_normal((len(pairs), 2))
            azimuth = wrap(np.arctan2(v[:, 1], v[:, 0]) + jitter[:, 0])
            elevation = np.arcsin(np.clip(v[:, 2] / np.linalg.norm(v, axis=1), -1.0, 1.0)) + jitter[:, 1]
            directions = tuple(
                Direction(pair=tuple(p), azimuth=float(a), elevation=float(e), sigma=sigma)
                for p, a, e in zip(pairs.tolist(), azimuth, elevation)
            )

    bearings = problem.bearings
    if bearings:
        frames: np.ndarray = rng.uniform(-np.pi, np.pi, n)  # type: ignore[assignment]  # stubs: n is Any
        pairs = np.array([b.pair for b in bearings], dtype=np.intp)
        v = x[pairs[:, 1]] - x[pairs[:, 0]]
        angle = np.arctan2(v[:, 1], v[:, 0]) - frames[pairs[:, 0]]
        angle = wrap(angle + noise_angle * rng.standard_normal(len(pairs)))
        bearings = tuple(Bearing(pair=tuple(p), angle=float(a), sigma=sigma)
                         for p, a in zip(pairs.tolist(), angle))

    new = replace(problem, lower=lower, upper=upper, directions=directions, bearings=bearings,
                  sigma=sigma_d, sigma_factor=RANGE_SIGMAS)
    return Draw(new, distances, tuple((int(i[j]), int(k[j])) for j in bad))


def redraw(problem: Problem | str, *, noise_distance: float, noise_angle: float,
           rng: np.random.Generator, noise: str = "truncated", outliers: float = 0.0,
           outlier_scale: float | None = None) -> Problem:
    """:func:`draw` without the raw distances."""
    return draw(problem, noise_distance=noise_distance, noise_angle=noise_angle, rng=rng,
                noise=noise, outliers=outliers, outlier_scale=outlier_scale).problem


def orientation_signs(
    truth: np.ndarray, fraction: float, rng: np.random.Generator
) -> tuple[Orientation, ...]:
    """Signs from the truth for ``round(fraction * total)`` distinct random (face, apex pair) choices.

    A face is ``dimension`` points, the apexes two others; -1 same side, +1 opposite.  Choices
    with an apex (nearly) on the face's hyperplane are dropped, by the rule the solver reads
    signs with (:func:`locsolve.embed.realized_signs`), so that the truth satisfies every sign.
    """
    n, q = truth.shape
    if fraction <= 0 or n < q + 2:
        return ()
    total = orientation_choices(n, q)
    count = min(total, round(fraction * total))
    chosen: list[tuple[tuple[int, ...], tuple[int, int]]] = []
    if count > total // 2 or total <= 5000:
        everything = [
            (face, apexes)
            for face in combinations(range(n), q)
            for apexes in combinations([p for p in range(n) if p not in face], 2)
        ]
        for index in np.sort(rng.choice(len(everything), size=count, replace=False)):
            chosen.append(everything[index])
    else:
        seen: set[tuple[tuple[int, ...], tuple[int, int]]] = set()
        while len(chosen) < count:
            points = rng.choice(n, size=q + 2, replace=False)
            face = tuple(sorted(points[:q].tolist()))
            apexes = tuple(sorted(points[q:].tolist()))
            if (face, apexes) not in seen:
                seen.add((face, apexes))
                chosen.append((face, apexes))
    if not chosen:
        return ()
    face_rows = np.array([c[0] for c in chosen], dtype=np.intp)
    apex_rows = np.array([c[1] for c in chosen], dtype=np.intp)
    sign = realized_signs(truth, face_rows, apex_rows)
    return tuple(
        Orientation(face=tuple(f), apexes=tuple(a), sign=int(s))
        for f, a, s in zip(face_rows.tolist(), apex_rows.tolist(), sign.tolist())
        if s != 0
    )


def _description(nodes: int, dim: int, *, radius, square, orient_fraction, bearings, directions,
                 noise_distance, noise_angle, noise="truncated", misread=(),
                 outlier_scale=None) -> str:
    """What the network is, naming only what was set (no "radius None")."""
    shape = "square" if dim == 2 else "cube" if dim == 3 else f"{dim}-D box"
    parts = [f"{nodes} points uniform in a {shape} of side {square:g}",
             "every pair measured" if radius is None else f"pairs within radius {radius:g} measured"]
    parts.append(f"distance noise {noise_distance:g} ({noise_text(noise)})" if noise_distance
                 else "exact distances")
    if orient_fraction:
        parts.append(f"orientation signs for {orient_fraction:g} of the (face, apex pair) choices")
    if directions:
        parts.append("directions both ways" if directions == "both" else "directions")
    if bearings:
        parts.append("bearings")
    if noise_angle and (directions or bearings):
        parts.append(f"angle noise {noise_angle:g} rad")
    if misread:
        parts.append(misread_text(list(misread), outlier_scale))
    return ", ".join(parts)


def _template(measured: np.ndarray, dim: int, **fields) -> Problem:
    """A problem of points P1, P2, ... measured on ``measured``, its ranges still to draw."""
    n = len(measured)
    return Problem(labels=tuple(f"P{j + 1}" for j in range(n)), dimension=dim,
                   lower=np.zeros((n, n)), upper=np.zeros((n, n)), measured=measured, **fields)


def network(
    nodes: int,
    dim: int,
    *,
    radius: float | None = None,
    square: float = 1.0,
    orient_fraction: float = 0.0,
    bearings: bool = False,
    directions: bool | str = False,
    noise_distance: float = 0.0,
    noise_angle: float = 0.0,
    noise: str = "truncated",
    outliers: float = 0.0,
    outlier_scale: float | None = None,
    seed: int = 0,
) -> Problem:
    """A random scenario with truth (see the module docstring).

    ``directions``: True for one direction per measured pair (lower index to higher), "both"
    for both ways with independent noise.  ``bearings`` (2-D): both ends of each measured pair.
    ``noise``: one of :data:`NOISE_MODELS`; ``outliers``: the fraction of the ranges misread,
    by an error of scale ``outlier_scale`` (default :data:`OUTLIER_SCALE` times ``square``).
    """
    if nodes < 2:
        raise ValueError("a network needs at least 2 nodes")
    if dim < 1:
        raise ValueError("dimension must be at least 1")
    if bearings and dim != 2:
        raise ValueError("bearings are planar (2-D)")
    if directions and dim not in (2, 3):
        raise ValueError("directions are 2-D or 3-D")
    check_request(nodes, dim, square=square, orient_fraction=orient_fraction,
                  noise_distance=noise_distance)
    check_noise(noise, outliers, outlier_scale)
    scale = OUTLIER_SCALE * square if outlier_scale is None else outlier_scale
    rng = np.random.default_rng(seed)
    truth = rng.uniform(0.0, square, size=(nodes, dim))
    if noise_distance == 0:
        truth = on_grid(truth, square)
    if radius is None:
        measured = np.ones((nodes, nodes), dtype=bool)
    else:  # row by row: (nodes, dim) at a time, not (nodes, nodes, dim)
        rows = np.arange(nodes)
        measured = np.array([np.sqrt(_squared(truth, np.full(nodes, j), rows)) <= radius
                             for j in range(nodes)])
    np.fill_diagonal(measured, False)
    i, k = np.nonzero(np.triu(measured, 1))
    pairs = list(zip(i.tolist(), k.tolist()))
    if directions == "both":
        direction_pairs = [p for a, b in pairs for p in ((a, b), (b, a))]
    elif directions:
        direction_pairs = pairs
    else:
        direction_pairs = []
    bearing_pairs = [p for a, b in pairs for p in ((a, b), (b, a))] if bearings else []
    described = dict(radius=radius, square=square, orient_fraction=orient_fraction,
                     bearings=bearings, directions=directions, noise_distance=noise_distance,
                     noise_angle=noise_angle, noise=noise)
    template = _template(
        measured, dim,
        unknown_max=float(square * math.sqrt(dim)),
        name=f"network-{nodes}-{dim}d-seed{seed}",
        description=_description(nodes, dim, **described),
        orientations=orientation_signs(truth, orient_fraction, rng),
        directions=tuple(Direction(pair=p, angle=0.0, azimuth=0.0, elevation=0.0) for p in direction_pairs),
        bearings=tuple(Bearing(pair=p, angle=0.0) for p in bearing_pairs),
        truth=truth,
    )
    drawn = draw(template, noise_distance=noise_distance, noise_angle=noise_angle, rng=rng,
                 noise=noise, outliers=outliers, outlier_scale=scale)
    if not drawn.misread:
        return drawn.problem
    labels = drawn.problem.labels
    names = [f"{labels[a]}-{labels[b]}" for a, b in drawn.misread]
    return replace(drawn.problem, description=_description(
        nodes, dim, **described, misread=names, outlier_scale=scale))


def henneberg(nodes: int, dim: int, rng: np.random.Generator, *, splits: float) -> list[tuple[int, int]]:
    """The pairs of a random minimally rigid graph (generically: ``dim * nodes - C(dim+1, 2)``
    pairs) grown by Henneberg steps from a ``dim``-clique: each new node either joins ``dim``
    earlier ones (type I) or, with probability ``splits`` once there are ``dim + 1`` earlier
    nodes, replaces a pair (a, b) by joins to a, b and ``dim - 1`` others (type II, an edge
    split: what makes frameworks that trilateration cannot build)."""
    pairs = {(i, k) for i, k in combinations(range(min(dim, nodes)), 2)}
    for v in range(dim, nodes):
        if v > dim and pairs and rng.random() < splits:
            a, b = sorted(pairs)[int(rng.integers(len(pairs)))]
            pairs.discard((a, b))
            others = [u for u in range(v) if u not in (a, b)]
            chosen = [a, b, *rng.choice(others, dim - 1, replace=False).tolist()]
        else:
            chosen = rng.choice(v, min(dim, v), replace=False).tolist()
        pairs.update((int(u), v) for u in chosen)
    return sorted(pairs)


def framework(nodes: int, dim: int, *, splits: float = 0.8, seed: int = 0) -> Problem:
    """A random minimally rigid framework with exact distances: ``nodes`` points uniform in the
    unit square or cube (:func:`on_grid`), the pairs of :func:`henneberg`; the truth included.  Its solutions
    (up to congruence) are the real assembly modes of the framework: typically several, and
    more with more type-II steps."""
    if nodes < dim + 1:
        raise ValueError(f"a rigid framework in {dim}-D needs at least {dim + 1} nodes")
    check_request(nodes, dim)
    rng = np.random.default_rng(seed)
    pairs = henneberg(nodes, dim, rng, splits=splits)
    truth = on_grid(rng.uniform(0.0, 1.0, size=(nodes, dim)), 1.0)
    measured = np.zeros((nodes, nodes), dtype=bool)
    for i, k in pairs:
        measured[i, k] = measured[k, i] = True
    template = _template(
        measured, dim,
        unknown_max=float(math.sqrt(dim)),
        name=f"framework-{nodes}-{dim}d-seed{seed}",
        description=(f"{nodes} points uniform in the unit {'square' if dim == 2 else 'cube'} "
                     f"(on a grid of 2^-{GRID_BITS}), a "
                     f"minimally rigid graph of {len(pairs)} pairs by Henneberg steps "
                     f"(edge splits with probability {splits:g}), exact distances"),
        truth=truth,
    )
    return redraw(template, noise_distance=0.0, noise_angle=0.0, rng=rng)
