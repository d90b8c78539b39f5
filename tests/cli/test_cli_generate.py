"""`locsolve generate network` and `locsolve generate campaign`: files that validate and load back
as the generator's problem, truth inside every range they write, CSV tables that convert reads
back into the same problem."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from locsolve import generate
from locsolve.cli import main
from locsolve.io import dump_problem, load_problem, loads_problem, problems_equal


def cli(*args: str):
    return CliRunner().invoke(main, list(args))


def test_generate_then_validate_round_trip(tmp_path):
    path = tmp_path / "net.yaml"
    result = cli("generate", "network", "--nodes", "7", "--dim", "2", "--seed", "3", "-o", str(path))
    assert result.exit_code == 0, result.output
    assert result.stdout.startswith(f"wrote {path} (dimension 2, 7 points, 21 measured pairs")
    check = cli("validate", str(path))
    assert check.exit_code == 0, check.output
    assert check.stdout.strip().endswith("truth)")
    loaded = load_problem(path)
    assert problems_equal(loaded, generate.network(7, 2, seed=3))
    assert not list(tmp_path.glob(".*.tmp"))  # atomic write leaves no temporary


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (["--nodes", "8", "--dim", "2", "--radius", "0.6", "--bearings", "--directions",
          "--orient-fraction", "0.2", "--noise-distance", "0.01", "--noise-angle", "0.05", "--seed", "5"],
         dict(nodes=8, dim=2, radius=0.6, bearings=True, directions=True, orient_fraction=0.2,
              noise_distance=0.01, noise_angle=0.05, seed=5)),
        (["--nodes", "6", "--dim", "3", "--square", "10", "--directions", "--orient-fraction", "0.1"],
         dict(nodes=6, dim=3, square=10.0, directions=True, orient_fraction=0.1)),
        (["--nodes", "5", "--dim", "4"], dict(nodes=5, dim=4)),
        (["--nodes", "10", "--dim", "2", "--noise-distance", "0.01", "--noise", "untruncated",
          "--outliers", "0.1", "--outlier-scale", "0.3", "--seed", "2"],
         dict(nodes=10, dim=2, noise_distance=0.01, noise="untruncated", outliers=0.1,
              outlier_scale=0.3, seed=2)),
    ],
)
def test_every_option_reaches_the_generator(tmp_path, args, kwargs):
    path = tmp_path / "net.yaml"
    result = cli("generate", "network", *args, "-o", str(path))
    assert result.exit_code == 0, result.output
    assert cli("validate", str(path)).exit_code == 0
    nodes, dim = kwargs.pop("nodes"), kwargs.pop("dim")
    expected = generate.network(nodes, dim, **kwargs)
    loaded = load_problem(path)
    assert problems_equal(loaded, expected)
    assert loaded.truth is not None and loaded.truth.shape == (nodes, dim)
    if kwargs.get("orient_fraction"):
        assert len(loaded.orientations) > 0
    if kwargs.get("directions"):
        assert len(loaded.directions) == len(loaded.measured_pairs())
    if kwargs.get("bearings"):
        assert len(loaded.bearings) == 2 * len(loaded.measured_pairs())
    if "radius" in kwargs:
        assert len(loaded.measured_pairs()) < nodes * (nodes - 1) // 2
    if "square" in kwargs:
        assert loaded.unknown_max == pytest.approx(10.0 * np.sqrt(3))


def test_seed_decides_the_file(tmp_path):
    texts = []
    for name, seed in (("a", "1"), ("b", "1"), ("c", "2")):
        path = tmp_path / f"{name}.yaml"
        assert cli("generate", "network", "--nodes", "6", "--dim", "2", "--seed", seed,
                   "-o", str(path)).exit_code == 0
        texts.append(path.read_bytes())
    assert texts[0] == texts[1] != texts[2]


def test_stdout_output_is_a_problem_file():
    result = cli("generate", "network", "--nodes", "5", "--dim", "2", "--seed", "2", "-o", "-")
    assert result.exit_code == 0, result.output
    assert problems_equal(loads_problem(result.stdout, "<stdout>"), generate.network(5, 2, seed=2))


def test_generated_scenario_works_with_compare_trials(tmp_path):
    path = tmp_path / "net.yaml"
    assert cli("generate", "network", "--nodes", "6", "--dim", "2", "--bearings",
               "-o", str(path)).exit_code == 0
    result = cli("compare", str(path), "--methods", "orient,cdm", "--trials", "2", "--json", "-")
    assert result.exit_code == 0, result.output
    assert '"status": "ok"' in result.stdout and '"not_applicable"' not in result.stdout


def one_error_line(result, prefix: str) -> None:
    assert result.exit_code == 2, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(prefix), result.stderr


def test_bad_combinations_are_one_line_and_write_nothing(tmp_path):
    path = tmp_path / "x.yaml"
    one_error_line(cli("generate", "network", "--nodes", "6", "--dim", "3", "--bearings", "-o", str(path)),
                   "--bearings: bearings are planar (2-D)")
    one_error_line(cli("generate", "network", "--nodes", "6", "--dim", "4", "--directions", "-o", str(path)),
                   "--directions: directions are 2-D or 3-D")
    one_error_line(cli("generate", "network", "--nodes", "6", "--dim", "2",
                       "-o", str(tmp_path / "no" / "x.yaml")),
                   f"{tmp_path / 'no' / 'x.yaml'}: -o: cannot write here: no folder")
    assert list(tmp_path.iterdir()) == []


def test_usage_errors_exit_2():
    for args in (["--dim", "2", "-o", "x.yaml"], ["--nodes", "1", "--dim", "2", "-o", "x.yaml"],
                 ["--nodes", "5", "--dim", "2"],
                 ["--nodes", "5", "--dim", "2", "--orient-fraction", "2", "-o", "x"]):
        result = cli("generate", "network", *args)
        assert result.exit_code == 2 and "Error" in result.stderr, args


# ---- huge requests: a stated limit, one line, before anything is allocated ----------------


@pytest.mark.parametrize("args, prefix", [
    (["--nodes", "1000000", "--dim", "2"], "--nodes: 1,000,000 nodes: at most 2000, the most points"),
    (["--nodes", "2001", "--dim", "2"], "--nodes: 2,001 nodes: at most 2000"),
    (["--nodes", "200", "--dim", "2", "--orient-fraction", "0.5"],
     "--orient-fraction: 0.5 of the 388,109,700 (face, apex pair) choices of 200 points in 2-D "
     "is 194,054,850 signs: at most 100,000"),
    (["--nodes", "5", "--dim", "1000000"], "--dim: dimension 1,000,000: at most 1000"),
    (["--nodes", "5", "--dim", "2", "--square", "1e200"], "--square: 1e+200: the diagonal"),
    (["--nodes", "5", "--dim", "2", "--noise-distance", "1e200"], "--noise-distance: 1e+200: above"),
])
def test_huge_requests_are_refused_before_allocating(tmp_path, monkeypatch, args, prefix):
    monkeypatch.setattr(np.random, "default_rng", None)  # nothing may be drawn, let alone allocated
    path = tmp_path / "huge.yaml"
    one_error_line(cli("generate", "network", *args, "-o", str(path)), prefix)
    assert list(tmp_path.iterdir()) == []
    debug = cli("--debug", "generate", "network", *args, "-o", str(path))
    assert debug.exit_code == 2 and debug.stderr.splitlines()[-1].startswith(prefix)
    assert "rerun with --debug" not in debug.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_limits_are_those_of_the_library(monkeypatch):
    from locsolve.bnp.limits import MAX_REGION_POINTS
    from locsolve.errors import OptionError

    assert generate.MAX_NODES == MAX_REGION_POINTS
    monkeypatch.setattr(np.random, "default_rng", None)
    with pytest.raises(OptionError, match="^nodes: "):
        generate.network(10**6, 2)
    with pytest.raises(OptionError, match="^orient_fraction: "):
        generate.network(200, 3, orient_fraction=0.01)


def test_the_largest_network_is_generated(tmp_path):
    problem = generate.network(generate.MAX_NODES, 2, radius=0.05, seed=1)
    assert problem.n == 2000 and problem.measured.any()


def test_internal_error_under_debug_does_not_ask_for_debug(monkeypatch, tmp_path):
    def broken(*args, **kwargs):
        raise RuntimeError("boom")

    monkeypatch.setattr(generate, "network", broken)
    args = ["generate", "network", "--nodes", "5", "--dim", "2", "-o", str(tmp_path / "x.yaml")]
    plain = cli(*args)
    assert plain.exit_code == 1
    assert plain.stderr.splitlines() == ["internal error: RuntimeError: boom (rerun with --debug)"]
    debug = cli("--debug", *args)
    assert debug.exit_code == 1 and "Traceback" in debug.stderr
    assert debug.stderr.splitlines()[-1] == "internal error: RuntimeError: boom"


# ---- generated truth lies inside its ranges, read back from the file ----------------------


def squared_both_ways(x, i, k):
    """The truth's squared distances as `locsolve info` and as the metrics compute them."""
    from locsolve.embed import squared_distances

    return ((x[i] - x[k]) ** 2).sum(axis=1), squared_distances(x)[i, k]


