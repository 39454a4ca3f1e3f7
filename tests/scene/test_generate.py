"""meshgrasp.scene.generate and ``meshgrasp scene``: scene folders, byte-identical for a
seed, resumable, refusing other parameters."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest

from meshgrasp.cli import main
from meshgrasp.scene.files import read_scene_h5
from meshgrasp.scene.generate import SceneOptions, generate_scenes

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"
OBJECTS = [ASSETS / "box.obj", ASSETS / "t_shape.obj", ASSETS / "l_bracket.obj"]
QUICK = {"grasps_per_object": 10, "views": 0, "objects_per_scene": (2, 3),
         "executor": "serial", "progress": False}
#: the end-to-end runs: views rendered, placements settled in MuJoCo, a sphere in the set
FULL = {**QUICK, "views": 1, "settle": True, "view_files": True}


def _files(folder: pathlib.Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes()
            for sub in ("scenes", "scene_contacts", "views") if (folder / sub).is_dir()
            for p in sorted((folder / sub).iterdir())}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    out = tmp_path_factory.mktemp("made")
    summary = generate_scenes(OBJECTS, out, count=2, seed=3, **QUICK)
    return out, summary


def test_a_run_writes_both_files_per_scene_and_a_manifest(made):
    out, summary = made
    assert summary.done == 2 and summary.failed == 0 and summary.skipped == 0
    assert sorted(_files(out)) == ["scene_contacts/000000.npz", "scene_contacts/000001.npz",
                                   "scenes/000000.h5", "scenes/000001.h5"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["done"] == 2 and manifest["params"]["seed"] == 3
    assert set(manifest["scenes"]) == {"000000", "000001"}
    scene = read_scene_h5(out / "scenes" / "000000.h5")
    assert 2 <= len(scene.scene) <= 3 and len(scene.views) == 0
    assert np.load(out / "scene_contacts" / "000000.npz",
                   allow_pickle=False)["obj_paths"].tolist() == [f"{k}.obj"
                                                                 for k in scene.scene.keys]
    assert "scenes" in summary.table()


def test_the_same_seed_gives_byte_identical_files_and_another_seed_does_not(made, tmp_path):
    out, _ = made
    again = tmp_path / "again"
    generate_scenes(OBJECTS, again, count=2, seed=3, **QUICK)
    assert _files(again) == _files(out)
    other = tmp_path / "other"  # one scene is enough to differ
    generate_scenes(OBJECTS, other, count=1, seed=4, **QUICK)
    first = {k: v for k, v in _files(out).items() if "000000" in k}
    assert sorted(_files(other)) == sorted(first) and _files(other) != first


def test_a_second_run_resumes_and_keeps_finished_scenes(made, tmp_path):
    out, _ = made
    folder = tmp_path / "resume"
    generate_scenes(OBJECTS, folder, count=1, seed=3, **QUICK)
    first = (folder / "scenes" / "000000.h5").stat().st_mtime_ns
    summary = generate_scenes(OBJECTS, folder, count=2, seed=3, **QUICK)
    assert summary.skipped == 1 and summary.done == 2
    assert (folder / "scenes" / "000000.h5").stat().st_mtime_ns == first
    assert _files(folder) == _files(out)


def test_other_parameters_are_refused_unless_overwrite(made, tmp_path):
    folder = tmp_path / "refuse"
    generate_scenes(OBJECTS, folder, count=1, seed=3, **QUICK)
    with pytest.raises(ValueError, match="other parameters.*seed"):
        generate_scenes(OBJECTS, folder, count=1, seed=5, **QUICK)
    summary = generate_scenes(OBJECTS, folder, count=1, seed=5, overwrite=True, **QUICK)
    assert summary.done == 1 and summary.skipped == 0
    again = generate_scenes(OBJECTS, folder, count=1, seed=5, overwrite=True, **QUICK)
    assert again.skipped == 0  # overwrite makes every scene again


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"count": 0}, "count"),
    ({"objects_per_scene": (3, 2)}, "objects_per_scene"),
    ({"views": 65}, "views"),
    ({"support": "shelf"}, "support"),
    ({"max_approach_angle": -1.0}, "max_approach_angle"),
    ({"executor": "threads"}, "executor"),
])
def test_bad_options_are_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SceneOptions(**kwargs)


@pytest.mark.slow  # a process pool, rendered views
def test_rendered_scenes_are_byte_identical_over_one_and_two_worker_processes(tmp_path):
    objects = [*OBJECTS, ASSETS / "sphere.obj"]
    serial = tmp_path / "serial"
    summary = generate_scenes(objects, serial, count=3, seed=3, **FULL)
    assert summary.unplaceable == ("sphere",)
    manifest = json.loads((serial / "manifest.json").read_text())
    assert manifest["unplaceable"] == ["sphere"] and manifest["params"]["settle"] is True
    scene = read_scene_h5(serial / "scenes" / "000000.h5")
    assert "sphere" not in scene.scene.keys
    assert len(scene.views) == 1 and scene.views[0].depth.shape == (480, 640)
    ids = set(np.unique(scene.views[0].segmentation).tolist())
    assert ids <= {0, 1, *range(2, 2 + len(scene.scene))} and len(ids) >= 3
    assert scene.visible.shape == (1, len(scene.grasps), 2)
    assert sorted(p.name for p in (serial / "views").iterdir()) == [
        "000000_00.npz", "000001_00.npz", "000002_00.npz"]
    pool = tmp_path / "pool"
    generate_scenes(objects, pool, count=3, seed=3, **{**FULL, "executor": "process"},
                    workers=2)
    assert _files(pool) == _files(serial)


def test_the_command_makes_scenes_and_prints_the_summary(tmp_path, capsys):
    status = main(["scene", str(ASSETS / "box.obj"), str(ASSETS / "t_shape.obj"), "--out",
                   str(tmp_path / "s"), "--count", "1", "--objects-per-scene", "2..2",
                   "--views", "0", "--grasps-per-object", "10", "--executor", "serial",
                   "--no-progress", "--max-approach-angle", "90"])
    assert status == 0
    printed = capsys.readouterr().out
    assert "1 of 1 done" in printed and "removed: approach" in printed
    assert (tmp_path / "s" / "scene_contacts" / "000000.npz").is_file()
    manifest = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert manifest["params"]["max_approach_angle"] == 90


def test_grasps_are_read_from_a_folder_of_grasp_files_by_key(tmp_path, bundled_objects, caplog):
    from meshgrasp import ParallelJawGripper, sample_antipodal_grasps
    from meshgrasp.formats.graspfile import write_grasp_file

    folder = tmp_path / "grasps"
    folder.mkdir()
    box = bundled_objects["box"]
    sampled = sample_antipodal_grasps(box, ParallelJawGripper(), 12, friction=0.5, rng=1)
    write_grasp_file(folder / "box.h5", sampled, obj=box, gripper=ParallelJawGripper())
    with caplog.at_level("WARNING", logger="meshgrasp.scene.generate"):
        generate_scenes([ASSETS / "box.obj", ASSETS / "t_shape.obj"], tmp_path / "s",
                        count=1, seed=0, grasps=str(folder), **{**QUICK,
                                                                "objects_per_scene": (2, 2)})
    assert "no grasp file for object t_shape" in caplog.text
    scene = read_scene_h5(tmp_path / "s" / "scenes" / "000000.h5")
    on_box = scene.grasps.object_index == scene.scene.keys.index("box")
    assert on_box.all()  # t_shape has none
    assert scene.sources[scene.scene.keys.index("box")] == "analytic:force_closure"
    kept = scene.grasps.source_index
    i = scene.scene.keys.index("box")
    assert np.allclose(scene.grasps.poses, scene.scene.transforms[i] @ sampled.poses[kept])


def test_the_command_refuses_a_bad_range_by_name(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["scene", str(ASSETS / "box.obj"), "--out", str(tmp_path / "s"),
              "--objects-per-scene", "three"])
    assert "--objects-per-scene" in capsys.readouterr().err


@pytest.mark.slow  # a local Dask cluster
def test_a_dask_cluster_writes_the_same_bytes_as_this_process(made, tmp_path):
    out, _ = made
    folder = tmp_path / "dask"
    generate_scenes(OBJECTS, folder, count=2, seed=3, **{**QUICK, "executor": "dask"},
                    workers=1)
    assert _files(folder) == _files(out)
