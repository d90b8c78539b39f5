"""Atomic writes: a temporary file in the target's folder, renamed into place when complete.

Every output of locsolve goes through here, so every output fails the same way:

* :func:`check_writable` (and :func:`check_folder` for a batch's folder) refuse, before any
  work, a path that cannot be written: ``PATH: OPTION: what`` (:class:`OutputError`, exit 2);
* a write that still fails later (disk full, the folder turned read-only) raises the same
  :class:`OutputError` naming the path, and leaves the target as it was (no half-written file,
  no temporary left behind).
"""

from __future__ import annotations

import os
import stat
import tempfile
from collections.abc import Mapping
from contextlib import contextmanager
from pathlib import Path

from locsolve.errors import OutputError

#: suffixes of a result file: a batch's -o with one of these is a file name, not a folder
RESULT_SUFFIXES = (".h5", ".hdf5")


def check_distinct(paths: Mapping[str, str | os.PathLike | None], inputs=()) -> None:
    """Refuse, before any work, two outputs on one path (``{option: path}``; None and "-"
    skipped) or an output on one of the ``inputs``: the second write would destroy the first
    (or the input).  Raises :class:`OutputError` naming the path and both options."""
    seen: dict[str, str] = {}
    for option, path in paths.items():
        if path is None or str(path) == "-":
            continue
        key = os.path.realpath(os.fspath(path))
        if key in seen:
            raise OutputError(f"is also the path of {seen[key]}; give each output its own "
                              "file", path=os.fspath(path), field=option)
        seen[key] = option
        for given in inputs:
            if given is not None and os.path.exists(given) and os.path.exists(path) and \
                    os.path.samefile(given, path):
                raise OutputError("is an input file; the output would replace it",
                                  path=os.fspath(path), field=option)


def _cannot_write(err: OSError, target: Path, option: str | None) -> OutputError:
    if err.errno:
        what = os.strerror(err.errno)
    else:  # e.g. a library's OSError without errno: its first line
        what = (str(err).strip().splitlines() or [type(err).__name__])[0]
    return OutputError(f"cannot write: {what}", path=str(target), field=option)


@contextmanager
def atomic_path(target: str | os.PathLike, option: str | None = None):
    """Yield a temporary path beside ``target``; on success it replaces ``target``, on any
    failure (an exception, Ctrl-C) it is removed, so ``target`` is never half-written.

    An :class:`OSError` while creating, writing or renaming the temporary becomes an
    :class:`OutputError` (``TARGET: OPTION: cannot write: ...``); ``option`` names the flag
    the path came from (None: no flag, e.g. a library call)."""
    shown = Path(target)
    # through a symbolic link: the file it points to is replaced, the link kept
    target = Path(os.path.realpath(shown)) if shown.is_symlink() else shown
    folder = target.parent if str(target.parent) else Path(".")
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)  # a replaced file keeps its mode
    except OSError:
        mode = 0o644
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as err:
        raise _cannot_write(err, shown, option) from err
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(err, OSError):
            raise _cannot_write(err, shown, option) from err
        raise


def write_text(target: str | os.PathLike, text: str, option: str | None = None) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically (errors as for :func:`atomic_path`)."""
    with atomic_path(target, option) as tmp, open(tmp, "w", encoding="utf-8") as handle:
        handle.write(text)
        handle.flush()
        os.fsync(handle.fileno())
    return Path(target)


def _writable_folder(folder: Path) -> bool:
    return os.access(folder, os.W_OK | os.X_OK)


def check_writable(path: str | os.PathLike | None, option: str, *, hint: str | None = None) -> None:
    """Refuse, before any work, an output path that cannot be written: a folder or another
    non-regular file (a device, a FIFO), a missing or read-only folder.  ``None`` and ``-``
    (stdout) pass.  Raises :class:`OutputError` (``PATH: option: what``; ``hint`` is added
    after a semicolon, e.g. to say the path is a default)."""
    if path is None or str(path) == "-":
        return
    p = Path(path)

    def refuse(what: str):
        return OutputError(what + (f"; {hint}" if hint else ""), path=str(p), field=option)

    if p.is_dir():
        raise refuse("is a folder; give a file name")
    if p.exists() and not p.is_file():
        raise refuse("is not a regular file (the result replaces it)")
    if p.exists() and not os.stat(p).st_mode & 0o222:  # refused for every user, root too
        raise refuse("cannot write: the file is read-only")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise refuse(f"cannot write here: no folder {parent}")
    if not _writable_folder(parent):
        raise refuse(f"cannot write here: folder {parent} is not writable")


def check_folder(path: str | os.PathLike, option: str, *, hint: str | None = None) -> None:
    """Refuse, before any work, a folder of outputs that cannot be made or written: a file,
    a read-only folder, or a missing one whose nearest existing parent is read-only."""
    p = Path(path)

    def refuse(what: str):
        return OutputError(what + (f"; {hint}" if hint else ""), path=str(p), field=option)

    if p.exists() and not p.is_dir():
        raise refuse("is a file; several problems need a folder")
    if not p.exists() and p.suffix.lower() in RESULT_SUFFIXES:
        raise refuse(f"names a {p.suffix} file; several problems need a folder (one result "
                     "each)")
    if p.is_dir():
        if not _writable_folder(p):
            raise refuse("cannot write here: the folder is not writable")
        return
    ancestor = p.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise refuse(f"cannot make the folder: {ancestor} is not a folder")
    if not _writable_folder(ancestor):
        raise refuse(f"cannot make the folder: {ancestor} is not writable")