@pytest.mark.parametrize("args", [
    ["--nodes", "6", "--dim", "2"],  # the file of the issue: seed 0
    *(["--nodes", "12", "--dim", str(d), "--seed", str(s)] for d in (1, 2, 3, 4) for s in range(5)),
    ["--nodes", "30", "--dim", "3", "--radius", "0.6", "--square", "7.3", "--seed", "2"],
    ["--nodes", "20", "--dim", "2", "--square", "1e-3", "--directions", "--seed", "4"],
])
def test_exact_generated_file_read_back_has_its_truth_inside_every_range(tmp_path, args):
    from locsolve.describe import truth_violation

    path = tmp_path / "net.yaml"
    assert cli("generate", "network", *args, "-o", str(path)).exit_code == 0
    loaded = load_problem(path)
    assert truth_violation(loaded) == 0
    i, k = np.nonzero(np.triu(loaded.measured, 1))
    for s in squared_both_ways(loaded.truth, i, k):
        assert np.all(loaded.lower[i, k] <= s) and np.all(s <= loaded.upper[i, k])
    # exact data: zero-width ranges, and the truth (on its grid) exactly on them both ways
    assert np.array_equal(loaded.upper[i, k], loaded.lower[i, k])
    info = cli("info", str(path))
    assert "inside every measured range" in info.stdout, info.stdout


