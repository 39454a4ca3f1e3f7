"""The suite's own pytest set-up (pyproject's addopts, conftest): the plugins it needs are
loaded by name, so no installed plugin's distribution is assertion-rewritten, a named
Hypothesis profile works under pytest-xdist, and each xdist worker runs one BLAS thread."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_the_named_plugins_are_loaded_and_hypothesis_is_not_assertion_rewritten(pytestconfig):
    import hypothesis.core

    for plugin in ("xdist.plugin", "_hypothesis_pytestplugin"):
        assert pytestconfig.pluginmanager.hasplugin(plugin), plugin
    # a rewritten module is loaded by pytest's hook; found by entry point, all of
    # Hypothesis was, in every process (with no bytecode cache: seconds each run)
    assert type(hypothesis.core.__loader__).__name__ != "AssertionRewritingHook"


@pytest.mark.slow  # a pytest run with two workers
def test_a_named_hypothesis_profile_works_with_xdist():
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-n", "2", "-p",
                          "no:cacheprovider", "--hypothesis-profile", "meshgrasp",
                          "tests/statics/test_linf.py"], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]


def test_xdist_workers_start_with_the_pool_workers_one_blas_thread(pytestconfig):
    import conftest
    from meshgrasp.dataset.executors import THREAD_VARS

    assert conftest.WORKER_THREAD_VARS == THREAD_VARS
    if hasattr(pytestconfig, "workerinput"):  # set before NumPy loaded, unless the user set it
        assert all(os.environ.get(var) for var in THREAD_VARS)
