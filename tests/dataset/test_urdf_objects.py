"""Object sets of URDF files: a folder in PyBullet's random_urdfs layout lists one object
per URDF, generates at the URDF's scale and records which file each object came from;
``simulate`` finds the URDF through the dataset's resolver and uses its mass."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from meshgrasp.cli import main
from meshgrasp.dataset import generate, resolve_objects
from meshgrasp.dataset.physics_labels import read_physics_labels
from meshgrasp.formats.graspfile import read_grasp_file


def test_a_folder_of_urdfs_lists_each_urdf_once_and_not_its_mesh(pybullet_urdfs):
    specs = resolve_objects(pybullet_urdfs)
    assert [s.key for s in specs] == ["000/000", "001/001"]
    assert [s.mesh_file for s in specs] == ["000/000.urdf", "001/001.urdf"]
    assert {s.scale for s in specs} == {1.0}  # the URDFs' own scales apply at load
    globbed = resolve_objects(str(pybullet_urdfs / "*" / "*"))
    assert [s.key for s in globbed] == ["000/000", "001/001"]


def test_a_mesh_no_urdf_uses_is_still_an_object(pybullet_urdfs, tmp_path):
    import shutil

    folder = tmp_path / "set"
    shutil.copytree(pybullet_urdfs / "000", folder / "000")
    shutil.copy(pybullet_urdfs / "001" / "001.obj", folder / "loose.obj")
    assert [s.key for s in resolve_objects(folder)] == ["000/000", "loose"]


def test_the_visual_mesh_of_a_urdf_is_not_an_object_either(tmp_path):
    import trimesh

    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(tmp_path / "duck.obj")
    trimesh.creation.box(extents=(0.05, 0.05, 0.05)).export(tmp_path / "duck_vhacd.obj")
    (tmp_path / "duck.urdf").write_text(
        '<robot name="duck"><link name="duck">'
        '<visual><geometry><mesh filename="duck.obj"/></geometry></visual>'
        '<collision><geometry><mesh filename="duck_vhacd.obj"/></geometry></collision>'
        '</link></robot>')
    assert [s.key for s in resolve_objects(tmp_path)] == ["duck"]


@pytest.mark.slow  # generate, then MuJoCo trials through `meshgrasp simulate`
def test_generate_over_urdfs_records_the_file_and_simulate_uses_its_mass(pybullet_urdfs,
                                                                        tmp_path, caplog):
    out = tmp_path / "data"
    with caplog.at_level(logging.WARNING):
        summary = generate([pybullet_urdfs], out, grasps_per_object=3, executor="serial",
                           progress=False)
    assert summary.done == 2 and not summary.failures
    assert "scale=" not in caplog.text  # no size warning: the URDF scale applied
    path = out / "grasps" / "000__000.h5"
    content = read_grasp_file(path)
    info = content.object_info
    assert info["file"] == "000/000.urdf" and info["scale"] == 1.0
    assert info["mass"] == pytest.approx(0.1)
    assert info["description"]["mesh_files"] == ["000.obj"]
    assert info["description"]["mesh_scales"] == [[0.015, 0.015, 0.015]]
    assert info["description"]["inertia"] == "mesh"  # PyBullet's ixx = iyy = 1, izz = 0
    contacts = content.grasps.contacts.reshape(-1, 3)
    assert np.all(np.abs(contacts) <= np.array([0.03, 0.02, 0.05]) + 1e-6)  # a 6x4x10 cm box
    assert main(["simulate", str(out)]) == 0
    for key, mass in (("000__000", 0.1), ("001__001", 0.3)):
        labels = read_physics_labels(out / "grasps" / f"{key}.h5")
        assert labels is not None and labels[1]["mass"] == pytest.approx(mass)
