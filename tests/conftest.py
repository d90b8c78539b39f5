"""Fixtures and paths shared by several test files (``from conftest import PROBLEMS``: the
test folders are on pytest's ``pythonpath``)."""

from __future__ import annotations

import importlib
import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

from locsolve import embed as _embed
from locsolve import levenberg as _levenberg
from locsolve import sampling as _sampling
from locsolve import uncertainty as _uncertainty
from locsolve.bounds import kernel as _kernel
from locsolve.bounds import newton as _newton
from locsolve.certify import system as _system

#: the repository's top folder, and its corpus of problem files
ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"


@pytest.fixture(params=["default", "numpy"])
def kernel(request, monkeypatch):
    """Run the test with the sweeps a solve uses by default (the compiled kernels where they
    are built) and again with the numpy ones, so soundness never rests on the bitwise
    differential between the two alone.  Yields the kernel's name."""
    if request.param == "numpy":
        monkeypatch.setattr(_kernel, "compiled", None)
        monkeypatch.setattr(_uncertainty, "compiled", None)  # the enclosure's sweeps too
        monkeypatch.setattr(_sampling, "compiled", None)  # and the sampled radius's walks
        monkeypatch.setattr(_levenberg, "compiled", None)  # and the best estimate's fits
        monkeypatch.setattr(_system, "compiled", None)  # and the certificates' choice of rows
        monkeypatch.setattr(_embed, "compiled", None)  # and the embeddings' normal equations
        monkeypatch.setattr(_newton, "compiled", None)  # and the coordinate boxes' signed axis
        assert _kernel.name() == "numpy"
    yield _kernel.name()


def kernel_module(name: str):
    """The compiled kernel ``name`` as built by ``pip install`` (whatever
    ``LOCSOLVE_KERNEL`` says), or None where it was not built: its tests then fail, not skip
    (each kernel's test file: ``test_kernel_is_built``)."""
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def same(got, want) -> bool:
    """Bit for bit (any NaN equal to any NaN): a kernel against its numpy code."""
    got, want = np.asarray(got, dtype=np.float64), np.asarray(want, dtype=np.float64)
    return got.shape == want.shape and bool(
        ((got.view(np.int64) == want.view(np.int64)) | (np.isnan(got) & np.isnan(want))).all())


def kernel_harness(name: str, user):
    """A compiled kernel's test harness: ``(module, built, test_kernel_is_built)``: the
    kernel as built (None where not), a fixture ``built`` that fails a test (not skips it)
    where pip could not build it, and a test that it was built and that ``user`` (the module
    that dispatches to it) runs it unless ``LOCSOLVE_KERNEL=numpy``."""
    module = kernel_module(name)
    message = f"{name} was not built: is a C compiler installed? (see test_kernel_is_built)"

    def built():
        assert module is not None, message

    def test_kernel_is_built():
        """``pip install`` builds the kernel where a C compiler is found (setup.py); without
        it the numpy code runs."""
        assert module is not None, message
        if os.environ.get("LOCSOLVE_KERNEL", "").lower() != "numpy":
            assert user.compiled is module

    return module, pytest.fixture(name="built")(built), test_kernel_is_built


def script(name: str):
    """The module of ``scripts/NAME.py`` (e.g. ``bench_batch``: its UWB snapshots), loaded from
    its file (scripts/ is not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
