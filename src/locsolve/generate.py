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

Distance noise (:func:`noisy_reads`).  By default (``noise="truncated"``) the Gaussian noise
is *truncated* to +-3 sigma by resampling: a draw beyond 3 sigma is replaced by a fresh
Gaussian draw until it is within, so the noise follows the Gaussian conditioned on
``|e| <= 3 sigma`` (a truncated normal, standard deviation 0.987 sigma).  Resampling rather than
clipping: clipping would put 0.27 % of the reads exactly 3 sigma off, the truth on the very
edge of their ranges, an atom no sensor model has.  So the truth meets every range a generated
file writes.  ``noise="untruncated"`` keeps the plain Gaussian (about 0.27 % of the ranges then
miss the truth) and the file's description says so.  Each range's standard deviation is
recorded in ``Problem.sigma`` (``distances[].sigma`` in the file) with ``sigma_factor`` 3.

Outliers (:func:`misread`).  ``outliers`` (a fraction of the measured ranges; at least one when
it is above 0) are misread by a heavy-tailed error: a Laplace error of scale ``outlier_scale``
conditioned on leaving the +-3 sigma range, which by the memorylessness of the exponential is
``+-(3 sigma + Exponential(outlier_scale))`` with a random sign; the read must lie in ``[0,
span]`` (a distance is never read negative nor longer than the scenario's diagonal: such a
draw is redrawn).  A misread range is written as ``+- 3 sigma`` around the misread value, with
the range's own sigma, as any other (the sensor does not know), so the truth leaves every
misread range; the description names the misread pairs (``misread ranges (...): A-B, C-D``,
read back by :func:`misread_pairs`).

:func:`campaign` is a measurement campaign: robots moving in a room range the landmarks on its
walls (the anchors) and each other, and in 2-D may take bearings of what they range in their own
frames (see its docstring); :func:`tables` gives the CSV tables ``locsolve convert`` reads back
(ranges, anchors and truth: no bearings).

Requests above :func:`check_request`'s limits are refused (:class:`OptionError`) before
anything is allocated.

