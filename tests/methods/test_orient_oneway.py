"""orient with one-way bearings: headings from sightings of placed points (robots and landmarks).

Problems are built here with known truth: landmarks (anchors) at the corners of a square,
robots inside it with random headings, ranges robot-landmark (and robot-robot), bearings taken
by the robots only.  Two-way problems must keep today's result (the same composition of
frames, edges and cdm that orient ran before one-way bearings were handled).
"""

import numpy as np
import pytest

from locsolve import generate
from locsolve.anchors import fold
from locsolve.angles import wrap
from locsolve.compare import compare
from locsolve.evaluate import rmse
from locsolve.methods import cdm, mds, orient
from locsolve.methods.base import distance_values
from locsolve.methods.edges import bearing_edges
from locsolve.methods.frames import localize_orientations
from locsolve.problem import Bearing, Problem

SIDE = 10.0
CORNERS = np.array([[0.0, 0.0], [SIDE, 0.0], [SIDE, SIDE], [0.0, SIDE]])


def build(x, headings, ranges, bearings, *, anchors=(), noise_distance=0.0, noise_bearing=0.0,
          rng=None):
    """A problem with truth ``x``: ``ranges`` read ``d + e`` (``e ~ N(0, noise_distance^2)``, the
    range ``+-3 sigma`` around it, exact without noise), ``bearings`` ``(i, j)`` seen in the frame
    of i (heading ``headings[i]``) with ``N(0, noise_bearing^2)`` noise; anchors folded."""
    rng = rng if rng is not None else np.random.default_rng(0)
    n = len(x)
    lower, upper = np.zeros((n, n)), np.full((n, n), 4 * SIDE**2)
    np.fill_diagonal(upper, 0.0)
    measured = np.zeros((n, n), bool)
    sigma = np.full((n, n), np.nan) if noise_distance else None
    for a, b in ranges:
        d = float(np.linalg.norm(x[a] - x[b]))
        read = d + noise_distance * rng.standard_normal()
        lo, hi = max(read - 3 * noise_distance, 0.0) ** 2, (read + 3 * noise_distance) ** 2
        lower[a, b] = lower[b, a] = lo
        upper[a, b] = upper[b, a] = hi
        measured[a, b] = measured[b, a] = True
        if sigma is not None:
            sigma[a, b] = sigma[b, a] = noise_distance
    seen = []
    for i, j in bearings:
        v = x[j] - x[i]
        angle = np.arctan2(v[1], v[0]) - headings[i] + noise_bearing * rng.standard_normal()
        seen.append(Bearing(pair=(i, j), angle=float(wrap(angle)), sigma=noise_bearing or None))
    labels = tuple(f"L{i}" if i in anchors else f"R{i}" for i in range(n))
    problem = Problem(labels, 2, lower, upper, measured, 2 * SIDE, bearings=tuple(seen),
                      anchors={i: x[i].copy() for i in anchors}, sigma=sigma, truth=x)
    return fold(problem)


def robots_and_landmarks(seed, *, robots=6, noise_distance=0.0, noise_bearing=0.0,
                         robot_ranges=True, headings=None):
    """Four landmarks at the corners, ``robots`` inside with uniform headings (or the given
    ones); every robot ranges and sights every landmark (and ranges the other robots):
    (problem, headings)."""
    rng = np.random.default_rng(seed)
    x = np.vstack([CORNERS, rng.uniform(1.0, SIDE - 1.0, (robots, 2))])
    drawn = rng.uniform(-np.pi, np.pi, len(x))
    headings = drawn if headings is None else np.asarray(headings, dtype=float)
    marks, bots = range(4), range(4, len(x))
    ranges = [(a, r) for a in marks for r in bots]
    if robot_ranges:
        ranges += [(r, s) for r in bots for s in bots if r < s]
    sights = [(r, a) for r in bots for a in marks]
    problem = build(x, headings, ranges, sights, anchors=marks, noise_distance=noise_distance,
                    noise_bearing=noise_bearing, rng=rng)
    return problem, headings


def heading_error(result, headings, nodes):
    return np.abs(wrap(np.asarray(result.info["orientations"])[nodes] - headings[nodes])).max()


def ranges_only(problem):
    """The positions the ranges alone give: each robot trilaterated from the landmarks (the
    method's own position step before any heading is known)."""
    values = distance_values(problem)
    x = np.array(problem.truth, dtype=float)
    marks = np.array(sorted(problem.anchors))
    for i in range(problem.n):
        if i not in problem.anchors:
            x[i] = orient.trilaterate(x[marks], values[i, marks])
    return x


# -- two-way problems: today's result -------------------------------------------------------------


