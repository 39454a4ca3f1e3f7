"""Bad input files get one clear line naming the file: grasp JSON, gripper specs, dataset and
object manifests, damaged grasp files in a dataset; and the generate summary says why an
object has no grasps."""

from __future__ import annotations

import json
import logging
import pathlib

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp import wrench_matrix
from meshgrasp.cli import main
from meshgrasp.dataset import DatasetSummary, generate
from meshgrasp.dataset.objectsets import resolve_objects
from meshgrasp.formats.graspfile import read_grasp_file, read_params, read_qualities
from meshgrasp.gripper.parallel_jaw import gripper_from_spec

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call

PNG = b"\x89PNG\r\n\x1a\n" + bytes(range(256))  # what a not-a-grasp binary file starts with

GRASP = {"points": [[0.05, 0, 0], [-0.05, 0, 0], [0, 0.05, 0]],
         "normals": [[-1, 0, 0], [1, 0, 0], [0, -1, 0]], "torsion": 0.002}


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.fixture()
def binary(tmp_path) -> pathlib.Path:
    path = tmp_path / "not_grasp.h5"
    path.write_bytes(PNG)
    return path


def test_gripper_spec_naming_a_binary_file_says_it_is_not_json(binary):
    with pytest.raises(ValueError, match=rf"^gripper: {binary} is not a JSON file \(it is not "
                                         r"UTF-8 text\)"):
        gripper_from_spec(str(binary))


@pytest.mark.parametrize("text, words", [
    ("[1, 2]", "must hold a JSON object of gripper dimensions, got list"),
    ('{"max_width": ', "is not valid JSON (Expecting value"),
])
def test_gripper_spec_file_of_bad_json_is_named(tmp_path, text, words):
    path = tmp_path / "g.json"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        gripper_from_spec(str(path))
    assert str(info.value).startswith(f"gripper: the file {path} ") and words in str(info.value)


def test_evaluate_of_a_binary_file_is_one_line_pointing_to_poses(binary, capsys):
    assert main(["evaluate", str(binary)]) == 2
    err = _one_line(capsys)
    assert f"{binary} is not a JSON grasp file (it is not UTF-8 text)" in err
    assert "--poses FILE" in err


def test_evaluate_with_a_binary_gripper_file_is_one_line(binary, tmp_path, capsys):
    poses = tmp_path / "p.npy"
    np.save(poses, np.eye(4)[None])
    assert main(["evaluate", "--poses", str(poses), "--gripper", str(binary)]) == 2
    assert f"--gripper: {binary} is not a JSON file" in _one_line(capsys)


def _grasp_file(tmp_path, **entries) -> pathlib.Path:
    path = tmp_path / "g.json"
    path.write_text(json.dumps({**GRASP, **entries}))
    return path


@pytest.mark.parametrize("entries, words", [
    ({"friction": "0.5"}, "friction must be a number or a list of one number per contact, "
                          "got '0.5'"),
    ({"friction": [0.5, "x", 0.4]}, "friction must be a number or a list"),
    ({"friction": True}, "friction must be a number"),
    ({"torsion": "0.002"}, "torsion must be a number, got '0.002'"),
    ({"num_edges": 8.5}, "num_edges must be a whole number, got 8.5"),
    ({"characteristic_length": None}, "characteristic_length must be a number, got None"),
    ({"center": "0 0 0"}, "center must be null or a list of coordinates"),
])
def test_evaluate_refuses_a_grasp_files_non_numbers_by_name(tmp_path, capsys, entries, words):
    path = _grasp_file(tmp_path, **entries)
    assert main(["evaluate", str(path)]) == 2
    err = _one_line(capsys)
    assert "FILE: the grasp's " in err and words in err