:func:`redraw` keeps a problem's truth, measured pairs, orientation signs and which pairs have
bearings or directions, and draws new noisy measurements (``compare --trials``), truncated or
not and with outliers as :func:`network` draws them (pairs folded from anchors keep their
ranges: they are no measurements); :func:`draw` does the same and also returns the raw noisy
distances, whose range midpoint differs from the value when the range was clipped at 0 (the
protocol of Baechler et al. 2018 uses the values), and the misread pairs.
"""

from __future__ import annotations

import math
import re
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
                          "takes (locsolve.bnp.limits.MAX_POINTS)", option="nodes")
    if dim > MAX_DIMENSION:
        raise OptionError(f"dimension {dim:,}: at most {MAX_DIMENSION}, the most a problem file "
                          "may have", option="dim")
    count = round(orient_fraction * orientation_choices(nodes, dim))
    if count > MAX_ORIENTATIONS:
        raise OptionError(f"{orient_fraction:g} of the {orientation_choices(nodes, dim):,} "
                          f"(face, apex pair) choices of {nodes} points in {dim}-D is "
                          f"{count:,} signs: at most {MAX_ORIENTATIONS:,}", option="orient_fraction")
    for value, flag in ((square, "square"), (noise_distance, "noise_distance"),
                        (orient_fraction, "orient_fraction")):
        if not math.isfinite(value):  # before the limits: "nan: above 1e+100" misleads
            raise OptionError(f"must be a finite number, got {value}", option=flag)
    if not square * math.sqrt(dim) <= MAX_SPAN:
        raise OptionError(f"{square:g}: the diagonal of the {dim}-D box is above {MAX_SPAN:g} "
                          "(squared distances would overflow)", option="square")
    if not noise_distance <= MAX_SPAN:
        raise OptionError(f"{noise_distance:g}: above {MAX_SPAN:g} (squared distances would "
                          "overflow)", option="noise_distance")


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


#: the distance noise: the Gaussian truncated to +-RANGE_SIGMAS by resampling (the default),
#: or the plain Gaussian (see the module docstring)
NOISE_MODELS = ("truncated", "untruncated")
#: default scale of the outliers' error: this fraction of the square's side (:func:`network`)
#: or of the room's longest side (:func:`campaign`)
OUTLIER_SCALE = 0.1
#: draws of a misread value in [0, span] before it is clipped there (only when 3 sigma leaves
#: no room on either side, e.g. a sigma as large as the scenario)
MISREAD_TRIES = 100


def check_noise(noise: str, outliers: float = 0.0, outlier_scale: float | None = None) -> None:
    """Refuse a noise model other than :data:`NOISE_MODELS`, an outlier fraction outside
    [0, 1] or a scale not in (0, :data:`MAX_SPAN`] (:class:`OptionError` naming the option)."""
    if noise not in NOISE_MODELS:
        raise OptionError(f"{noise!r}: the noise is {' or '.join(NOISE_MODELS)}", option="noise")
    if not 0.0 <= outliers <= 1.0:
        raise OptionError(f"{outliers:g}: a fraction of the ranges, in [0, 1]", option="outliers")
    if outlier_scale is not None and not 0.0 < outlier_scale <= MAX_SPAN:
        raise OptionError(f"{outlier_scale:g}: must be above 0 and at most {MAX_SPAN:g}",
                          option="outlier_scale")


def noisy_reads(d: np.ndarray, sd, rng: np.random.Generator, *, noise: str = "truncated",
                nonnegative: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Reads ``d + e`` of the true distances ``d`` and their errors ``e``: e ~ N(0, sd^2)
    (``sd`` a scalar or one per distance), redrawn where ``|e| > 3 sd`` (``noise="truncated"``)
    and, with ``nonnegative``, where the read would be negative: the Gaussian conditioned on
    both (a redraw never clips).  The first ``len(d)`` normals are drawn at once, so a draw
    that needs no redraw consumes the generator as the plain Gaussian does."""
    d = np.asarray(d, dtype=np.float64)
    sd = np.broadcast_to(np.asarray(sd, dtype=np.float64), d.shape)
    half = RANGE_SIGMAS * sd
    e = sd * rng.standard_normal(len(d))

    def bad(idx: np.ndarray) -> np.ndarray:
        out = np.zeros(len(idx), dtype=bool)
        if noise == "truncated":
            out |= np.abs(e[idx]) > half[idx]
        if nonnegative:
            out |= d[idx] + e[idx] < 0
        return idx[out]

    pending = bad(np.arange(len(d)))
    while len(pending):  # each redraw is accepted with probability above 0.49
        e[pending] = sd[pending] * rng.standard_normal(len(pending))
        pending = bad(pending)
    return d + e, e


def misread_count(fraction: float, ranges: int) -> int:
    """How many of ``ranges`` a fraction ``fraction`` misreads: ``round(fraction * ranges)``,
    at least one when the fraction is above 0."""
    if fraction <= 0 or ranges == 0:
        return 0
    return min(ranges, max(1, round(fraction * ranges)))


def misread(d: np.ndarray, sd: np.ndarray, rng: np.random.Generator, count: int, scale: float,
            span: float) -> tuple[np.ndarray, np.ndarray]:
    """``count`` distinct random indices of ``d`` (sorted) and their misread values: the true
    distance plus ``+-(3 sd + Exponential(scale))`` (a Laplace error of scale ``scale``
    conditioned on leaving the +-3 sd range), redrawn until the read is in ``[0, span]``; after
    :data:`MISREAD_TRIES` draws (no room beyond 3 sd inside [0, span]) clipped there."""
    d = np.asarray(d, dtype=np.float64)
    sd = np.broadcast_to(np.asarray(sd, dtype=np.float64), d.shape)
    idx = np.sort(rng.choice(len(d), size=count, replace=False))
    reads = np.empty(count)
    pending = np.arange(count)
    for _ in range(MISREAD_TRIES):
        j = idx[pending]
        size = RANGE_SIGMAS * sd[j] + rng.exponential(scale, len(j))
        value = d[j] + size * rng.choice((-1.0, 1.0), len(j))
        ok = (value >= 0) & (value <= span)
        reads[pending[ok]] = value[ok]
        pending = pending[~ok]
        if not len(pending):
            break
    else:
        reads[pending] = np.clip(value[~ok], 0.0, span)
    return idx, reads