def two_way_orient(problem):
    """orient as it was before one-way bearings: frames (eq. 8-12), bearing edges, cdm."""
    orientations = localize_orientations(problem)
    if orientations.root < 0:
        return None
    edges = bearing_edges(problem, orientations, distance_values(problem))
    return cdm.from_edges(edges).coordinates if edges.connected else None


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("radius", [None, 0.8, 0.5])
@pytest.mark.parametrize("noise", [(0.0, 0.0), (0.03, 0.1)])
def test_two_way_bearings_keep_todays_result(seed, radius, noise):
    problem = generate.network(8, 2, radius=radius, bearings=True, seed=seed,
                               noise_distance=noise[0], noise_angle=noise[1])
    expected = two_way_orient(problem)
    result = orient.estimate(problem)
    if expected is None:
        assert result.status == "failed"
        assert result.reason.startswith("orient: the oriented bearings with distances do not "
                                        "connect all points")
        return
    assert result.status == "ok" and result.reason == "" and "frame_from" not in result.info
    np.testing.assert_array_equal(result.coordinates[0], expected[0])
    np.testing.assert_array_equal(result.info["orientations"], localize_orientations(problem).theta)


# -- one-way bearings from robots to landmarks ----------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_exact_sightings_give_the_headings_and_positions(seed):
    problem, headings = robots_and_landmarks(seed)
    assert localize_orientations(problem).root < 0  # no edge has bearings from both ends
    for fit in (True, False):
        result = orient.estimate(problem, fit=fit)
        assert result.status == "ok", result.reason
        assert result.info["frame_from"] == "anchors" and result.info["undetermined"] == {}
        assert heading_error(result, headings, range(4, problem.n)) < 1e-9
        assert rmse(result.coordinates, problem.truth, "relative") < 1e-9
        # the anchors are held: the coordinates are in their frame
        np.testing.assert_allclose(result.coordinates[0][:4], CORNERS, atol=1e-12)


@pytest.mark.parametrize("robot_ranges", [True, False])
def test_noisy_sightings_recover_headings_and_do_not_worsen_positions(robot_ranges):
    # sigma 0.05 on ranges of up to 14, 0.02 rad on bearings: a sighting's error across its
    # line of sight (up to 0.28) dominates its range's; RMSE of the positions over 20 draws
    sigma_d, sigma_b = 0.05, 0.02
    with_bearings, plain_cdm, trilaterated, distances_only = [], [], [], []
    for seed in range(20):
        problem, headings = robots_and_landmarks(seed, noise_distance=sigma_d, noise_bearing=sigma_b,
                                                 robot_ranges=robot_ranges)
        result = orient.estimate(problem)
        assert result.status == "ok", result.reason
        # four sightings each: the heading's error is about sigma_b / 2 plus the position's
        assert heading_error(result, headings, range(4, problem.n)) < 3 * sigma_b
        with_bearings.append(rmse(result.coordinates, problem.truth, "relative"))
        plain_cdm.append(rmse(orient.estimate(problem, fit=False).coordinates, problem.truth, "relative"))
        trilaterated.append(rmse([ranges_only(problem)], problem.truth, "relative"))
        distances_only.append(rmse(mds.estimate(problem).coordinates, problem.truth, "relative"))
    mean = {k: float(np.mean(v)) for k, v in (("fit", with_bearings), ("cdm", plain_cdm),
                                                ("trilateration", trilaterated),
                                                ("mds", distances_only))}
    # not worse than without the bearings (ranges only: trilateration, mds) ...
    assert mean["fit"] <= mean["trilateration"] and mean["fit"] <= mean["mds"], mean
    # ... which cdm's unweighted edge vectors alone would be here (why the fit is there)
    assert mean["cdm"] > mean["trilateration"], mean


def test_headings_near_the_cut_are_averaged_on_the_circle():
    # headings within 0.06 of +-pi and noisy bearings: the estimates of one robot's heading
    # from its four sightings fall on both sides of the cut, where their arithmetic mean
    # would land near 0
    near = np.concatenate([np.zeros(4), wrap(np.pi + 0.01 * np.arange(1, 7) * (-1.0) ** np.arange(6))])
    problem, headings = robots_and_landmarks(3, noise_bearing=0.02, headings=near)
    assert (headings[4:] > 3).any() and (headings[4:] < -3).any()
    for fit in (True, False):
        result = orient.estimate(problem, fit=fit)
        assert result.status == "ok"
        assert heading_error(result, headings, range(4, 10)) < 0.05


def test_a_two_way_group_takes_its_heading_from_one_members_sightings():
    # R4 and R5 sight each other (a two-way edge), only R4 sights the landmarks; R5 ranges to
    # R4 and one landmark only, so it is placed by R4's oriented bearing of it.  R6 sights
    # the landmarks only, so the two-way step leaves it (and the landmarks' frame) out
    rng = np.random.default_rng(11)
    x = np.vstack([CORNERS, rng.uniform(1, SIDE - 1, (3, 2))])
    headings = rng.uniform(-np.pi, np.pi, 7)
    ranges = [(a, r) for a in range(4) for r in (4, 6)] + [(0, 5), (4, 5)]
    sights = [(r, a) for r in (4, 6) for a in range(4)] + [(4, 5), (5, 4)]
    problem = build(x, headings, ranges, sights, anchors=range(4), rng=rng)
    result = orient.estimate(problem)
    assert result.status == "ok", result.reason
    assert heading_error(result, headings, [4, 5, 6]) < 1e-9
    assert list(result.info["sighted"]) == ["R4, R5", "R6"]
    # oriented in the first round, from R4's sightings of the landmarks (R5 not placed yet)
    assert result.info["sighted"]["R4, R5"]["bearings"] == 4 and result.info["one_way_rounds"] == 2
    assert rmse(result.coordinates, x, "relative") < 1e-9


