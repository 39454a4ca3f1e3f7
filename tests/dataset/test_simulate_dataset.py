"""meshgrasp.dataset.simulate_dataset: what `meshgrasp simulate` does, from Python; the
command only parses, calls it and prints."""

from __future__ import annotations

import dataclasses
import json
import pathlib
import re

import pytest
import trimesh

from meshgrasp import dataset
from meshgrasp.cli import main


def _summary(**fields) -> dataset.SimulationSummary:
    base = {"source": pathlib.Path("data"), "folder": None, "protocol": "tug",
            "labelled": (pathlib.Path("a.h5"),), "skipped": (), "failures": (),
            "grasps": 4, "held": 3, "simulated": 4, "seconds": 2.0}
    return dataset.SimulationSummary(**{**base, **fields})


def test_the_command_passes_its_options_to_simulate_dataset_and_prints_its_summary(
        tmp_path, monkeypatch, capsys):
    calls = []

    def fake(source, **keywords):
        calls.append((source, keywords))
        keywords["on_failure"]({"key": "b", "file": "b.h5", "status": "failed",
                                "error_type": "ValueError", "message": "b.h5: broken"})
        return _summary(failures=({"key": "b"},))

    monkeypatch.setattr(dataset, "simulate_dataset", fake)
    assert main(["simulate", str(tmp_path), "--protocol", "tug", "--trials", "3",
                 "--workers", "2", "--seed", "7", "--hull"]) == 1
    (source, keywords), = calls
    assert str(source) == str(tmp_path)
    assert {k: keywords[k] for k in ("protocol", "trials", "workers", "seed", "hull",
                                     "overwrite", "mesh_root", "also")} == {
        "protocol": "tug", "trials": 3, "workers": 2, "seed": 7, "hull": True,
        "overwrite": False, "mesh_root": None, "also": None}
    captured = capsys.readouterr()
    assert captured.err == "b: failed: ValueError: b.h5: broken\n"
    assert captured.out == ("files: 1 simulated, 0 skipped, 1 failed; grasps: 4, held: 3 "
                            "(75%); protocol tug; 2.0 grasps/s\n")


def test_simulation_summary_is_frozen_and_says_whether_every_file_succeeded():
    s = _summary()
    assert s.ok and s.rate == 2.0
    assert not _summary(failures=({"key": "b"},)).ok
    assert _summary(seconds=0.0, simulated=0).rate is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.held = 0  # type: ignore[misc]


def test_simulate_dataset_checks_its_parameters_by_name(tmp_path):
    with pytest.raises(ValueError, match="workers must be >= 1"):
        dataset.simulate_dataset(tmp_path, workers=0)
    with pytest.raises(ValueError, match="force_limit must be"):
        dataset.simulate_dataset(tmp_path, force_limit=-1.0)
    # at the entry, not as a failure of every file (argparse's choices guard the command)
    with pytest.raises(ValueError, match=r"^protocol must be one of \('shake', "):
        dataset.simulate_dataset(tmp_path, protocol="bogus")
    with pytest.raises(ValueError, match="source: no grasp files"):
        dataset.simulate_dataset(tmp_path)


@pytest.mark.parametrize("options, words", [
    ({"trials": 0}, "trials must be an int from 1 to 100, got 0"),
    ({"also": "bogus"}, "also must be protocols from"),
    ({"also": "shake"}, "also must be protocols"),  # the label's own protocol
])
def test_simulate_dataset_refuses_trials_and_also_before_reading_the_dataset(
        tmp_path, capsys, options, words):
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    (damaged / "manifest.json").write_text("[1")
    with pytest.raises(ValueError, match="^" + re.escape(words)):
        dataset.simulate_dataset(damaged, **options)
    (option, value), = options.items()
    assert main(["simulate", str(damaged), f"--{option}", str(value)]) == 2
    assert f"error: --{option} must be" in capsys.readouterr().err
    with pytest.raises(ValueError, match="manifest.json is not valid JSON"):
        dataset.simulate_dataset(damaged)  # it is damaged: read, it fails


def test_simulate_dataset_refuses_a_mesh_root_that_is_no_folder(tmp_path, capsys):
    missing = tmp_path / "nope"
    want = f"^mesh_root: no such folder: {re.escape(str(missing))}$"
    with pytest.raises(ValueError, match=want):
        dataset.simulate_dataset(tmp_path, mesh_root=missing)
    (tmp_path / "file").write_text("")
    with pytest.raises(ValueError, match="mesh_root: no such folder"):
        dataset.simulate_dataset(tmp_path, mesh_root=tmp_path / "file")
    # the command says it in its words, as evaluate --poses and view do
    assert main(["simulate", str(tmp_path), "--mesh-root", str(missing)]) == 2
    assert capsys.readouterr().err == (
        f"meshgrasp simulate: error: --mesh-root: no such folder: {missing}\n")


@pytest.mark.slow  # MuJoCo trials
def test_simulate_dataset_labels_a_dataset_records_failures_as_values_and_resumes(tmp_path):
    from meshgrasp.dataset.physics_labels import read_physics_labels

    meshes = tmp_path / "meshes"
    meshes.mkdir()
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(meshes / "box.obj")
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(meshes / "gone.obj")
    out = tmp_path / "data"
    dataset.generate(meshes, out, grasps_per_object=3, executor="serial", progress=False)
    (meshes / "gone.obj").unlink()
    seen = []
    s = dataset.simulate_dataset(out, protocol="tug", on_failure=seen.append)
    assert s.folder == out.resolve() and s.protocol == "tug"
    assert s.labelled == (out / "grasps" / "box.h5",) and s.skipped == ()
    assert [f["key"] for f in s.failures] == ["gone"] and seen == list(s.failures)
    assert s.failures[0]["error_type"] == "FileNotFoundError"
    assert "gone.obj" in s.failures[0]["message"]
    assert s.grasps == s.simulated == 3 and 0 <= s.held <= 3 and not s.ok
    labels, params = read_physics_labels(out / "grasps" / "box.h5")
    assert int(labels.held.sum()) == s.held and params["protocol"] == "tug"
    manifest = json.loads((out / "manifest.json").read_text())
    assert {e["key"]: e.get("object_in_gripper") for e in manifest["objects"]}["box"] \
        == "mujoco:tug"
    assert not (out / ".lock").exists()
    again = dataset.simulate_dataset(out, protocol="tug")
    assert again.labelled == () and again.skipped == (out / "grasps" / "box.h5",)
    assert again.held == s.held and again.rate is None