def _measure(true_s: np.ndarray, sd: np.ndarray, rng: np.random.Generator, *, noise: str,
             nonnegative: bool, outliers: float, outlier_scale: float | None, span: float):
    """Reads of the pairs whose true squared distances are ``true_s`` (standard deviations
    ``sd``), their squared ranges ``read +- 3 sd`` (:func:`_contain`) and the indices of the
    misread ones.  Exact pairs (sd 0) get the truth's squared distance."""
    true_d = np.sqrt(true_s)
    reads, error = noisy_reads(true_d, sd, rng, noise=noise, nonnegative=nonnegative)
    count = misread_count(outliers, len(true_s))
    bad = np.zeros(0, dtype=np.intp)
    if count:
        if outlier_scale is None:
            raise ValueError("outliers need an outlier scale")
        bad, values = misread(true_d, sd, rng, count, outlier_scale, span)
        reads[bad] = values
        error[bad] = values - true_d[bad]
    half = RANGE_SIGMAS * sd
    inside = np.abs(error) <= half
    low, high = _contain(np.maximum(reads - half, 0.0) ** 2, np.maximum(reads + half, 0.0) ** 2,
                         true_s, inside)
    exact = (sd == 0) & inside  # zero-width ranges: the truth's squared distances
    low[exact] = high[exact] = true_s[exact]
    return reads, low, high, bad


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


def noise_text(noise: str) -> str:
    """How a description names the noise model."""
    return ("Gaussian truncated at 3 sigma" if noise == "truncated"
            else "untruncated Gaussian: the truth may leave a range")


def misread_text(names: list[str], scale: float) -> str:
    """The description's last part: which ranges were misread (:func:`misread_pairs`)."""
    count = f"{len(names)} range{'s' if len(names) != 1 else ''}"
    return (f"{count} misread by Laplace outliers of scale {scale:g} beyond 3 sigma: "
            + ", ".join(names))


def misread_pairs(problem: Problem | str) -> list[tuple[str, ...]]:
    """The misread pairs a generated problem's description names (labels; [] for none)."""
    text = problem if isinstance(problem, str) else problem.description
    m = re.search(r"misread by Laplace outliers of scale [^:]*: (.*)$", text)
    if not m:
        return []
    return [tuple(pair.split("-", 1)) for pair in m.group(1).split(", ")]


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


# --- measurement campaigns: robots in a room ranging landmarks and each other ----------------

#: a campaign's room (metres, x by y [by z]) by dimension
ROOMS = {2: (15.0, 8.0), 3: (15.0, 8.0, 3.0)}
#: how far inside the walls the robots stay (a quarter of the smallest side in a smaller room)
WALL_MARGIN = 0.5
#: a robot's turn per step: the standard deviation of the change of its unit heading
TURN = 0.4
#: default standard deviation of a campaign's bearings (radians, about 0.3 degrees)
BEARING_SIGMA = 0.005


