"""locsolve convert: measurement tables (CSV, TSV) to problem files that pass validate, round
trips, repeated pairs, and one FILE:LINE:COL error per malformed line with nothing written."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from locsolve import generate
from locsolve.cli import main
from locsolve.io import load_problem
from locsolve.io.table import table_problem


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return str(path)


@pytest.mark.parametrize("delimiter", [",", "\t"])
def test_a_generated_network_round_trips_through_a_table(tmp_path, delimiter):
    p = generate.network(10, 2, radius=0.7, noise_distance=0.01, seed=3)
    rows = ["# exported ranges", delimiter.join(["a", "b", "lower", "upper"])]
    for i, k in p.measured_pairs():
        rows.append(delimiter.join([p.labels[i], p.labels[k], repr(float(np.sqrt(p.lower[i, k]))),
                                    repr(float(np.sqrt(p.upper[i, k])))]))
    src = write(tmp_path / "m.csv", "\n".join(rows) + "\n")
    anchors = write(tmp_path / "a.csv", "name,x,y\n" + "".join(
        f"{p.labels[i]},{float(p.truth[i, 0])!r},{float(p.truth[i, 1])!r}\n" for i in (0, 1, 2)))
    out = tmp_path / "p.yaml"
    res = CliRunner().invoke(main, ["convert", src, "--anchors", anchors, "--dimension", "2",
                                    "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert res.output.startswith(f"wrote {out} (dimension 2, 10 points")
    assert CliRunner().invoke(main, ["validate", str(out)]).exit_code == 0
    q = load_problem(out)
    order = [q.labels.index(label) for label in p.labels]
    assert sorted(q.labels) == sorted(p.labels)
    ix = np.ix_(order, order)
    # the anchors are data: their pairs are measured too, with the distance of their positions
    among = np.zeros_like(p.measured)
    among[np.ix_([0, 1, 2], [0, 1, 2])] = True
    np.fill_diagonal(among, False)
    assert np.array_equal(q.measured[ix], p.measured | among)
    d2 = ((p.truth[:, None] - p.truth[None]) ** 2).sum(-1)
    assert (q.lower[ix][among] <= d2[among]).all() and (d2[among] <= q.upper[ix][among]).all()
    # the ranges are distances squared as the loader squares a range: within rounding
    m = p.measured & ~among
    assert np.allclose(q.lower[ix][m], p.lower[m], rtol=1e-14, atol=0)
    assert np.allclose(q.upper[ix][m], p.upper[m], rtol=1e-14, atol=0)
    assert q.anchors.keys() == {q.index(p.labels[i]) for i in (0, 1, 2)}
    assert np.array_equal(q.anchors[q.index("P1")], p.truth[0])


def test_sigma_makes_ranges_and_repeated_pairs_are_intersected(tmp_path):
    src = write(tmp_path / "m.csv", "A,B,distance,sigma\n".lower() + (
        "A,B,2.0,0.1\nB,C,1.0,\nB,A,2.1,0.1\n# comment\n\nA,C,\"1.5\",0.05\n"))
    p = table_problem(src, dimension=2, sigma=2.0)
    a, b, c = (p.index(x) for x in "ABC")
    assert np.sqrt(p.lower[a, b]) == pytest.approx(1.9) and np.sqrt(p.upper[a, b]) == pytest.approx(2.2)
    assert p.lower[b, c] == p.upper[b, c] == 1.0  # no sigma: exact
    assert np.sqrt(p.upper[a, c]) == pytest.approx(1.6)
    assert p.unknown_max == pytest.approx(2.2 + 1.0 + 1.6)
    # the default K is 3
    p3 = table_problem(src, dimension=2)
    assert np.sqrt(p3.lower[a, c]) == pytest.approx(1.35)


BAD = [  # table, expected start of the error line (FILE is m.csv)
    ("a,b,dist\nA,B,1\n", "m.csv:1:5: header: unknown column 'dist'"),
    ("a,b\nA,B\n", "m.csv:1:1: header: the columns are"),
    ("a,b,a,distance\n", "m.csv:1:5: header: column 'a' twice"),
    ("a,b,distance\nA,B,1\nA,C\n", "m.csv:3:4: row: 2 cells, the header names 3"),
    ("a,b,distance\nA,B,1,2\n", "m.csv:2:7: row: 4 cells"),
    ("# c\na,b,distance\nA,B,x1\n", "m.csv:3:5: distance: not a number: 'x1'"),
    ("a,b,distance\nA,B,-1\n", "m.csv:2:5: distance: must be >= 0"),
    ("a,b,distance\nA,B,nan\n", "m.csv:2:5: distance: must be finite"),
    ("a,b,distance\nA,B,\n", "m.csv:2:5: distance: empty cell"),
    ("a,b,lower,upper\nA,B,2,1\n", "m.csv:2:7: upper: empty range"),
    ("a,b,distance\nA,A,1\n", "m.csv:2:3: b: pair A-A: the same point twice"),
    ("a,b,distance\n,B,1\n", "m.csv:2:1: a: empty cell"),
    ("a,b,distance\nA,B,1\nB,C,1\nB,A,1.5\n",
     "m.csv:4:5: distance: pair A-B: range [1.5, 1.5] does not meet [1, 1] of line 2"),
    ("a\tb\tdistance\nA\tB\t1e400\n", "m.csv:2:5: distance: must be finite"),
    ("", "m.csv:1:1: file: no header row"),
    ("a,b,distance\n# nothing\n", "m.csv:1:1: file: no measurements"),
]


@pytest.mark.parametrize("table,expected", BAD)
def test_a_malformed_line_is_one_error_and_nothing_is_written(tmp_path, monkeypatch, table,
                                                               expected):
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "m.csv", table)
    res = CliRunner().invoke(main, ["convert", "m.csv", "--dimension", "2", "-o", "p.yaml"])
    assert res.exit_code == 2
    assert res.stdout == "" and len(res.stderr.splitlines()) == 1, res.output
    assert res.stderr.startswith(expected), res.stderr
    assert not (tmp_path / "p.yaml").exists()


@pytest.mark.parametrize("anchors,expected", [
    ("name,x\nA,0\n", "a.csv:1:1: header: the columns of a 2-D anchors table are name, x, y"),
    ("name,x,y\nZ,0,0\n", "a.csv:2:1: name: unknown point 'Z'"),
    ("name,x,y\nA,0,0\nA,1,1\n", "a.csv:3:1: name: anchor A given twice (first on line 2)"),
    ("name,x,y\nA,0,inf\n", "a.csv:2:5: y: must be finite"),
])
def test_a_malformed_anchor_line_is_one_error(tmp_path, monkeypatch, anchors, expected):
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "m.csv", "a,b,distance\nA,B,1\n")
    write(tmp_path / "a.csv", anchors)
    res = CliRunner().invoke(main, ["convert", "m.csv", "--anchors", "a.csv", "--dimension",
                                    "2", "-o", "p.yaml"])
    assert res.exit_code == 2 and res.stderr.startswith(expected), res.output
    assert not (tmp_path / "p.yaml").exists()


def test_sigma_needs_a_sigma_column(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path / "m.csv", "a,b,distance\nA,B,1\n")
    res = CliRunner().invoke(main, ["convert", "m.csv", "--dimension", "2", "--sigma", "2",
                                    "-o", "p.yaml"])
    assert res.exit_code == 2 and res.stderr == "--sigma: the table has no sigma column\n"


def test_every_table_error_class_has_a_case(tmp_path):
    from locsolve import errors

    raised = set()
    for table, _ in BAD:
        try:
            table_problem(write(tmp_path / "m.csv", table), dimension=2)
        except errors.LocsolveError as err:
            raised.add(type(err))
    tables = {c for c in vars(errors).values() if isinstance(c, type)
              and issubclass(c, errors.TableError) and c is not errors.TableError}
    assert tables - raised == set()
