"""The common frame of every solution (locsolve/certify/gauge.py): on random configurations, its
degenerate cases and mirror images, and on solved corpus problems, in the file, the summary and
``--json``."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.certify import carried_radius, roles, to_gauge
from locsolve.cli import main
from locsolve.embed import orientation_sign, squared_distances
from locsolve.io import load_problem
from locsolve.io.hdf5 import read_result


def rotation(rng, q):
    Q, R = np.linalg.qr(rng.normal(size=(q, q)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


@pytest.mark.parametrize("q", [1, 2, 3])
def test_gauge_fixes_the_first_points_and_keeps_distances(q):
    rng = np.random.default_rng(q)
    for _ in range(20):
        X = rng.normal(size=(6, q)) * 5
        Y = to_gauge(X)
        assert np.array_equal(Y[0], np.zeros(q))
        assert Y[1, 0] > 0 and (q == 1 or np.all(Y[1, 1:] == 0))
        if q >= 2:
            assert Y[2, 1] > 0 and np.all(Y[2, 2:] == 0)
        if q == 3:
            assert Y[3, 2] > 0
        assert np.allclose(squared_distances(Y), squared_distances(X), rtol=1e-12, atol=1e-12)
        # moved rigidly anywhere first: the same picture
        Z = X @ rotation(rng, q) + rng.normal(size=q) * 10
        assert np.allclose(to_gauge(Z), Y, atol=1e-9)


def test_mirror_images_of_one_configuration_are_one_picture():
    """2-D: the third point's side is fixed; 3-D: the fourth point's (z > 0); so a mirror
    image (the same solution in distance space) is the same picture."""
    rng = np.random.default_rng(7)
    X = rng.normal(size=(5, 2))
    assert np.allclose(to_gauge(X * [1, -1]), to_gauge(X), atol=1e-12)
    for _ in range(20):
        X = rng.normal(size=(6, 3))
        Y = to_gauge(X)
        assert Y[3, 2] > 0
        assert np.allclose(to_gauge(X * [1, 1, -1]), Y, atol=1e-12)
        assert np.allclose(to_gauge(X @ rotation(rng, 3) * [-1, 1, 1]), Y, atol=1e-9)
    # the fourth point in the plane of the first three: the next one takes its role
    X = rng.normal(size=(6, 3))
    X[3] = X[0] + 0.3 * (X[1] - X[0]) + 0.5 * (X[2] - X[0])
    assert to_gauge(X)[3, 2] == pytest.approx(0.0, abs=1e-12) and to_gauge(X)[4, 2] > 0


def test_degenerate_points_are_skipped():
    X = np.array([[1.0, 1.0], [1.0, 1.0], [3.0, 1.0], [5.0, 1.0], [2.0, -1.0]])
    assert roles(X) == (0, 2, 4)  # 1 coincides with 0; 3 is on the line of 0 and 2
    Y = to_gauge(X)
    assert np.allclose(Y, [[0, 0], [0, 0], [2, 0], [4, 0], [1, 2]])
    line = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.0, 0.0, -1.0]])
    assert np.allclose(to_gauge(line), [[0, 0, 0], [2, 0, 0], [-1, 0, 0]])
    assert np.array_equal(to_gauge(np.zeros((3, 2))), np.zeros((3, 2)))


def test_orientation_signs_survive_the_gauge():
    rng = np.random.default_rng(3)
    for q in (2, 3):
        for _ in range(20):
            X = rng.normal(size=(q + 3, q))
            face, apexes = tuple(range(q)), (q, q + 1)
            assert orientation_sign(to_gauge(X), face, apexes) == orientation_sign(X, face, apexes)


def test_carried_radius_covers_the_motion():
    rng = np.random.default_rng(5)
    X = rng.normal(size=(6, 3)) * 20
    Y = to_gauge(X)
    r = carried_radius(X, Y, 1e-10)
    assert 1e-10 < r < 1e-9  # at most sqrt(3) times, plus the rounding
    assert carried_radius(X, Y, 0.0) > 0  # an inexact motion: no longer "the coordinates"


def test_robots6_free_solutions_share_a_frame_and_flips_show_as_mirror_images():
    """R1 at the origin, R2 on +x, R3 above in all 8 solutions; two solutions that differ only
    in R5 show it mirrored across the line R2-R6 (R5 is hinged on R2 and R6)."""
    r = solve(load_problem(PROBLEMS / "robots6-free.yaml"))
    X = [s.coordinates for s in r.solutions]
    assert len(X) == 8
    for Y in X:
        assert np.array_equal(Y[0], [0.0, 0.0]) and Y[1, 1] == 0.0 and Y[1, 0] > 0
        assert Y[2, 1] > 0
        assert np.allclose(Y[:3], X[0][:3], atol=1e-3)  # the triangle R1 R2 R3 is one picture
    pairs = 0
    for i in range(8):
        for j in range(i + 1, 8):
            others = [0, 1, 2, 3, 5]
            if np.allclose(X[i][others], X[j][others], atol=0.05):
                a, b = X[i][1], X[i][5]
                e = (b - a) / np.linalg.norm(b - a)
                p = X[i][4] - a
                mirror = a + 2 * (p @ e) * e - p
                assert np.allclose(mirror, X[j][4], atol=0.05)
                pairs += 1
    assert pairs == 4


def test_octahedral_modes_share_the_base(tmp_path):
    out = tmp_path / "octa.h5"
    res = CliRunner().invoke(main, ["solve", str(PROBLEMS / "octahedral.yaml"), "-o", str(out),
                                    "--json", "-"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    base = np.array([[0, 0, 0], [12, 0, 0], [6, 6 * np.sqrt(3), 0]])
    stored = read_result(out).solutions
    assert len(stored) == 6
    for s, d in zip(stored, data["solutions"]):
        assert np.allclose(s.coordinates[:3], base, atol=1e-9)
        assert np.array_equal(np.asarray(d["coordinates"]), s.coordinates)  # summary == file
        assert s.certified == "unique"
