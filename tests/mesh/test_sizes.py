"""The size warning: the scale that brings an object into a parallel-jaw gripper's range
(largest extent 0.005-0.5 m, narrowest width within the opening), and objects wider than
the opening in every direction."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from meshgrasp.mesh.objects import load_object
from meshgrasp.mesh.sizes import narrowest_width, size_hint


def _warnings(caplog, mesh, **kwargs):
    caplog.clear()
    with caplog.at_level("WARNING", logger="meshgrasp"):
        load_object(mesh, **kwargs)
    return caplog.text


def _box(extents):
    return trimesh.creation.box(extents=extents)


def test_a_1_mm_box_is_scaled_up_by_ten():
    hint = size_hint(_box((0.001, 0.001, 0.001)).vertices)
    assert "unusual size" in hint and "--scale 10)" in hint
    assert "wider" not in hint  # 100 would make it a 10 cm cube, too wide for 8 cm


def test_an_8_m_object_gets_centimetres_not_millimetres(caplog):
    """PyBullet's random_urdfs are 8 m in their files (0.015 in their URDFs): 0.01 makes
    this one 8 cm, 0.001 would make it 8 mm."""
    text = _warnings(caplog, _box((8.0, 6.0, 4.0)))
    assert "if its units are centimetres, load it with scale=0.01 (--scale 0.01)" in text
    assert "--scale 0.001" not in text
    assert "wider than the gripper's 0.08 m opening in every direction" in text
    assert "narrowest width 4 m" in text


def test_a_1_5_m_object_gets_a_hint(caplog):
    """1-2 m objects (PyBullet's duck, cube, table) had none: inches make this 3.8 cm."""
    text = _warnings(caplog, _box((1.5, 1.2, 1.0)))
    assert "unusual size" in text and "inches" in text and "(--scale 0.0254)" in text


def test_the_units_a_collada_file_states_are_named_and_suggested_not_a_guess(tmp_path,
                                                                             caplog):
    """PyBullet's racecar cone.dae states <unit meter="0.0254" name="inch"/>; its 6.7
    units read as 6.7 m, and the guess (centimetres: 6.7 cm, nearer 10 cm than inches'
    17 cm) was not what the file says."""
    path = tmp_path / "cone.dae"
    path.write_bytes(trimesh.exchange.dae.export_collada(_box((2.5, 2.5, 6.7))))
    text = path.read_text()
    assert text.count("<asset>") == 1 and "<unit" not in text
    path.write_text(text.replace("<asset>", '<asset><unit meter="0.0254" name="inch"/>'))
    warned = _warnings(caplog, path)
    assert "its file states its units as inches (0.0254 m): load it with scale=0.0254" \
        in warned
    assert "--scale 0.01)" not in warned
    # the guess where the file states nothing, and once a scale is given
    assert "if its units are centimetres" in size_hint(_box((2.5, 2.5, 6.7)).vertices)
    assert "states its units" not in size_hint(_box((2.5, 2.5, 6.7)).vertices * 1e-4,
                                               scale=1e-4, declared=(0.0254, "inches"))


def test_a_30_cm_cube_is_wider_than_the_opening_everywhere(caplog):
    text = _warnings(caplog, _box((0.3, 0.3, 0.3)))
    assert "wider than the gripper's 0.08 m opening in every direction" in text
    assert "--scale" not in text  # 30 cm is a plausible size in metres
    assert _warnings(caplog, _box((0.3, 0.3, 0.3)), gripper_width=0.4) == ""


def test_a_30_cm_long_box_thin_enough_to_grasp_gets_no_warning(caplog):
    assert _warnings(caplog, _box((0.3, 0.06, 0.04))) == ""


def test_a_5_cm_box_gets_no_warning(caplog):
    assert _warnings(caplog, _box((0.05, 0.05, 0.05))) == ""


def test_a_tilted_plate_fits_though_its_axis_box_does_not(caplog):
    """Its bounding box is 12 cm in every axis; across the plate it is 1 cm."""
    plate = _box((0.1, 0.1, 0.01))
    plate.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 4, [1, 1, 0]))
    assert np.all(plate.extents > 0.08)
    assert narrowest_width(plate.vertices) == pytest.approx(0.01)
    assert _warnings(caplog, plate) == ""


