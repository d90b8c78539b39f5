"""A measurement campaign with truth: robots moving in a room range the landmarks on its walls
(the anchors) and each other, and in 2-D may take bearings of what they range in their own
frames.

:func:`campaign` draws one in steps, each from the one generator of its seed and in this
order: the landmarks on the walls (:func:`landmark_positions`), each robot's smooth random
walk (:func:`robot_walk`), which pairs each pose ranges (:func:`_ranged`, no draw), the ranges'
sigmas and reads (:func:`_ranges`, with the noise and misreads of :mod:`locsolve.noise`), the
surveyed anchors (:func:`_survey`) and last the bearings (:func:`pose_bearings`); then it
writes the problem: its labels (:func:`_labels`), its description (:func:`_describe`) and its
``unknown_max`` as ``locsolve convert`` sets it from the CSV tables
(:func:`_with_unknown_max`, :mod:`locsolve.io.table_writer`).  :func:`check_campaign` refuses
options that cannot be honoured before anything is drawn.
"""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np

from locsolve.anchors import fold
from locsolve.angles import wrap
from locsolve.errors import OptionError
from locsolve.io.table_writer import range_reads
from locsolve.noise import (
    OUTLIER_SCALE,
    RANGE_SIGMAS,
    _measure,
    _squared,
    check_noise,
    misread_text,
    noise_text,
    noisy_reads,
)
from locsolve.problem import Bearing, Problem
from locsolve.scenario_limits import MAX_NODES, MAX_SPAN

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


