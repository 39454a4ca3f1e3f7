"""Objects from robot description files: URDF (yourdfpy) and simple MJCF, read into
``load_object`` with the file's mesh scale, origins, mass and inertia."""

from __future__ import annotations

import logging
import pathlib

import numpy as np
import pytest
import trimesh

from meshgrasp.mesh.description import read_description
from meshgrasp.mesh.objects import load_object

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"


def _urdf(path: pathlib.Path, link: str) -> pathlib.Path:
    path.write_text(f'<robot name="r">{link}</robot>')
    return path


def test_urdf_object_is_its_mesh_at_the_file_scale_without_a_size_warning(
        pybullet_urdfs, caplog):
    with caplog.at_level(logging.WARNING):
        obj = load_object(pybullet_urdfs / "000" / "000.urdf")
    box = trimesh.load(ASSETS / "box.obj")
    np.testing.assert_allclose(obj.mesh.extents, box.extents, atol=1e-8)  # OBJ digits
    assert obj.scale == 1.0 and obj.name == "000"
    assert obj.description.mesh_scale == (0.015, 0.015, 0.015)
    assert obj.description.mesh_files == (str((pybullet_urdfs / "000" / "000.obj").resolve()),)
    assert obj.description.geometry == "collision"
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING]


def test_the_mesh_alone_gets_the_inch_guess_that_the_urdf_scale_replaces(pybullet_urdfs,
                                                                         caplog):
    with caplog.at_level(logging.WARNING):
        load_object(pybullet_urdfs / "000" / "000.obj")
    assert "scale=" in caplog.text  # 6.7 m across: the size hint speaks


def test_a_size_warning_names_the_scale_the_urdf_states(tmp_path, caplog):
    trimesh.load(ASSETS / "box.obj").export(tmp_path / "box.obj")
    path = _urdf(tmp_path / "huge.urdf", """<link name="a"><collision><geometry>
      <mesh filename="box.obj" scale="10 10 10"/></geometry></collision></link>""")
    with caplog.at_level(logging.WARNING):
        load_object(path)
    assert "scale multiplies the mesh scale 10 10 10 that huge.urdf states" in caplog.text


def test_impossible_stated_inertia_gives_way_to_the_mesh_at_the_stated_mass(pybullet_urdfs):
    obj = load_object(pybullet_urdfs / "000" / "000.urdf")
    assert obj.mass == pytest.approx(0.1)
    assert obj.inertia is None  # ixx = iyy = 1, izz = 0 kg m^2: not a body's
    assert obj.center_of_mass_method == "volume"


def test_possible_stated_inertia_and_centre_of_mass_are_the_objects(pybullet_urdfs):
    obj = load_object(pybullet_urdfs / "001" / "001.urdf")
    bracket = trimesh.load(ASSETS / "l_bracket.obj")
    assert obj.mass == pytest.approx(0.3)
    assert obj.center_of_mass_method == "file"
    np.testing.assert_allclose(obj.center_of_mass, bracket.center_mass + (0.002, 0, 0),
                               atol=1e-9)
    # stated in its principal axes, rotated back into the object's
    expected = 1.2 * bracket.moment_inertia * 0.3 / bracket.volume
    np.testing.assert_allclose(obj.inertia, expected, rtol=1e-6, atol=1e-12)
    assert abs(expected[0, 2]) > 1e-6  # the bracket's axes are not the frame's


def test_load_scale_multiplies_the_file_scale_and_scales_the_stated_inertia(pybullet_urdfs):
    one = load_object(pybullet_urdfs / "001" / "001.urdf")
    two = load_object(pybullet_urdfs / "001" / "001.urdf", scale=2.0)
    np.testing.assert_allclose(two.mesh.extents, 2 * one.mesh.extents)
    assert two.scale == 2.0 and two.mass == one.mass
    np.testing.assert_allclose(two.center_of_mass, 2 * one.center_of_mass)
    np.testing.assert_allclose(two.inertia, 4 * one.inertia)


def test_collision_geometry_wins_over_visual_and_origins_place_it(tmp_path):
    path = _urdf(tmp_path / "brick.urdf", """<link name="brick">
      <visual><geometry><box size="0.5 0.5 0.5"/></geometry></visual>
      <collision><origin xyz="0 0 0.1" rpy="0 0 1.5707963267948966"/>
        <geometry><box size="0.02 0.04 0.06"/></geometry></collision></link>""")
    obj = load_object(path)
    assert obj.description.geometry == "collision" and obj.mass is None
    np.testing.assert_allclose(obj.mesh.extents, [0.04, 0.02, 0.06], atol=1e-12)  # turned
    np.testing.assert_allclose(obj.center_of_mass, [0, 0, 0.1], atol=1e-12)


