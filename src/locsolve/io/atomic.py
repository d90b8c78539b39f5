"""Atomic writes: a temporary file in the target's folder, renamed into place when complete."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from locsolve.errors import OutputError


@contextmanager
def atomic_path(target: str | os.PathLike):
    """Yield a temporary path beside ``target``; on success it replaces ``target``, on any
    failure (an exception, Ctrl-C) it is removed, so ``target`` is never half-written."""
    target = Path(target)
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text(target: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``target`` atomically."""
    with atomic_path(target) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")
    return Path(target)


def check_writable(path: str | os.PathLike | None, option: str) -> None:
    """Refuse, before any work, an output path that cannot be written: a folder, a missing or
    read-only folder.  ``None`` and ``-`` (stdout) pass.  Raises :class:`OutputError`
    (``PATH: option: what``)."""
    if path is None or str(path) == "-":
        return
    p = Path(path)
    if p.is_dir():
        raise OutputError("is a folder; give a file name", path=str(p), field=option)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"cannot write here: no folder {parent}", path=str(p), field=option)
    if not os.access(parent, os.W_OK):
        raise OutputError(f"cannot write here: folder {parent} is not writable", path=str(p),
                          field=option)
