"""Scenario generator: random networks and campaigns with truth, and fresh noisy draws."""

import math

import numpy as np
import pytest

from locsolve import generate
from locsolve.describe import describe, truth_violation
from locsolve.evaluate import in_range, orientation_ok
from locsolve.io import dump_problem, loads_problem
from locsolve.io.table import table_problem
from locsolve.methods.edges import unit_vectors


def test_points_in_the_square_and_reproducible():
    a = generate.network(20, 2, square=3.0, seed=5)
    b = generate.network(20, 2, square=3.0, seed=5)
    c = generate.network(20, 2, square=3.0, seed=6)
    assert a.truth.shape == (20, 2) and a.truth.min() >= 0 and a.truth.max() <= 3.0
    np.testing.assert_array_equal(a.truth, b.truth)
    np.testing.assert_array_equal(a.lower, b.lower)
    assert not np.allclose(a.truth, c.truth)
    assert a.unknown_max == pytest.approx(3.0 * math.sqrt(2))
    cube = generate.network(10, 3, seed=0)
    assert cube.truth.shape == (10, 3) and cube.dimension == 3


def test_radius_graph_and_noiseless_ranges():
    problem = generate.network(15, 2, radius=0.4, seed=2)
    d = np.linalg.norm(problem.truth[:, None] - problem.truth[None], axis=2)
    off = ~np.eye(15, dtype=bool)
    np.testing.assert_array_equal(problem.measured[off], (d <= 0.4)[off])
    m = problem.measured
    np.testing.assert_allclose(problem.lower[m], d[m] ** 2, rtol=1e-12)
    np.testing.assert_allclose(problem.upper[m], d[m] ** 2, rtol=1e-12)
    assert np.all(problem.lower[~m] == 0)
    assert np.all(problem.upper[~m & off] == pytest.approx(problem.unknown_max**2))
    assert np.all(np.diag(problem.upper) == 0)
    np.testing.assert_array_equal(problem.lower, problem.lower.T)
    assert generate.network(6, 2, seed=0).measured[off[:6, :6]].all()


def test_noisy_ranges_are_value_plus_minus_three_sigma():
    sigma = 0.02
    draw = generate.draw(generate.network(30, 2, seed=1), noise_distance=sigma, noise_angle=0.0,
                         rng=np.random.default_rng(3))
    p, values = draw.problem, draw.distances
    m = np.triu(p.measured, 1)
    np.testing.assert_allclose(np.sqrt(p.upper[m]), values[m] + 3 * sigma)
    np.testing.assert_allclose(np.sqrt(p.lower[m]), np.maximum(values[m] - 3 * sigma, 0))
    d = np.linalg.norm(p.truth[:, None] - p.truth[None], axis=2)[m]
    noise = values[m] - d
    assert abs(noise.std() - sigma) < 0.1 * sigma and abs(noise.mean()) < 0.2 * sigma
    # the truth sits inside a 3-sigma range in about 99.7 % of the pairs
    assert in_range(p.truth, p) > 0.98


def test_orientation_signs_from_truth():
    problem = generate.network(7, 2, orient_fraction=0.25, seed=4)
    total = math.comb(7, 2) * math.comb(5, 2)
    assert len(problem.orientations) == round(0.25 * total)
    keys = {(o.face, o.apexes) for o in problem.orientations}
    assert len(keys) == len(problem.orientations)
    assert {o.sign for o in problem.orientations} == {-1, 1}
    assert orientation_ok(problem.truth, problem) == 1.0
    for o in problem.orientations:
        assert len(o.face) == 2 and not set(o.face) & set(o.apexes)
    cube = generate.network(12, 3, orient_fraction=0.001, seed=4)  # sampled, not enumerated
    assert len(cube.orientations) == round(0.001 * math.comb(12, 3) * math.comb(9, 2))
    assert orientation_ok(cube.truth, cube) == 1.0


def test_directions_from_truth_2d_and_3d():
    for dim in (2, 3):
        problem = generate.network(6, dim, radius=0.9, directions=True, seed=dim)
        assert [d.pair for d in problem.directions] == problem.measured_pairs()
        u = unit_vectors(problem.directions, dim)
        for (i, k), row in zip([d.pair for d in problem.directions], u):
            v = problem.truth[k] - problem.truth[i]
            np.testing.assert_allclose(row, v / np.linalg.norm(v), atol=1e-12)
    both = generate.network(5, 2, directions="both", seed=0)
    assert len(both.directions) == 2 * 10


