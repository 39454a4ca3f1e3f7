"""The pool worker's start: manifold3d's thread pool (TBB) with one thread."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from meshgrasp.dataset import executors
from meshgrasp.dataset._worker import _one_union_thread

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="CPU affinity and /proc are Linux's here")

# A fresh interpreter with one BLAS thread: its threads after one manifold3d union, with
# (argv "one") or without the worker's start before it.
_UNION = """\
import json, os, sys
import manifold3d
from meshgrasp.dataset._worker import _one_union_thread
if sys.argv[1] == "one":
    _one_union_thread()
cube = manifold3d.Manifold.cube((1.0, 1.0, 1.0))
(cube + cube.translate((0.5, 0.0, 0.0))).num_vert()
print(json.dumps({"threads": len(os.listdir("/proc/self/task")),
                  "cpus": sorted(os.sched_getaffinity(0))}))
"""


def _union_threads(tmp_path, mode: str) -> dict:
    script = tmp_path / "union.py"
    script.write_text(_UNION)
    env = {**os.environ, **{var: "1" for var in executors.THREAD_VARS}}
    out = subprocess.run([sys.executable, str(script), mode], env=env, capture_output=True,
                         text=True, check=True, timeout=120)
    return json.loads(out.stdout)


@pytest.mark.slow
@linux_only
def test_a_pool_worker_unites_pieces_on_its_own_thread_only(tmp_path):
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU: TBB starts no second thread anyway")
    plain = _union_threads(tmp_path, "plain")
    if plain["threads"] < 2:
        pytest.skip("this manifold3d runs its unions without a thread pool")
    one = _union_threads(tmp_path, "one")
    assert one["threads"] == 1
    assert one["cpus"] == plain["cpus"]  # and it may run on every CPU again


@linux_only
def test_the_worker_start_gives_the_process_back_every_cpu_it_had():
    before = os.sched_getaffinity(0)
    _one_union_thread()
    assert os.sched_getaffinity(0) == before
