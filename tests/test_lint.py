"""Lint: ruff, with pyproject.toml's rule selection, is clean on everything we ship and
run (the package, tests, benchmarks, the asset and docs scripts)."""

import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow  # a ruff process over the repository; in the quick loop, run ruff itself
def test_ruff_is_clean_on_the_repository():
    from ruff.__main__ import find_ruff_bin

    paths = ["meshgrasp", "tests", "benchmarks", "assets", "docs", "conftest.py"]
    run = subprocess.run([find_ruff_bin(), "check", "--no-cache", *paths], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