def test_noisy_directions_have_the_requested_spread():
    problem = generate.network(40, 2, directions=True, noise_angle=0.1, seed=7)
    truth = generate.network(40, 2, directions=True, seed=7)
    error = np.array([a.angle - b.angle for a, b in zip(problem.directions, truth.directions)])
    error = np.mod(error + np.pi, 2 * np.pi) - np.pi
    assert abs(error.std() - 0.1) < 0.01
    assert all(d.sigma == 0.1 for d in problem.directions)


def test_bearings_are_in_random_local_frames():
    problem = generate.network(6, 2, bearings=True, seed=9)
    assert len(problem.bearings) == 2 * 15 and problem.directions == ()
    bearing = {b.pair: b.angle for b in problem.bearings}
    x = problem.truth
    offsets = []
    for (i, k), angle in bearing.items():
        v = x[k] - x[i]
        offsets.append((i, np.mod(np.arctan2(v[1], v[0]) - angle, 2 * np.pi)))
    # one frame angle per observer, and not the common frame
    frames = {}
    for i, off in offsets:
        frames.setdefault(i, off)
        assert abs(np.angle(np.exp(1j * (frames[i] - off)))) < 1e-12
    assert max(abs(np.angle(np.exp(1j * f))) for f in frames.values()) > 0.1
    with pytest.raises(ValueError):
        generate.network(6, 3, bearings=True)


def test_redraw_keeps_the_scenario_and_changes_the_measurements():
    base = generate.network(8, 2, radius=0.8, orient_fraction=0.1, directions=True, bearings=True, seed=1)
    a = generate.redraw(base, noise_distance=0.05, noise_angle=0.1, rng=np.random.default_rng(1))
    b = generate.redraw(base, noise_distance=0.05, noise_angle=0.1, rng=np.random.default_rng(1))
    c = generate.redraw(base, noise_distance=0.05, noise_angle=0.1, rng=np.random.default_rng(2))
    for p in (a, c):
        np.testing.assert_array_equal(p.truth, base.truth)
        np.testing.assert_array_equal(p.measured, base.measured)
        assert p.orientations == base.orientations
        assert [d.pair for d in p.directions] == [d.pair for d in base.directions]
        assert [x.pair for x in p.bearings] == [x.pair for x in base.bearings]
    np.testing.assert_array_equal(a.lower, b.lower)
    assert a.directions == b.directions
    assert not np.allclose(a.upper, c.upper)
    m = np.triu(base.measured, 1)
    assert np.all(a.upper[m] > a.lower[m])
    with pytest.raises(ValueError):
        base.truth = None
        generate.redraw(base, noise_distance=0.1, noise_angle=0.1, rng=np.random.default_rng(0))


# ---- truncated noise: the truth meets every range; each range's sigma recorded -------------


def read_back(problem):
    return loads_problem(dump_problem(problem), f"{problem.name}.yaml")


def pair_violation(problem):
    """(n, n) amount by which the truth leaves each measured range (0 inside)."""
    x = problem.truth
    s = ((x[:, None, :] - x[None, :, :]) ** 2).sum(axis=2)
    out = np.maximum(problem.lower - s, s - problem.upper)
    return np.where(problem.measured, np.maximum(out, 0.0), 0.0)


@pytest.mark.parametrize("seed", range(1, 21))
def test_truncated_noise_keeps_the_truth_inside_every_range(seed):
    """The issue's command (``--nodes 40 --dim 3 --radius 0.6 --noise-distance 0.002``):
    untruncated, 11 of these 20 seeds leave a range (seed 1 by 0.000151); truncated, none."""
    problem = generate.network(40, 3, radius=0.6, noise_distance=0.002, seed=seed)
    assert truth_violation(read_back(problem)) == 0
    assert "(Gaussian truncated at 3 sigma)" in problem.description