def test_evaluate_takes_per_contact_friction_as_the_library_does(tmp_path, capsys):
    friction = [0.5, 0.3, 0.4]
    path = _grasp_file(tmp_path, friction=friction)
    assert main(["evaluate", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    W = wrench_matrix(np.array(GRASP["points"], float), np.array(GRASP["normals"], float),
                      friction=friction, torsion=0.002)
    assert out["friction"] == friction and out["wrench_matrix_shape"] == list(W.shape)
    assert out["force_closure_exact_cones"] is True


def test_evaluate_refuses_a_grasp_file_that_is_not_an_object(tmp_path, capsys):
    path = tmp_path / "g.json"
    path.write_text("[1, 2]")
    assert main(["evaluate", str(path)]) == 2
    assert "must hold a JSON object with points and normals, got a list" in _one_line(capsys)


def test_evaluate_poses_refuses_a_missing_mesh_root(tmp_path, capsys):
    poses = tmp_path / "p.npy"
    np.save(poses, np.eye(4)[None])
    missing = tmp_path / "nonexistent"
    assert main(["evaluate", "--poses", str(poses), "--mesh-root", str(missing)]) == 2
    assert f"--mesh-root: no such folder: {missing}" in _one_line(capsys)


# ----------------------------------------------------------------------------- manifests
@pytest.fixture(scope="module")
def mesh_folder(tmp_path_factory) -> pathlib.Path:
    folder = tmp_path_factory.mktemp("meshes")
    for name in ("a", "b"):
        trimesh.creation.box(extents=(0.05, 0.04, 0.1)).export(folder / f"{name}.obj")
    return folder


@pytest.mark.parametrize("content, words", [
    (b"[1, 2]", "is not a meshgrasp dataset manifest (it holds a JSON list, not an object)"),
    (PNG, "is not a meshgrasp dataset manifest (not UTF-8 text"),
    (b'{"format": "meshgrasp-dataset/1", "objects": [1]}', "is damaged: its objects must be"),
])
@pytest.mark.parametrize("command", ["generate", "export", "view"])
def test_a_dataset_manifest_that_is_not_one_is_one_line_naming_it(
        tmp_path, mesh_folder, capsys, content, words, command):
    ds = tmp_path / "ds"
    (ds / "grasps").mkdir(parents=True)
    (ds / "manifest.json").write_bytes(content)
    argv = {"generate": ["generate", str(mesh_folder), "--out", str(ds), "--no-progress"],
            "export": ["export", str(ds), "--parquet", str(tmp_path / "all.parquet")],
            "view": ["view", str(ds), "--save", str(tmp_path / "all.rrd")]}[command]
    assert main(argv) == 2
    err = _one_line(capsys)
    assert f"{ds / 'manifest.json'} {words}" in err or f"manifest.json {words}" in err
    assert (ds / "manifest.json").read_bytes() == content


@pytest.mark.parametrize("suffix, content, words", [
    (".json", b'[{"file": "a.obj"}, {"file": ]', "is not valid JSON (Expecting value: line 1"),
    (".json", PNG, ": an object manifest must be UTF-8 text"),
    (".csv", b"file\na.obj\n\xff\xfe\n", ": an object manifest must be UTF-8 text"),
])
def test_a_broken_object_manifest_is_named(mesh_folder, tmp_path, suffix, content, words):
    path = tmp_path / f"objects{suffix}"
    path.write_bytes(content)
    with pytest.raises(ValueError) as info:
        resolve_objects(path)
    assert str(info.value).startswith(f"{path}{words}" if words[0] == ":" else
                                      f"{path} {words}")


# ----------------------------------------------------------------- damaged grasp files
@pytest.mark.parametrize("reader", [read_grasp_file, read_params, read_qualities])
@pytest.mark.parametrize("content, words", [
    (PNG, "file signature not found"), (b"\x89HDF\r\n\x1a\n" + bytes(64), ""),
])
def test_grasp_file_readers_name_a_file_that_is_not_hdf5(tmp_path, reader, content, words):
    path = tmp_path / "x.h5"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=f"^{path} is not a readable HDF5 grasp file") as info:
        reader(path)
    assert words in str(info.value)



@pytest.mark.parametrize("reader, prefix", [
    ("meshgrasp.formats.posefiles:read_poses", "poses: "),
    ("meshgrasp.formats.posefiles:read_acronym", "poses: "),
    ("meshgrasp.scene.files:read_scene_h5", "scene: "),
    ("meshgrasp.dataset.physics_labels:grasp_file_layout", ""),
])
def test_every_hdf5_reader_names_a_file_that_is_not_hdf5_in_the_same_words(tmp_path, reader,
                                                                           prefix):
    import importlib

    module, name = reader.split(":")
    path = tmp_path / "x.h5"
    path.write_bytes(PNG)
    with pytest.raises(ValueError) as info:
        getattr(importlib.import_module(module), name)(path)
    assert str(info.value) == (f"{prefix}{path} is not a readable HDF5 file (file signature "
                               "not found)")

def test_resume_regenerates_a_damaged_grasp_file_and_says_so_export_names_it(
        mesh_folder, tmp_path, capsys, caplog):
    ds = tmp_path / "ds"
    options = {"grasps_per_object": 3, "seed": 0, "executor": "serial", "progress": False}
    generate(mesh_folder, ds, **options)
    damaged = ds / "grasps" / "a.h5"
    whole = damaged.read_bytes()
    damaged.write_bytes(whole[:2000])  # truncated
    assert main(["export", str(ds), "--parquet", str(tmp_path / "all.parquet")]) == 2
    assert f"{damaged} is not a readable HDF5 grasp file (truncated file" in _one_line(capsys)
    assert not (tmp_path / "all.parquet").exists()
    with caplog.at_level(logging.WARNING, logger="meshgrasp.dataset"):
        summary = generate(mesh_folder, ds, **options)
    assert f"{damaged} is not a readable HDF5 grasp file" in caplog.text
    assert "a will be generated again" in caplog.text
    assert (summary.done, summary.skipped) == (1, 1)
    assert damaged.read_bytes() == whole  # the same grasps as the first run


# ---------------------------------------------------------------------- summary text
def _summary(**fields) -> DatasetSummary:
    base = {"out_dir": pathlib.Path("ds"), "objects": 25, "done": 0, "skipped": 0,
            "failed": 0, "timeouts": 0, "crashed": 0, "grasps": 0, "force_closure": 0,
            "seconds": 1.0, "stage_seconds": {}, "failures": ()}
    return DatasetSummary(**{**base, **fields})


def test_summary_says_why_each_object_has_no_grasps():
    hint = "mesh r000 is 100 m across after scale=1 (--scale 0.001)"
    text = _summary(no_grasps=2, no_grasp_keys=("r000", "r001"), warned=2,
                    warnings=(("r000", hint), ("r002", "mesh r002 is open"))).table()
    assert f"  no grasps: r000: {hint}" in text.splitlines()
    assert "  no grasps: r001" in text.splitlines()  # no warning: nothing invented
    assert "  warning: r002: mesh r002 is open" in text.splitlines()


def test_summary_lists_the_first_twenty_reasons_and_says_where_the_rest_are():
    keys = tuple(f"r{i:03d}" for i in range(25))
    text = _summary(no_grasps=25, no_grasp_keys=keys, warned=25,
                    warnings=tuple((k, f"{k} is too large") for k in keys)).table()
    assert "  no grasps: r019: r019 is too large" in text
    assert "r020 is too large" not in text
    assert ("  ... and 5 more without grasps (status no_grasps and their warnings in "
            "manifest.json)") in text


def test_generate_summary_gives_the_size_hint_of_an_object_without_grasps(tmp_path, capsys):
    folder = tmp_path / "raw"
    folder.mkdir()
    trimesh.creation.box(extents=(50.0, 40.0, 100.0)).export(folder / "r000.obj")
    assert main(["generate", str(folder), "--out", str(tmp_path / "ds"), "--no-progress",
                 "--grasps-per-object", "2", "--executor", "serial"]) == 3
    out = capsys.readouterr().out
    assert "  no grasps: r000: mesh r000 is 100 m across" in out and "--scale 0.001" in out


def test_view_finds_an_object_by_its_stored_name_past_a_damaged_file(mesh_folder, tmp_path):
    from meshgrasp.commands.view import _dataset_grasp_file

    ds = tmp_path / "ds"
    generate(mesh_folder, ds, grasps_per_object=2, seed=0, executor="serial", progress=False)
    (ds / "grasps" / "a.h5").write_bytes(PNG)
    with h5py.File(ds / "grasps" / "b.h5", "r+") as f:
        del f["object/name"]
        f["object/name"] = "second box"
    assert _dataset_grasp_file(ds, "second box") == ds / "grasps" / "b.h5"
