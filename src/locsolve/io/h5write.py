"""A write-only view of an h5py group whose datasets and attributes go through h5py's low-level
calls: the same types, shapes, names and creation properties as h5py's ``create_dataset`` and
``attrs[name] = value`` make (contiguous, no timestamps, attribute order untracked), so the file
written is the same byte for byte, at a fraction of the cost.

Why: a small problem's result file has ~26 datasets and ~30 attributes, and h5py's high-level
bookkeeping around each (argument checks, property-list set-up, an existence test before every
attribute) was most of the time of writing it: more than solving the problem (issue 25, a batch
of 9-point snapshots).  Only what a fresh file needs is done here: nothing is overwritten, so the
existence tests are dropped.  Anything else (compression, chunks: the search tree) is handed to
h5py's own call unchanged.
"""

from __future__ import annotations

from typing import Any

import h5py
import numpy as np
from h5py import h5a, h5d, h5f, h5g, h5p, h5s, h5t

#: h5py's tagged dtypes for text: what its high-level calls store ``str`` and ``bytes`` as
_TEXT: dict[type | None, np.dtype] = {str: h5py.string_dtype(),
                                      bytes: h5py.string_dtype(encoding="ascii")}


def _item_type(data: Any) -> type | None:
    """The one type of ``data``'s items (nested lists and tuples, object arrays), or None: as
    h5py decides whether data is text."""
    if isinstance(data, np.ndarray):
        if data.dtype.kind != "O" or h5py.check_string_dtype(data.dtype) is not None:
            return None
        types: set[type | None] = {type(e) for e in data.flat}
    elif isinstance(data, (list, tuple)):
        types = {_item_type(e) for e in data}
    else:
        return type(data)
    return types.pop() if len(types) == 1 else None


def _array(data: Any, dtype: Any = None) -> np.ndarray:
    """``data`` as the array h5py's high-level calls write: a list with a dtype given made
    in it; else text (a string, or a collection of strings alone) in h5py's tagged string
    dtype; else numpy's own array (HDF5 converts it to the dataset's type as it writes).
    h5py's helper for this is private; this is its rule for what a result file holds."""
    if dtype is not None and not isinstance(data, np.ndarray):
        as_dtype: np.dtype | None = np.dtype(dtype)
    else:
        as_dtype = _TEXT.get(_item_type(data))
    arr = np.asarray(data, order="C", dtype=as_dtype)
    return arr if as_dtype is None else arr.view(as_dtype)


#: the HDF5 types made so far (:func:`_htype`)
_TYPES: dict[tuple, h5t.TypeID] = {}


def _htype(dtype: np.dtype, logical: bool) -> h5t.TypeID:
    """``h5t.py_create(dtype, logical)``, made once per process for each dtype: a result file
    asks for the same few (float64, int64, bool, UTF-8 strings) ~60 times.  A transient type
    is only copied into the file by HDF5, so one serves every dataset and attribute.  Keyed
    by the dtype's metadata too: h5py marks its string dtypes there (``{"vlen": str}``),
    which numpy's dtype equality does not see."""
    meta = dtype.metadata
    key = (dtype, logical) if meta is None else (dtype, logical,
                                                 tuple(sorted(meta.items(), key=str)))
    tid = _TYPES.get(key)
    if tid is None:
        tid = _TYPES[key] = h5t.py_create(dtype, logical=logical)
    return tid


#: the dataspaces made so far (:func:`_space`)
_SPACES: dict[tuple[int, ...], h5s.SpaceID] = {}


def _space(shape: tuple[int, ...]) -> h5s.SpaceID:
    """``h5s.create_simple(shape)``, made once per process for each shape: HDF5 copies a
    dataspace into the object made with it (it is never selected on here), and a result file
    asks for ~55 of a few shapes, each ~7 us to make."""
    space = _SPACES.get(shape)
    if space is None:
        space = _SPACES[shape] = h5s.create_simple(shape)
    return space


