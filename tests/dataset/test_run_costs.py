"""A run's fixed costs: grasp files flushed once per run instead of once per file, and the
start-up (workers started, imported, warmed up) shown in the summary."""

from __future__ import annotations

import json
import os

import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.formats import graspfile
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("costs") / "objects"
    folder.mkdir()
    for i, size in enumerate((0.03, 0.04)):
        trimesh.creation.box(extents=(size, 0.03, 0.05)).export(folder / f"box{i}.obj")
    return folder


def _count(monkeypatch, name):
    calls = []
    real = getattr(os, name)

    def counted(*args):
        calls.append(args)
        return real(*args)

    monkeypatch.setattr(os, name, counted)
    return calls


def test_a_grasp_file_written_without_its_flush_has_the_same_bytes(tmp_path, monkeypatch):
    box = load_object(trimesh.creation.box(extents=(0.04, 0.03, 0.05)))
    gripper = ParallelJawGripper()
    grasps = sample_antipodal_grasps(box, gripper, 3, rng=0)
    flushes = _count(monkeypatch, "fsync")
    flushed = graspfile.write_grasp_file(tmp_path / "a.h5", grasps, obj=box, gripper=gripper)
    assert len(flushes) == 1
    unflushed = graspfile.write_grasp_file(tmp_path / "b.h5", grasps, obj=box,
                                           gripper=gripper, fsync=False)
    assert len(flushes) == 1
    assert flushed.read_bytes() == unflushed.read_bytes()
    with pytest.raises(ValueError, match="fsync"):
        graspfile.write_grasp_file(tmp_path / "c.h5", grasps, obj=box, fsync="no")


@pytest.mark.skipif(not hasattr(os, "sync"), reason="no os.sync: files flushed one by one")
def test_a_local_run_flushes_its_grasp_files_once_at_its_end(tmp_path, boxes, monkeypatch):
    flushes = _count(monkeypatch, "fsync")
    syncs = _count(monkeypatch, "sync")
    summary = dataset.generate(boxes, tmp_path / "d", grasps_per_object=2, seed=1,
                               executor="serial", progress=False)
    assert summary.done == 2
    assert len(syncs) == 1
    assert len(flushes) == 0  # neither grasp file nor manifest flushed one by one


def test_the_summary_shows_the_start_up_and_the_manifest_does_not_keep_it(tmp_path, boxes):
    summary = dataset.generate(boxes, tmp_path / "d", grasps_per_object=2, seed=1,
                               executor="serial", progress=False)
    assert summary.startup_seconds is not None
    assert 0.0 <= summary.startup_seconds <= summary.seconds
    row = next(line for line in summary.table().splitlines() if line.startswith("wall time"))
    assert f"(start-up {summary.startup_seconds:.1f} s)" in row
    manifest = json.loads((tmp_path / "d" / "manifest.json").read_text())
    assert all("started" not in entry for entry in manifest["objects"])


def test_a_run_with_nothing_to_do_has_no_start_up(tmp_path, boxes):
    out = tmp_path / "d"
    dataset.generate(boxes, out, grasps_per_object=2, seed=1, executor="serial",
                     progress=False)
    again = dataset.generate(boxes, out, grasps_per_object=2, seed=1, executor="serial",
                             progress=False)
    assert again.skipped == 2 and again.startup_seconds is None
    assert "start-up" not in again.table()
