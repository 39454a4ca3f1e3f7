"""Type checks: the whole package is clean under mypy, and the statics under
``mypy --disallow-untyped-defs``."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_mypy_disallow_untyped_defs_is_clean_on_the_statics():
    from mypy import api
    out, err, status = api.run(["--disallow-untyped-defs", "--no-incremental",
                                "--cache-dir", "/dev/null", str(ROOT / "meshgrasp" / "statics")])
    assert status == 0, out + err


@pytest.mark.slow
def test_mypy_is_clean_on_the_whole_package():
    from mypy import api
    out, err, status = api.run(["--no-incremental", "--cache-dir", "/dev/null",
                                str(ROOT / "meshgrasp")])
    assert status == 0, out + err