def test_untruncated_noise_is_the_plain_gaussian_and_says_so():
    left = 0
    for seed in range(1, 21):
        p = generate.network(40, 3, radius=0.6, noise_distance=0.002, noise="untruncated", seed=seed)
        assert "untruncated Gaussian" in p.description
        left += truth_violation(read_back(p)) > 0
    assert left == 11  # seeds 1, 3, 4, 6, 7, 8, 10, 11, 16, 17, 18
    # without an exceedance the two draws are the same numbers (one generator stream)
    a = generate.network(40, 3, radius=0.6, noise_distance=0.002, seed=2)
    b = generate.network(40, 3, radius=0.6, noise_distance=0.002, noise="untruncated", seed=2)
    np.testing.assert_array_equal(a.lower, b.lower)
    with pytest.raises(generate.OptionError, match="^noise: "):
        generate.network(5, 2, noise_distance=0.1, noise="clipped")


def test_each_range_carries_its_sigma():
    p = generate.network(15, 2, radius=0.5, noise_distance=0.01, seed=3)
    m = p.measured
    assert p.sigma_factor == 3.0 and np.all(p.sigma[m] == 0.01) and np.isnan(p.sigma[~m]).all()
    text = dump_problem(p)
    assert text.count("sigma: 0.01}") == len(p.measured_pairs())
    assert np.array_equal(read_back(p).sigma, p.sigma, equal_nan=True)
    assert generate.network(6, 2).sigma is None  # exact data: no sigma


def test_draw_truncates_and_redraw_follows_draw():
    base = generate.network(60, 2, radius=0.4, seed=1)
    i, k = np.nonzero(np.triu(base.measured, 1))
    d = np.linalg.norm(base.truth[i] - base.truth[k], axis=1)
    worst = {}
    for noise in generate.NOISE_MODELS:
        errors = []
        for t in range(30):
            drawn = generate.draw(base, noise_distance=0.01, noise_angle=0.0, noise=noise,
                                  rng=np.random.default_rng([7, t]))
            errors.append(drawn.distances[i, k] - d)
            if noise == "truncated":
                assert truth_violation(read_back(drawn.problem)) == 0
            again = generate.redraw(base, noise_distance=0.01, noise_angle=0.0, noise=noise,
                                    rng=np.random.default_rng([7, t]))
            np.testing.assert_array_equal(again.upper, drawn.problem.upper)
        worst[noise] = np.abs(np.concatenate(errors)).max()
        e = np.concatenate(errors)
        assert abs(e.std() - 0.01) < 0.05 * 0.01
    assert worst["truncated"] <= 3 * 0.01 < worst["untruncated"]


def test_truncated_reads_are_redrawn_not_clipped():
    rng = np.random.default_rng(0)
    d = np.full(200_000, 5.0)
    reads, error = generate.noisy_reads(d, 0.1, rng)
    assert np.abs(error).max() <= 0.3 and np.mean(np.abs(error) > 0.2999) < 1e-4  # no atom at 3 sigma
    assert error.std() == pytest.approx(0.1 * 0.98658, rel=0.01)  # the truncated normal's
    reads, error = generate.noisy_reads(np.full(1000, 0.01), 0.1, rng, nonnegative=True)
    assert reads.min() >= 0


# ---- heavy tails: misread ranges, named in the description --------------------------------


def test_outliers_are_misread_beyond_3_sigma_and_named():
    p = generate.network(30, 2, radius=0.5, noise_distance=0.002, outliers=0.05, seed=4)
    named = generate.misread_pairs(p)
    m = len(p.measured_pairs())
    assert len(named) == round(0.05 * m) and "scale 0.1 " in p.description
    violation = pair_violation(read_back(p))
    left = {(p.labels[i], p.labels[k]) for i, k in zip(*np.nonzero(np.triu(violation, 1)))}
    assert left == set(named)  # the truth leaves exactly the misread ranges
    # misread by metres-scale errors, as sigma ranges: each still value +- 3 sigma
    i, k = (np.array([p.index(a) for a, _ in named]), np.array([p.index(b) for _, b in named]))
    width = np.sqrt(p.upper[i, k]) - np.sqrt(p.lower[i, k])
    np.testing.assert_allclose(width[np.sqrt(p.lower[i, k]) > 0], 6 * 0.002, rtol=1e-6)
    d = np.linalg.norm(p.truth[i] - p.truth[k], axis=1)
    mid = 0.5 * (np.sqrt(p.upper[i, k]) + np.sqrt(p.lower[i, k]))
    assert np.all(np.abs(mid - d) > 3 * 0.002)
    assert np.median(np.abs(mid - d)) > 0.02
    # at least one whenever asked; none by default; reproducible
    assert len(generate.misread_pairs(generate.network(8, 2, noise_distance=0.01, outliers=1e-6,
                                                       seed=1))) == 1
    assert generate.misread_pairs(generate.network(8, 2, noise_distance=0.01, seed=1)) == []
    again = generate.network(30, 2, radius=0.5, noise_distance=0.002, outliers=0.05, seed=4)
    assert again.description == p.description
    np.testing.assert_array_equal(again.upper, p.upper)