def test_the_gripper_width_decides_what_is_too_wide():
    cube = _box((0.09, 0.09, 0.09)).vertices
    assert "wider than the gripper's 0.08 m opening" in size_hint(cube)
    assert size_hint(cube, gripper_width=0.1) is None
    assert "0.05 m opening" in size_hint(_box((0.06, 0.06, 0.06)).vertices,
                                         gripper_width=0.05)


def test_the_suggested_scale_replaces_the_given_one(caplog):
    text = _warnings(caplog, _box((8.0, 6.0, 4.0)), scale=0.5)
    assert "4 m across after scale=0.5" in text and "(--scale 0.01)" in text


def test_bad_gripper_width_raises():
    with pytest.raises(ValueError, match="gripper_width"):
        load_object(_box((0.05, 0.05, 0.05)), gripper_width=-1.0)


@settings(max_examples=60, deadline=None)
@given(extents=st.tuples(*[st.floats(-4.0, 4.0)] * 3), seed=st.integers(0, 1000))
def test_property_loading_with_the_suggested_scale_fits_the_gripper(extents, seed):
    """Whatever the box (1e-4 to 1e4 m per side, any orientation), the suggested scale
    gives an object in range: loading it with that scale warns no more."""
    box = _box(10.0 ** np.asarray(extents))
    box.apply_transform(np.vstack([np.column_stack([
        Rotation.random(random_state=seed).as_matrix(), np.zeros(3)]), [0, 0, 0, 1]]))
    hint = size_hint(box.vertices)
    if hint is None or "--scale" not in hint:
        return
    factor = float(re.search(r"\(--scale ([^)]+)\)", hint).group(1))
    assert factor in (0.001, 0.01, 0.0254, 10.0, 100.0, 1000.0) \
        or np.log10(factor) == pytest.approx(round(np.log10(factor)))
    assert size_hint(box.vertices * factor, scale=factor) is None


def test_narrowest_width_of_known_shapes():
    rng = np.random.default_rng(0)
    box = _box((0.1, 0.2, 0.03))
    box.apply_transform(trimesh.transformations.random_rotation_matrix(rng.random(3)))
    assert narrowest_width(box.vertices) == pytest.approx(0.03)
    cyl = trimesh.creation.cylinder(radius=0.05, height=0.3, sections=64)
    # a 64-gon: across two flat sides, 2 r cos(pi / 64)
    assert narrowest_width(cyl.vertices) == pytest.approx(0.1 * np.cos(np.pi / 64))
    # a regular tetrahedron: the narrowest slab rests on two opposite edges (a / sqrt 2),
    # not on a facet (a sqrt(2/3))
    tet = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    assert narrowest_width(tet) == pytest.approx(2.0)
    # a flat double wedge: 2 h between its two edges; across its facets about 4 h
    h = 0.01
    wedge = np.array([[1, 0, h], [-1, 0, h], [0, 1, -h], [0, -1, -h]])
    assert narrowest_width(wedge) == pytest.approx(2 * h)
    assert narrowest_width(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])) == 0.0


@pytest.mark.slow  # a 40,962-vertex icosphere thinned to 4,096 points and 256 corners: 0.2 s
def test_narrowest_width_of_a_large_sphere_is_a_lower_bound_within_a_few_per_cent():
    sphere = trimesh.creation.icosphere(subdivisions=6, radius=0.05)
    assert len(sphere.vertices) > 4096
    assert 0.095 <= narrowest_width(sphere.vertices) <= 0.1


