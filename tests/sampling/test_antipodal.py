"""Samplers on primitives with known answers: contacts, antipodal grasps, contact sets."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.grasps import ContactSets, Grasps
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh import surface as _surface
from meshgrasp.mesh.objects import load_object
from meshgrasp.sampling import antipodal as sampling
from meshgrasp.sampling import contact_sets
from meshgrasp.sampling.antipodal import (
    SamplingStats,
    default_torsion,
    sample_antipodal_grasps,
    sample_contacts,
)
from meshgrasp.sampling.contact_sets import sample_contact_sets
from meshgrasp.statics import theorems
from meshgrasp.statics.closure import is_force_closure
from meshgrasp.statics.quality import epsilon_quality
from meshgrasp.statics.wrench import wrench_matrix
from meshgrasp.tolerances import SURFACE_TOL

BOX_EXTENTS = np.array([0.06, 0.04, 0.1])
SPHERE_RADIUS = 0.03
GRIPPER = ParallelJawGripper()


@pytest.fixture(scope="module")
def box():
    return load_object(trimesh.creation.box(extents=BOX_EXTENTS))


@pytest.fixture(scope="module")
def sphere():
    return load_object(trimesh.creation.icosphere(subdivisions=3, radius=SPHERE_RADIUS))


@pytest.fixture(scope="module")
def cylinder():
    return load_object(trimesh.creation.cylinder(radius=0.025, height=0.1, sections=32))


@pytest.fixture(scope="module")
def objects(box, sphere, cylinder):
    return {"box": box, "sphere": sphere, "cylinder": cylinder}


@pytest.fixture(scope="module")
def sampled(objects):
    """40 grasps (and stats) per primitive, seed 7."""
    return {name: sample_antipodal_grasps(obj, GRIPPER, 40, rng=7, return_stats=True)
            for name, obj in objects.items()}


def _surface_distance(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    _, distance, _ = trimesh.proximity.closest_point(mesh, points)
    return distance


def _assert_on_surface_pointing_in(obj, points, normals):
    size = obj.characteristic_length
    assert np.all(_surface_distance(obj.mesh, points) < SURFACE_TOL * size)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    step = 1e-3 * size
    assert obj.mesh.contains(points + step * normals).all()  # a step along n goes in
    assert not obj.mesh.contains(points - step * normals).any()  # a step back goes out


# ---------------------------------------------------------------------- contacts
@pytest.mark.parametrize("name", ["box", "sphere", "cylinder"])
def test_sampled_contacts_lie_on_the_surface_with_inward_normals(objects, name):
    obj = objects[name]
    points, normals = sample_contacts(obj, 300, rng=1)
    assert points.shape == normals.shape == (300, 3)
    _assert_on_surface_pointing_in(obj, points, normals)


def test_contacts_are_area_weighted(box):
    points, normals = sample_contacts(box, 6000, rng=2)
    # fraction of points on the faces normal to each axis ~ that pair's share of the area
    axis = np.argmax(np.abs(normals), axis=1)
    e = BOX_EXTENTS
    areas = np.array([e[1] * e[2], e[0] * e[2], e[0] * e[1]])
    expected = areas / areas.sum()
    observed = np.bincount(axis, minlength=3) / len(axis)
    np.testing.assert_allclose(observed, expected, atol=0.025)


def test_contacts_are_seeded(box):
    a = sample_contacts(box, 50, rng=5)
    b = sample_contacts(box, 50, rng=np.random.default_rng(5))
    c = sample_contacts(box, 50, rng=6)
    np.testing.assert_array_equal(a[0], b[0])
    assert not np.array_equal(a[0], c[0])


# ---------------------------------------------------------------------- antipodal
def test_sphere_grasps_pass_through_the_centre(sphere):
    mu = 0.05
    # long fingers: a chord through the centre puts the palm 4 cm behind it, clear of the
    # 3 cm sphere (the default palm, 3.7 cm behind, would hit it)
    gripper = ParallelJawGripper(finger_length=0.07, contact_depth=0.03)
    g = sample_antipodal_grasps(sphere, gripper, 30, friction=mu, rng=3)
    assert len(g) == 30
    p0, p1 = g.contacts[:, 0], g.contacts[:, 1]
    axis = (p1 - p0) / np.linalg.norm(p1 - p0, axis=1, keepdims=True)
    centre = sphere.center_of_mass
    offset = np.linalg.norm(np.cross(centre - p0, axis), axis=1)
    # On a true sphere a chord inside the cone of half-angle atan(mu) misses the centre by
    # at most R sin(atan mu). On the icosphere the face normal's own line misses it by
    # |(p0 - c) x n0| (up to ~0.1 R at a face corner), which adds to that bound.
    facet = np.linalg.norm(np.cross(p0 - centre, g.normals[:, 0]), axis=1)
    radius = np.linalg.norm(p0 - centre, axis=1)
    assert np.all(offset <= facet + radius * math.sin(math.atan(mu)) + 1e-12)
    assert np.median(offset) < 0.1 * SPHERE_RADIUS
    np.testing.assert_allclose(g.widths, 2 * SPHERE_RADIUS, rtol=0.03)


def test_box_grasps_sit_on_opposite_faces(sampled):
    g, _ = sampled["box"]
    n0, n1 = g.normals[:, 0], g.normals[:, 1]
    np.testing.assert_allclose(n0, -n1, atol=1e-12)
    axis = np.argmax(np.abs(n0), axis=1)
    half = BOX_EXTENTS / 2
    rows = np.arange(len(g))
    np.testing.assert_allclose(np.abs(g.contacts[rows, 0, axis]), half[axis], atol=1e-9)
    np.testing.assert_allclose(np.abs(g.contacts[rows, 1, axis]), half[axis], atol=1e-9)
    # the 10 cm faces are farther apart than the 8 cm opening
    assert set(np.unique(axis)) <= {0, 1}
    gap = np.abs(g.contacts[rows, 1, axis] - g.contacts[rows, 0, axis])
    np.testing.assert_allclose(gap, BOX_EXTENTS[axis], atol=1e-9)
    # the chord between the faces is tilted by at most the cone half-angle atan(0.5)
    assert np.all(g.widths >= gap - 1e-12)
    assert np.all(g.widths <= gap * math.sqrt(1 + 0.5**2) + 1e-12)


@pytest.mark.parametrize("name", ["box", "sphere", "cylinder"])
def test_grasp_contacts_are_on_the_surface_with_inward_normals(objects, sampled, name):
    g, _ = sampled[name]
    assert len(g) == 40
    _assert_on_surface_pointing_in(objects[name], g.contacts.reshape(-1, 3),
                                   g.normals.reshape(-1, 3))


@pytest.mark.parametrize("name", ["box", "sphere", "cylinder"])
def test_widths_fit_the_gripper_and_poses_follow_the_convention(sampled, name):
    g, _ = sampled[name]
    assert np.all((g.widths >= GRIPPER.min_width) & (g.widths <= GRIPPER.max_width))
    np.testing.assert_allclose(g.widths, np.linalg.norm(g.contacts[:, 1] - g.contacts[:, 0],
                                                        axis=1), atol=1e-12)
    rot = g.poses[:, :3, :3]
    np.testing.assert_allclose(rot @ np.swapaxes(rot, 1, 2),
                               np.broadcast_to(np.eye(3), rot.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-12)
    # contact 0 at (-w/2, 0, tcp_offset) and contact 1 at (+w/2, 0, tcp_offset) of the
    # gripper's base frame
    np.testing.assert_array_equal(g.tcp_offsets, GRIPPER.tcp_offset)
    for sign, k in ((-1.0, 0), (1.0, 1)):
        local = np.zeros((len(g), 4))
        local[:, 0] = sign * g.widths / 2
        local[:, 2] = GRIPPER.tcp_offset
        local[:, 3] = 1.0
        world = np.einsum("nij,nj->ni", g.poses, local)[:, :3]
        np.testing.assert_allclose(world, g.contacts[:, k], atol=1e-12)


@pytest.mark.parametrize("name", ["box", "sphere", "cylinder"])
def test_no_returned_pose_collides_by_an_independent_fcl_query(objects, sampled, name):
    obj = objects[name]
    g, _ = sampled[name]
    manager = trimesh.collision.CollisionManager()
    manager.add_object("object", obj.mesh)
    open_mesh = GRIPPER.mesh()
    hits = [manager.in_collision_single(open_mesh, transform=pose) for pose in g.poses]
    assert not any(hits)
    # nor is any part of the gripper inside the object (a surface test alone misses that)
    corners = np.concatenate([trimesh.transform_points(open_mesh.vertices, pose)
                              for pose in g.poses])
    assert not obj.mesh.contains(corners).any()


def test_rejected_poses_really_collide(box):
    # sampling without the collision filter would return poses with the palm in the box
    g, stats = sample_antipodal_grasps(box, GRIPPER, 20, rng=7, return_stats=True)
    assert stats.collision_free < stats.candidates
    manager = trimesh.collision.CollisionManager()
    manager.add_object("object", box.mesh)
    deeper = g.poses.copy()
    deeper[:, :3, 3] += 0.05 * g.poses[:, :3, 2]  # push every gripper 5 cm along approach
    assert all(manager.in_collision_single(GRIPPER.mesh(), transform=p) for p in deeper)


def test_same_seed_same_grasps(cylinder):
    a = sample_antipodal_grasps(cylinder, GRIPPER, 25, rng=11)
    b = sample_antipodal_grasps(cylinder, GRIPPER, 25, rng=np.random.default_rng(11))
    c = sample_antipodal_grasps(cylinder, GRIPPER, 25, rng=12)
    assert isinstance(a, Grasps)
    assert a == b
    assert not np.array_equal(a.contacts, c.contacts)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "sphere", "cylinder"])
def test_scores_equal_the_statics_on_their_own_wrench_matrices(objects, sampled, name):
    obj = objects[name]
    g, _ = sampled[name]
    w = wrench_matrix(g.contacts, g.normals, friction=0.5, num_edges=8,
                      torsion=default_torsion(GRIPPER, 0.5), center=obj.center_of_mass,
                      characteristic_length=obj.characteristic_length)
    np.testing.assert_array_equal(g.force_closure, is_force_closure(w))
    # two soft fingers are scored from their facets (pair_epsilon), not qhull: equal to
    # rounding, not bit for bit
    np.testing.assert_allclose(g.epsilon, epsilon_quality(w), rtol=1e-9, atol=0.0)
    assert g.force_closure.any()


def test_explicit_torsion_and_edges_are_used(box):
    g = sample_antipodal_grasps(box, GRIPPER, 10, torsion=0.004, num_edges=4, friction=0.3,
                                rng=1)
    w = wrench_matrix(g.contacts, g.normals, friction=0.3, num_edges=4, torsion=0.004,
                      center=box.center_of_mass,
                      characteristic_length=box.characteristic_length)
    assert w.shape == (10, 6, 16)
    np.testing.assert_allclose(g.epsilon, epsilon_quality(w), rtol=1e-9, atol=0.0)


def test_zero_torsion_makes_point_contacts_that_no_pair_holds_in_closure(box):
    # Two point contacts with friction cannot resist a turn about the line through them
    # (chapter 3): a valid request (evaluate_poses and contact sets take 0 too), no closure.
    g = sample_antipodal_grasps(box, GRIPPER, 10, torsion=0.0, rng=1)
    assert len(g) == 10 and not g.force_closure.any()
    np.testing.assert_array_equal(g.epsilon, 0.0)
    w = wrench_matrix(g.contacts, g.normals, friction=0.5, num_edges=8, torsion=0.0,
                      center=box.center_of_mass,
                      characteristic_length=box.characteristic_length)
    assert not is_force_closure(w).any()


def test_default_torsion_follows_the_uniform_patch_formula():
    # (2/3) mu a with a = finger_width / 4
    assert default_torsion(GRIPPER, 0.5) == pytest.approx(2 / 3 * 0.5 * 0.021 / 4)


def test_stats_count_every_stage(sampled):
    g, stats = sampled["cylinder"]
    assert isinstance(stats, SamplingStats)
    assert stats.returned == len(g)
    assert stats.rays_cast == stats.surface_samples * 4
    assert stats.candidates == stats.antipodal_pairs * 8
    assert stats.candidates >= stats.collision_free >= stats.returned >= stats.force_closure
    assert stats.force_closure == int(g.force_closure.sum())
    assert 0 < stats.scored_pairs <= min(stats.returned, stats.antipodal_pairs)
    assert stats.ray_engine in ("ray_pyembree", "ray_triangle")
    assert set(stats.seconds) == {"sample", "rays", "pairs", "collision", "scoring", "total"}
    assert all(v >= 0 for v in stats.seconds.values())
    assert stats.to_dict()["returned"] == len(g)


def test_too_few_samples_returns_fewer_grasps_and_says_so(box, caplog):
    with caplog.at_level(logging.WARNING, logger="meshgrasp.sampling.antipodal"):
        g, stats = sample_antipodal_grasps(box, GRIPPER, 500, max_samples=50, rng=0,
                                           return_stats=True)
    assert 0 < len(g) < 500 and stats.surface_samples == 50
    assert "max_samples" in caplog.text


def test_an_object_too_big_for_the_gripper_gives_no_grasps(box):
    small = ParallelJawGripper(max_width=0.03)
    g = sample_antipodal_grasps(box, small, 5, max_samples=300, rng=0)
    assert len(g) == 0 and g.poses.shape == (0, 4, 4)


def test_pure_numpy_ray_engine_gives_the_same_grasps(box, monkeypatch):
    from trimesh.ray.ray_triangle import RayMeshIntersector

    fast = sample_antipodal_grasps(box, GRIPPER, 10, rng=4)
    slow_engine = RayMeshIntersector(box.mesh)
    monkeypatch.setattr(_surface, "_ray_intersector", lambda mesh: slow_engine)
    monkeypatch.setattr(_surface, "USE_PYEMBLITE", False)  # the numpy engine itself
    assert sampling.ray_engine_name(box.mesh) == "ray_triangle"
    slow = sample_antipodal_grasps(box, GRIPPER, 10, rng=4)
    np.testing.assert_allclose(slow.contacts, fast.contacts, atol=1e-9)
    np.testing.assert_array_equal(slow.force_closure, fast.force_closure)


@settings(max_examples=5, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), width=st.floats(0.05, 0.1))
def test_property_grasps_fit_and_touch_the_surface(cylinder, seed, width):
    gripper = ParallelJawGripper(max_width=width)
    g = sample_antipodal_grasps(cylinder, gripper, 8, rng=seed, max_samples=2000)
    assert np.all(g.widths <= width)
    d = _surface_distance(cylinder.mesh, g.contacts.reshape(-1, 3))
    assert np.all(d < SURFACE_TOL * cylinder.characteristic_length)


@pytest.mark.parametrize("kwargs, name", [
    ({"count": 0}, "count"),
    ({"friction": 0.0}, "friction"),
    ({"friction": -0.5}, "friction"),
    ({"num_edges": 2}, "num_edges"),
    ({"approach_angles": 0}, "approach_angles"),
    ({"torsion": -0.001}, "torsion"),
    ({"rays_per_sample": 0}, "rays_per_sample"),
    ({"max_samples": 0}, "max_samples"),
])
def test_bad_parameters_raise_value_error_naming_them(box, kwargs, name):
    args = {"count": 5, **kwargs}
    count = args.pop("count")
    with pytest.raises(ValueError, match=name):
        sample_antipodal_grasps(box, GRIPPER, count, **args)


def test_bad_contact_count_raises(box):
    with pytest.raises(ValueError, match="count"):
        sample_contacts(box, -1)


# ---------------------------------------------------------------------- contact sets
@pytest.mark.slow
def test_frictionless_seven_contact_sets_on_a_box_reach_form_closure(box):
    sets = sample_contact_sets(box, 7, 30, friction=0.0, rng=0)
    assert isinstance(sets, ContactSets) and len(sets) == 30
    assert sets.force_closure.sum() >= 10
    w = wrench_matrix(sets.contacts, sets.normals, friction=0.0, center=box.center_of_mass,
                      characteristic_length=box.characteristic_length)
    np.testing.assert_array_equal(sets.force_closure, is_force_closure(w))
    np.testing.assert_array_equal(sets.epsilon, epsilon_quality(w))
    assert np.all(np.diff(sets.epsilon) <= 0)  # best first
    _assert_on_surface_pointing_in(box, sets.contacts.reshape(-1, 3),
                                   sets.normals.reshape(-1, 3))


def test_six_frictionless_contacts_are_refused(box):
    with pytest.raises(ValueError, match="^contacts must be >= 7 for frictionless"):
        sample_contact_sets(box, 6, 10, friction=0.0)


@pytest.mark.parametrize("k", [3, 4, 5])
def test_fingertip_sets_with_friction_close_and_are_scored(cylinder, k):
    sets = sample_contact_sets(cylinder, k, 6, friction=0.5, rng=1)  # 3 contacts: 4 close
    assert sets.contacts.shape == (6, k, 3)
    assert sets.force_closure.any()
    w = wrench_matrix(sets.contacts, sets.normals, friction=0.5, num_edges=8,
                      center=cylinder.center_of_mass,
                      characteristic_length=cylinder.characteristic_length)
    np.testing.assert_array_equal(sets.force_closure, is_force_closure(w))
    assert np.all(np.diff(sets.epsilon) <= 0)


def test_opposing_pools_close_more_often_than_uniform_sets(cylinder):
    guided = sample_contact_sets(cylinder, 3, 60, friction=0.5, rng=2)
    uniform = sample_contact_sets(cylinder, 3, 60, friction=0.5, rng=2, pool_factor=1)
    assert guided.force_closure.sum() > uniform.force_closure.sum()


def test_contact_sets_are_seeded(box):
    a = sample_contact_sets(box, 3, 10, friction=0.4, rng=9)
    b = sample_contact_sets(box, 3, 10, friction=0.4, rng=np.random.default_rng(9))
    c = sample_contact_sets(box, 3, 10, friction=0.4, rng=10)
    assert a == b
    assert not np.array_equal(a.contacts, c.contacts)  # the seed is really used


@pytest.mark.slow
@pytest.mark.parametrize("name", ["box", "cylinder"])
def test_three_contact_li_fast_path_agrees_with_the_lp(objects, name, monkeypatch):
    obj = objects[name]
    fast = sample_contact_sets(obj, 3, 60, friction=0.4, rng=3)
    assert fast.force_closure.any() and not fast.force_closure.all()
    w = wrench_matrix(fast.contacts, fast.normals, friction=0.4, num_edges=8,
                      center=obj.center_of_mass, characteristic_length=obj.characteristic_length)
    np.testing.assert_array_equal(fast.force_closure, is_force_closure(w))
    # scored from the facets (triple_epsilon), not qhull: equal to rounding
    np.testing.assert_allclose(fast.epsilon, epsilon_quality(w), rtol=1e-9, atol=0.0)
    # the theorem really rejected sets (the fast path did work) and never a closure one
    li = theorems.li_closure(fast.contacts, fast.normals, friction=0.4)
    assert (~li).any() and not (fast.force_closure & ~li).any()
    # and without the theorem the sampler gives the same sets and scores
    monkeypatch.setattr(contact_sets, "_li_candidates", lambda *a: None)
    assert sample_contact_sets(obj, 3, 60, friction=0.4, rng=3) == fast


@pytest.mark.parametrize("kwargs, name", [
    ({"contacts": 2, "friction": 0.5}, "^contacts must be >= 3"),
    ({"contacts": 3, "friction": -1.0}, "friction"),
    ({"contacts": 3, "friction": 0.5, "count": 0}, "count"),
    ({"contacts": 3, "friction": 0.5, "torsion": -1.0}, "torsion"),
    ({"contacts": 3, "friction": 0.5, "num_edges": 1}, "num_edges"),
])
def test_contact_set_bad_parameters_raise(box, kwargs, name):
    args = {"count": 5, **kwargs}
    k, count = args.pop("contacts"), args.pop("count")
    with pytest.raises(ValueError, match=name):
        sample_contact_sets(box, k, count, **args)


@pytest.mark.slow
@pytest.mark.parametrize("tcp", [0.0, 0.05])
def test_the_tcp_offset_moves_the_poses_and_nothing_else(objects, sampled, tcp):
    # the same hand described from another base origin: the same grasps, same seed
    import dataclasses

    moved = dataclasses.replace(GRIPPER, tcp_offset=tcp)
    for name, obj in objects.items():
        g, _ = sampled[name]
        h = sample_antipodal_grasps(obj, moved, 40, rng=7)
        np.testing.assert_array_equal(h.contacts, g.contacts)
        np.testing.assert_array_equal(h.widths, g.widths)
        np.testing.assert_array_equal(h.epsilon, g.epsilon)
        np.testing.assert_allclose(h.tcp_poses, g.tcp_poses, atol=1e-15)
        shift = (GRIPPER.tcp_offset - tcp) * g.poses[:, :3, 2]
        np.testing.assert_allclose(h.poses[:, :3, 3] - g.poses[:, :3, 3], shift, atol=1e-15)
