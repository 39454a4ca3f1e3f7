"""JSON inputs a person writes (Windows Notepad, Excel) may start with a UTF-8 byte order
mark: a grasp file, a gripper file or description, a GraspGen pose file read as without
one (json refuses the mark: 'Unexpected UTF-8 BOM')."""

from __future__ import annotations

import json
import pathlib

import numpy as np
import trimesh

from meshgrasp.cli import main
from meshgrasp.gripper.description import description_fields

DATA = pathlib.Path(__file__).resolve().parents[2] / "meshgrasp" / "data"


def _with_mark(path: pathlib.Path, value: object) -> pathlib.Path:
    path.write_text(json.dumps(value), encoding="utf-8-sig")
    assert path.read_bytes().startswith(b"\xef\xbb\xbf")
    return path


def test_a_grasp_file_with_a_byte_order_mark_is_scored(tmp_path, capsys):
    grasp = json.loads((DATA / "example_grasp.json").read_text())
    assert main(["evaluate", str(_with_mark(tmp_path / "g.json", grasp)), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["force_closure"] is True


def test_a_gripper_file_and_description_with_a_byte_order_mark_are_read(tmp_path):
    from meshgrasp.gripper.parallel_jaw import gripper_from_spec

    fields = _with_mark(tmp_path / "hand.json", {"max_width": 0.1})
    assert gripper_from_spec(str(fields)).max_width == 0.1
    description = json.loads((DATA / "grippers" / "panda.json").read_text())
    description.pop("mujoco", None)  # its model file is beside the bundled one, not here
    fields, _ = description_fields(_with_mark(tmp_path / "panda.json", description))
    assert fields["name"] == "panda"


def test_a_graspgen_pose_file_with_a_byte_order_mark_is_read(tmp_path, capsys):
    box = tmp_path / "box.obj"
    trimesh.creation.box(extents=(0.04, 0.04, 0.04)).export(box)
    pose = np.eye(4)
    pose[2, 3] = -0.1034 - 0.01  # the Franka's grasp centre just inside the box's top
    poses = _with_mark(tmp_path / "p.json", {"object": {"file": "box.obj", "scale": 1.0},
                                             "grasps": {"transforms": [pose.tolist()]}})
    assert main(["evaluate", "--poses", str(poses), "--mesh", str(box), "--no-epsilon",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["poses"] == 1