def test_narrowest_width_of_a_thinned_set_is_a_lower_bound(monkeypatch):
    """The thinning of the slow test above with smaller caps (1,024 points, then 64 hull
    corners): a sphere of 2,562 vertices goes through both, to a lower bound."""
    import meshgrasp.mesh.sizes as sizes

    monkeypatch.setattr(sizes, "_WIDTH_POINTS", 1024)
    monkeypatch.setattr(sizes, "_WIDTH_CORNERS", 64)
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    assert len(sphere.vertices) > 1024
    assert 0.09 <= narrowest_width(sphere.vertices) <= 0.1


def _reference_width(points):
    """The narrowest width as it was computed before the screen: the hull of all n**2
    differences of the hull's corners, de-duplicated by np.unique (small inputs: no
    thinning)."""
    from meshgrasp.statics.hull import facets, qhull

    points = np.asarray(points, dtype=np.float64)
    hull = qhull(points) if len(points) > 3 else None
    corners = points if hull is None else points[hull.vertices]
    differences = (corners[:, None, :] - corners[None, :, :]).reshape(-1, 3)
    found = facets(np.unique(differences, axis=0)) if len(corners) > 3 else None
    return 0.0 if found is None else max(0.0, float(found.offsets.min()))


def _tilted(mesh, seed):
    rotation = Rotation.random(random_state=seed).as_matrix()
    return mesh.vertices @ rotation.T + [0.3, -0.2, 0.1]


_WIDTH_CASES = {
    "box": lambda: _tilted(_box((0.1, 0.2, 0.03)), 1),
    "axis-aligned box": lambda: _box((0.3, 0.3, 0.3)).vertices,
    "tetrahedron (edge-edge)": lambda: np.array(
        [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float),
    "flat double wedge": lambda: np.array(
        [[1, 0, 0.01], [-1, 0, 0.01], [0, 1, -0.01], [0, -1, -0.01]]),
    "flat square": lambda: np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]]),
    "flat cloud": lambda: np.column_stack([np.random.default_rng(2).normal(size=(50, 2)),
                                           np.zeros(50)]),
    "duplicated box": lambda: np.repeat(_box((0.12, 0.1, 0.09)).vertices, 3, axis=0),
    "thin plate": lambda: _tilted(_box((0.3, 0.3, 0.002)), 2),
    "needle": lambda: _tilted(trimesh.creation.cylinder(radius=1e-4, height=0.3,
                                                        sections=12), 3),
    "cylinder": lambda: _tilted(trimesh.creation.cylinder(radius=0.05, height=0.3,
                                                          sections=24), 4),
    "sphere": lambda: trimesh.creation.icosphere(subdivisions=1, radius=0.07).vertices,
    "gaussian cloud": lambda: np.random.default_rng(5).normal(size=(200, 3)),
    "cube cloud, large": lambda: np.random.default_rng(6).random((300, 3)) * 1e3,
    "10 cm cloud 2 km from the origin": lambda: np.random.default_rng(10).normal(
        size=(120, 3)) * 0.05 + [1e3, -2e3, 5e2],
}


@pytest.mark.parametrize("screen_from", [4, None], ids=["screened", "default"])
@pytest.mark.parametrize("case", list(_WIDTH_CASES))
def test_narrowest_width_equals_the_hull_of_all_differences(case, screen_from, monkeypatch):
    """With the screen on every set of 4 corners or more, and at its default (small sets
    then give qhull every difference: the same float)."""
    import meshgrasp.mesh.sizes as sizes

    if screen_from is not None:
        monkeypatch.setattr(sizes, "_SCREEN_CORNERS", screen_from)
    points = _WIDTH_CASES[case]()
    expected = _reference_width(points)
    got = narrowest_width(points)
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-300)
    assert got <= expected * (1 + 1e-12)  # never wider than the exact width
    if screen_from is None and len(points) < sizes._SCREEN_CORNERS:
        assert got == expected


@pytest.mark.slow  # 40 draws, two qhulls of up to 1,600 differences each; the cases above
@settings(max_examples=40, deadline=None)  # are the quick run's
@given(grid=st.lists(st.tuples(*[st.integers(-6, 6)] * 3), min_size=4, max_size=40),
       scale=st.sampled_from([1e-3, 0.1, 7.0]))
