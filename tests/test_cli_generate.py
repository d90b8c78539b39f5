"""`locsolve generate network`: files that validate and load back as the generator's problem."""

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
        assert cli("generate", "network", "--nodes", "6", "--dim", "2", "--seed", seed, "-o", str(path)).exit_code == 0
        texts.append(path.read_bytes())
    assert texts[0] == texts[1] != texts[2]


def test_stdout_output_is_a_problem_file():
    result = cli("generate", "network", "--nodes", "5", "--dim", "2", "--seed", "2", "-o", "-")
    assert result.exit_code == 0, result.output
    assert problems_equal(loads_problem(result.stdout, "<stdout>"), generate.network(5, 2, seed=2))


def test_generated_scenario_works_with_compare_trials(tmp_path):
    path = tmp_path / "net.yaml"
    assert cli("generate", "network", "--nodes", "6", "--dim", "2", "--bearings", "-o", str(path)).exit_code == 0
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
    one_error_line(cli("generate", "network", "--nodes", "6", "--dim", "2", "-o", str(tmp_path / "no" / "x.yaml")),
                   f"{tmp_path / 'no' / 'x.yaml'}: -o: cannot write here: no folder")
    assert list(tmp_path.iterdir()) == []


def test_usage_errors_exit_2():
    for args in (["--dim", "2", "-o", "x.yaml"], ["--nodes", "1", "--dim", "2", "-o", "x.yaml"],
                 ["--nodes", "5", "--dim", "2"], ["--nodes", "5", "--dim", "2", "--orient-fraction", "2", "-o", "x"]):
        result = cli("generate", "network", *args)
        assert result.exit_code == 2 and "Error" in result.stderr, args


# ---- huge requests: a stated limit, one line, before anything is allocated ----------------


@pytest.mark.parametrize("args, prefix", [
    (["--nodes", "1000000", "--dim", "2"], "--nodes: 1,000,000 nodes: at most 200, the most points"),
    (["--nodes", "201", "--dim", "2"], "--nodes: 201 nodes: at most 200"),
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
    from locsolve.bnp.limits import MAX_POINTS
    from locsolve.errors import OptionError

    assert generate.MAX_NODES == MAX_POINTS
    monkeypatch.setattr(np.random, "default_rng", None)
    with pytest.raises(OptionError, match="^--nodes: "):
        generate.network(10**6, 2)
    with pytest.raises(OptionError, match="^--orient-fraction: "):
        generate.network(200, 3, orient_fraction=0.01)


def test_the_largest_network_is_generated(tmp_path):
    problem = generate.network(generate.MAX_NODES, 3, radius=0.3, seed=1)
    assert problem.n == 200 and problem.measured.any()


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
                    "distance noise 0.01, orientation signs for 0.2 of the (face, apex pair) choices, "
                    "directions, bearings, angle noise 0.05 rad")
    for kwargs in ({}, {"radius": 0.5}, {"noise_angle": 0.1}, {"dim": 3, "directions": "both"}):
        text = generate.network(6, kwargs.pop("dim", 2), **kwargs).description
        assert "None" not in text and "angle" not in text
