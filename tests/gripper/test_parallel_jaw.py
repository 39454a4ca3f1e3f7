"""ParallelJawGripper: geometry at an opening, pose convention, validation, serialisation."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.gripper.parallel_jaw import PRESETS, ParallelJawGripper, gripper_from_spec


def _finger_faces(g: ParallelJawGripper, width: float | None = None) -> tuple[float, float]:
    """x of the inner faces of the -x and +x fingers."""
    extents, transforms = g.boxes(width)
    left = transforms[0, 0, 3] + extents[0, 0] / 2
    right = transforms[1, 0, 3] - extents[1, 0] / 2
    return left, right


def test_defaults_are_the_franka_hand_as_acronym_models_it():
    g = ParallelJawGripper()
    assert g.max_width == 0.08 and g.min_width == 0.0
    assert g.tcp_offset == pytest.approx(0.1034)  # franka_description's panda_hand_tcp
    extents, transforms = g.boxes()
    assert extents.shape == (3, 3) and transforms.shape == (3, 4, 4)
    np.testing.assert_allclose(extents[0], [0.0265, 0.021, 0.0462])
    np.testing.assert_allclose(transforms[:, :3, :3], np.broadcast_to(np.eye(3), (3, 3, 3)))
    lo, hi = g.mesh().bounds
    # ACRONYM's marker: fingertips at z = 0.1122, hand body up to z = 0.066
    assert hi[2] == pytest.approx(0.1122)
    assert g.parts()[2].bounds[1, 2] == pytest.approx(0.066)
    assert lo[2] == pytest.approx(-0.0259)


@settings(max_examples=25, deadline=None)
@given(st.floats(0.0, 0.08))
def test_inner_finger_faces_sit_at_plus_minus_half_the_width(width):
    left, right = _finger_faces(ParallelJawGripper(), width)
    assert left == pytest.approx(-width / 2, abs=1e-12)
    assert right == pytest.approx(width / 2, abs=1e-12)


def test_fully_open_when_width_is_none():
    g = ParallelJawGripper(max_width=0.06)
    assert _finger_faces(g) == pytest.approx((-0.03, 0.03))
    np.testing.assert_allclose(g.mesh().bounds, g.mesh(0.06).bounds)


@pytest.mark.parametrize("tcp", [0.0, 0.05, 0.1034])
def test_fingers_point_along_plus_z_with_tips_at_contact_depth_beyond_the_tcp(tcp):
    g = ParallelJawGripper(tcp_offset=tcp)
    lo, hi = (np.asarray(b) for b in g.parts()[0].bounds)
    assert hi[2] == pytest.approx(tcp + g.contact_depth)
    assert lo[2] == pytest.approx(tcp + g.contact_depth - g.finger_length)
    palm_lo, palm_hi = g.parts()[2].bounds
    assert palm_hi[2] == pytest.approx(lo[2])
    assert palm_lo[2] == pytest.approx(lo[2] - g.palm_depth)
    # the grasp centre (0, 0, tcp_offset) lies between the pads, outside every box
    mesh = g.mesh()
    assert not mesh.contains([[0.0, 0.0, tcp]])[0]


def test_tcp_poses_move_the_origin_along_the_approach_and_base_poses_invert_it():
    from scipy.spatial.transform import Rotation

    from meshgrasp.gripper.parallel_jaw import base_poses, tcp_poses

    rng = np.random.default_rng(0)
    poses = np.tile(np.eye(4), (5, 1, 1))
    poses[:, :3, :3] = Rotation.random(5, random_state=rng).as_matrix()
    poses[:, :3, 3] = rng.normal(size=(5, 3))
    shift = np.eye(4)
    shift[2, 3] = 0.1034
    np.testing.assert_allclose(tcp_poses(poses, 0.1034), poses @ shift, atol=1e-15)
    np.testing.assert_allclose(tcp_poses(poses[0], 0.1034), poses[0] @ shift, atol=1e-15)
    offsets = rng.uniform(0, 0.2, 5)
    np.testing.assert_allclose(base_poses(tcp_poses(poses, offsets), offsets), poses,
                               atol=1e-15)
    with pytest.raises(ValueError, match="tcp_offset"):
        tcp_poses(poses, np.zeros(4))
    with pytest.raises(ValueError, match="poses"):
        tcp_poses(np.eye(3), 0.1)


def test_mesh_volume_is_the_sum_of_the_boxes():
    g = ParallelJawGripper()
    extents, _ = g.boxes(0.03)
    mesh = g.mesh(0.03)
    assert isinstance(mesh, trimesh.Trimesh)
    assert mesh.volume == pytest.approx(np.prod(extents, axis=1).sum())


@pytest.mark.parametrize("kwargs, name", [
    ({"max_width": 0.02, "min_width": 0.03}, "max_width"),
    ({"max_width": 0.05, "min_width": 0.05}, "max_width"),
    ({"min_width": -0.01}, "min_width"),
    ({"finger_length": 0.0}, "finger_length"),
    ({"finger_width": -1.0}, "finger_width"),
    ({"finger_thickness": float("nan")}, "finger_thickness"),
    ({"palm_depth": "big"}, "palm_depth"),
    ({"contact_depth": 0.05}, "contact_depth"),
    ({"tcp_offset": -0.01}, "tcp_offset"),
])
def test_bad_parameters_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ParallelJawGripper(**kwargs)


@pytest.mark.parametrize("width", [-0.001, 0.0801, float("inf")])
def test_width_outside_the_range_raises(width):
    with pytest.raises(ValueError, match="width"):
        ParallelJawGripper().mesh(width)


def test_to_dict_round_trips_through_json():
    g = ParallelJawGripper(max_width=0.1, finger_length=0.05, palm_length=0.15)
    d = json.loads(json.dumps(g.to_dict()))
    assert d["type"] == "parallel_jaw"
    assert ParallelJawGripper.from_dict(d) == g


def test_from_dict_rejects_unknown_keys_and_types():
    with pytest.raises(ValueError, match="unknown"):
        ParallelJawGripper.from_dict({"max_width": 0.08, "colour": "red"})
    with pytest.raises(ValueError, match="type"):
        ParallelJawGripper.from_dict({"type": "suction"})


def _mesh_gripper() -> ParallelJawGripper:
    # base frame, TCP at z = 0.1: pad face at x = 0, tip at z = 0.12
    finger = trimesh.creation.box(extents=[0.008, 0.02, 0.04])
    finger.apply_translation([0.004, 0.0, 0.1])
    palm = trimesh.creation.box(extents=[0.12, 0.05, 0.03])
    palm.apply_translation([0.0, 0.0, 0.065])
    return ParallelJawGripper.from_mesh(finger, palm, max_width=0.07, tcp_offset=0.1)


def test_from_mesh_mirrors_the_finger_and_opens_it():
    g = _mesh_gripper()
    left, right, palm = g.parts(0.05)
    assert left.bounds[1, 0] == pytest.approx(-0.025)
    assert right.bounds[0, 0] == pytest.approx(0.025)
    assert left.volume == pytest.approx(right.volume) and left.volume > 0  # winding kept
    assert palm.bounds[1, 2] == pytest.approx(0.08)
    assert _finger_faces(g, 0.05) == pytest.approx((-0.025, 0.025))
    assert g.contact_depth == pytest.approx(0.02) and g.tcp_offset == 0.1


def test_from_mesh_round_trips_and_validates():
    g = _mesh_gripper()
    again = ParallelJawGripper.from_dict(json.loads(json.dumps(g.to_dict())))
    assert again == g
    np.testing.assert_allclose(again.mesh(0.03).bounds, g.mesh(0.03).bounds)
    bad = trimesh.creation.box(extents=[0.01, 0.01, 0.01])  # straddles x = 0
    with pytest.raises(ValueError, match="finger"):
        ParallelJawGripper.from_mesh(bad, max_width=0.05, tcp_offset=0.0)
    finger = trimesh.creation.box(extents=[0.01, 0.01, 0.01])
    finger.apply_translation([0.005, 0.0, 0.0])
    nan_palm = trimesh.Trimesh([[0, 0, 0], [np.nan, 0, 0], [0, 1, 0]], [[0, 1, 2]],
                               process=False)
    with pytest.raises(ValueError, match="palm"):
        ParallelJawGripper.from_mesh(finger, nan_palm, max_width=0.05, tcp_offset=0.0)


def test_body_has_one_piece_per_box_and_collides_like_its_mesh():
    from meshgrasp.mesh.collision import ObjectCollision

    g = ParallelJawGripper()
    assert len(g.body()) == 3
    assert len(_mesh_gripper().body()) == 3
    block = trimesh.creation.box(extents=[0.03, 0.03, 0.03])
    coll = ObjectCollision(block, [block])
    far = np.eye(4)
    far[2, 3] = -1.0
    centred = np.eye(4)  # the block sits between the open fingers, clear of the palm
    centred[2, 3] = -g.tcp_offset  # (base frame: the grasp centre at the block's)
    deep = centred.copy()
    deep[2, 3] += 0.03  # the gripper advanced: the block reaches the palm
    inside = np.eye(4)
    inside[:3, 3] = [0.0, 0.0, 0.0]
    hits = coll.in_collision(g.body(), np.stack([far, centred, deep]))
    assert hits.tolist() == [False, False, True]
    # a finger entirely inside a large object is a collision
    big = trimesh.creation.box(extents=[0.5, 0.5, 0.5])
    assert coll_in(big, g, inside)


def coll_in(mesh: trimesh.Trimesh, g: ParallelJawGripper, pose: np.ndarray) -> bool:
    from meshgrasp.mesh.collision import ObjectCollision

    return bool(ObjectCollision(mesh, [mesh]).in_collision(g.body(), pose[None])[0])


def test_gripper_from_spec_accepts_presets_json_and_files(tmp_path):
    assert gripper_from_spec(None) == ParallelJawGripper()
    panda = gripper_from_spec("panda")  # the default hand, with its name and MuJoCo model
    assert panda.boxes()[0].tolist() == ParallelJawGripper().boxes()[0].tolist()
    assert panda.name == "panda" and set(PRESETS) == {"panda", "robotiq-2f85", "robotiq-2f140"}
    assert gripper_from_spec("robotiq-2f85").max_width == 0.085
    assert gripper_from_spec('{"max_width": 0.05}').max_width == 0.05
    path = tmp_path / "g.json"
    path.write_text(json.dumps(ParallelJawGripper(max_width=0.07).to_dict()))
    assert gripper_from_spec(str(path)).max_width == 0.07
    with pytest.raises(ValueError, match="gripper"):
        gripper_from_spec("no-such-hand")
    with pytest.raises(ValueError, match="JSON"):
        gripper_from_spec("{not json")