def test_draw_reports_its_misread_pairs():
    base = generate.network(20, 2, radius=0.6, seed=2)
    drawn = generate.draw(base, noise_distance=0.01, noise_angle=0.0, outliers=0.1,
                          outlier_scale=0.2, rng=np.random.default_rng(1))
    assert len(drawn.misread) == round(0.1 * len(base.measured_pairs()))
    violation = pair_violation(drawn.problem)
    assert set(zip(*np.nonzero(np.triu(violation, 1)))) == set(drawn.misread)
    i, k = np.array(drawn.misread).T
    assert np.all((drawn.distances[i, k] >= 0) & (drawn.distances[i, k] <= base.unknown_max))
    with pytest.raises(ValueError, match="outlier scale"):
        generate.draw(base, noise_distance=0.01, noise_angle=0.0, outliers=0.1,
                      rng=np.random.default_rng(1))


@pytest.mark.parametrize("nodes,noise,fraction,seed", [(12, 0.002, 0.05, 2), (15, 0.005, 0.03, 3),
                                                        (10, 0.002, 0.03, 1)])
def test_diagnose_names_a_misread_range(nodes, noise, fraction, seed):
    from locsolve.diagnose import diagnose

    p = generate.network(nodes, 2, radius=0.6, noise_distance=noise, outliers=fraction, seed=seed)
    misread = set(generate.misread_pairs(p))
    assert 1 <= len(misread) <= 3  # a repair removes at most 3 (diagnose's max_drop)
    d = diagnose(p)
    assert d.status == "repaired", d.as_dict()
    named = {tuple(p.labels[i] for i in d.constraints[j].pair) for r in d.repairs for j in r}
    assert named & misread, (named, misread)


def test_diagnose_names_a_misread_range_of_a_campaign():
    from locsolve.diagnose import diagnose

    p = generate.campaign(landmarks=6, robots=2, poses=4, outliers=0.05, seed=1)
    misread = set(generate.misread_pairs(p))
    d = diagnose(p)
    assert d.status == "repaired", d.as_dict()
    named = {tuple(p.labels[i] for i in d.constraints[j].pair) for r in d.repairs for j in r}
    assert named & misread, (named, misread)


# ---- campaigns: robots in a room ranging landmarks (the anchors) and each other -----------


def ranged_pairs(p):
    """The measured pairs that are ranges (not the anchors' folded pairs)."""
    return p.measured & ~p.anchor_pairs