def campaign(*, dim: int = 2, room=None, landmarks: int = 12, robots: int = 4, poses: int = 20,
             radius: float = 8.0, step: float = 0.3, sigma_min: float = 0.05,
             sigma_max: float = 0.2, anchor_sigma: float | None = None, noise: str = "truncated",
             outliers: float = 0.0, outlier_scale: float | None = None, bearings: bool = False,
             bearing_sigma: float = BEARING_SIGMA, seed: int = 0) -> Problem:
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
    read of the true distance with the noise of :func:`~locsolve.noise.noisy_reads`
    (``noise``; a read is never negative: the Gaussian conditioned on that too) and optional
    ``outliers`` (:func:`~locsolve.noise.misread`, scale ``outlier_scale``, default
    :data:`OUTLIER_SCALE` times the longest side, reads within the room's diagonal); the range
    is ``read +- 3 sigma`` as in :func:`locsolve.generate.network`, so the truth meets every
    range that is not misread.  ``unknown_max`` is the sum of the measured upper distances as
    :func:`~locsolve.io.table_writer.tables` writes them, the rule of ``locsolve convert`` and
    the format's default, so the problem read back from its CSV tables is this one (less its
    bearings: no table carries them).  The result is folded (:func:`locsolve.anchors.fold`:
    the anchors' pairs measured).  Options that cannot be honoured raise
    :class:`OptionError` (:func:`check_campaign`).

    ``bearings`` (2-D only): each pose also takes a bearing of every point it ranges, landmarks
    and other robots alike, in its own frame (:func:`pose_bearings`: a uniform random heading
    per pose; the landmarks, being anchors, take none), with the noise of the ranges
    (``noise``; no outliers) and standard deviation ``bearing_sigma`` radians
    (``Problem.bearings``; the solver turns two bearings of one pose into a signed angle,
    :func:`locsolve.angles.from_bearings`).  The headings and the bearings' errors are drawn
    after everything else, so a campaign without bearings is the same for the same seed."""
    room = tuple(float(v) for v in (ROOMS.get(dim, ()) if room is None else room))
    check_campaign(dim=dim, room=room, landmarks=landmarks, robots=robots, poses=poses,
                   radius=radius, step=step, sigma_min=sigma_min, sigma_max=sigma_max,
                   anchor_sigma=anchor_sigma, noise=noise, outliers=outliers,
                   outlier_scale=outlier_scale, bearings=bearings, bearing_sigma=bearing_sigma)
    scale = OUTLIER_SCALE * max(room) if outlier_scale is None else outlier_scale
    rng = np.random.default_rng(seed)
    marks = landmark_positions(room, landmarks, rng)
    walks = np.array([robot_walk(room, poses, step, rng) for _ in range(robots)])  # (R, P, q)
    truth = np.vstack([marks, walks.reshape(robots * poses, dim)])
    measured = _ranged(truth, walks, radius)
    span = float(math.sqrt(sum(v * v for v in room)))  # misreads stay within the diagonal
    lower, upper, sigma, misread = _ranges(truth, measured, rng, sigma_min=sigma_min,
                                           sigma_max=sigma_max, noise=noise, outliers=outliers,
                                           scale=scale, span=span)
    anchors_at = marks if not anchor_sigma else _survey(marks, anchor_sigma, rng)
    # last: the bearings draw nothing that comes before them
    taken = pose_bearings(truth, measured, landmarks, bearing_sigma, rng, noise=noise) if bearings else ()
    labels = _labels(landmarks, robots, poses)
    description = _describe(room, landmarks=landmarks, anchor_sigma=anchor_sigma, robots=robots,
                            poses=poses, step=step, radius=radius, sigma_min=sigma_min,
                            sigma_max=sigma_max, noise=noise,
                            bearing_sigma=bearing_sigma if bearings else None,
                            misread=[f"{labels[a]}-{labels[b]}" for a, b in misread], scale=scale)
    problem = Problem(labels=labels, dimension=dim, lower=lower, upper=upper, measured=measured,
                      unknown_max=0.0, name=f"campaign-{dim}d-seed{seed}",
                      description=description, bearings=taken,
                      anchors={j: anchors_at[j].copy() for j in range(landmarks)},
                      anchor_sigma=({j: float(anchor_sigma) for j in range(landmarks)}
                                    if anchor_sigma else {}),
                      sigma=sigma, sigma_factor=RANGE_SIGMAS, truth=truth)
    return fold(_with_unknown_max(problem))


def _labels(landmarks: int, robots: int, poses: int) -> tuple[str, ...]:
    """The campaign's names: the landmarks ``L01``, ``L02``, ..., then the robots' poses
    ``R1.01``, ``R1.02``, ..., ``R2.01``, ... (as many digits as the largest number needs,
    at least two)."""
    width_l, width_p = max(2, len(str(landmarks))), max(2, len(str(poses)))
    return tuple([f"L{j + 1:0{width_l}d}" for j in range(landmarks)]
                 + [f"R{r + 1}.{t + 1:0{width_p}d}" for r in range(robots) for t in range(poses)])


def _ranged(truth: np.ndarray, walks: np.ndarray, radius: float) -> np.ndarray:
    """(n, n) symmetric: which pairs the campaign ranges.  ``truth``: the landmarks, then the
    poses of ``walks`` ((robots, poses, q), robot by robot).  Each pose ranges the landmarks
    within ``radius`` (the nearest ``q + 1`` when fewer are in range) and the other robots'
    poses of the same time step within ``radius``; a landmark that no pose ranges is ranged by
    its nearest pose."""
    robots, poses, dim = walks.shape
    n = len(truth)
    first = n - robots * poses  # poses start at index ``first``: the landmarks come first
    marks = truth[:first]
    pose = np.arange(robots * poses).reshape(robots, poses) + first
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
    for j in np.flatnonzero(~measured[first:, :first].any(axis=0)):
        measured[first + int(np.argmin(to_marks[:, j])), j] = True
    measured |= measured.T
    return measured


def _ranges(truth: np.ndarray, measured: np.ndarray, rng: np.random.Generator, *,
            sigma_min: float, sigma_max: float, noise: str, outliers: float, scale: float,
            span: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[tuple[int, int]]]:
    """(n, n) squared ranges ``lower``, ``upper`` of the ``measured`` pairs (0 elsewhere: the
    unmeasured pairs' upper ends are set last, :func:`_with_unknown_max`), their sigmas (NaN
    elsewhere) and the misread pairs ``(i, k)``, ``i < k``.  Drawn for the pairs in index
    order: first a sigma each, uniform in ``[sigma_min, sigma_max]``, then the reads of
    :func:`locsolve.noise._measure` (never negative; ``outliers`` misread by an error of scale
    ``scale``, within ``span``)."""
    n = len(truth)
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
    return lower, upper, sigma, [(int(i[j]), int(k[j])) for j in bad]


def _describe(room: tuple[float, ...], *, landmarks: int, anchor_sigma: float | None,
              robots: int, poses: int, step: float, radius: float, sigma_min: float,
              sigma_max: float, noise: str, bearing_sigma: float | None, misread: list[str],
              scale: float) -> str:
    """What the campaign is: its room (one side a dimension), landmarks, robots, ranging rule,
    sigmas and noise, its bearings (``bearing_sigma``; None: none) and last the misread ranges
    (``misread``: their names, ``A-B``; :func:`locsolve.noise.misread_pairs` reads them
    back)."""
    shape = " x ".join(f"{v:g}" for v in room)
    robots_text = f"{robots} robot{'s' if robots != 1 else ''}"
    poses_text = f"{poses} pose{'s' if poses != 1 else ''}"
    surveyed = f" (surveyed, sigma {anchor_sigma:g} m)" if anchor_sigma else ""
    parts = [f"measurement campaign in a {shape} m room: {landmarks} landmarks on the walls as "
             f"anchors{surveyed}",
             f"{robots_text} at {poses_text} each (smooth random walks, steps of {step:g} m)",
             (f"each pose ranging the landmarks within {radius:g} m (at least the nearest "
              f"{len(room) + 1}) and the other robots within {radius:g} m at the same time step"),
             f"range sigma uniform in [{sigma_min:g}, {sigma_max:g}] m",
             f"noise {noise_text(noise)}"]
    if bearing_sigma is not None:
        parts.append(f"bearings at each pose of every point it ranges, in its own frame (a "
                     f"uniform random heading), sigma {bearing_sigma:g} rad")
    if misread:  # the last part (misread_pairs reads it)
        parts.append(misread_text(misread, scale))
    return ", ".join(parts)


def _with_unknown_max(problem: Problem) -> Problem:
    """``problem`` with its ``unknown_max`` as ``locsolve convert`` sets it from the tables
    (the same floats, summed in the same order: the reads of
    :func:`locsolve.io.table_writer.range_reads` plus 3 sigma), then its unmeasured pairs'
    upper ends set from it (in place)."""
    _, reads, sds = range_reads(problem)
    problem.unknown_max = float(sum(float(d) + RANGE_SIGMAS * float(s) for d, s in zip(reads, sds)))
    unknown = ~problem.measured & ~np.eye(problem.n, dtype=bool)
    problem.upper[unknown] = problem.unknown_max * problem.unknown_max
    return problem
