"""Campaigns with bearings (``generate.campaign(bearings=True)``, ``locsolve generate campaign
--bearings``): each pose takes a bearing of every point it ranges in its own frame, drawn after
everything else (a campaign without bearings is unchanged for its seed), the truth meets every
pair of bearings of one pose up to that pose's heading, 3-D is refused, and the file validates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from locsolve import generate
from locsolve.angles import ANGLE_SLACK, from_bearings, wrap
from locsolve.cli import main
from locsolve.describe import truth_violation
from locsolve.io import dump_problem, load_problem, problems_equal

#: small campaigns (the default room) and the default one
CASES = [dict(robots=2, poses=6, seed=3), dict(robots=3, poses=8, radius=5.0, seed=11),
         dict(seed=1), dict(landmarks=5, robots=2, poses=7, radius=3.0, outliers=0.05, seed=2)]


def cli(*args: str):
    return CliRunner().invoke(main, list(args))


def ranged(p):
    """The pairs the campaign ranged (not the anchors' folded pairs)."""
    return p.measured & ~p.anchor_pairs


@pytest.mark.parametrize("kwargs", CASES + [dict(anchor_sigma=0.02, seed=4),
                                            dict(noise="untruncated", robots=2, seed=5)])
def test_without_bearings_the_campaign_is_unchanged(kwargs):
    plain = generate.campaign(**kwargs)
    again = generate.campaign(**kwargs, bearings=False)
    with_b = generate.campaign(**kwargs, bearings=True, bearing_sigma=0.02)
    assert not plain.bearings and not again.bearings and with_b.bearings
    assert dump_problem(plain) == dump_problem(again)  # bitwise, the file's text
    assert plain.labels == with_b.labels and plain.name == with_b.name
    for name in ("lower", "upper", "measured", "sigma", "truth", "anchor_pairs"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(with_b, name), err_msg=name)
        assert getattr(plain, name).tobytes() == getattr(with_b, name).tobytes(), name
    assert plain.unknown_max == with_b.unknown_max
    assert plain.anchors.keys() == with_b.anchors.keys() and plain.anchor_sigma == with_b.anchor_sigma
    for j in plain.anchors:
        assert plain.anchors[j].tobytes() == with_b.anchors[j].tobytes()
    # the same description, the bearings' part added before any misread part (read back)
    assert generate.misread_pairs(plain) == generate.misread_pairs(with_b)
    assert "sigma 0.02 rad" in with_b.description and "bearings" not in plain.description


@pytest.mark.parametrize("kwargs", CASES)
def test_a_bearing_for_each_end_of_a_ranged_pair_at_a_pose(kwargs):
    p = generate.campaign(**kwargs, bearings=True)
    landmarks = len(p.anchors)
    r = ranged(p)
    i, k = np.nonzero(np.triu(r, 1))
    ends_at_poses = int((i >= landmarks).sum() + (k >= landmarks).sum())
    assert len(p.bearings) == ends_at_poses
    pairs = [b.pair for b in p.bearings]
    assert len(set(pairs)) == len(pairs) and pairs == sorted(pairs)
    assert {(a, b) for a, b in pairs} == {(int(a), int(b)) for a, b in zip(*np.nonzero(r))
                                          if a >= landmarks}
    assert all(a >= landmarks for a, _ in pairs)  # the landmarks (anchors) take none
    assert all(b.sigma == generate.BEARING_SIGMA for b in p.bearings)
    assert all(-math.pi <= b.angle < math.pi for b in p.bearings)


def true_direction(x, a, b):
    return math.atan2(x[b, 1] - x[a, 1], x[b, 0] - x[a, 0])


@pytest.mark.parametrize("kwargs", CASES)
@pytest.mark.parametrize("sigma", [0.005, 0.05])
def test_the_truth_meets_every_bearing_up_to_the_heading(kwargs, sigma):
    p = generate.campaign(**kwargs, bearings=True, bearing_sigma=sigma)
    x = np.asarray(p.truth)
    k = p.sigma_factor
    assert k == 3
    by_pose: dict[int, list] = {}
    for b in p.bearings:
        by_pose.setdefault(b.pair[0], []).append(b)
    assert len(by_pose) == p.n - len(p.anchors)  # every pose ranges at least dim + 1 landmarks
    worst, headings = 0.0, []
    for at, seen in by_pose.items():
        # what the truth gives the heading from each bearing: all agree within 3 sigma
        heading = [wrap(true_direction(x, at, b.pair[1]) - b.angle) for b in seen]
        headings.append(float(heading[0]))
        for m, b1 in enumerate(seen):
            for b2 in seen[m + 1:]:
                measured = wrap(b2.angle - b1.angle)
                truth = wrap(true_direction(x, at, b2.pair[1]) - true_direction(x, at, b1.pair[1]))
                off = abs(float(wrap(measured - truth)))
                reach = k * (b1.sigma + b2.sigma)
                assert off <= reach + ANGLE_SLACK, (p.labels[at], off, reach)
                worst = max(worst, off / reach)
    assert worst > 0.3  # there is noise (the bound is not met trivially)
    # the headings are random: spread around the circle
    assert np.ptp(headings) > math.pi
    # the solver's view: every signed angle from_bearings makes holds the true angle
    for a in from_bearings(p):
        at, (u, v) = a.at, a.between
        theta = true_direction(x, at, v) - true_direction(x, at, u)
        m = round((0.5 * (a.lower + a.upper) - theta) / (2 * math.pi))
        theta += 2 * math.pi * m
        assert a.lower - ANGLE_SLACK <= theta <= a.upper + ANGLE_SLACK, a
    assert truth_violation(p) == 0 or kwargs.get("outliers")


def test_the_seed_decides_the_headings():
    a = generate.campaign(robots=2, poses=5, bearings=True, seed=1)
    b = generate.campaign(robots=2, poses=5, bearings=True, seed=1)
    c = generate.campaign(robots=2, poses=5, bearings=True, seed=2)
    assert a.bearings == b.bearings and a.bearings != c.bearings


@pytest.mark.parametrize("kwargs, flag", [
    (dict(dim=3, bearings=True), "--bearings"),
    (dict(bearings=True, bearing_sigma=0.0), "--bearing-sigma"),
    (dict(bearings=True, bearing_sigma=4.0), "--bearing-sigma"),
    (dict(bearings=True, bearing_sigma=float("nan")), "--bearing-sigma"),
])
def test_bearings_refused_in_3d_and_bad_sigmas(kwargs, flag):
    with pytest.raises(generate.OptionError) as caught:
        generate.campaign(**kwargs)
    assert str(caught.value).startswith(flag[2:].replace("-", "_") + ": ")
    assert caught.value.cli_line().startswith(flag + ": ")
    if flag == "--bearings":
        assert "planar (2-D)" in str(caught.value)
    assert not generate.campaign(dim=3, robots=1, poses=2, seed=0).bearings  # 3-D without: fine


def test_cli_round_trip(tmp_path):
    path = tmp_path / "bearings.yaml"
    result = cli("generate", "campaign", "--bearings", "--bearing-sigma", "0.01", "--robots", "3",
                 "--poses", "8", "--seed", "4", "-o", str(path))
    assert result.exit_code == 0, result.output
    expected = generate.campaign(robots=3, poses=8, bearings=True, bearing_sigma=0.01, seed=4)
    assert result.stdout.startswith(f"wrote {path} (dimension 2, 36 points, ")
    assert f"{len(expected.bearings)} bearings" in result.stdout
    check = cli("validate", str(path))
    assert check.exit_code == 0, check.output
    loaded = load_problem(path)
    assert problems_equal(loaded, expected) and loaded.bearings == expected.bearings
    assert truth_violation(loaded) == 0
    # the default sigma, and without --bearings the same file as before
    default = cli("generate", "campaign", "--bearings", "--robots", "2", "--poses", "4", "-o", "-")
    assert default.exit_code == 0, default.output
    assert "sigma: 0.005" in default.stdout
    plain = cli("generate", "campaign", "--robots", "2", "--poses", "4", "-o", "-")
    assert plain.stdout == dump_problem(generate.campaign(robots=2, poses=4))


def test_cli_3d_bearings_is_one_line_and_writes_nothing(tmp_path):
    result = cli("generate", "campaign", "--dim", "3", "--bearings", "-o", str(tmp_path / "x.yaml"),
                 "--csv", str(tmp_path / "snap"))
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("--bearings: bearings are planar (2-D)"), lines
    assert list(tmp_path.iterdir()) == []
    sigma = cli("generate", "campaign", "--bearings", "--bearing-sigma", "5", "-o", "-")
    assert sigma.exit_code == 2 and sigma.stderr.startswith("--bearing-sigma: 5: must be above 0")


def test_cli_csv_says_the_tables_carry_no_bearings(tmp_path):
    folder = tmp_path / "snap"
    result = cli("generate", "campaign", "--bearings", "--robots", "2", "--poses", "4",
                 "-o", str(tmp_path / "c.yaml"), "--csv", str(folder))
    assert result.exit_code == 0, result.output
    n = len(load_problem(tmp_path / "c.yaml").bearings)
    assert result.stderr.strip() == (f"warning: --csv: the tables carry no bearings ({n} bearings "
                                     "left out; only the problem file has them)")
    # the tables are those of the campaign without bearings
    plain = generate.tables(generate.campaign(robots=2, poses=4))
    for name, text in plain.items():
        assert (folder / name).read_text() == text
    assert "warning" not in cli("generate", "campaign", "--robots", "2", "--poses", "4",
                                "--csv", str(tmp_path / "plain")).stderr


def test_help_names_the_bearings():
    result = cli("generate", "campaign", "--help")
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    assert "--bearings" in text and "--bearing-sigma RADIANS" in text and "[default: 0.005" in text
    assert "locsolve generate campaign --bearings --bearing-sigma 0.01" in text