def test_one_way_bearings_propagate_headings_without_anchors():
    # no anchors: the two-way component of R0..R3 (reference R0) is oriented by eq. 8-12; R4
    # sights R1 and R2 one way and ranges to R0, R1, R2 (placed by trilateration, oriented in
    # the first round); R4 also sights R5 one way with a range, which places R5 once R4 is
    # oriented; R5 sights R3 one way (second round)
    rng = np.random.default_rng(5)
    x = rng.uniform(0, SIDE, (6, 2))
    headings = rng.uniform(-np.pi, np.pi, 6)
    core = [(0, 1), (1, 2), (2, 3), (0, 3), (0, 2)]
    sights = [p for a, b in core for p in ((a, b), (b, a))] + [(4, 1), (4, 2), (4, 5), (5, 3)]
    ranges = core + [(0, 4), (1, 4), (2, 4), (4, 5), (3, 5)]
    problem = build(x, headings, ranges, sights)
    result = orient.estimate(problem)
    assert result.status == "ok", result.reason
    assert result.info["frame_from"] == "reference node" and result.info["reference"] == 0
    assert result.info["one_way_rounds"] == 3 and result.info["trilaterated"] == []
    assert list(result.info["sighted"]) == ["R4", "R5"]
    relative = wrap(headings - headings[0])
    np.testing.assert_allclose(wrap(np.asarray(result.info["orientations"]) - relative + 1) - 1, 0,
                               atol=1e-9)
    assert rmse(result.coordinates, x, "relative") < 1e-9


def test_nodes_without_enough_to_orient_them_are_named():
    # R9 ranges to two landmarks only and nobody oriented sights it: neither placed nor
    # oriented; R8 is placed (four landmark ranges) but its only bearing sights R9
    problem, _ = robots_and_landmarks(2, robots=6)
    keep = [b for b in problem.bearings if b.pair[0] not in (8, 9)]
    problem.bearings = tuple(keep) + (Bearing(pair=(9, 0), angle=0.3), Bearing(pair=(9, 1), angle=1.0),
                                      Bearing(pair=(8, 9), angle=0.1))
    for k in (2, 3, 4, 5, 6, 7, 8):  # R9 keeps its ranges to L0 and L1 only
        problem.measured[9, k] = problem.measured[k, 9] = False
        problem.lower[9, k] = problem.lower[k, 9] = 0.0
        problem.upper[9, k] = problem.upper[k, 9] = 4 * SIDE**2
    result = orient.estimate(problem)
    assert result.status == "failed" and result.coordinates == []
    assert "not placed: R9 (ranges to 2 placed points, 3 needed" in result.reason
    assert "heading not determined" in result.reason
    assert set(result.info["undetermined"]) == {"R8", "R9"}
    assert result.info["undetermined"]["R8"] == "it sights R9, none placed"
    assert result.info["undetermined"]["R9"].startswith("not placed: ranges to 2 placed points")
    assert set(result.info["unplaced"]) == {"R9"}
    # the other robots are oriented all the same
    assert np.isfinite(np.asarray(result.info["orientations"])[4:8]).all()
    # and compare shows the reason in its row
    row = compare([problem], ["orient"])[0]
    assert row["status"] == "failed" and "R9" in row["reason"] and "R8" in row["reason"]


def test_without_anchors_or_two_way_edges_nothing_gives_a_frame():
    problem, _ = robots_and_landmarks(0)
    problem.anchors = {}
    result = orient.estimate(problem)
    assert result.status == "failed"
    assert result.reason.startswith("orient: no edge has bearings from both ends")
    assert "anchors" in result.reason


def test_collinear_landmarks_leave_the_mirror_open():
    # three landmarks on a line cannot trilaterate: the robots are not placed, and said so
    rng = np.random.default_rng(1)
    x = np.vstack([[[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]], rng.uniform(1, 9, (2, 2))])
    headings = rng.uniform(-np.pi, np.pi, 5)
    problem = build(x, headings, [(a, r) for a in range(3) for r in (3, 4)],
                    [(r, a) for a in range(3) for r in (3, 4)], anchors=range(3))
    result = orient.estimate(problem)
    assert result.status == "failed"
    assert "R3, R4 (its 3 ranges to placed points are collinear" in result.reason
