"""The low-level result writer (io/h5write.py) makes the same file, byte for byte, as h5py's
high-level calls: ``_fill`` run on a plain h5py file and on a :class:`Writer` of one, with the
creation time fixed; results with orientations, components, ambiguities and a search tree."""

from __future__ import annotations

import datetime as dt
import io

import h5py
import numpy as np
import pytest

import locsolve.io.hdf5 as hdf5
from conftest import PROBLEMS
from locsolve.bnp import solve
from locsolve.io import load_problem
from locsolve.io.h5write import Writer, _array


class _Fixed:
    """Stands for the datetime module in hdf5.py: one creation time for both files."""
    UTC = dt.UTC

    class datetime:
        @staticmethod
        def now(tz):
            return dt.datetime(2026, 1, 1, tzinfo=tz)


def _image(result, wrap) -> bytes:
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        hdf5._fill(wrap(f), result)
    return buf.getvalue()


@pytest.mark.parametrize("name, options", [
    ("line5-oriented", {"save_tree": True}),
    ("infeasible-triangle", {}),
    ("robots6", {"components": "on", "max_boxes": 200}),
    ("prism2d", {"max_boxes": 200}),
])
def test_same_bytes_as_h5py(monkeypatch, name, options):
    monkeypatch.setattr(hdf5, "_dt", _Fixed)
    r = solve(load_problem(PROBLEMS / f"{name}.yaml"), **options)
    assert _image(r, Writer) == _image(r, lambda f: f)


def test_shape_given_and_other_keywords_handed_to_h5py():
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        w = Writer(f)
        w.create_dataset("a", data=[1.0, 2.0, 3.0, 4.0], shape=(2, 2))
        w.create_dataset("z", data=[[1.0] * 4] * 4, compression="gzip")
        w.create_group("g").attrs["x"] = "text"
        assert f["a"].shape == (2, 2) and f["z"].compression == "gzip"
        assert f["g"].attrs["x"] == "text"


@pytest.mark.parametrize("data, dtype", [
    ("text", None), (b"bytes", None), (["a", "bc"], None), ([["a"], ["b"]], None),
    (np.array(["a", "b"], dtype=object), None), (np.array(["a", "b"], dtype=object), "str"),
    ([1, 2], None), ([1, 2], np.float64), (np.arange(4.0), np.int64), (3.5, None), (True, None),
    (np.zeros((0, 3)), None), ([], np.int64), (["a", 1], None), (np.int8(3), None),
])
def test_arrays_as_h5py_makes_them(data, dtype):
    # h5py's own (private) helper is the reference for the writer's public-API copy of its rule
    from h5py._hl.base import array_for_new_object

    if dtype == "str":
        dtype = h5py.string_dtype()
    want = array_for_new_object(data, specified_dtype=dtype)
    got = _array(data, dtype)
    assert got.dtype == want.dtype and got.dtype.metadata == want.dtype.metadata
    assert got.shape == want.shape and got.tolist() == want.tolist()


def _tree(f) -> dict:
    """Every group, dataset and attribute of an HDF5 file, as comparable values."""
    out: dict = {}

    def value(v):
        a = np.asarray(v)
        return (a.dtype.str, a.shape, a.tolist() if a.dtype.kind != "f" else a.tobytes())

    def visit(name, node):
        out[name] = (type(node).__name__, value(node[()]) if isinstance(node, h5py.Dataset)
                     else None, {k: value(node.attrs[k]) for k in sorted(node.attrs)})

    visit("/", f)
    f.visititems(visit)
    return out


@pytest.mark.parametrize("name, options", [
    ("line5-oriented", {"save_tree": True}), ("robots6", {"components": "on", "max_boxes": 200}),
    ("trilateration3d", {}),
])
@pytest.mark.parametrize("core_points", [hdf5.CORE_POINTS, 0])
def test_the_in_memory_image_holds_the_same_file(monkeypatch, name, options, core_points):
    # result_image builds a small result's file with HDF5's in-memory driver (a large one's
    # through a Python buffer): other bytes on disk than a Python file object's driver gives,
    # the same groups, datasets, attributes and values
    monkeypatch.setattr(hdf5, "_dt", _Fixed)
    monkeypatch.setattr(hdf5, "CORE_POINTS", core_points)
    r = solve(load_problem(PROBLEMS / f"{name}.yaml"), **options)
    with h5py.File(io.BytesIO(hdf5.result_image(r)), "r") as got, \
            h5py.File(io.BytesIO(_image(r, Writer)), "r") as want:
        assert _tree(got) == _tree(want)


@pytest.mark.parametrize("name, options", [
    ("line5-oriented", {}), ("robots6", {"components": "on", "max_boxes": 200}),
    ("trilateration3d", {}),
])
def test_core_file_makes_the_bytes_h5py_makes(monkeypatch, name, options):
    # h5write.core_file stands for h5py.File(name, "w", driver="core", backing_store=False):
    # the same access and creation lists, so the same file image byte for byte
    from h5py import h5f

    from locsolve.io.h5write import core_file

    monkeypatch.setattr(hdf5, "_dt", _Fixed)
    r = solve(load_problem(PROBLEMS / f"{name}.yaml"), **options)
    with h5py.File(f"h5py-{name}", "w", driver="core", backing_store=False) as f:
        hdf5._fill(Writer(f), r)
        f.flush()
        want = f.id.get_file_image()
    fid = core_file(f"core-{name}")
    try:
        hdf5._fill(Writer(fid), r)
        h5f.flush(fid)
        got = fid.get_file_image()
    finally:
        fid.close()
    assert got == want
    assert hdf5.result_image(r) == want
