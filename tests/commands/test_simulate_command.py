"""Physics labels in grasp files: `generate --physics` and `meshgrasp simulate`."""

from __future__ import annotations

import json

import h5py
import mujoco  # noqa: F401  (the physics extra; CI installs it)
import numpy as np
import pytest
import trimesh

pytestmark = pytest.mark.slow  # MuJoCo trials

from meshgrasp.cli import main  # noqa: E402
from meshgrasp.dataset import generate  # noqa: E402
from meshgrasp.dataset.physics_labels import LABEL, read_physics_labels  # noqa: E402


@pytest.fixture()
def objects(tmp_path):
    folder = tmp_path / "meshes"
    folder.mkdir()
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(folder / "box.obj")
    trimesh.creation.cylinder(radius=0.02, height=0.08, sections=24).export(
        folder / "can.obj")
    (folder / "broken.obj").write_text("this is not a mesh\n")
    return folder


def _labels(path):
    with h5py.File(path, "r") as f:
        return f[LABEL][()], f[LABEL].attrs["source"]


def test_generate_with_physics_labels_every_good_object_and_a_broken_one_fails_alone(
        objects, tmp_path):
    out = tmp_path / "data"
    summary = generate([objects], out, grasps_per_object=4, executor="serial",
                       progress=False, physics="shake")
    assert [f["key"] for f in summary.failures] == ["broken"]
    for key in ("box", "can"):
        label, source = _labels(out / "grasps" / f"{key}.h5")
        assert source == "mujoco:shake"
        assert label.dtype == np.int64 and len(label) == 4 and set(label) <= {0, 1}
        results, params = read_physics_labels(out / "grasps" / f"{key}.h5")
        np.testing.assert_array_equal(results.held, label.astype(bool))
        assert params["protocol"] == "shake" and params["key"] == key
    assert not list((out / "grasps").glob(".*"))  # no staging file left behind
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["object_in_gripper"] == "mujoco:shake"


def test_simulate_adds_labels_and_resumes(objects, tmp_path, capsys):
    out = tmp_path / "data"
    generate([objects / "box.obj", objects / "can.obj"], out, grasps_per_object=3,
             executor="serial", progress=False)
    assert read_physics_labels(out / "grasps" / "box.h5") is None
    assert main(["simulate", str(out), "--protocol", "tug"]) == 0
    assert "2 simulated, 0 skipped" in capsys.readouterr().out
    first, _ = read_physics_labels(out / "grasps" / "box.h5")
    assert _labels(out / "grasps" / "box.h5")[1] == "mujoco:tug"
    assert main(["simulate", str(out), "--protocol", "tug"]) == 0  # nothing left to do
    assert "0 simulated, 2 skipped" in capsys.readouterr().out
    assert main(["simulate", str(out / "grasps" / "box.h5"), "--protocol", "shake"]) == 0
    assert "1 simulated" in capsys.readouterr().out
    assert _labels(out / "grasps" / "box.h5")[1] == "mujoco:shake"  # replaced, not added
    assert len(first) == 3


def test_simulate_reports_a_file_whose_object_is_gone(objects, tmp_path, capsys):
    out = tmp_path / "data"
    mesh = tmp_path / "gone.obj"
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(mesh)
    generate([mesh, objects / "box.obj"], out, grasps_per_object=2, executor="serial",
             progress=False)
    mesh.unlink()
    assert main(["simulate", str(out)]) == 1
    captured = capsys.readouterr()
    assert "1 simulated, 0 skipped, 1 failed" in captured.out
    assert "gone" in captured.err


def test_simulate_refuses_a_missing_source(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "nothing")]) == 2
    assert "no dataset folder or grasp file" in capsys.readouterr().err


def test_simulate_of_a_mesh_says_to_make_grasps_on_it_first(box_file, capsys):
    assert main(["simulate", str(box_file)]) == 2
    err = capsys.readouterr().err
    assert "is a mesh, not a grasp file" in err and f"meshgrasp generate {box_file}" in err


