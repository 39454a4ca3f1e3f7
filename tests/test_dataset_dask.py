"""The Dask executor: a real distributed LocalCluster gives the same files as a local run."""

from __future__ import annotations

import pytest
import trimesh

from meshgrasp import dataset

distributed = pytest.importorskip("distributed")


def _files(out):
    return {p.name: p.read_bytes() for p in sorted((out / "grasps").glob("*.h5"))}


def test_dask_cluster_writes_the_same_files_as_a_local_run(tmp_path):
    objects = tmp_path / "objects"
    objects.mkdir()
    trimesh.creation.box(extents=(0.04, 0.03, 0.05)).export(objects / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.05, sections=12).export(objects / "cyl.obj")
    trimesh.creation.icosphere(subdivisions=1, radius=0.025).export(objects / "ball.obj")
    (objects / "nan.obj").write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    local = dataset.generate(objects, tmp_path / "local", grasps_per_object=4, seed=3,
                             executor="serial", progress=False)
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        summary = dataset.generate(objects, tmp_path / "dask", grasps_per_object=4, seed=3,
                                   executor="dask", scheduler=cluster.scheduler_address,
                                   progress=False)
    assert (summary.done, summary.failed) == (local.done, local.failed) == (3, 1)
    assert summary.failures[0]["key"] == "nan"
    assert _files(tmp_path / "dask") == _files(tmp_path / "local")
    assert len(_files(tmp_path / "local")) == 3