def check_campaign(*, dim: int, room, landmarks: int, robots: int, poses: int, radius: float,
                   step: float, sigma_min: float, sigma_max: float, anchor_sigma: float | None,
                   noise: str, outliers: float, outlier_scale: float | None,
                   bearings: bool = False, bearing_sigma: float = BEARING_SIGMA) -> None:
    """Refuse options :func:`campaign` cannot honour, before anything is drawn
    (:class:`OptionError` naming the option)."""
    if dim not in ROOMS:
        raise OptionError(f"dimension {dim}: a campaign is 2-D or 3-D", option="dim")
    if bearings and dim != 2:
        raise OptionError(f"bearings are planar (2-D): a {dim}-D campaign takes none",
                          option="bearings")
    if not 0 < bearing_sigma <= math.pi:  # NaN too
        raise OptionError(f"{bearing_sigma:g}: must be above 0 and at most pi (radians)",
                          option="bearing_sigma")
    if len(room) != dim:
        raise OptionError(f"{len(room)} sides for a {dim}-D room: give {dim} (e.g. "
                          f"{'x'.join(f'{v:g}' for v in ROOMS[dim])})", option="room")
    if not all(0 < v and v * math.sqrt(dim) <= MAX_SPAN for v in room):
        raise OptionError(f"{'x'.join(f'{v:g}' for v in room)}: each side above 0 and the "
                          f"diagonal at most {MAX_SPAN:g}", option="room")
    if landmarks < dim + 1:
        raise OptionError(f"{landmarks} landmarks: at least {dim + 1} (each pose ranges "
                          f"{dim + 1} of them)", option="landmarks")
    if robots < 1:
        raise OptionError(f"{robots} robots: at least 1", option="robots")
    if poses < 1:
        raise OptionError(f"{poses} poses: at least 1", option="poses")
    total = landmarks + robots * poses
    if total > MAX_NODES:
        raise OptionError(f"{landmarks} landmarks + {robots} robots x {poses} poses is {total:,} "
                          f"points: at most {MAX_NODES}, the most points the solver takes",
                          option="poses")
    for value, flag in ((radius, "radius"), (step, "step")):
        if not 0 < value <= MAX_SPAN:
            raise OptionError(f"{value:g}: must be above 0 and at most {MAX_SPAN:g}", option=flag)
    if not 0 < sigma_min <= MAX_SPAN:
        raise OptionError(f"{sigma_min:g}: must be above 0", option="sigma_min")
    if not sigma_min <= sigma_max <= MAX_SPAN:
        raise OptionError(f"{sigma_max:g}: must be at least the smallest sigma ({sigma_min:g})",
                          option="sigma_max")
    if anchor_sigma is not None and not 0 <= anchor_sigma <= MAX_SPAN:
        raise OptionError(f"{anchor_sigma:g}: must be at least 0", option="anchor_sigma")
    check_noise(noise, outliers, outlier_scale)


def _on_perimeter(t: np.ndarray, width: float, depth: float) -> np.ndarray:
    """Points at arc length ``t`` along the walls of a ``width`` x ``depth`` rectangle,
    counter-clockwise from the corner (0, 0)."""
    t = np.mod(t, 2 * (width + depth))
    x = np.select([t <= width, t <= width + depth, t <= 2 * width + depth],
                  [t, width, 2 * width + depth - t], 0.0)
    y = np.select([t <= width, t <= width + depth, t <= 2 * width + depth],
                  [0.0, t - width, depth], 2 * (width + depth) - t)
    return np.column_stack([x, y])