def test_view_replay_logs_the_trial_and_the_labelled_crowd(objects, tmp_path):
    import rerun as rr

    out = tmp_path / "data"
    generate([objects / "box.obj"], out, grasps_per_object=3, executor="serial",
             progress=False, physics="shake")
    rrd = tmp_path / "replay.rrd"
    assert main(["view", str(out / "grasps" / "box.h5"), "--replay", "1",
                 "--save", str(rrd)]) == 0
    store = rr.chunk.RrdReader(rrd).stream().collect()
    entities = {chunk.entity_path for chunk in store.stream()}
    assert {"/world/trial/object", "/world/trial/hand/boxes", "/world/physics/axes"} <= entities
    # the layout: the trial in a view of its own beside the grasps (which leave it out),
    # the time panel on its sim_time
    reader = rr.chunk.RrdReader(rrd)
    (blueprint,) = reader.blueprints()
    names, queries, timelines = {}, {}, []
    for chunk in reader.stream(store=blueprint).collect().stream():
        b, path = chunk.to_record_batch(), str(chunk.entity_path)
        if "ViewBlueprint:display_name" in b.schema.names:
            names[path] = b.column("ViewBlueprint:display_name").to_pylist()[0][0]
        if "ViewContents:query" in b.schema.names:
            queries[path.removesuffix("/ViewContents")] = b.column(
                "ViewContents:query").to_pylist()[0]
        if "TimePanelBlueprint:timeline" in b.schema.names:
            timelines += b.column("TimePanelBlueprint:timeline").to_pylist()[0]
    views = {name: queries[path] for path, name in names.items()}
    assert views["replayed trial (shake)"] == ["+ /world/trial/**"]
    assert views["grasps"] == ["+ /world/**", "- /world/trial/**"]
    assert timelines == ["sim_time"]
    assert main(["view", str(out / "grasps" / "box.h5"), "--replay", "7",
                 "--save", str(rrd)]) == 2


def test_view_replay_reports_a_failed_simulation_as_its_own(objects, tmp_path, capsys,
                                                            monkeypatch):
    import meshgrasp.physics.simulate

    out = tmp_path / "data"
    generate([objects / "box.obj"], out, grasps_per_object=2, executor="serial",
             progress=False)

    def broken(*args, **kwargs):
        raise RuntimeError("mj_step: simulation unstable")

    monkeypatch.setattr(meshgrasp.physics.simulate, "replay_grasp", broken)
    rrd = tmp_path / "replay.rrd"
    assert main(["view", str(out / "grasps" / "box.h5"), "--replay", "0",
                 "--save", str(rrd)]) == 1
    err = capsys.readouterr().err
    assert "--replay: the simulation of grasp 0 failed: mj_step" in err
    assert "viewer" not in err
    assert not rrd.exists()


def _manifest(out):
    return json.loads((out / "manifest.json").read_text())


def test_simulate_updates_the_dataset_manifest_label_source(objects, tmp_path):
    out = tmp_path / "data"
    generate([objects / "box.obj", objects / "can.obj"], out, grasps_per_object=3,
             executor="serial", progress=False)
    before = _manifest(out)
    assert before["object_in_gripper"] == "analytic:force_closure"
    assert main(["simulate", str(out), "--protocol", "tug"]) == 0
    after = _manifest(out)
    assert after["object_in_gripper"] == "mujoco:tug"
    assert after["params"] == before["params"]  # generate still resumes on the folder
    for entry in after["objects"]:
        label, source = _labels(out / entry["output"])
        assert entry["object_in_gripper"] == source == "mujoco:tug"
        assert entry["num_held"] == int(label.sum())
    assert not (out / ".lock").exists()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # no staging file
    generate([objects / "box.obj", objects / "can.obj"], out, grasps_per_object=3,
             executor="serial", progress=False)  # resumes: nothing to redo, no refusal