@pytest.mark.parametrize("dim,seed", [(2, 0), (2, 1), (2, 7), (3, 0), (3, 5)])
def test_campaign_truth_meets_every_range(dim, seed):
    p = generate.campaign(dim=dim, seed=seed)
    assert p.n == 12 + 4 * 20 and p.dimension == dim
    assert p.labels[:3] == ("L01", "L02", "L03") and p.labels[12:14] == ("R1.01", "R1.02")
    assert p.labels[-1] == "R4.20"
    loaded = read_back(p)
    assert truth_violation(loaded) == 0 and truth_violation(p) == 0
    info = describe(loaded)
    assert info["graph"]["connected"] and info["graph"]["rigid"]
    room = np.array(generate.ROOMS[dim])
    x = p.truth
    assert np.all(x >= 0) and np.all(x <= room)
    # the landmarks are on the walls and are the anchors
    marks = x[:12]
    on_wall = np.isclose(marks[:, 0], 0) | np.isclose(marks[:, 0], room[0]) | \
        np.isclose(marks[:, 1], 0) | np.isclose(marks[:, 1], room[1])
    assert on_wall.all() and sorted(p.anchors) == list(range(12)) and not p.anchor_sigma
    for j in range(12):
        np.testing.assert_array_equal(p.anchors[j], marks[j])
    # the poses stay inside, a smooth walk of 0.3 m steps
    poses = x[12:].reshape(4, 20, dim)
    assert np.all(poses >= 0.5 - 1e-12) and np.all(poses <= room - 0.5 + 1e-12)
    steps = np.linalg.norm(np.diff(poses, axis=1), axis=2)
    assert np.all(steps <= 0.3 + 1e-9) and np.median(steps) > 0.25
    # every pose ranges at least dim + 1 landmarks; poses range only poses of their time step
    r = ranged_pairs(p)
    assert np.all(r[12:, :12].sum(axis=1) >= dim + 1) and np.all(r[:12, :12] == 0)
    step_of = np.tile(np.arange(20), 4)
    a, b = np.nonzero(np.triu(r[12:, 12:], 1))
    assert np.all(step_of[a] == step_of[b]) and len(a) > 0
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    nearest = d[12:, :12] <= 8.0
    assert np.all(r[12:, :12][nearest])  # every landmark within the radius is ranged
    # each range's sigma in [0.05, 0.2], the range its read +- 3 sigma
    sd = p.sigma[r]
    assert np.all((sd >= 0.05) & (sd <= 0.2)) and np.isnan(p.sigma[~r]).all()
    assert p.sigma_factor == 3
    lo, hi = np.sqrt(p.lower[r]), np.sqrt(p.upper[r])
    np.testing.assert_allclose((hi - lo)[lo > 0], 6 * sd[lo > 0], rtol=1e-9)
    assert np.all(hi - 3 * sd >= -1e-12)  # a read is never negative (two robots side by side)


def test_campaign_is_reproducible_and_the_seed_decides():
    a, b = generate.campaign(seed=3), generate.campaign(seed=3)
    c = generate.campaign(seed=4)
    assert dump_problem(a) == dump_problem(b) != dump_problem(c)


def test_campaign_options():
    p = generate.campaign(room=(20, 10), landmarks=5, robots=2, poses=7, radius=3.0, step=0.5,
                          sigma_min=0.1, sigma_max=0.1, seed=2)
    assert p.n == 5 + 14 and p.labels[-1] == "R2.07"
    assert np.all(p.truth <= [20, 10]) and truth_violation(read_back(p)) == 0
    r = ranged_pairs(p)
    assert np.all(p.sigma[r] == 0.1)
    # short radius: the nearest dim + 1 landmarks when fewer are within it
    assert np.all(r[5:, :5].sum(axis=1) >= 3)
    # every landmark is ranged by some pose (so that convert finds every anchor)
    assert np.all(r[5:, :5].any(axis=0))
    wide = generate.campaign(landmarks=15, robots=10, poses=3, seed=1)
    assert wide.labels[15:17] == ("R1.01", "R1.02") and wide.labels[-1] == "R10.03"


def test_campaign_with_surveyed_anchors():
    p = generate.campaign(dim=3, anchor_sigma=0.05, seed=1)
    assert p.anchor_sigma == {j: 0.05 for j in range(12)}
    moved = np.array([np.linalg.norm(p.anchors[j] - p.truth[j]) for j in range(12)])
    assert np.all(moved <= 3 * 0.05) and np.all(moved > 0)
    assert truth_violation(read_back(p)) == 0  # the anchors' pairs widened by their reach
    assert "surveyed, sigma 0.05 m" in p.description


@pytest.mark.parametrize("dim", [2, 3])
def test_campaign_outliers_are_the_ranges_the_truth_leaves(dim):
    p = generate.campaign(dim=dim, outliers=0.02, seed=6)
    named = generate.misread_pairs(p)
    assert len(named) == round(0.02 * ranged_pairs(p)[np.triu_indices(p.n, 1)].sum())
    violation = pair_violation(read_back(p))
    left = {(p.labels[i], p.labels[k]) for i, k in zip(*np.nonzero(np.triu(violation, 1)))}
    assert left == set(named)
    assert "scale 1.5 " in p.description  # 0.1 of the 15 m side