def test_property_narrowest_width_equals_the_hull_of_all_differences(grid, scale):
    """Points on a small grid (duplicates, coplanar and collinear sets, flat ones), the
    screen on from 4 corners."""
    from unittest import mock

    import meshgrasp.mesh.sizes as sizes

    points = np.asarray(grid, dtype=np.float64) * scale
    with mock.patch.object(sizes, "_SCREEN_CORNERS", 4):
        got = narrowest_width(points)
    assert got == pytest.approx(_reference_width(points), rel=1e-12, abs=1e-300)


def test_unique_rows_are_numpys_unique_rows_in_numpys_order():
    from meshgrasp.mesh.sizes import _unique_rows

    rng = np.random.default_rng(7)
    rows = rng.integers(-3, 4, size=(2000, 3)) * 0.25 + rng.integers(0, 2, (2000, 1)) * 1e-17
    assert np.array_equal(_unique_rows(rows), np.unique(rows, axis=0))


def test_the_screen_keeps_every_corner_of_the_difference_body_and_drops_interior_ones():
    from scipy.spatial import ConvexHull

    from meshgrasp.mesh.sizes import _difference_points

    corners = np.random.default_rng(8).normal(size=(80, 3)) * [0.1, 0.05, 0.01]
    every = np.unique((corners[:, None, :] - corners[None, :, :]).reshape(-1, 3), axis=0)
    kept = _difference_points(corners)
    as_set = {tuple(row) for row in kept.tolist()}
    assert as_set <= {tuple(row) for row in every.tolist()} and len(as_set) == len(kept)
    assert np.array_equal(kept, np.unique(kept, axis=0))  # np.unique's order
    corners_of_all = every[ConvexHull(every).vertices]
    assert all(tuple(row) in as_set for row in corners_of_all.tolist())
    assert len(kept) < len(every) / 4  # the screen does drop the interior


def test_a_flat_set_keeps_every_difference():
    from meshgrasp.mesh.sizes import _difference_points

    corners = np.column_stack([np.random.default_rng(9).normal(size=(40, 2)), np.zeros(40)])
    every = np.unique((corners[:, None, :] - corners[None, :, :]).reshape(-1, 3), axis=0)
    assert np.array_equal(_difference_points(corners), every)


def test_sample_command_checks_against_its_gripper(monkeypatch, tmp_path):
    """`meshgrasp sample --max-width` reaches the size warning."""
    import meshgrasp.mesh.objects as objects
    from meshgrasp.cli import main

    seen = {}

    class Stop(Exception):
        pass

    def spy(*args, **kwargs):
        seen.update(kwargs)
        raise Stop

    monkeypatch.setattr(objects, "load_object", spy)
    path = tmp_path / "cube.obj"
    _box((0.09, 0.09, 0.09)).export(path)
    with pytest.raises(Stop):
        main(["sample", str(path), "--max-width", "0.12"])
    assert seen["gripper_width"] == pytest.approx(0.12)


def test_generate_checks_against_its_gripper(tmp_path):
    """A 9 cm cube is too wide for the default 8 cm opening, not for this 12 cm one: no
    size warning in the manifest."""
    from meshgrasp import dataset
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    path = tmp_path / "cube.obj"
    _box((0.09, 0.09, 0.09)).export(path)
    out = tmp_path / "out"
    dataset.generate(path, out, grasps_per_object=2, executor="serial", progress=False,
                     gripper=ParallelJawGripper(max_width=0.12))
    entry = json.loads((out / "manifest.json").read_text())["objects"][0]
    assert entry["status"] == "done" and not entry.get("warnings")


def test_the_mesh_layers_default_gripper_width_is_the_default_grippers():
    """The mesh layer holds the default opening itself (it sits below the gripper)."""
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.mesh.sizes import DEFAULT_GRIPPER_WIDTH

    assert DEFAULT_GRIPPER_WIDTH == ParallelJawGripper().max_width