def test_visual_geometry_is_the_object_when_there_is_no_collision(tmp_path):
    path = _urdf(tmp_path / "ball.urdf", """<link name="ball">
      <visual><geometry><sphere radius="0.03"/></geometry></visual></link>""")
    obj = load_object(path)
    assert obj.description.geometry == "visual"
    assert obj.mesh.extents.max() == pytest.approx(0.06, rel=1e-6)


def test_package_and_relative_mesh_names_resolve_beside_the_urdf(tmp_path):
    (tmp_path / "pkg" / "meshes").mkdir(parents=True)
    trimesh.load(ASSETS / "box.obj").export(tmp_path / "pkg" / "meshes" / "box.stl")
    (tmp_path / "pkg" / "urdf").mkdir()
    path = _urdf(tmp_path / "pkg" / "urdf" / "box.urdf", """<link name="box"><collision>
      <geometry><mesh filename="package://pkg/meshes/box.stl"/></geometry></collision>
      </link>""")
    obj = load_object(path)
    np.testing.assert_allclose(obj.mesh.extents, [0.06, 0.04, 0.1], atol=1e-9)


@pytest.mark.parametrize(("link", "words"), [
    ("""<link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
       </link><link name="b"><visual><geometry><sphere radius="0.1"/></geometry></visual>
       </link>""", "articulated objects are not supported"),
    ('<link name="a"/>', "no link has geometry"),
    ("""<link name="a"><collision><geometry><mesh filename="box.obj" scale="0 1 1"/>
       </geometry></collision></link>""", "scale must be"),
    ("""<link name="a"><collision><geometry><box size="0.1 -0.1 0.1"/></geometry>
       </collision></link>""", "dimensions > 0"),
])
def test_urdf_that_is_not_one_rigid_object_is_refused_by_name(tmp_path, link, words):
    path = _urdf(tmp_path / "bad.urdf", link)
    with pytest.raises(ValueError, match=words) as info:
        load_object(path)
    assert str(path) in str(info.value)


def test_missing_mesh_and_malformed_xml_name_the_file(tmp_path):
    path = _urdf(tmp_path / "gone.urdf", """<link name="a"><collision><geometry>
      <mesh filename="gone.obj"/></geometry></collision></link>""")
    with pytest.raises(FileNotFoundError, match="gone.obj"):
        load_object(path)
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot><link>")
    with pytest.raises(ValueError, match="not a valid XML description") as info:
        load_object(broken)
    assert "broken.urdf" in str(info.value)


def test_simple_mjcf_body_gives_its_mesh_asset_scale_and_inertial(tmp_path):
    (tmp_path / "meshes").mkdir()
    box = trimesh.load(ASSETS / "box.obj")
    trimesh.Trimesh(box.vertices * 100, box.faces).export(tmp_path / "meshes" / "box.obj")
    path = tmp_path / "box.xml"
    path.write_text("""<mujoco model="box"><compiler meshdir="meshes"/>
      <asset><mesh name="box" file="box.obj" scale="0.01 0.01 0.01"/></asset>
      <worldbody><body name="box" pos="1 2 3"><freejoint/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="2e-4 2.3e-4 0.9e-4"/>
        <geom type="mesh" mesh="box" quat="0.7071067811865476 0 0 0.7071067811865476"/>
        <geom type="sphere" size="0.5" contype="0" conaffinity="0"/>
      </body></worldbody></mujoco>""")
    obj = load_object(path)
    assert obj.description.format == "mjcf" and obj.description.geometry == "collision"
    np.testing.assert_allclose(obj.mesh.extents, [0.04, 0.06, 0.1], atol=1e-9)  # turned
    assert obj.mass == pytest.approx(0.2)
    np.testing.assert_allclose(np.diag(obj.inertia), [2e-4, 2.3e-4, 0.9e-4])


@pytest.mark.parametrize(("body", "words"), [
    ('<geom type="capsule" fromto="0 0 0 0 0 1" size="0.1"/>', "fromto"),
    ('<geom type="box" size="0.1 0.1 0.1" axisangle="0 0 1 1"/>', "axisangle"),
    ('<geom type="mesh" mesh="nothing"/>', "names no <mesh> asset"),
])
def test_mjcf_beyond_the_simple_reader_is_refused_by_name(tmp_path, body, words):
    path = tmp_path / "bad.xml"
    path.write_text(f'<mujoco><worldbody><body name="b">{body}</body></worldbody></mujoco>')
    with pytest.raises(ValueError, match=words):
        load_object(path)


def test_xml_that_is_no_description_is_refused(tmp_path):
    path = tmp_path / "notes.xml"
    path.write_text("<notes/>")
    with pytest.raises(ValueError, match="root element must be <robot>"):
        read_description(path)