@pytest.mark.parametrize("seed", range(5))
def test_noisy_draw_read_back_contains_the_truth_where_the_noise_is_within_3_sigma(seed):
    sigma = 0.01
    base = generate.network(25, 2, seed=seed)
    drawn = generate.draw(base, noise_distance=sigma, noise_angle=0.0, rng=np.random.default_rng(seed))
    loaded = loads_problem(dump_problem(drawn.problem), "net.yaml")
    i, k = np.nonzero(np.triu(loaded.measured, 1))
    d = np.sqrt(((loaded.truth[i] - loaded.truth[k]) ** 2).sum(axis=1))
    within = np.abs(drawn.distances[i, k] - d) <= generate.RANGE_SIGMAS * sigma
    assert within.mean() > 0.98
    for s in squared_both_ways(loaded.truth, i, k):
        assert np.all((loaded.lower[i, k] <= s)[within]) and np.all((s <= loaded.upper[i, k])[within])


def test_description_names_only_what_was_set():
    assert generate.network(6, 2).description == (
        "6 points uniform in a square of side 1, every pair measured, exact distances")
    assert generate.network(5, 4).description.startswith("5 points uniform in a 4-D box of side 1")
    full = generate.network(8, 2, radius=0.6, square=2.5, orient_fraction=0.2, bearings=True,
                            directions=True, noise_distance=0.01, noise_angle=0.05, seed=5).description
    assert full == ("8 points uniform in a square of side 2.5, pairs within radius 0.6 measured, "
                    "distance noise 0.01 (Gaussian truncated at 3 sigma), orientation signs for "
                    "0.2 of the (face, apex pair) choices, directions, bearings, angle noise 0.05 rad")
    plain = generate.network(8, 2, noise_distance=0.01, noise="untruncated", outliers=0.1,
                             seed=5).description
    assert plain == ("8 points uniform in a square of side 1, every pair measured, distance noise "
                     "0.01 (untruncated Gaussian: the truth may leave a range), 3 ranges misread "
                     "by Laplace outliers of scale 0.1 beyond 3 sigma: P1-P5, P3-P5, P4-P8")
    for kwargs in ({}, {"radius": 0.5}, {"noise_angle": 0.1}, {"dim": 3, "directions": "both"}):
        text = generate.network(6, kwargs.pop("dim", 2), **kwargs).description
        assert "None" not in text and "angle" not in text


# ---- truncated noise and outliers through the command line --------------------------------


