"""``locsolve plot`` and ``solve --plot`` (locsolve/plot.py), and ``compare --plot``'s panels:
the figure's panels and the coordinates its artists hold, read back against the result file;
every kind of corpus result; one-line errors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from conftest import PROBLEMS
from locsolve import compare as compare_lib
from locsolve import plot as lib
from locsolve.bnp import solve
from locsolve.cli import main
from locsolve.io import load_problem
from locsolve.io.hdf5 import read_result, write_result

#: one of each kind: complete 2-D with 8 solutions (interval data), 3-D, 1-D with a sign,
#: incomplete (a flex), infeasible
KINDS = ("robots6-free", "octahedral-oriented", "line5-oriented", "fourbar-flex",
         "infeasible-triangle")


def cli(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def shown(sol) -> np.ndarray:
    """What a panel draws: the best estimate, else the coordinates."""
    return sol.coordinates if sol.estimate is None else sol.estimate


def one_line(result, prefix: str) -> str:
    assert result.exit_code == 2, (result.output, result.exception)
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith(prefix), lines
    return lines[0]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plot")
    return {name: write_result(solve(load_problem(PROBLEMS / f"{name}.yaml")),
                               folder / f"{name}.h5") for name in KINDS}


def drawn_points(ax, q: int) -> np.ndarray:
    """The coordinates of the collection with gid "points", as matplotlib holds them."""
    (points,) = [c for c in ax.collections if c.get_gid() == "points"]
    if q == 3:
        return np.column_stack(points._offsets3d)
    xy = np.asarray(points.get_offsets())
    return xy[:, :1] if q == 1 else xy


@pytest.mark.parametrize("name", KINDS)
def test_every_kind_of_result_plots_with_one_panel_per_solution(results, name, tmp_path):
    data = read_result(results[name])
    fig = lib.figure(data)
    panels = lib.panels(fig)
    assert len(panels) == max(len(data.solutions), 1)
    q = data.problem.dimension
    for ax in panels[:len(data.solutions)]:
        j = ax._locsolve_solution
        assert np.allclose(drawn_points(ax, q), shown(data.solutions[j]), atol=1e-12)
        assert ax.get_title().startswith(f"solution {j + 1}: ")
    head = fig._suptitle.get_text()
    assert head.startswith(f"{data.problem.name}: {data.status}")
    if data.status == "incomplete":
        assert "more solutions may exist" in head
    if data.status == "infeasible":
        (ax,) = panels
        assert "infeasible" in ax.texts[0].get_text()
        assert data.infeasible_reason.split()[0] in ax.texts[0].get_text()
    # and through the command line, in each format
    out = tmp_path / f"{name}.png"
    res = cli("plot", results[name], "-o", out)
    assert res.exit_code == 0, res.output
    assert out.read_bytes().startswith(b"\x89PNG") and f"wrote {out}" in res.stdout


def test_selected_solutions_titles_and_the_3d_and_1d_panels(results):
    data = read_result(results["robots6-free"])
    fig = lib.figure(data, solutions=lib.parse_solutions("3,1,3", len(data.solutions)))
    panels = lib.panels(fig)
    assert [ax._locsolve_solution for ax in panels] == [2, 0]
    assert "(2 shown)" in fig._suptitle.get_text()
    assert "certified feasible" in panels[0].get_title()
    octa = read_result(results["octahedral-oriented"])
    ax = lib.panels(lib.figure(octa))[0]
    assert ax.name == "3d"
    # the orientation faces: one shaded triangle per sign, with its vertices
    faces = [c for c in ax.collections if type(c).__name__ == "Poly3DCollection"]
    assert len(faces) == len(octa.problem.orientations)
    line = read_result(results["line5-oriented"])
    ax = lib.panels(lib.figure(line))[0]
    assert [t.get_text() for t in ax.texts].count("≠") == 1  # the one sign, opposite


def test_edges_are_the_measured_pairs(results):
    data = read_result(results["robots6-free"])
    ax = lib.panels(lib.figure(data, solutions=[4]))[0]
    X = shown(data.solutions[4])
    (edges,) = [c for c in ax.collections if type(c).__name__ == "LineCollection"]
    drawn = {tuple(sorted(map(tuple, np.round(seg, 9)))) for seg in edges.get_segments()}
    want = {tuple(sorted(map(tuple, np.round(X[[a, b]], 9))))
            for a, b in data.problem.measured_pairs()}
    assert drawn == want and len(want) == 9


def test_the_cloud_of_interval_data_fits_the_box_and_exact_data_has_none(results):
    data = read_result(results["robots6-free"])
    s = data.solutions[0]
    cloud = lib._cloud(data.problem, s, 0)
    assert cloud is not None and len(cloud) >= 10
    from locsolve.embed import squared_distances
    for Y in cloud:
        d = squared_distances(Y)
        assert ((d >= s.lower - 1e-9) & (d <= s.upper + 1e-9)).all()
    assert np.array_equal(cloud, lib._cloud(data.problem, s, 0))  # seeded
    ax = lib.panels(lib.figure(data, solutions=[0]))[0]
    assert len([c for c in ax.collections if c.get_gid() is None and len(c.get_offsets()) > 50])
    octa = read_result(results["octahedral-oriented"])
    ax = lib.panels(lib.figure(octa))[0]
    assert all(len(c.get_offsets()) <= octa.problem.n for c in ax.collections
               if hasattr(c, "get_offsets"))


def test_truth_overlay_fits_the_solution(results):
    data = read_result(results["line5-oriented"])
    ax = lib.panels(lib.figure(data))[0]
    (truth,) = [c for c in ax.collections if c.get_label() == "truth"]
    X = data.solutions[ax._locsolve_solution].coordinates
    T = np.asarray(truth.get_offsets())[:, 0]
    assert np.ptp(T) == pytest.approx(10.0)  # the truth 0 .. 10, moved, not rescaled
    assert np.abs(T - X[:, 0]).max() < 10  # drawn where the solution is


def test_solve_plot_and_formats(tmp_path):
    out, fig = tmp_path / "octa.h5", tmp_path / "octa.svg"
    res = cli("solve", PROBLEMS / "octahedral.yaml", "-o", out, "--plot", fig, "-q")
    assert res.exit_code == 0, res.output
    assert b"<svg" in fig.read_bytes()[:400] and out.exists()
    pdf = tmp_path / "x.pdf"
    assert cli("plot", out, "-o", pdf, "--solutions", "2").exit_code == 0
    assert pdf.read_bytes().startswith(b"%PDF")


def test_errors_are_one_line_and_write_nothing(results, tmp_path):
    png = tmp_path / "x.png"
    one_line(cli("plot", PROBLEMS / "robots6.yaml", "-o", png), f"{PROBLEMS / 'robots6.yaml'}: ")
    one_line(cli("plot", tmp_path / "missing.h5", "-o", png), f"{tmp_path / 'missing.h5'}: ")
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = 1
    one_line(cli("plot", other, "-o", png), f"{other}: format: ")
    damaged = tmp_path / "damaged.h5"
    damaged.write_bytes(Path(results["robots6-free"]).read_bytes()[:3000])
    one_line(cli("plot", damaged, "-o", png), f"{damaged}: ")
    one_line(cli("plot", results["robots6-free"], "-o", png, "--solutions", "9"),
             "--solutions: no solution 9: the result holds 8 solutions")
    one_line(cli("plot", results["robots6-free"], "-o", png, "--solutions", "1,x"),
             "--solutions: not a solution number: 'x'")
    one_line(cli("plot", results["robots6-free"], "-o", tmp_path / "x.jpg"),
             f"{tmp_path / 'x.jpg'}: -o: suffix '.jpg'")
    one_line(cli("plot", results["robots6-free"], "-o", tmp_path / "no" / "x.png"),
             f"{tmp_path / 'no' / 'x.png'}: -o: cannot write here")
    one_line(cli("solve", PROBLEMS / "line5.yaml", PROBLEMS / "robots6.yaml", "-o", tmp_path,
                 "--plot", png), "--plot: draws one problem's result")
    one_line(cli("solve", PROBLEMS / "line5.yaml", "-o", tmp_path / "l.h5", "--plot",
                 tmp_path / "l.gif"), f"{tmp_path / 'l.gif'}: --plot: suffix '.gif'")
    assert not png.exists() and not (tmp_path / "l.h5").exists()


def test_without_matplotlib_one_line_before_any_work(results, tmp_path, monkeypatch):
    for name in [m for m in sys.modules if m == "matplotlib" or m.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib -> ImportError
    png = tmp_path / "x.png"
    line = one_line(cli("plot", results["robots6-free"], "-o", png), "locsolve plot: needs matplotlib")
    assert "pip install -e '.[plot]'" in line
    out = tmp_path / "l.h5"
    one_line(cli("solve", PROBLEMS / "line5.yaml", "-o", out, "--plot", png),
             "--plot: needs matplotlib")
    assert not png.exists() and not out.exists()


def test_headless_in_a_fresh_process_with_the_agg_canvas(results, tmp_path):
    """No display, no backend chosen: the figure is drawn by Agg and pyplot is never loaded
    (so no global backend is touched)."""
    out = tmp_path / "fresh.png"
    code = ("import sys; from locsolve.cli import main; "
            f"sys.argv = ['locsolve', 'plot', {str(results['line5-oriented'])!r}, '-o', {str(out)!r}]\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            "assert 'matplotlib.pyplot' not in sys.modules\n")
    env = {"PATH": "/usr/bin:/bin", "MPLBACKEND": "", "DISPLAY": ""}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert out.read_bytes().startswith(b"\x89PNG")


# ---- compare --plot ----------------------------------------------------------------------


def test_compare_plot_has_a_panel_per_file_percentile_bars_and_a_title(tmp_path, monkeypatch):
    from locsolve import generate

    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    for path, seed, scale in ((a, 1, 1.0), (b, 2, 1000.0)):
        res = cli("generate", "network", "--nodes", "5", "--dim", "2", "--directions",
                  "--square", scale, "--seed", seed, "-o", path)
        assert res.exit_code == 0, res.output
    rows = compare_lib.compare([str(a), str(b)], ["mds", "cdm"], trials=4,
                               noise_distance=[0.01])
    figs = []
    monkeypatch.setattr("matplotlib.figure.Figure.savefig",
                        lambda self, *a, **k: figs.append(self))
    assert compare_lib.plot(rows, str(tmp_path / "c.png")) == "bars"
    (fig,) = figs
    axes = fig.axes
    assert [ax.get_title() for ax in axes] == ["a.yaml", "b.yaml"]  # never averaged together
    head = fig._suptitle.get_text()
    assert str(a) in head and str(b) in head and "4 trials" in head and "σ_α = 0.108" in head
    for ax, path in zip(axes, (a, b)):
        mine = [r["rmse"] for r in rows if r["problem"] == str(path) and r["method"] == "mds"]
        bar = ax.patches[0]
        assert bar.get_height() == pytest.approx(np.mean(mine))
        # the error bar runs from the 16th to the 84th percentile, never below zero
        ((lo, hi),) = [seg[:, 1] for coll in ax.collections
                       for seg in coll.get_segments()[:1]] or [(None, None)]
        assert lo == pytest.approx(np.percentile(mine, 16)) and lo >= 0
        assert hi == pytest.approx(np.percentile(mine, 84))
    del generate


def test_a_result_by_components_draws_each_solved_component(tmp_path):
    """Issue 23: not "no solution found" when the rigid components have solutions."""
    from cases import TWO_TRIANGLES

    path = tmp_path / "two.yaml"
    path.write_text(TWO_TRIANGLES, encoding="utf-8")
    r = solve(load_problem(path), components="on")
    write_result(r, tmp_path / "two.h5")
    fig = lib.figure(read_result(tmp_path / "two.h5"))
    panels = lib.panels(fig)
    assert len(panels) == 2
    assert [ax.get_title() for ax in panels] == ["component 1: 3 points, complete",
                                                 "component 2: 3 points, complete"]
    assert "2 rigid components, 1 solution each; G not determined" in " ".join(
        fig._suptitle.get_text().split())
    for ax, c in zip(panels, [c for c in r.components if c.solved and c.solutions]):
        s = c.solutions[0]
        assert np.allclose(drawn_points(ax, 2), shown(s), atol=1e-12)


def test_interval_solutions_draw_each_points_radius(results):
    data = read_result(results["robots6-free"])
    s = data.solutions[0]
    assert s.estimate is not None and s.radius is not None
    ax = lib.panels(lib.figure(data, solutions=[0]))[0]
    (discs,) = [c for c in ax.collections if c.get_gid() == "radius"]
    assert len(discs.get_paths()) == int(np.isfinite(s.radius).sum())


@pytest.mark.parametrize("name", ["infeasible-triangle", "infeasible-planar-k4"])
def test_the_reason_of_an_infeasible_result_lies_inside_the_figure(name):
    """Issue 24, item 13: the reason line ran off both edges of the figure (bound smoothing's
    triangle: from x = 8 to 505 of 500 pixels); it is wrapped until it fits."""
    r = solve(load_problem(str(PROBLEMS / f"{name}.yaml")))
    assert r.status == "infeasible"
    fig = lib.figure(r)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    texts = list(fig.texts) + [t for ax in fig.axes for t in ax.texts]
    assert any(r.infeasible_reason.split()[0] in t.get_text() for t in texts)
    for t in texts:
        box = t.get_window_extent(renderer)
        assert 0 <= box.x0 and box.x1 <= fig.bbox.width, (t.get_text(), box)
        assert 0 <= box.y0 and box.y1 <= fig.bbox.height, (t.get_text(), box)
    # every word of the reason is shown (wrapping only breaks lines)
    assert " ".join(r.infeasible_reason.split()) in " ".join(
        " ".join(t.get_text().split()) for t in texts)
