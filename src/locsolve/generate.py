"""Scenarios with truth: random networks (Baechler et al. 2018, Sec. 5) and fresh noisy draws of them.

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

Requests above :func:`check_request`'s limits are refused (:class:`OptionError`) before
anything is allocated.

:func:`redraw` keeps a problem's truth, measured pairs, orientation signs and which pairs have
bearings or directions, and draws new noisy measurements (``compare --trials``);
:func:`draw` does the same and also returns the raw noisy distances, whose range midpoint
differs from the value when the range was clipped at 0 (the protocol of Baechler et al. 2018 uses the values).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import combinations

import numpy as np

from locsolve.angles import wrap
from locsolve.bnp.limits import MAX_POINTS
from locsolve.embed import realized_signs
from locsolve.errors import OptionError
from locsolve.io.problem_file import MAX_DIMENSION, as_problem
from locsolve.problem import Bearing, Direction, Orientation, Problem

#: half-width of a range in standard deviations
RANGE_SIGMAS = 3.0
#: the most nodes of a network: the most points the solver takes (``bnp/limits.py``)
MAX_NODES = MAX_POINTS
#: the most orientation signs of a network (about 6 MB of YAML, well below what the loader
#: reads; the solver checks every sign of every box)
MAX_ORIENTATIONS = 100_000
#: the largest diagonal of the square and distance noise: squared distances stay finite
MAX_SPAN = 1e100


def orientation_choices(nodes: int, dim: int) -> int:
    """(face, apex pair) choices of ``nodes`` points in ``dim`` dimensions."""
    if nodes < dim + 2:
        return 0
    return math.comb(nodes, dim) * math.comb(nodes - dim, 2)


def check_request(nodes: int, dim: int, *, square: float = 1.0, orient_fraction: float = 0.0,
                  noise_distance: float = 0.0) -> None:
    """Refuse a network above the stated limits, before anything is allocated: more than
    :data:`MAX_NODES` nodes (the solver's own limit), a dimension the loader does not read
    (``MAX_DIMENSION``), more than :data:`MAX_ORIENTATIONS` signs, a diagonal or a distance
    noise above :data:`MAX_SPAN` (squares would overflow).  Raises :class:`OptionError`
    naming the option."""
    if nodes > MAX_NODES:
        raise OptionError(f"{nodes:,} nodes: at most {MAX_NODES}, the most points the solver "
                          "takes (locsolve.bnp.limits.MAX_POINTS)", option="--nodes")
    if dim > MAX_DIMENSION:
        raise OptionError(f"dimension {dim:,}: at most {MAX_DIMENSION}, the most a problem file "
                          "may have", option="--dim")
    count = round(orient_fraction * orientation_choices(nodes, dim))
    if count > MAX_ORIENTATIONS:
        raise OptionError(f"{orient_fraction:g} of the {orientation_choices(nodes, dim):,} "
                          f"(face, apex pair) choices of {nodes} points in {dim}-D is "
                          f"{count:,} signs: at most {MAX_ORIENTATIONS:,}", option="--orient-fraction")
    if not square * math.sqrt(dim) <= MAX_SPAN:
        raise OptionError(f"{square:g}: the diagonal of the {dim}-D box is above {MAX_SPAN:g} "
                          "(squared distances would overflow)", option="--square")
    if not noise_distance <= MAX_SPAN:
        raise OptionError(f"{noise_distance:g}: above {MAX_SPAN:g} (squared distances would "
                          "overflow)", option="--noise-distance")


#: bits of a coordinate on the grid of exact data (squares and Gram products stay exact)
GRID_BITS = 20


def on_grid(x: np.ndarray, span: float) -> np.ndarray:
    """``x`` rounded to a power-of-2 grid of about ``span * 2**-GRID_BITS``: coordinates of at
    most 21 bits, so every squared distance, computed from differences or from Gram products,
    is a float exactly and exact data (zero-width ranges) hold the truth whichever way it is
    evaluated."""
    grid = 2.0 ** (math.floor(math.log2(span)) - GRID_BITS)
    return np.round(x / grid) * grid


def _squared(x: np.ndarray, i: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Squared distances of pairs (i, k) of the rows of ``x``, as ``locsolve info`` computes
    them (differences, squares, sum over the coordinates)."""
    out = np.empty(len(i))
    step = max(1, (1 << 21) // max(1, x.shape[1]))  # pairs at a time: about 16 MB of differences
    for a in range(0, len(i), step):
        out[a:a + step] = ((x[i[a:a + step]] - x[k[a:a + step]]) ** 2).sum(axis=1)
    return out


def _contain(low: np.ndarray, high: np.ndarray, s: np.ndarray, inside: np.ndarray):
    """Ranges [low, high] rounded outward by one ulp; where ``inside``, also stretched to ``s``."""
    low = np.where(inside, np.minimum(low, s), low)
    high = np.where(inside, np.maximum(high, s), high)
    return np.maximum(np.nextafter(low, -np.inf), 0.0), np.nextafter(high, np.inf)


@dataclass(frozen=True)
class Draw:
    """A problem with fresh noisy measurements, and the raw noisy distances behind its ranges."""

    problem: Problem
    #: (n, n) noisy distances for measured pairs (may be negative for large noise), NaN elsewhere
    distances: np.ndarray


def draw(
    problem: Problem | str,
    *,
    noise_distance: float,
    noise_angle: float,
    rng: np.random.Generator,
) -> Draw:
    """New measurements for the same truth and measured pairs (see the module docstring);
    ``problem``: a problem or the path of its file."""
    problem = as_problem(problem)
    if problem.truth is None:
        raise ValueError("redrawing measurements needs a problem with truth")
    x = np.asarray(problem.truth, dtype=np.float64)
    n, q = x.shape
    i, k = np.nonzero(np.triu(problem.measured, 1))
    true_s = _squared(x, i, k)
    true_d = np.sqrt(true_s)
    noise = noise_distance * rng.standard_normal(len(i))
    noisy = true_d + noise
    half = RANGE_SIGMAS * noise_distance
    if noise_distance == 0:  # exact data: zero-width ranges, the truth's squared distances
        low = high = true_s
    else:
        low, high = _contain(np.maximum(noisy - half, 0.0) ** 2,
                             np.maximum(noisy + half, 0.0) ** 2, true_s, np.abs(noise) <= half)
    unknown = problem.unknown_max**2
    lower = np.zeros((n, n))
    upper = np.full((n, n), unknown)
    np.fill_diagonal(upper, 0.0)
    lower[i, k] = lower[k, i] = low
    upper[i, k] = upper[k, i] = high
    distances = np.full((n, n), np.nan)
    distances[i, k] = distances[k, i] = noisy
    sigma = noise_angle if noise_angle > 0 else None

    directions = problem.directions
    if directions:
        pairs = np.array([d.pair for d in directions], dtype=np.intp)
        v = x[pairs[:, 1]] - x[pairs[:, 0]]
        if q == 2:
            angle = wrap(np.arctan2(v[:, 1], v[:, 0]) + noise_angle * rng.standard_normal(len(pairs)))
            directions = tuple(Direction(pair=tuple(p), angle=float(a), sigma=sigma) for p, a in zip(pairs.tolist(), angle))
        else:
            noise = noise_angle * rng.standard_normal((len(pairs), 2))
            azimuth = wrap(np.arctan2(v[:, 1], v[:, 0]) + noise[:, 0])
            elevation = np.arcsin(np.clip(v[:, 2] / np.linalg.norm(v, axis=1), -1.0, 1.0)) + noise[:, 1]
            directions = tuple(
                Direction(pair=tuple(p), azimuth=float(a), elevation=float(e), sigma=sigma)
                for p, a, e in zip(pairs.tolist(), azimuth, elevation)
            )

    bearings = problem.bearings
    if bearings:
        frames = rng.uniform(-np.pi, np.pi, n)
        pairs = np.array([b.pair for b in bearings], dtype=np.intp)
        v = x[pairs[:, 1]] - x[pairs[:, 0]]
        angle = np.arctan2(v[:, 1], v[:, 0]) - frames[pairs[:, 0]]
        angle = wrap(angle + noise_angle * rng.standard_normal(len(pairs)))
        bearings = tuple(Bearing(pair=tuple(p), angle=float(a), sigma=sigma) for p, a in zip(pairs.tolist(), angle))

    new = replace(problem, lower=lower, upper=upper, directions=directions, bearings=bearings)
    return Draw(new, distances)


def redraw(problem: Problem | str, *, noise_distance: float, noise_angle: float,
           rng: np.random.Generator) -> Problem:
    """:func:`draw` without the raw distances."""
    return draw(problem, noise_distance=noise_distance, noise_angle=noise_angle, rng=rng).problem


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
    face = np.array([c[0] for c in chosen], dtype=np.intp)
    apexes = np.array([c[1] for c in chosen], dtype=np.intp)
    sign = realized_signs(truth, face, apexes)
    return tuple(
        Orientation(face=tuple(f), apexes=tuple(a), sign=int(s))
        for f, a, s in zip(face.tolist(), apexes.tolist(), sign.tolist())
        if s != 0
    )


def _description(nodes: int, dim: int, *, radius, square, orient_fraction, bearings, directions,
                 noise_distance, noise_angle) -> str:
    """What the network is, naming only what was set (no "radius None")."""
    shape = "square" if dim == 2 else "cube" if dim == 3 else f"{dim}-D box"
    parts = [f"{nodes} points uniform in a {shape} of side {square:g}",
             "every pair measured" if radius is None else f"pairs within radius {radius:g} measured"]
    parts.append(f"distance noise {noise_distance:g}" if noise_distance else "exact distances")
    if orient_fraction:
        parts.append(f"orientation signs for {orient_fraction:g} of the (face, apex pair) choices")
    if directions:
        parts.append("directions both ways" if directions == "both" else "directions")
    if bearings:
        parts.append("bearings")
    if noise_angle and (directions or bearings):
        parts.append(f"angle noise {noise_angle:g} rad")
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
    seed: int = 0,
) -> Problem:
    """A random scenario with truth (see the module docstring).

    ``directions``: True for one direction per measured pair (lower index to higher), "both"
    for both ways with independent noise.  ``bearings`` (2-D): both ends of each measured pair.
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
    template = _template(
        measured, dim,
        unknown_max=float(square * math.sqrt(dim)),
        name=f"network-{nodes}-{dim}d-seed{seed}",
        description=_description(nodes, dim, radius=radius, square=square,
                                 orient_fraction=orient_fraction, bearings=bearings,
                                 directions=directions, noise_distance=noise_distance,
                                 noise_angle=noise_angle),
        orientations=orientation_signs(truth, orient_fraction, rng),
        directions=tuple(Direction(pair=p, angle=0.0, azimuth=0.0, elevation=0.0) for p in direction_pairs),
        bearings=tuple(Bearing(pair=p, angle=0.0) for p in bearing_pairs),
        truth=truth,
    )
    return redraw(template, noise_distance=noise_distance, noise_angle=noise_angle, rng=rng)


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
