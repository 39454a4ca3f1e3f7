"""Shared test set-up: the Hypothesis profile and the fixtures several test files use.

Hypothesis keeps no example database (nothing is written into the checkout) and has no
per-example deadline (the machines running the suite are shared and their timings vary).
``pytest -m "not slow"`` is the quick run; the ``slow`` tests are the end-to-end ones
(process pools, subprocesses, a Dask cluster, MuJoCo, large parameter sweeps).
"""

from __future__ import annotations

import pathlib

import pytest
from hypothesis import settings

from meshgrasp.mesh.objects import GraspObject, load_object

settings.register_profile("meshgrasp", database=None, deadline=None)
settings.load_profile("meshgrasp")

ASSETS = pathlib.Path(__file__).resolve().parents[1] / "assets"


@pytest.fixture(scope="session")
def mug() -> GraspObject:
    """``assets/mug.obj``: a non-convex mug with a handle."""
    return load_object(ASSETS / "mug.obj")


@pytest.fixture
def no_sampling(monkeypatch):
    """Sampling fails the test: a command's refusal of its outputs must come first."""
    import meshgrasp.sampling.antipodal

    def refuse(*args, **kwargs):
        raise AssertionError("sampled before checking the outputs")

    monkeypatch.setattr(meshgrasp.sampling.antipodal, "sample_antipodal_grasps", refuse)
