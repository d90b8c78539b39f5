"""The loading rule of the compiled kernels (locsolve/compiled.py): a module is used only when
it has every function its caller names, so a build older than its sources (an editable install
that was not rebuilt) leaves the numpy code running instead of failing inside a solve."""

from __future__ import annotations

import json

from locsolve.compiled import load


def test_a_module_with_every_named_function_is_loaded():
    assert load("json", "dumps", "loads") is json


def test_a_module_without_one_of_them_is_not():
    assert load("json", "dumps", "not_in_an_older_build") is None


def test_a_module_that_is_not_there_is_not():
    assert load("locsolve._no_such_kernel") is None


def test_the_environment_turns_every_kernel_off(monkeypatch):
    monkeypatch.setenv("LOCSOLVE_KERNEL", "numpy")
    assert load("json", "dumps") is None


def test_each_kernel_module_is_loaded_with_the_functions_its_caller_calls():
    # where a kernel is built (and not turned off), its caller has it: the functions the
    # caller names are the build's (a name no build has would turn the kernel off silently)
    import importlib.util
    import os

    from locsolve import levenberg, sampling, uncertainty
    from locsolve.bounds import kernel
    from locsolve.certify import system

    off = os.environ.get("LOCSOLVE_KERNEL", "").strip().lower() == "numpy"
    for module, name in ((kernel, "locsolve.bounds._sweep"), (levenberg, "locsolve._lm"),
                         (sampling, "locsolve._walk"), (uncertainty, "locsolve._enclose"),
                         (system, "locsolve.certify._certify")):
        if importlib.util.find_spec(name) is not None and not off:
            assert module.compiled is not None, name
