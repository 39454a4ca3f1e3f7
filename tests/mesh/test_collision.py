"""ObjectCollision: surface, inside and enclosing bodies, batching, an independent check."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from meshgrasp.mesh.collision import GripperBody, ObjectCollision, body_from_boxes, body_from_mesh
from meshgrasp.mesh.objects import load_object

# A parallel-jaw-like body: a palm and two fingers (metres), body frame.
EXTENTS = np.array([[0.02, 0.1, 0.02], [0.01, 0.02, 0.05], [0.01, 0.02, 0.05]])
OFFSETS = np.array([[0.0, 0.0, -0.06], [0.0, 0.045, -0.025], [0.0, -0.045, -0.025]])


def _translations(offsets):
    tfs = np.tile(np.eye(4), (len(offsets), 1, 1))
    tfs[:, :3, 3] = offsets
    return tfs


def _pose(translation=(0.0, 0.0, 0.0), rotation=None):
    pose = np.eye(4)
    if rotation is not None:
        pose[:3, :3] = rotation
    pose[:3, 3] = translation
    return pose


def _gripper_mesh(extents, offsets):
    return trimesh.util.concatenate(
        [trimesh.creation.box(e, transform=t) for e, t in zip(extents, _translations(offsets),
                                                              strict=True)])


@pytest.fixture(scope="module")
def cube():
    return load_object(trimesh.creation.box((0.1, 0.1, 0.1)))


@pytest.fixture(scope="module")
def torus():
    return load_object(trimesh.creation.torus(0.05, 0.02, major_sections=48,
                                              minor_sections=24))


@pytest.fixture(scope="module")
def coarse_torus():
    """The torus with a quarter of the faces (576): each moved copy builds its own BVH."""
    return load_object(trimesh.creation.torus(0.05, 0.02, major_sections=24,
                                              minor_sections=12))


@pytest.fixture(scope="module")
def gripper():
    return body_from_boxes(EXTENTS, _translations(OFFSETS))


def _box_body(side):
    return body_from_boxes([[side, side, side]], np.eye(4)[None])


# --- known answers ----------------------------------------------------------------------

def test_box_fully_inside_the_object_collides(cube):
    assert cube.collision.in_collision(_box_body(0.02), _pose()).tolist() == [True]


def test_body_enclosing_the_object_collides(cube):
    assert cube.collision.in_collision(_box_body(0.5), _pose((0.01, 0.0, 0.0)))[0]


def test_far_body_is_free(cube, gripper):
    assert not cube.collision.in_collision(gripper, _pose((0.0, 0.0, 1.0)))[0]


def test_touching_or_penetrating_finger_collides_and_a_gap_does_not(cube):
    finger = body_from_boxes([[0.01, 0.02, 0.05]], np.eye(4)[None])
    # finger spans x in [c - 0.005, c + 0.005]; the cube's face is at x = 0.05
    penetrating = _pose((0.0549, 0.0, 0.0))
    touching = _pose((0.055, 0.0, 0.0))
    gap = _pose((0.0552, 0.0, 0.0))
    result = cube.collision.in_collision(finger, np.stack([penetrating, touching, gap]))
    assert result[0] and not result[2]
    assert result[1]  # exact contact counts (fcl treats touching shapes as colliding)


def test_single_pose_gives_one_result_and_no_pose_gives_none(cube, gripper):
    assert cube.collision.in_collision(gripper, np.eye(4)).shape == (1,)
    assert cube.collision.in_collision(gripper, np.zeros((0, 4, 4))).shape == (0,)


def test_torus_hole_is_free_exactly_but_not_with_the_hull(torus):
    """A small body in the hole: the exact ("contains") check frees it, the convex hull
    as the only part ("parts", the conservative fallback) flags it."""
    body = _box_body(0.01)
    assert torus.collision.solid == "contains"
    assert not torus.collision.in_collision(body, _pose())[0]
    hull_only = ObjectCollision(torus.mesh, torus.parts, solid="parts")
    assert hull_only.in_collision(body, _pose())[0]
    # inside the tube: both flag it
    in_tube = _pose((0.05, 0.0, 0.0))
    assert torus.collision.in_collision(_box_body(0.005), in_tube)[0]
    assert hull_only.in_collision(_box_body(0.005), in_tube)[0]


def test_open_mesh_uses_its_hull_as_solid():
    box = trimesh.creation.box((0.1, 0.1, 0.1))
    keep = box.face_normals[:, 2] < 0.5
    obj = load_object(trimesh.Trimesh(box.vertices, box.faces[keep], process=False))
    assert obj.collision.solid == "parts"
    assert obj.collision.in_collision(_box_body(0.02), _pose())[0]
    assert not obj.collision.in_collision(_box_body(0.02), _pose((0.0, 0.0, 0.2)))[0]


def test_decomposed_parts_are_tight_in_a_concavity():
    a = trimesh.creation.box((0.1, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.1, 0.02))
    b.apply_translation((0.04, 0.04, 0.0))
    # the L's two bars are its convex parts (CoACD's on this L: tests/mesh/test_decompose.py)
    obj = dataclasses.replace(load_object(trimesh.util.concatenate([a, b])),
                              decomposition=(a, b))
    assert len(obj.parts) == 2
    notch = _pose((0.0, 0.035, 0.0))  # inside the L's hull, outside the L
    body = _box_body(0.005)
    assert not ObjectCollision(obj.mesh, obj.parts, solid="parts").in_collision(body, notch)[0]
    assert ObjectCollision(obj.mesh, (obj.mesh.convex_hull,),
                           solid="parts").in_collision(body, notch)[0]
    assert ObjectCollision(obj.mesh, obj.parts, solid="parts").in_collision(
        body, _pose((0.0, 0.0, 0.0)))[0]


def test_body_from_mesh_agrees_with_boxes(torus, gripper, random_poses):
    from_mesh = body_from_mesh(_gripper_mesh(EXTENTS, OFFSETS))
    assert isinstance(from_mesh, GripperBody) and len(from_mesh) == 3
    assert {p.kind for p in from_mesh.pieces} == {"convex"}
    poses = random_poses(300, seed=4, spread=0.1)
    np.testing.assert_array_equal(torus.collision.in_collision(from_mesh, poses),
                                  torus.collision.in_collision(gripper, poses))


def test_non_convex_body_mesh_enclosing_the_object_collides(cube):
    # a thick L-shaped body, one component, not convex: kept as a BVH piece
    a = trimesh.creation.box((1.0, 0.3, 0.3))
    b = trimesh.creation.box((0.3, 1.0, 0.3))
    b.apply_translation((0.35, 0.35, 0.0))
    body = body_from_mesh(load_object(trimesh.util.concatenate([a, b])).mesh)
    assert [p.kind for p in body.pieces] == ["mesh"]
    assert cube.collision.in_collision(body, _pose())[0]  # cube inside the L's bar
    assert not cube.collision.in_collision(body, _pose((0.0, 0.35, 0.0)))[0]  # in the notch


# --- batching and an independent check --------------------------------------------------

def test_batched_equals_single_pose_checks(torus, gripper, random_poses):
    poses = random_poses(150, seed=2, spread=0.1)
    batched = torus.collision.in_collision(gripper, poses)
    single = np.array([torus.collision.in_collision(gripper, p)[0] for p in poses])
    np.testing.assert_array_equal(batched, single)
    assert 0.1 < batched.mean() < 0.9  # the poses exercise both answers


def test_agrees_with_trimesh_collision_manager_off_a_thin_band(torus, gripper, random_poses):
    """Ground truth: trimesh's CollisionManager (mesh-mesh fcl) on a gripper shrunk and
    grown by TOL, plus ray-parity containment for bodies inside or around the object."""
    tol = 1e-4
    poses = random_poses(200, seed=3, spread=0.1)  # 70 sure hits, 128 sure misses
    mine = torus.collision.in_collision(gripper, poses)
    manager = trimesh.collision.CollisionManager()
    manager.add_object("object", torus.mesh)
    shrunk = _gripper_mesh(EXTENTS - 2 * tol, OFFSETS)
    grown = _gripper_mesh(EXTENTS + 2 * tol, OFFSETS)
    sure_hit = np.array([manager.in_collision_single(shrunk, transform=p) for p in poses])
    maybe_hit = np.array([manager.in_collision_single(grown, transform=p) for p in poses])
    centres = np.einsum("nij,mj->nmi", poses[:, :3, :3], OFFSETS) + poses[:, None, :3, 3]
    inside = torus.mesh.contains(centres.reshape(-1, 3)).reshape(len(poses), -1).any(axis=1)
    sure_hit |= inside
    maybe_hit |= inside
    band = sure_hit != maybe_hit
    assert band.mean() < 0.05
    np.testing.assert_array_equal(mine[~band], sure_hit[~band])
    assert sure_hit.sum() > 50 and (~maybe_hit).sum() > 50


@settings(max_examples=8, deadline=None)
@given(angles=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
       shift=st.tuples(*[st.floats(-0.5, 0.5)] * 3))
def test_moving_the_object_and_the_poses_together_changes_nothing(coarse_torus, gripper,
                                                                   random_poses, angles,
                                                                   shift):
    moved_frame = _pose(shift, Rotation.from_euler("xyz", angles).as_matrix())
    moved = coarse_torus.mesh.copy()
    moved.apply_transform(moved_frame)
    poses = random_poses(60, seed=5, spread=0.1)
    expected = coarse_torus.collision.in_collision(gripper, poses)
    got = ObjectCollision(moved, ()).in_collision(gripper, moved_frame @ poses)
    # rounding can flip a pose that grazes the surface; allow one
    assert np.sum(expected != got) <= 1


# --- validation -------------------------------------------------------------------------

def test_bad_arguments_raise(cube, gripper):
    with pytest.raises(ValueError, match="poses"):
        cube.collision.in_collision(gripper, np.zeros((3, 3, 3)))
    with pytest.raises(ValueError, match="finite"):
        cube.collision.in_collision(gripper, np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="GripperBody"):
        cube.collision.in_collision("gripper", np.eye(4))
    with pytest.raises(ValueError, match="extents"):
        body_from_boxes([[0.0, 1.0, 1.0]], np.eye(4)[None])
    with pytest.raises(ValueError, match="transforms"):
        body_from_boxes([[1.0, 1.0, 1.0]], np.eye(4)[None].repeat(2, axis=0))
    with pytest.raises(ValueError, match="solid"):
        ObjectCollision(cube.mesh, cube.parts, solid="maybe")
    with pytest.raises(ValueError, match="mesh"):
        body_from_mesh(np.eye(3))


def test_objects_and_bodies_survive_pickling(torus, gripper, random_poses):
    """Worker processes receive objects by pickle; fcl geometry is rebuilt there."""
    import pickle

    obj2 = pickle.loads(pickle.dumps(torus))
    body2 = pickle.loads(pickle.dumps(gripper))
    mesh_body = pickle.loads(pickle.dumps(body_from_mesh(_gripper_mesh(EXTENTS, OFFSETS))))
    poses = random_poses(100, seed=6, spread=0.1)
    expected = torus.collision.in_collision(gripper, poses)
    np.testing.assert_array_equal(obj2.collision.in_collision(body2, poses), expected)
    np.testing.assert_array_equal(obj2.collision.in_collision(mesh_body, poses), expected)


def test_non_rigid_poses_raise(cube, gripper):
    scaled = np.diag([2.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="rigid"):
        cube.collision.in_collision(gripper, scaled)
    mirrored = np.diag([-1.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="rigid"):
        cube.collision.in_collision(gripper, mirrored)


def test_enclosing_one_of_several_bodies_collides():
    a = trimesh.creation.box((0.02, 0.02, 0.02))
    b = trimesh.creation.box((0.02, 0.02, 0.02))
    b.apply_translation((0.2, 0.0, 0.0))
    obj = load_object(trimesh.util.concatenate([a, b]))
    assert obj.mesh.body_count == 2 and obj.collision.solid == "contains"
    cage = _box_body(0.05)
    result = obj.collision.in_collision(cage, np.stack([_pose((0.2, 0.0, 0.0)),
                                                        _pose((0.1, 0.0, 0.0))]))
    assert result.tolist() == [True, False]


def test_flat_body_piece_is_kept_as_a_surface(cube):
    plate = trimesh.Trimesh([[0, 0, 0], [0.3, 0, 0], [0, 0.3, 0], [0.3, 0.3, 0]],
                            [[0, 1, 2], [1, 3, 2]], process=False)
    body = body_from_mesh(plate, convex=True)
    assert [p.kind for p in body.pieces] == ["mesh"]
    hits = cube.collision.in_collision(body, np.stack([_pose((-0.1, -0.1, 0.0)),
                                                       _pose((-0.1, -0.1, 0.2))]))
    assert hits.tolist() == [True, False]