def reordered(problem, labels):
    """``problem``'s arrays with its points in the order ``labels``."""
    order = [problem.labels.index(lab) for lab in labels]
    ix = np.ix_(order, order)
    back = {old: new for new, old in enumerate(order)}
    return dict(lower=problem.lower[ix], upper=problem.upper[ix], measured=problem.measured[ix],
                sigma=problem.sigma[ix],
                anchors={back[i]: v for i, v in problem.anchors.items()},
                anchor_sigma={back[i]: v for i, v in problem.anchor_sigma.items()})


def assert_same_data(yaml_problem, csv_problem):
    """The truth-free data of two problems agree up to rounding (points matched by label)."""
    assert sorted(yaml_problem.labels) == sorted(csv_problem.labels)
    c = reordered(csv_problem, yaml_problem.labels)
    y = yaml_problem
    assert y.dimension == csv_problem.dimension and y.sigma_factor == csv_problem.sigma_factor
    assert y.unknown_max == pytest.approx(csv_problem.unknown_max, rel=1e-12)
    np.testing.assert_array_equal(y.measured, c["measured"])
    np.testing.assert_allclose(y.lower, c["lower"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y.upper, c["upper"], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y.sigma, c["sigma"], rtol=1e-15)  # NaN where NaN
    assert y.anchors.keys() == c["anchors"].keys() and y.anchor_sigma == c["anchor_sigma"]
    for j in y.anchors:
        np.testing.assert_array_equal(y.anchors[j], c["anchors"][j])


@pytest.mark.parametrize("dim,kwargs", [(2, {}), (3, {"anchor_sigma": 0.02, "outliers": 0.02}),
                                        (2, {"noise": "untruncated", "robots": 2, "seed": 5})])
def test_campaign_tables_read_back_by_convert(tmp_path, dim, kwargs):
    p = generate.campaign(dim=dim, **kwargs)
    written = generate.write_tables(p, tmp_path / "snap")
    assert [f.rsplit("/", 1)[1] for f in written] == ["ranges.csv", "anchors.csv", "truth.csv"]
    head = (tmp_path / "snap" / "ranges.csv").read_text().splitlines()
    assert head[0] == "a,b,distance,sigma" and len(head) == 1 + ranged_pairs(p)[np.triu_indices(p.n, 1)].sum()
    anchors = (tmp_path / "snap" / "anchors.csv").read_text().splitlines()
    assert anchors[0] == ("name,x,y" if dim == 2 else "name,x,y,z,sigma") and len(anchors) == 13
    truth = (tmp_path / "snap" / "truth.csv").read_text().splitlines()
    assert truth[0] == "name," + ",".join("xyz"[:dim]) and len(truth) == 1 + p.n
    converted = table_problem(tmp_path / "snap" / "ranges.csv",
                              anchors=tmp_path / "snap" / "anchors.csv", dimension=dim)
    assert_same_data(read_back(p), converted)
    rows = {line.split(",")[0]: [float(v) for v in line.split(",")[1:]] for line in truth[1:]}
    np.testing.assert_array_equal([rows[lab] for lab in p.labels], p.truth)


def test_campaign_refuses_what_it_cannot_do():
    Err = generate.OptionError
    for kwargs, flag in [({"dim": 4}, "--dim"), ({"room": (15, 8, 3)}, "--room"),
                         ({"room": (15, -8)}, "--room"), ({"landmarks": 2}, "--landmarks"),
                         ({"dim": 3, "landmarks": 3}, "--landmarks"), ({"robots": 0}, "--robots"),
                         ({"poses": 500}, "--poses"), ({"radius": 0}, "--radius"),
                         ({"sigma_min": 0}, "--sigma-min"),
                         ({"sigma_min": 0.3, "sigma_max": 0.2}, "--sigma-max"),
                         ({"anchor_sigma": -1}, "--anchor-sigma"), ({"outliers": 2}, "--outliers"),
                         ({"noise": "plain"}, "--noise"), ({"outlier_scale": 0}, "--outlier-scale"),
                         ({"step": 0}, "--step")]:
        with pytest.raises(Err) as caught:
            generate.campaign(**kwargs)
        # the parameter from Python, the flag on the command line (issue 24, item 10)
        assert str(caught.value).startswith(flag[2:].replace("-", "_") + ": "), kwargs
        assert caught.value.cli_line().startswith(flag + ": "), (kwargs, str(caught.value))