def test_issue_command_seeds_1_to_20_keep_the_truth_inside(tmp_path):
    """``locsolve generate network --nodes 40 --dim 3 --radius 0.6 --noise-distance 0.002``:
    each seed's file, read back, has its truth inside every range (``locsolve info``'s
    check); with ``--noise untruncated`` some leave one and the description says so."""
    from locsolve.describe import truth_violation

    args = ["generate", "network", "--nodes", "40", "--dim", "3", "--radius", "0.6",
            "--noise-distance", "0.002"]
    left = 0
    for seed in range(1, 21):
        path = tmp_path / f"net{seed}.yaml"
        assert cli(*args, "--seed", str(seed), "-o", str(path)).exit_code == 0
        loaded = load_problem(path)
        assert truth_violation(loaded) == 0, seed
        assert loaded.sigma_factor == 3 and np.all(loaded.sigma[loaded.measured] == 0.002)
        plain = tmp_path / f"plain{seed}.yaml"
        assert cli(*args, "--seed", str(seed), "--noise", "untruncated", "-o", str(plain)).exit_code == 0
        loaded = load_problem(plain)
        assert "untruncated Gaussian" in loaded.description
        left += truth_violation(loaded) > 0
    assert left > 5
    info = cli("info", str(tmp_path / "net1.yaml"))
    assert "inside every measured range" in info.stdout, info.stdout
    assert "leaves a measured range by 0.000151" in cli("info", str(tmp_path / "plain1.yaml")).stdout


def test_diagnose_names_a_misread_range_of_a_generated_file(tmp_path):
    import json

    path = tmp_path / "outliers.yaml"
    made = cli("generate", "network", "--nodes", "12", "--dim", "2", "--radius", "0.6",
               "--noise-distance", "0.002", "--outliers", "0.05", "--seed", "2", "-o", str(path))
    assert made.exit_code == 0, made.output
    misread = {tuple(p) for p in generate.misread_pairs(load_problem(path))}
    assert misread
    result = cli("diagnose", str(path), "-q", "--json", "-")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["status"] == "repaired"
    named = {tuple(c["pair"]) for repair in data["repairs"] for c in repair}
    assert named & misread, (named, misread)


# ---- campaigns -----------------------------------------------------------------------------


def campaign_cli(*args):
    return cli("generate", "campaign", *args)


