"""A run's fixed cost: the start-up (workers started, imported, warmed up before the first
object) shown in the summary."""

from __future__ import annotations

import json

import pytest
import trimesh

from meshgrasp import dataset


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("costs") / "objects"
    folder.mkdir()
    for i, size in enumerate((0.03, 0.04)):
        trimesh.creation.box(extents=(size, 0.03, 0.05)).export(folder / f"box{i}.obj")
    return folder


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
