"""--gripper NAME|FILE on the commands: the presets and a description file end to end."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest
import trimesh

from meshgrasp.cli import main
from meshgrasp.dataset.physics_labels import read_physics_labels
from meshgrasp.gripper.description import data_dir

pytestmark = pytest.mark.usefixtures("one_parser")  # one parser for every main() call


@pytest.fixture()
def box(tmp_path):
    path = tmp_path / "box.obj"
    trimesh.creation.box(extents=(0.04, 0.05, 0.06)).export(path)
    return path


def test_poses_made_for_one_hand_are_refused_for_another_unless_asked(box, tmp_path, capsys):
    out = tmp_path / "box.h5"
    assert main(["sample", str(box), "--count", "5", "--out", str(out), "--seed", "0"]) == 0
    capsys.readouterr()
    args = ["evaluate", "--poses", str(out), "--mesh", str(box), "--no-epsilon"]
    assert main([*args, "--gripper", "robotiq-2f85"]) == 2
    err = capsys.readouterr().err
    assert "was made for panda, not for robotiq-2f85" in err and "--other-gripper" in err
    assert main([*args, "--gripper", "panda"]) == 0  # the same hand, named
    assert main([*args, "--gripper", "robotiq-2f85", "--other-gripper"]) == 0


@pytest.mark.slow
@pytest.mark.parametrize("spec", ["robotiq-2f85", "my_gripper.json"])
def test_generate_simulate_view_export_with_a_gripper(spec, tmp_path, capsys):
    """generate assets/ --gripper SPEC, then simulate, view and export its dataset (the
    hand, its links and its force limit recorded and used at every step)."""
    import pathlib

    assets = pathlib.Path(__file__).resolve().parents[2] / "assets"
    if spec.endswith(".json"):
        d = json.loads((data_dir() / "robotiq_2f140.json").read_text())
        d.update(name="mine", force_limit=90.0)
        d["opening"]["max_width"] = 0.11
        spec = str(tmp_path / spec)
        pathlib.Path(spec).write_text(json.dumps(d))
    want = "robotiq-2f85" if spec == "robotiq-2f85" else "mine"
    data = tmp_path / "data"
    assert main(["generate", str(assets), "--out", str(data), "--gripper", spec,
                 "--count", "4", "--executor", "serial"]) == 0
    with h5py.File(data / "grasps" / "box.h5", "r") as f:
        geometry = json.loads(f["gripper/geometry"][()])
        widths = f["grasps/widths"][()]
    assert geometry["name"] == want and geometry["links"]
    assert len(widths) == 4 and (widths <= geometry["max_width"]).all()
    assert main(["simulate", str(data), "--protocol", "tug"]) == 0
    results, params = read_physics_labels(data / "grasps" / "box.h5")
    assert len(results) == 4
    assert "7 simulated" in capsys.readouterr().out  # every object of assets/
    assert params["force_limit"] == (235.0 if want == "robotiq-2f85" else 90.0)
    # evaluate --poses: the file's own hand, so none of its sampled poses collides and
    # every one closes on the box
    scores = tmp_path / "box_scores.npz"
    assert main(["evaluate", "--poses", str(data / "grasps" / "box.h5"), "--no-epsilon",
                 "--out", str(scores)]) == 0
    with np.load(scores) as ev:
        assert len(ev["collides"]) == 4 and not ev["collides"].any() and ev["contact"].all()
        # a pad tilted on the face touches at its edge, at or before the sampled contacts
        assert np.all(ev["widths"] >= widths - 1e-6)
        assert np.all(ev["widths"] <= geometry["max_width"])
    rrd = tmp_path / "box.rrd"
    assert main(["view", str(data / "grasps" / "box.h5"), "--rrd", str(rrd)]) == 0
    assert rrd.stat().st_size > 0
    assert main(["export", str(data), "--graspgen", str(tmp_path / "gg")]) == 0
    doc = json.loads((tmp_path / "gg" / "box.json").read_text())
    assert doc["gripper"]["name"] == ("robotiq_2f_85" if want == "robotiq-2f85" else "mine")
    capsys.readouterr()


@pytest.mark.parametrize("spec", ["my_gripper.json", "grippers/mine"])
def test_a_gripper_file_that_is_not_there_is_named_as_missing(spec, box, tmp_path, capsys):
    assert main(["sample", str(box), "--gripper", str(tmp_path / spec)]) == 2
    err = capsys.readouterr().err
    assert f"--gripper: no such file: {tmp_path / spec} (or give a preset: panda," in err
