"""``formats.read_acronym``: an ACRONYM file's poses, object and gripper, as the physics
labels and the benchmarks read them."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from meshgrasp.formats import read_acronym
from meshgrasp.gripper.parallel_jaw import preset


def _acronym_file(path, **datasets):
    with h5py.File(path, "w") as f:
        f["grasps/transforms"] = np.tile(np.eye(4), (2, 1, 1))
        f["grasps/qualities/flex/object_in_gripper"] = np.array([1, 0])
        for key, value in datasets.items():
            f[key.replace("__", "/")] = value
    return path


def test_the_gripper_type_names_the_preset_and_the_object_keeps_its_friction_and_mass(
        tmp_path):
    path = _acronym_file(tmp_path / "a.h5", gripper__type=b"robotiq-2f85",
                         object__file=b"meshes/a.obj", object__friction=0.8,
                         object__mass=0.3)
    info = read_acronym(path)
    assert info["gripper"].to_dict() == preset("robotiq-2f85").to_dict()
    assert (info["file"], info["scale"], info["friction"], info["mass"]) == (
        "meshes/a.obj", 1.0, 0.8, 0.3)
    np.testing.assert_array_equal(info["poses"], np.tile(np.eye(4), (2, 1, 1)))


def test_a_file_without_a_gripper_is_the_franka_hand_with_no_friction_or_mass(tmp_path):
    info = read_acronym(_acronym_file(tmp_path / "a.h5"))
    assert info["gripper"].to_dict() == preset("panda").to_dict()
    assert (info["file"], info["friction"], info["mass"]) == ("", None, None)


def test_an_unknown_gripper_type_is_refused_by_name(tmp_path):
    path = _acronym_file(tmp_path / "a.h5", gripper__type=b"shadow-hand")
    with pytest.raises(ValueError, match="gripper/type 'shadow-hand' is not a gripper"):
        read_acronym(path)


def test_a_pose_file_that_is_not_hdf5_is_refused(tmp_path):
    path = tmp_path / "poses.npy"
    np.save(path, np.tile(np.eye(4), (2, 1, 1)))
    with pytest.raises(ValueError, match="not an ACRONYM or meshgrasp grasp file"):
        read_acronym(path)