def assert_same_data(yaml_problem, csv_problem):
    """The truth-free data of two problems agree up to rounding, points matched by label
    (convert names them in order of first appearance in the table)."""
    y, c = yaml_problem, csv_problem
    assert sorted(y.labels) == sorted(c.labels)
    order = [c.labels.index(lab) for lab in y.labels]
    ix, back = np.ix_(order, order), {old: new for new, old in enumerate(order)}
    assert y.dimension == c.dimension and y.sigma_factor == c.sigma_factor
    assert y.unknown_max == pytest.approx(c.unknown_max, rel=1e-12)
    np.testing.assert_array_equal(y.measured, c.measured[ix])
    np.testing.assert_allclose(y.lower, c.lower[ix], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y.upper, c.upper[ix], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(y.sigma, c.sigma[ix], rtol=1e-15)  # NaN where NaN
    assert y.anchor_sigma == {back[i]: v for i, v in c.anchor_sigma.items()}
    assert y.anchors.keys() == {back[i] for i in c.anchors}
    for i, v in c.anchors.items():
        np.testing.assert_array_equal(y.anchors[back[i]], v)


@pytest.mark.parametrize("dim", [2, 3])
def test_campaign_yaml_and_csv_routes_agree(tmp_path, dim):
    from locsolve.describe import truth_violation

    yaml_path, folder = tmp_path / "campaign.yaml", tmp_path / "snap"
    result = campaign_cli("--dim", str(dim), "--seed", "1", "-o", str(yaml_path), "--csv", str(folder))
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    assert lines[0].startswith(f"wrote {yaml_path} (dimension {dim}, 92 points, ")
    assert lines[0].endswith(", 12 anchors, truth)")
    assert lines[1].startswith(f"wrote {folder / 'ranges.csv'} (") and "(12 anchors)" in lines[1]
    assert lines[1].endswith(f"{folder / 'truth.csv'} (92 points)")
    assert cli("validate", str(yaml_path)).exit_code == 0
    loaded = load_problem(yaml_path)
    assert problems_equal(loaded, generate.campaign(dim=dim, seed=1))
    assert truth_violation(loaded) == 0
    info = cli("info", str(yaml_path)).stdout
    assert "inside every measured range" in info and "they fix the frame" in info
    snap = tmp_path / "snap.yaml"
    converted = cli("convert", str(folder / "ranges.csv"), "--anchors", str(folder / "anchors.csv"),
                    "--dimension", str(dim), "-o", str(snap))
    assert converted.exit_code == 0, converted.output
    assert_same_data(loaded, load_problem(snap))


def test_campaign_options_reach_the_generator(tmp_path):
    path = tmp_path / "c.yaml"
    args = ["--dim", "3", "--room", "12x6x2.5", "--landmarks", "9", "--robots", "3", "--poses",
            "7", "--step", "0.4", "--radius", "5", "--sigma-min", "0.1", "--sigma-max", "0.15",
            "--anchor-sigma", "0.01", "--noise", "untruncated", "--outliers", "0.05",
            "--outlier-scale", "2", "--seed", "4"]
    result = campaign_cli(*args, "-o", str(path))
    assert result.exit_code == 0, result.output
    expected = generate.campaign(dim=3, room=(12, 6, 2.5), landmarks=9, robots=3, poses=7,
                                 step=0.4, radius=5, sigma_min=0.1, sigma_max=0.15,
                                 anchor_sigma=0.01, noise="untruncated", outliers=0.05,
                                 outlier_scale=2, seed=4)
    assert problems_equal(load_problem(path), expected)
    assert "12 x 6 x 2.5 m room" in expected.description and generate.misread_pairs(expected)


def test_campaign_seed_decides_and_stdout(tmp_path):
    texts = []
    for name, seed in (("a", "1"), ("b", "1"), ("c", "2")):
        path = tmp_path / f"{name}.yaml"
        assert campaign_cli("--seed", seed, "--robots", "2", "--poses", "5", "-o", str(path)).exit_code == 0
        texts.append(path.read_bytes())
    assert texts[0] == texts[1] != texts[2]
    out = campaign_cli("--seed", "1", "--robots", "2", "--poses", "5", "-o", "-")
    assert out.exit_code == 0 and out.stdout.encode() == texts[0]
    both = campaign_cli("--seed", "1", "--robots", "2", "--poses", "5", "-o", "-",
                        "--csv", str(tmp_path / "t"))
    assert both.exit_code == 0 and both.stdout.encode() == texts[0]
    assert both.stderr.startswith("wrote ") and (tmp_path / "t" / "ranges.csv").exists()
    csv_only = campaign_cli("--seed", "1", "--robots", "2", "--poses", "5", "--csv", str(tmp_path / "u"))
    assert csv_only.exit_code == 0 and csv_only.stdout.startswith("wrote ")
    assert (tmp_path / "u" / "ranges.csv").read_bytes() == (tmp_path / "t" / "ranges.csv").read_bytes()


def test_campaign_help_has_examples():
    for args in (["generate", "--help"], ["generate", "campaign", "--help"]):
        result = cli(*args)
        assert result.exit_code == 0 and "Examples:" in result.stdout
        assert "locsolve generate campaign" in result.stdout


@pytest.mark.parametrize("args, prefix", [
    (["--landmarks", "2"], "--landmarks: 2 landmarks: at least 3"),
    (["--dim", "3", "--landmarks", "3"], "--landmarks: 3 landmarks: at least 4"),
    (["--room", "15x8x3"], "--room: 3 sides for a 2-D room: give 2 (e.g. 15x8)"),
    (["--room", "wide"], "--room: 'wide': the sides in metres, e.g. 15x8"),
    (["--room", "15x0"], "--room: 15x0: each side above 0"),
    (["--poses", "500"], "--poses: 12 landmarks + 4 robots x 500 poses is 2,012 points: at most 2000"),
    (["--sigma-min", "0.3"], "--sigma-max: 0.2: must be at least the smallest sigma (0.3)"),
])
def test_campaign_bad_options_are_one_line_and_write_nothing(tmp_path, args, prefix):
    path, folder = tmp_path / "x.yaml", tmp_path / "snap"
    one_error_line(campaign_cli(*args, "-o", str(path), "--csv", str(folder)), prefix)
    assert list(tmp_path.iterdir()) == []


def test_campaign_needs_somewhere_to_write(tmp_path):
    one_error_line(campaign_cli("--seed", "1"), "-o: nothing to write: give -o FILE.yaml, --csv")
    (tmp_path / "file").write_text("x")
    one_error_line(campaign_cli("--csv", str(tmp_path / "file")),
                   f"{tmp_path / 'file'}: --csv: is a file; give a folder")
    one_error_line(campaign_cli("-o", str(tmp_path / "no" / "x.yaml")),
                   f"{tmp_path / 'no' / 'x.yaml'}: -o: cannot write here: no folder")
    (tmp_path / "snap").mkdir()
    one_error_line(campaign_cli("-o", str(tmp_path / "snap" / "truth.csv"), "--csv", str(tmp_path / "snap")),
                   f"{tmp_path / 'snap' / 'truth.csv'}: --csv: is also the path of -o")
    assert list((tmp_path / "snap").iterdir()) == []
    for usage in (["--dim", "4"], ["--outliers", "2"], ["--noise", "plain"], ["--robots", "0"]):
        result = campaign_cli(*usage, "-o", str(tmp_path / "y.yaml"))
        assert result.exit_code == 2 and "Error" in result.stderr, usage
