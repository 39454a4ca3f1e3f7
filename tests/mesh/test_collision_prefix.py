"""ObjectCollision.collision_prefix (the sampler's ordered check) and the bodies' vertices:
the same answers as in_collision and trimesh, pose for pose."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh import collision
from meshgrasp.mesh.collision import ObjectCollision, body_from_boxes
from meshgrasp.mesh.objects import load_object

GRIPPER = ParallelJawGripper()


@pytest.mark.parametrize("name", ["mug", "torus", "l_bracket"])
def test_collision_prefix_is_in_collision_up_to_the_needed_free_pose(bundled_objects, name,
                                                                     random_poses):
    obj = bundled_objects[name]
    body = GRIPPER.body()
    poses = random_poses(120, 3, 0.12)
    truth = obj.collision.in_collision(body, poses)
    free_at = np.flatnonzero(~truth)
    assert 3 < len(free_at) < len(poses)  # some of each, or the test proves nothing
    for need in (1, 3, len(free_at)):
        hit = obj.collision.collision_prefix(body, poses, need)
        assert len(hit) == free_at[need - 1] + 1  # stops at the need-th free pose
        assert hit.tobytes() == truth[:len(hit)].tobytes()
    # more than the poses hold: every pose, as in_collision
    assert obj.collision.collision_prefix(body, poses, len(poses)).tolist() == truth.tolist()
    assert len(obj.collision.collision_prefix(body, poses, 0)) == 0


def test_collision_prefix_goes_on_past_poses_the_solid_test_puts_inside():
    # a small cube fcl finds free inside the big box: the solid test makes it collide,
    # so the prefix has to go on to the free pose after it
    box = ObjectCollision(trimesh.creation.box(extents=(0.1, 0.1, 0.1)))
    cube = body_from_boxes([[0.01, 0.01, 0.01]], np.eye(4)[None])
    poses = np.tile(np.eye(4), (5, 1, 1))
    poses[[1, 3, 4], 0, 3] = 0.5  # free; 0 and 2 inside the box
    assert box.in_collision(cube, poses).tolist() == [True, False, True, False, False]
    assert box.collision_prefix(cube, poses, 1).tolist() == [True, False]
    assert box.collision_prefix(cube, poses, 2).tolist() == [True, False, True, False]


def test_collision_prefix_on_an_open_mesh_tests_the_parts(random_poses):
    mesh = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    mesh.update_faces(np.arange(len(mesh.faces)) != 0)  # a hole: not watertight
    obj = load_object(mesh)
    assert obj.collision.solid == "parts"
    body = GRIPPER.body()
    poses = random_poses(80, 4, 0.15)
    truth = obj.collision.in_collision(body, poses)
    hit = obj.collision.collision_prefix(body, poses, 2)
    assert len(hit) == np.flatnonzero(~truth)[1] + 1
    assert hit.tolist() == truth[:len(hit)].tolist()


@pytest.mark.parametrize("free", [-1, 1.5, True, "2"])
def test_collision_prefix_refuses_a_bad_free_count(bundled_objects, free):
    with pytest.raises(ValueError, match="free must be an int >= 0"):
        bundled_objects["box"].collision.collision_prefix(GRIPPER.body(), np.eye(4), free)


def _trimesh_vertices(mesh):
    groups = trimesh.graph.connected_components(mesh.face_adjacency,
                                                nodes=np.arange(len(mesh.faces)), min_len=1)
    return np.asarray(mesh.vertices[[mesh.faces[g[0], 0] for g in groups]], dtype=float)


def _bodies(count, seed):
    rng = np.random.default_rng(seed)
    parts = [trimesh.creation.icosphere(subdivisions=1, radius=0.01) for _ in range(count)]
    for part in parts:
        part.apply_translation(rng.uniform(-0.1, 0.1, 3))
    mesh = trimesh.util.concatenate(parts)
    order = rng.permutation(len(mesh.faces))  # bodies interleaved in the face order
    return trimesh.Trimesh(mesh.vertices, mesh.faces[order], process=False)


@pytest.mark.parametrize("count", [1, 2, 5])
def test_one_vertex_per_body_is_trimesh_face_components_first_vertex(count):
    mesh = _bodies(count, count)
    labels = collision._closed_face_labels(mesh)
    assert labels is not None and labels.max() + 1 == count
    np.testing.assert_array_equal(labels, trimesh.graph.connected_component_labels(
        mesh.face_adjacency, node_count=len(mesh.faces)))
    np.testing.assert_array_equal(collision._one_vertex_per_body(mesh),
                                  _trimesh_vertices(mesh))


def test_one_vertex_per_body_of_an_open_mesh_takes_trimesh_adjacency():
    mesh = _bodies(3, 7)
    mesh.update_faces(np.arange(len(mesh.faces)) != 5)  # one edge now has one face
    assert collision._closed_face_labels(mesh) is None
    np.testing.assert_array_equal(collision._one_vertex_per_body(mesh),
                                  _trimesh_vertices(mesh))