def core_file(name: str) -> h5f.FileID:
    """A new file in memory (HDF5's core driver, no backing file, ``name`` only HDF5's key
    for it) with the access and creation lists ``h5py.File(name, "w", driver="core",
    backing_store=False)`` makes (the same bytes; a test compares them), for a third of its
    cost: h5py's file object sets up each list from its dozen keywords on every call."""
    fapl = h5p.create(h5p.FILE_ACCESS)
    fapl.set_libver_bounds(h5f.LIBVER_EARLIEST, h5f.LIBVER_LATEST)
    fapl.set_alignment(1, 1)
    fapl.set_fapl_core(backing_store=False)
    fcpl = h5p.create(h5p.FILE_CREATE)
    if h5py.get_config().track_order:
        fcpl.set_link_creation_order(h5p.CRT_ORDER_TRACKED | h5p.CRT_ORDER_INDEXED)
        fcpl.set_attr_creation_order(h5p.CRT_ORDER_TRACKED | h5p.CRT_ORDER_INDEXED)
    fcpl.set_obj_track_times(False)
    return h5f.create(name.encode(), h5f.ACC_TRUNC, fapl=fapl, fcpl=fcpl)


def _dcpl() -> h5p.PropDCID:
    """The dataset creation list h5py's ``create_dataset`` makes by default (contiguous,
    ``track_times=False``, ``track_order`` h5py's global default, False)."""
    dcpl = h5p.create(h5p.DATASET_CREATE)
    dcpl.set_obj_track_times(False)
    if h5py.get_config().track_order:
        dcpl.set_attr_creation_order(h5p.CRT_ORDER_TRACKED | h5p.CRT_ORDER_INDEXED)
    else:
        dcpl.set_attr_creation_order(0)
    return dcpl


def _gcpl() -> h5p.PropGCID:
    """The group creation list h5py's ``create_group`` makes by default (no timestamps,
    ``track_order`` h5py's global default)."""
    gcpl = h5p.create(h5p.GROUP_CREATE)
    if h5py.get_config().track_order:
        flags = h5p.CRT_ORDER_TRACKED | h5p.CRT_ORDER_INDEXED
        gcpl.set_link_creation_order(flags)
        gcpl.set_attr_creation_order(flags)
    gcpl.set_obj_track_times(False)
    return gcpl


def _lcpl() -> h5p.PropLCID:
    """The link creation list h5py gives an ASCII name (intermediate groups made, ASCII)."""
    lcpl = h5p.create(h5p.LINK_CREATE)
    lcpl.set_create_intermediate_group(True)
    lcpl.set_char_encoding(h5t.CSET_ASCII)
    return lcpl


class Attributes:
    """``node.attrs[name] = value`` on a fresh object, as h5py's ``AttributeManager.create``
    with the data's own type."""

    def __init__(self, oid) -> None:
        self._id = oid

    def __setitem__(self, name: str, value: Any) -> None:
        data = _array(value)
        attr = h5a.create(self._id, name.encode("ascii"), _htype(data.dtype, True),
                          _space(data.shape))
        try:
            attr.write(data, mtype=_htype(data.dtype, False))
        finally:
            attr.close()


class Writer:
    """An h5py group (or file) to fill: ``attrs[name] = value``, ``create_dataset(name,
    data=..., dtype=..., shape=...)`` and ``create_group(name)`` as h5py's, for names without
    ``/``; other keywords (compression...) go to h5py's own ``create_dataset``."""

    def __init__(self, group: h5py.Group | h5g.GroupID | h5f.FileID, _lists: tuple | None = None) -> None:
        #: the group's low-level id (of the file: the root group)
        self.id = group.id if isinstance(group, h5py.Group) else group
        self.attrs = Attributes(self.id)
        # the creation lists, made once for a file and shared by its groups
        self._lists = (_dcpl(), _gcpl(), _lcpl()) if _lists is None else _lists
        self._dcpl = self._lists[0]

    def create_group(self, name: str) -> Writer:
        _, gcpl, lcpl = self._lists
        return Writer(h5g.create(self.id, name.encode("ascii"), lcpl=lcpl, gcpl=gcpl),
                      self._lists)

    def create_dataset(self, name: str, *, data: Any, dtype: Any = None,
                       shape: tuple[int, ...] | None = None, **other: Any) -> None:
        if other:
            h5py.Group(self.id).create_dataset(name, data=data, dtype=dtype, shape=shape,
                                               **other)
            return
        arr = _array(data, dtype)
        if shape is not None:  # as h5py: the data's size, this shape
            arr = arr.reshape(shape)
        tid = _htype(arr.dtype if dtype is None else np.dtype(dtype), True)
        dsid = h5d.create(self.id, name.encode("ascii"), tid,
                          _space(arr.shape), dcpl=self._dcpl)
        # the memory type h5py would make for the write (py_create of the array's dtype), made
        # once: the same conversion, the same bytes
        dsid.write(h5s.ALL, h5s.ALL, arr, mtype=_htype(arr.dtype, False))
