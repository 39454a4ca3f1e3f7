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


def _box_task(tmp_path, timeout):
    import trimesh

    from meshgrasp.dataset._worker import _Task
    from meshgrasp.dataset.objectsets import ObjectSpec
    from meshgrasp.dataset.options import GenerateOptions

    mesh = tmp_path / "box.obj"
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(mesh)
    spec = ObjectSpec(key="box", file=str(mesh), scale=1.0, friction=0.5,
                      root=str(tmp_path))
    params = GenerateOptions(grasps_per_object=2, seed=0).params()
    return _Task(spec=spec, params=params, out_path=str(tmp_path / "box.h5"),
                 timeout=timeout)


@pytest.mark.parametrize("timeout, status", [(1e-9, "timeout"), (None, "done")])
def test_an_object_past_its_timeout_in_a_worker_thread_writes_no_file(tmp_path, timeout,
                                                                      status):
    # A Dask worker runs objects in threads: no SIGALRM there, and the run cannot stop a
    # task it gave up on; the object must still not write a file after its deadline.
    import threading

    from meshgrasp.dataset._worker import _run_object

    task = _box_task(tmp_path, timeout)
    results = []
    thread = threading.Thread(target=lambda: results.append(_run_object(task)))
    thread.start()
    thread.join(60)
    assert results[0]["status"] == status
    assert (tmp_path / "box.h5").exists() == (status == "done")
