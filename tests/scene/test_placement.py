"""meshgrasp.scene.placement: resting poses on a plane, and objects that have none."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import trimesh
from scipy.spatial import Delaunay

from meshgrasp import load_object
from meshgrasp.scene.placement import (
    MIN_PROBABILITY,
    MIN_TIPPING_ANGLE,
    stable_placements,
    support_margin,
)


def _footprint_contains(mesh: trimesh.Trimesh, center_of_mass: np.ndarray,
                        transform: np.ndarray) -> tuple[float, bool]:
    """Lowest z of the posed mesh, and whether the centre of mass projects inside the
    convex hull of the vertices on the plane: inside one of the footprint's Delaunay
    triangles, by the signs of three cross products (not the hull's equations the library
    uses, nor scipy's find_simplex, whose LAPACK calls cost 0.1 s each on a loaded
    machine's multi-threaded OpenBLAS)."""
    v = trimesh.transform_points(mesh.vertices, transform)
    c = trimesh.transform_points(center_of_mass[None], transform)[0]
    foot = v[v[:, 2] <= v[:, 2].min() + 1e-6, :2]
    a, b, d = np.moveaxis(foot[Delaunay(foot).simplices], 1, 0)  # (t, 2) corners

    def cross(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[0] - p[:, 0])

    s1, s2, s3 = cross(a, b, c), cross(b, d, c), cross(d, a, c)
    inside = bool((((s1 >= 0) & (s2 >= 0) & (s3 >= 0))
                   | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))).any())
    return float(v[:, 2].min()), inside


def test_a_box_rests_on_its_six_faces_larger_faces_more_often():
    box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    placements = stable_placements(box)
    assert len(placements) == 6
    assert placements.probabilities.sum() == pytest.approx(1.0)
    heights = [float(trimesh.transform_points(box.mesh.vertices, tf)[:, 2].max())
               for tf in placements.transforms]
    # most probable first: on the 6 x 10 face (2 cm high), then 4 x 10, then 4 x 6
    assert heights == pytest.approx([0.04, 0.04, 0.06, 0.06, 0.1, 0.1])


def test_every_placement_rests_on_the_plane_with_its_centre_of_mass_over_the_origin(
        scene_objects):
    for name, item in scene_objects.items():
        obj = item.obj
        for tf in item.placements.transforms:
            v = trimesh.transform_points(obj.mesh.vertices, tf)
            c = trimesh.transform_points(obj.center_of_mass[None], tf)[0]
            assert v[:, 2].min() == pytest.approx(0.0, abs=1e-12), name
            assert c[:2] == pytest.approx([0.0, 0.0], abs=1e-12), name
            assert np.linalg.det(tf[:3, :3]) == pytest.approx(1.0), name


def test_the_centre_of_mass_projects_inside_the_support_polygon(scene_objects):
    checked = 0
    for name, item in scene_objects.items():
        obj = item.obj
        for tf in item.placements.transforms[::4]:  # the cylinder's 48 sides are alike
            # the hull's vertices on the plane are the mesh's: the same footprint
            _, inside = _footprint_contains(obj.mesh.convex_hull, obj.center_of_mass, tf)
            assert inside, name
            checked += 1
    assert checked > 15


def test_kept_poses_pass_both_thresholds_and_some_mug_poses_are_dropped(scene_objects, mug):
    placements = scene_objects["mug"].placements
    assert np.all(placements.probabilities >= MIN_PROBABILITY)
    assert np.all(placements.tipping_angles >= MIN_TIPPING_ANGLE)
    everything = stable_placements(mug, min_probability=0.0, min_tipping_angle=0.0)
    assert len(everything) > len(placements)


def test_a_sphere_has_no_stable_placement_and_says_so(caplog):
    # 320 facets, each holding it with probability 1/320 (assets/sphere.obj has 1,280:
    # the same answer, checked in test_settle and test_generate)
    sphere = load_object(trimesh.creation.icosphere(subdivisions=2, radius=0.03))
    with caplog.at_level(logging.INFO, logger="meshgrasp.scene.placement"):
        placements = stable_placements(sphere)
    assert len(placements) == 0
    assert placements.transforms.shape == (0, 4, 4)
    assert "no stable placement" in caplog.text
    with pytest.raises(ValueError, match="no stable placement"):
        placements.sample(np.random.default_rng(0))


def test_a_pose_whose_probability_is_exactly_min_probability_is_kept():
    box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    probabilities = stable_placements(box).probabilities
    least = float(probabilities.min())  # a 4 x 6 face
    assert len(stable_placements(box, min_probability=least)) == 6
    above = float(np.nextafter(least, 1))  # the one-ulp-larger threshold drops that face
    assert len(stable_placements(box, min_probability=above)) == (probabilities > least).sum()
    assert (probabilities > least).sum() < 6


def test_sampling_follows_the_probabilities():
    box = load_object(trimesh.creation.box(extents=(0.04, 0.06, 0.1)))
    placements = stable_placements(box)
    rng = np.random.default_rng(0)
    v = np.asarray(box.mesh.vertices)
    heights = [round(float((v @ tf[2, :3] + tf[2, 3]).max()), 3)  # top of the posed box
               for tf in (placements.sample(rng) for _ in range(2000))]
    share = np.mean(np.array(heights) == 0.04)
    assert share == pytest.approx(0.562, abs=0.04)  # 2 x 0.281


def test_support_margin_is_negative_outside_and_minus_infinity_on_an_edge():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], float)
    assert support_margin(square, [0.5, 0.5, 0.5]) == pytest.approx((0.5, 0.5))
    assert support_margin(square, [1.5, 0.5, 0.5])[0] == pytest.approx(-0.5)
    edge = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.5, 1]], float)
    assert support_margin(edge, [0.5, 0, 0.3])[0] == -np.inf


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"min_probability": 1.0}, "min_probability"),
    ({"min_probability": -0.1}, "min_probability"),
    ({"min_tipping_angle": float("nan")}, "min_tipping_angle"),
])
def test_bad_thresholds_are_refused_by_name(mug, kwargs, match):
    with pytest.raises(ValueError, match=match):
        stable_placements(mug, **kwargs)
