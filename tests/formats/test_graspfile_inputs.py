"""write_grasp_file as a script calls it wrongly (audit A8): a preset's name for the gripper
was stored as a gripper of type 'str' with no geometry, a path or None for the object failed
with AttributeError ('str' object has no attribute 'source')."""

import numpy as np
import pytest

from meshgrasp import Grasps
from meshgrasp.formats import read_grasp_file, write_grasp_file
from meshgrasp.gripper import preset


@pytest.fixture(scope="module")
def grasps():
    return Grasps(poses=np.tile(np.eye(4), (2, 1, 1)), widths=np.full(2, 0.04),
                  contacts=np.zeros((2, 2, 3)), normals=np.zeros((2, 2, 3)),
                  force_closure=np.array([True, False]), epsilon=np.array([0.1, 0.0]),
                  tcp_offsets=np.full(2, 0.1034))


def test_a_gripper_given_by_name_is_refused_and_nothing_is_written(tmp_path, grasps, mug):
    with pytest.raises(ValueError, match=r"gripper must be a ParallelJawGripper, a dict or "
                                         r"None, got str \(meshgrasp.gripper.preset\(NAME\)"):
        write_grasp_file(tmp_path / "g.h5", grasps, obj=mug, gripper="panda")
    assert not (tmp_path / "g.h5").exists()
    written = write_grasp_file(tmp_path / "g.h5", grasps, obj=mug, gripper=preset("panda"))
    stored = read_grasp_file(written).gripper
    assert stored["type"] == "ParallelJawGripper" and stored["max_width"] == 0.08


@pytest.mark.parametrize("obj", ["assets/mug.obj", None])
def test_an_object_that_is_not_loaded_is_refused_by_name(tmp_path, grasps, obj):
    with pytest.raises(ValueError, match="obj must be a GraspObject"):
        write_grasp_file(tmp_path / "g.h5", grasps, obj=obj)


def test_read_poses_refuses_a_gripper_given_by_name(tmp_path):
    """A GraspNet array read with gripper='panda' failed in poses_from_graspnet with
    "AttributeError: 'str' object has no attribute 'tcp_offset'"."""
    from meshgrasp import read_poses

    rows = np.zeros((1, 17))
    rows[0, :4] = 0.5, 0.04, 0.02, 0.02  # score, width, height, depth
    rows[0, 4:13] = np.eye(3).ravel()
    np.save(tmp_path / "graspnet.npy", rows)
    with pytest.raises(ValueError, match="gripper must be a ParallelJawGripper or None, got str"):
        read_poses(tmp_path / "graspnet.npy", gripper="panda")
    assert len(read_poses(tmp_path / "graspnet.npy", gripper=preset("panda"))) == 1