def landmark_positions(room, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` landmarks on the walls of ``room``: its corners first (in 3-D alternately the
    corners of the box's two inscribed tetrahedra, so that any first ``dim + 1`` span the
    space), then one uniform point in each of ``count - corners`` equal stretches of the walls'
    perimeter (stratified: spread around the room), at a uniform height in 3-D."""
    room = tuple(float(v) for v in room)
    corners: list[tuple[float, ...]]
    if len(room) == 2:
        w, d = room
        corners = [(0, 0), (w, 0), (w, d), (0, d)]
    else:
        w, d, h = room
        corners = [(0, 0, 0), (w, 0, h), (w, d, 0), (0, d, h),
                   (w, 0, 0), (0, 0, h), (0, d, 0), (w, d, h)]
    out = np.array(corners[:count], dtype=np.float64)
    rest = count - len(out)
    if rest > 0:
        t = (np.arange(rest) + rng.uniform(size=rest)) / rest * 2 * (room[0] + room[1])
        wall = _on_perimeter(t, room[0], room[1])
        if len(room) == 3:
            wall = np.column_stack([wall, rng.uniform(0.0, room[2], rest)])
        out = np.vstack([out, wall])
    return out


def robot_walk(room, poses: int, step: float, rng: np.random.Generator) -> np.ndarray:
    """``poses`` positions of a smooth random walk inside ``room`` (at least
    :data:`WALL_MARGIN` from the walls): a uniform start and heading, each step of length
    ``step`` along a heading turned by a Gaussian of :data:`TURN` (the unit heading plus
    ``TURN`` times a normal vector, normalised), reflected at the walls (position and heading)."""
    room = np.asarray(room, dtype=np.float64)
    margin = min(WALL_MARGIN, 0.25 * float(room.min()))
    lo, hi = np.full(len(room), margin), room - margin
    x = rng.uniform(lo, hi)
    v = rng.standard_normal(len(room))
    v /= np.linalg.norm(v)
    out = [x.copy()]
    for _ in range(1, poses):
        turned = v + TURN * rng.standard_normal(len(room))
        if np.linalg.norm(turned) > 0:
            v = turned / np.linalg.norm(turned)
        x = x + step * v
        below, above = x < lo, x > hi
        x = np.where(below, 2 * lo - x, np.where(above, 2 * hi - x, x))
        v = np.where(below | above, -v, v)
        x = np.clip(x, lo, hi)  # a step longer than the room
        out.append(x.copy())
    return np.array(out)


def _survey(truth: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    """Surveyed anchor positions: ``truth`` moved by a Gaussian of ``sigma`` per coordinate,
    redrawn where the move is above 3 sigma (the reach an anchor's sigma gives it, so that
    the truth meets the anchors' pairs)."""
    move = sigma * rng.standard_normal(truth.shape)
    while True:
        far = np.linalg.norm(move, axis=1) > RANGE_SIGMAS * sigma
        if not far.any():
            return truth + move
        move[far] = sigma * rng.standard_normal((int(far.sum()), truth.shape[1]))


def pose_bearings(truth: np.ndarray, ranged: np.ndarray, first: int, sigma: float,
                  rng: np.random.Generator, *, noise: str = "truncated") -> tuple[Bearing, ...]:
    """Bearings taken at the poses (points ``first`` on) of every point each ranges
    (``ranged``: (n, n), symmetric), in the pose's own frame: a heading per pose, uniform in
    [-pi, pi), drawn first (all poses at once), then the bearings in order of the pose and of
    the point it sees, each the true direction less the heading plus an error of
    :func:`noisy_reads` (``noise``: truncated at 3 sigma by default), wrapped to [-pi, pi)
    (:func:`locsolve.angles.wrap`), of standard deviation ``sigma`` (radians).  The truth meets
    each up to its pose's heading: two bearings of one pose differ by the true angle between
    the points they see to within 3 sigma each, modulo 2 pi (with truncated noise), the reach
    :func:`locsolve.angles.from_bearings` gives their signed angle."""
    n = len(truth)
    heading = rng.uniform(-np.pi, np.pi, n - first)
    at, to = np.nonzero(ranged[first:])
    at = at + first
    v = truth[to] - truth[at]
    reads, _ = noisy_reads(np.arctan2(v[:, 1], v[:, 0]) - heading[at - first], sigma, rng,
                           noise=noise)
    angle = wrap(reads)
    return tuple(Bearing(pair=(a, b), angle=float(t), sigma=float(sigma))
                 for a, b, t in zip(at.tolist(), to.tolist(), angle))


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


def campaign(
    *,
    dim: int = 2,
    room=None,
    landmarks: int = 12,
    robots: int = 4,
    poses: int = 20,
    radius: float = 8.0,
    step: float = 0.3,
    sigma_min: float = 0.05,
    sigma_max: float = 0.2,
    anchor_sigma: float | None = None,
    noise: str = "truncated",
    outliers: float = 0.0,
    outlier_scale: float | None = None,
    bearings: bool = False,
    bearing_sigma: float = BEARING_SIGMA,
    seed: int = 0,
) -> Problem:
    """A measurement campaign in a room, with truth (distances in metres).

    The room is ``room`` (sides along x, y[, z]; default :data:`ROOMS`: 15 x 8 m, 15 x 8 x 3 m
    in 3-D).  ``landmarks`` points on its walls (:func:`landmark_positions`), named ``L01``,
    ``L02``, ..., are the anchors: their coordinates are their truth, or with ``anchor_sigma``
    a survey of it (:func:`_survey`) with that sigma.  ``robots`` robots each take ``poses``
    poses of a smooth random walk (:func:`robot_walk`, ``step`` metres apart), named ``R1.01``,
    ``R1.02``, ..., ``R2.01``, ...  Each pose ranges the landmarks within ``radius`` (at least
    ``dim + 1``: the nearest when fewer are in range) and the other robots' poses of the same
    time step within ``radius``; a landmark that no pose ranges is ranged by its nearest pose
    (so every anchor appears among the ranges, as ``locsolve convert`` needs).  Each range gets
    a sigma uniform in ``[sigma_min, sigma_max]`` (``Problem.sigma``; ``sigma_factor`` 3), a
    read of the true distance with the noise of :func:`noisy_reads` (``noise``; a read is never
    negative: the Gaussian conditioned on that too) and optional ``outliers`` (:func:`misread`,
    scale ``outlier_scale``, default :data:`OUTLIER_SCALE` times the longest side, reads within
    the room's diagonal); the range is ``read +- 3 sigma`` as in :func:`network`, so the truth
    meets every range that is not misread.  ``unknown_max`` is the sum of the measured upper
    distances as :func:`tables` writes them, the rule of ``locsolve convert`` and the format's
    default, so the problem read back from its CSV tables is this one (less its bearings: no
    table carries them).  The result is folded (:func:`locsolve.anchors.fold`: the anchors'
    pairs measured).  Options that cannot be honoured raise :class:`OptionError`
    (:func:`check_campaign`).

    ``bearings`` (2-D only): each pose also takes a bearing of every point it ranges, landmarks
    and other robots alike, in its own frame (:func:`pose_bearings`: a uniform random heading
    per pose; the landmarks, being anchors, take none), with the noise of the ranges
    (``noise``; no outliers) and standard deviation ``bearing_sigma`` radians
    (``Problem.bearings``; the solver turns two bearings of one pose into a signed angle,
    :func:`locsolve.angles.from_bearings`).  The headings and the bearings' errors are drawn
    after everything else, so a campaign without bearings is the same for the same seed."""
    from locsolve.anchors import fold

    room = tuple(float(v) for v in (ROOMS.get(dim, ()) if room is None else room))
    check_campaign(dim=dim, room=room, landmarks=landmarks, robots=robots, poses=poses,
                   radius=radius, step=step, sigma_min=sigma_min, sigma_max=sigma_max,
                   anchor_sigma=anchor_sigma, noise=noise, outliers=outliers,
                   outlier_scale=outlier_scale, bearings=bearings, bearing_sigma=bearing_sigma)
    scale = OUTLIER_SCALE * max(room) if outlier_scale is None else outlier_scale
    span = float(math.sqrt(sum(v * v for v in room)))
    rng = np.random.default_rng(seed)
    marks = landmark_positions(room, landmarks, rng)
    walks = np.array([robot_walk(room, poses, step, rng) for _ in range(robots)])  # (R, P, q)
    truth = np.vstack([marks, walks.reshape(robots * poses, dim)])
    n, first = len(truth), landmarks  # poses start at index ``first``
    pose = np.arange(robots * poses).reshape(robots, poses) + first
    width_l, width_p = max(2, len(str(landmarks))), max(2, len(str(poses)))
    labels = tuple([f"L{j + 1:0{width_l}d}" for j in range(landmarks)]
                   + [f"R{r + 1}.{t + 1:0{width_p}d}" for r in range(robots) for t in range(poses)])

    measured = np.zeros((n, n), dtype=bool)
    to_marks = np.linalg.norm(truth[first:, None, :] - marks[None, :, :], axis=2)  # (poses, L)
    for p, d in enumerate(to_marks):
        seen = np.flatnonzero(d <= radius)
        if len(seen) < dim + 1:
            seen = np.argsort(d, kind="stable")[:dim + 1]
        measured[first + p, seen] = True
    for t in range(poses):
        for a, b in combinations(range(robots), 2):
            if np.linalg.norm(walks[a, t] - walks[b, t]) <= radius:
                measured[pose[a, t], pose[b, t]] = True
    for j in np.flatnonzero(~measured[first:, :landmarks].any(axis=0)):
        measured[first + int(np.argmin(to_marks[:, j])), j] = True
    measured |= measured.T

    i, k = np.nonzero(np.triu(measured, 1))
    sd = rng.uniform(sigma_min, sigma_max, len(i))
    true_s = _squared(truth, i, k)
    _, low, high, bad = _measure(true_s, sd, rng, noise=noise, nonnegative=True,
                                 outliers=outliers, outlier_scale=scale, span=span)
    lower, upper = np.zeros((n, n)), np.zeros((n, n))
    lower[i, k] = lower[k, i] = low
    upper[i, k] = upper[k, i] = high
    sigma = np.full((n, n), np.nan)
    sigma[i, k] = sigma[k, i] = sd
    anchors_at = marks if not anchor_sigma else _survey(marks, anchor_sigma, rng)
    # last: the bearings draw nothing that comes before them
    taken = pose_bearings(truth, measured, first, bearing_sigma, rng, noise=noise) if bearings else ()

    shape = " x ".join(f"{v:g}" for v in room)
    robots_text = f"{robots} robot{'s' if robots != 1 else ''}"
    poses_text = f"{poses} pose{'s' if poses != 1 else ''}"
    surveyed = f" (surveyed, sigma {anchor_sigma:g} m)" if anchor_sigma else ""
    parts = [f"measurement campaign in a {shape} m room: {landmarks} landmarks on the walls as "
             f"anchors{surveyed}",
             f"{robots_text} at {poses_text} each (smooth random walks, steps of {step:g} m)",
             (f"each pose ranging the landmarks within {radius:g} m (at least the nearest "
              f"{dim + 1}) and the other robots within {radius:g} m at the same time step"),
             f"range sigma uniform in [{sigma_min:g}, {sigma_max:g}] m",
             f"noise {noise_text(noise)}"]
    if bearings:
        parts.append(f"bearings at each pose of every point it ranges, in its own frame (a "
                     f"uniform random heading), sigma {bearing_sigma:g} rad")
    if len(bad):  # the last part (misread_pairs reads it)
        parts.append(misread_text([f"{labels[i[j]]}-{labels[k[j]]}" for j in bad], scale))
    problem = Problem(labels=labels, dimension=dim, lower=lower, upper=upper, measured=measured,
                      unknown_max=0.0, name=f"campaign-{dim}d-seed{seed}",
                      description=", ".join(parts), bearings=taken,
                      anchors={j: anchors_at[j].copy() for j in range(landmarks)},
                      anchor_sigma=({j: float(anchor_sigma) for j in range(landmarks)}
                                    if anchor_sigma else {}),
                      sigma=sigma, sigma_factor=RANGE_SIGMAS, truth=truth)
    # unknown_max as locsolve convert sets it from the tables (the same floats, summed in the
    # same order), then the unmeasured pairs
    _, reads, sds = range_reads(problem)
    problem.unknown_max = float(sum(float(d) + RANGE_SIGMAS * float(s) for d, s in zip(reads, sds)))
    unknown = ~measured & ~np.eye(n, dtype=bool)
    problem.upper[unknown] = problem.unknown_max * problem.unknown_max
    return fold(problem)


#: the files of :func:`tables`, in the order written
TABLES = ("ranges.csv", "anchors.csv", "truth.csv")


def _number(value: float) -> str:
    return repr(float(value))


def tables(problem: Problem) -> dict[str, str]:
    """The CSV tables of a problem whose ranges have sigmas (e.g. :func:`campaign`'s), as
    ``locsolve convert`` reads them: ``ranges.csv`` (``a,b,distance,sigma``: each range's read
    and sigma, :func:`range_reads`), ``anchors.csv`` (``name,x,y[,z]`` and ``sigma`` when an
    anchor has one) and ``truth.csv`` (``name,x,y[,z]``); floats with ``repr`` (17 digits).
    The problem read back (``locsolve convert ranges.csv --anchors anchors.csv --dimension D``)
    has these ranges up to rounding (and its points in order of first appearance).  Nothing
    else is written: no table carries the problem's bearings (:func:`campaign`'s
    ``bearings``), orientation signs, directions or angles."""
    from locsolve.io.table import axis_names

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
    from pathlib import Path

    from locsolve.io.atomic import write_text

    folder = Path(folder)
    texts = tables(problem)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        from locsolve.errors import OutputError

        raise OutputError(f"cannot make the folder: {err.strerror or err}", path=str(folder),
                          field=option) from None
    return [str(write_text(folder / name, text, option)) for name, text in texts.items()]