def test_simulating_one_file_of_a_dataset_makes_its_manifest_mixed(objects, tmp_path):
    out = tmp_path / "data"
    generate([objects / "box.obj", objects / "can.obj"], out, grasps_per_object=2,
             executor="serial", progress=False)
    assert main(["simulate", str(out / "grasps" / "box.h5")]) == 0
    manifest = _manifest(out)
    assert manifest["object_in_gripper"] == "mixed"
    by_key = {e["key"]: e for e in manifest["objects"]}
    assert by_key["box"]["object_in_gripper"] == "mujoco:shake"
    assert by_key["can"]["object_in_gripper"] == "analytic:force_closure"
    assert "num_held" not in by_key["can"]
    assert main(["simulate", str(out)]) == 0  # the rest: one source again
    assert _manifest(out)["object_in_gripper"] == "mujoco:shake"


def test_a_failed_manifest_write_leaves_the_old_manifest_whole(objects, tmp_path,
                                                                 monkeypatch):
    from meshgrasp.dataset import physics_labels
    from meshgrasp.dataset import simulate as _dataset_simulate

    out = tmp_path / "data"
    generate([objects / "box.obj"], out, grasps_per_object=2, executor="serial",
             progress=False)
    old = (out / "manifest.json").read_text()

    def broken_dumps(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(physics_labels.json, "dumps", broken_dumps)
    with pytest.raises(OSError, match="disk full"):
        _dataset_simulate.update_manifest(out)
    assert (out / "manifest.json").read_text() == old
    assert sorted(p.name for p in out.iterdir()) == ["grasps", "manifest.json"]


def test_simulate_refuses_a_dataset_a_running_generate_holds(objects, tmp_path, capsys):
    import os

    out = tmp_path / "data"
    generate([objects / "box.obj"], out, grasps_per_object=2, executor="serial",
             progress=False)
    (out / ".lock").write_text(f"{os.getpid()}\ngenerate")  # a live generate holds it
    assert main(["simulate", str(out)]) == 2
    assert "in use by another generate run" in capsys.readouterr().err
    assert read_physics_labels(out / "grasps" / "box.h5") is None
    assert _manifest(out)["object_in_gripper"] == "analytic:force_closure"


def test_simulate_outside_a_dataset_leaves_no_manifest(objects, tmp_path):
    out = tmp_path / "data"
    generate([objects / "box.obj"], out, grasps_per_object=2, executor="serial",
             progress=False)
    loose = tmp_path / "loose.h5"
    (out / "grasps" / "box.h5").rename(loose)
    assert main(["simulate", str(loose), "--mesh-root", str(objects)]) == 0
    assert not (tmp_path / "manifest.json").exists()


def test_generate_resuming_after_simulate_keeps_the_label_sources(objects, tmp_path):
    out = tmp_path / "data"
    generate([objects / "box.obj"], out, grasps_per_object=2, executor="serial",
             progress=False)
    assert main(["simulate", str(out)]) == 0
    generate([objects / "box.obj", objects / "can.obj"], out, grasps_per_object=2,
             executor="serial", progress=False)  # resumes: the can is new, analytic
    manifest = _manifest(out)
    assert manifest["object_in_gripper"] == "mixed"
    by_key = {e["key"]: e for e in manifest["objects"]}
    assert by_key["box"]["object_in_gripper"] == "mujoco:shake"
    assert by_key["can"]["object_in_gripper"] == "analytic:force_closure"


def test_a_file_without_grasps_does_not_make_the_manifest_mixed(objects, tmp_path):
    out = tmp_path / "data"
    wide = tmp_path / "wide.obj"
    trimesh.creation.box(extents=(0.3, 0.3, 0.3)).export(wide)  # wider than the opening
    generate([objects / "box.obj", wide], out, grasps_per_object=2, executor="serial",
             progress=False)
    status = {e["key"]: e["status"] for e in _manifest(out)["objects"]}
    assert status == {"box": "done", "wide": "no_grasps"}
    assert main(["simulate", str(out / "grasps" / "box.h5")]) == 0
    manifest = _manifest(out)
    assert manifest["object_in_gripper"] == "mujoco:shake"
    assert {e["key"]: e["object_in_gripper"] for e in manifest["objects"]} == {
        "box": "mujoco:shake", "wide": "analytic:force_closure"}
