"""The Dask executor on a real distributed LocalCluster: the same files as a local run, and
a worker that dies fails only its object."""

from __future__ import annotations

import functools
import os
import time

import pytest
import trimesh

from meshgrasp import dataset, executors, objectsets

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")


def _files(out):
    return {p.name: p.read_bytes() for p in sorted((out / "grasps").glob("*.h5"))}


@pytest.fixture(scope="module")
def cluster():
    # No retries of a task whose worker died (Dask's default is 3, each one a dead worker
    # and a restart): the first death is the KilledWorker the run must survive. HTTP on a
    # random port: 8787 may be another test run's.
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
            distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                     dashboard_address=":0") as c:
        yield c


def test_dask_cluster_writes_the_same_files_as_a_local_run(tmp_path, cluster):
    objects = tmp_path / "objects"
    objects.mkdir()
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(objects / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.05, sections=12).export(objects / "cyl.obj")
    trimesh.creation.icosphere(subdivisions=1, radius=0.025).export(objects / "ball.obj")
    (objects / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    local = dataset.generate(objects, tmp_path / "local", grasps_per_object=4, seed=3,
                             executor="serial", progress=False)
    summary = dataset.generate(objects, tmp_path / "dask", grasps_per_object=4, seed=3,
                               executor="dask", scheduler=cluster.scheduler_address,
                               progress=False)
    assert (summary.done, summary.failed) == (local.done, local.failed) == (3, 1)
    assert summary.failures[0]["key"] == "nan"
    assert _files(tmp_path / "dask") == _files(tmp_path / "local")
    assert len(_files(tmp_path / "local")) == 3


def _exit_on_c(task, start):
    if task.spec.key == "c":
        os._exit(1)  # the worker process dies at once, like a native abort
    time.sleep(0.05)
    return {"key": task.spec.key, "status": "done"}


def test_a_dask_worker_that_dies_fails_only_its_object(cluster):
    tasks = [dataset._Task(spec=objectsets.ObjectSpec(key=k, file=k, scale=1.0, friction=0.5),
                           params={}, out_path="", timeout=None) for k in "abcde"]
    results = []
    executors.run_tasks(tasks, functools.partial(dataset._run_object, work=_exit_on_c),
                        on_result=lambda task, r: results.append(dataset._as_result(task, r)),
                        executor="dask", scheduler=cluster.scheduler_address)
    by_key = {r["key"]: r for r in results}
    assert len(results) == 5
    assert {k for k, r in by_key.items() if r["status"] == "done"} == set("abde")
    assert by_key["c"]["status"] == "crashed" and by_key["c"]["error_type"] == "WorkerCrash"
