"""Fixtures and paths shared by several test files (``from conftest import PROBLEMS``: the
test folders are on pytest's ``pythonpath``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from locsolve import levenberg as _levenberg
from locsolve import sampling as _sampling
from locsolve import uncertainty as _uncertainty
from locsolve.bounds import kernel as _kernel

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
        assert _kernel.name() == "numpy"
    yield _kernel.name()
