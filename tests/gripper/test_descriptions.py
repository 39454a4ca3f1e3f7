"""Gripper descriptions and the presets built from them: panda, robotiq-2f85, robotiq-2f140."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from meshgrasp.gripper.description import PRESET_FILES, data_dir
from meshgrasp.gripper.identity import check_same_gripper, graspgen_name, same_geometry
from meshgrasp.gripper.mjcf import hand_mjcf, read_hand
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper, gripper_from_spec, preset
from meshgrasp.mesh.objects import load_object

PRESETS = list(PRESET_FILES)


def _description(path, **changes):
    d = json.loads((data_dir() / "robotiq_2f85.json").read_text())
    d.update(changes)
    path.write_text(json.dumps(d))
    return path


@pytest.mark.parametrize(("name", "width", "tcp", "force"), [
    ("panda", 0.08, 0.1034, 70.0), ("robotiq-2f85", 0.085, 0.1303, 235.0),
    ("robotiq-2f140", 0.1286, 0.195, 125.0)])
def test_presets_are_read_from_their_description_files(name, width, tcp, force):
    g = preset(name)
    assert (g.name, g.max_width, g.tcp_offset, g.force_limit) == (name, width, tcp, force)
    assert gripper_from_spec(name) == g
    assert g.mujoco is not None and g.mujoco.path().is_file()


def test_panda_preset_is_the_default_hand():
    g = preset("panda")
    assert same_geometry(g, ParallelJawGripper())
    for a, b in zip(g.boxes(0.03), ParallelJawGripper().boxes(0.03), strict=True):
        np.testing.assert_array_equal(a, b)
    # the default gripper's JSON is as it was before descriptions (files unchanged)
    assert set(ParallelJawGripper().to_dict()) == {
        "type", "max_width", "min_width", "finger_length", "finger_width",
        "finger_thickness", "contact_depth", "palm_length", "palm_width", "palm_depth",
        "tcp_offset"}


@pytest.mark.parametrize("name", PRESETS)
def test_fingertips_reach_contact_depth_beyond_the_tcp_and_the_palm_sits_behind_the_gap(name):
    g = preset(name)
    extents, transforms = g.boxes()
    tip = transforms[1, 2, 3] + extents[1, 2] / 2
    assert tip == pytest.approx(g.tcp_offset + g.contact_depth)
    palm_top = transforms[2, 2, 3] + extents[2, 2] / 2
    assert palm_top == pytest.approx(tip - g.finger_length - g.palm_gap)
    assert len(extents) == 3 + 2 * len(g.links)
    # the grasp centre lies between the pads, outside every box
    assert not g.mesh().contains([[0.0, 0.0, g.tcp_offset]])[0]


@pytest.mark.parametrize("name", ["robotiq-2f85", "robotiq-2f140"])
def test_links_mirror_in_x_and_only_moving_links_follow_the_fingers(name):
    g = preset(name)
    e_open, t_open = g.boxes()
    e_half, t_half = g.boxes(g.max_width / 2)
    np.testing.assert_array_equal(e_open, e_half)
    shift = g.max_width / 4
    for i, link in enumerate(g.links):
        left, right = 3 + 2 * i, 4 + 2 * i
        np.testing.assert_allclose(t_open[left, 0, 3], -t_open[right, 0, 3])
        np.testing.assert_allclose(t_open[left, :3, :3], np.diag([-1, 1, 1.0])
                                   @ t_open[right, :3, :3] @ np.diag([-1, 1, 1.0]))
        moved = t_open[right, 0, 3] - t_half[right, 0, 3]
        assert moved == pytest.approx(shift if link.moves else 0.0)


@pytest.mark.parametrize("name", PRESETS)
def test_description_round_trips_through_the_file_dict(name):
    g = preset(name)
    assert ParallelJawGripper.from_dict(json.loads(json.dumps(g.to_dict()))) == g


def test_a_description_file_with_a_relative_mjcf_is_read_beside_it(tmp_path):
    (tmp_path / "hand.xml").write_text(hand_mjcf(preset("robotiq-2f85")))
    path = _description(tmp_path / "my_gripper.json", name="mine",
                        mujoco={"mjcf": "hand.xml"})
    g = gripper_from_spec(str(path))
    assert g.name == "mine" and g.mujoco.path() == (tmp_path / "hand.xml").resolve()
    assert read_hand(g).joints[0].get("name") == "slide_left"


@pytest.mark.parametrize(("change", "words"), [
    ({"fingers": {"thickness": 0.01, "widht": 0.02, "length": 0.04}}, "did you mean 'width'"),
    ({"format": "meshgrasp-gripper/9"}, "format must be 'meshgrasp-gripper/1'"),
    ({"frame": {"tcp_offset": 0.1, "closing": "y"}}, "closes along 'x'"),
    ({"force_limit": -1.0}, "force_limit"),
    ({"links": [{"size": [0.01, 0.0, 0.01], "center": [0, 0, 0]}]}, "links[0].size"),
    ({"mujoco": {"mjcf": "hand.xml", "joints": ["a"]}}, "mujoco.joints must name two"),
])
def test_a_bad_description_is_refused_naming_the_key(tmp_path, change, words):
    path = _description(tmp_path / "bad.json", **change)
    with pytest.raises(ValueError, match="bad.json") as info:
        gripper_from_spec(str(path))
    assert words in str(info.value)


def test_a_mjcf_with_sections_the_scene_owns_is_refused(tmp_path):
    (tmp_path / "hand.xml").write_text(
        "<mujoco><worldbody><body name='h'/></worldbody><actuator/></mujoco>")
    g = gripper_from_spec(str(_description(tmp_path / "g.json",
                                           mujoco={"mjcf": "hand.xml"})))
    with pytest.raises(ValueError, match="holds only compiler, asset and worldbody.*actuator"):
        read_hand(g)


@pytest.mark.parametrize("name", PRESETS)
def test_bundled_mjcf_is_the_model_written_from_the_description(name):
    g = preset(name)
    assert g.mujoco.path().read_text() == hand_mjcf(g)


def test_graspgen_names_the_grippers_as_graspgen_does():
    assert [graspgen_name(preset(n)) for n in PRESETS] == [
        "franka_panda", "robotiq_2f_85", "robotiq_2f_140"]
    assert graspgen_name(ParallelJawGripper()) == "franka_panda"
    assert graspgen_name(ParallelJawGripper(max_width=0.05)) == "custom"


def test_grasps_made_for_one_hand_are_refused_for_another_unless_asked():
    panda, robotiq = ParallelJawGripper(), preset("robotiq-2f85")
    check_same_gripper(panda, preset("panda"), where="f.h5")  # same hand, other name
    check_same_gripper(None, robotiq, where="f.h5")  # the file records no gripper
    with pytest.raises(ValueError, match="f.h5 was made for panda, not for robotiq-2f85.*"
                                         "--other-gripper"):
        check_same_gripper(panda, robotiq, where="f.h5")
    check_same_gripper(panda, robotiq, where="f.h5", allow=True)


def _box_distance(points, extents, transforms):
    """Distance from each point (n, 3) to the nearest of its solid boxes (0 inside): boxes
    of ``extents`` (k, 3) placed by its row of ``transforms`` (n, k, 4, 4)."""
    local = np.einsum("nkj,nkji->nki", points[:, None] - transforms[..., :3, 3],
                      transforms[..., :3, :3])
    excess = np.maximum(np.abs(local) - extents / 2, 0.0)
    return np.linalg.norm(excess, axis=2).min(axis=1)


@pytest.mark.parametrize("name", PRESETS)
def test_open_hand_collision_in_fcl_agrees_with_the_drawn_marker_boxes(name):
    """fcl on the hand's body against the point-to-box distance of the boxes the rerun
    marker draws (viz.geometry.gripper_boxes), for a sphere at random poses."""
    from meshgrasp.viz.geometry import gripper_boxes

    g = preset(name)
    radius = 0.02
    sphere = load_object(trimesh.creation.icosphere(subdivisions=4, radius=radius))
    rng = np.random.default_rng(0)
    n = 300
    poses = np.tile(np.eye(4), (n, 1, 1))
    poses[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    # sphere centre in the hand frame: spread over the hand's bounding box
    lo, hi = g.mesh().bounds
    centres = rng.uniform(lo - radius, hi + radius, size=(n, 3))
    poses[:, :3, 3] = -np.einsum("nij,nj->ni", poses[:, :3, :3], centres)  # object-from-hand
    extents, transforms = gripper_boxes(g, np.full(n, g.max_width))
    dist = _box_distance(centres, extents, transforms)
    # the icosphere's faces sit up to 0.2 mm inside the sphere: skip the borderline poses
    clear = np.abs(dist - radius) > 5e-4
    collides = sphere.collision.in_collision(g.body(), poses)
    assert clear.sum() > 250 and 30 < collides.sum() < n - 30
    np.testing.assert_array_equal(collides[clear], (dist < radius)[clear])


@pytest.mark.parametrize("name", PRESETS)
def test_sampled_widths_lie_within_the_opening_and_contacts_on_the_pads(name):
    from meshgrasp.gripper.jaws import close_jaws
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps

    g = preset(name)
    obj = load_object(trimesh.creation.cylinder(radius=0.025, height=0.08, sections=24))
    grasps = sample_antipodal_grasps(obj, g, 20, rng=0)
    assert len(grasps) > 5
    assert np.all((grasps.widths >= g.min_width) & (grasps.widths <= g.max_width))
    # the contacts in the hand's own frame: on the pad faces, at the TCP's height
    inv = np.linalg.inv(grasps.poses)
    local = np.einsum("nij,nkj->nki", inv[:, :3, :3], grasps.contacts) + inv[:, None, :3, 3]
    np.testing.assert_allclose(np.abs(local[..., 0]),
                               np.repeat(grasps.widths[:, None] / 2, 2, axis=1), atol=1e-9)
    np.testing.assert_allclose(local[..., 2], g.tcp_offset, atol=1e-9)
    jaws = close_jaws(obj, g, grasps.poses)
    extents, transforms = g.boxes()
    tip = transforms[0, 2, 3] + extents[0, 2] / 2
    ok = jaws.contact
    assert ok.sum() > 5
    pts = jaws.patch_points[ok].reshape(-1, 3)
    pose = np.repeat(inv[ok], 8, axis=0)
    local = np.einsum("nij,nj->ni", pose[:, :3, :3], pts) + pose[:, :3, 3]
    assert np.all(np.abs(local[:, 1]) <= g.finger_width / 2 + 1e-9)
    assert np.all((local[:, 2] >= tip - g.finger_length - 1e-9) & (local[:, 2] <= tip + 1e-9))
    assert np.all(np.abs(local[:, 0]) <= g.max_width / 2 + 1e-9)


@pytest.mark.parametrize("name", ["robotiq-2f85", "robotiq-2f140"])
def test_moving_links_ride_with_their_pads_under_a_smaller_max_width(name):
    import dataclasses

    g = preset(name)
    narrow = dataclasses.replace(g, max_width=0.05)  # what --max-width does
    for hand in (g, narrow):
        extents, transforms = hand.boxes()
        pad_face = transforms[1, 0, 3] - extents[1, 0] / 2
        assert pad_face == pytest.approx(hand.max_width / 2)
        for i, link in enumerate(hand.links):
            x = transforms[4 + 2 * i, 0, 3]
            assert x == pytest.approx(pad_face + link.center[0] if link.moves
                                      else link.center[0])


def test_the_format_example_in_the_docs_is_a_valid_description():
    import pathlib
    import re

    doc = (pathlib.Path(__file__).resolve().parents[2] / "docs" / "grippers.md").read_text()
    example = re.search(r"```json\n(.*?)```", doc, re.S).group(1)
    g = gripper_from_spec(example)
    assert g.name == "my-gripper" and [link.moves for link in g.links] == [False, True]
    assert g.palm_gap == 0.02 and g.force_limit == 80.0 and g.mujoco.mjcf == "my_gripper.xml"
