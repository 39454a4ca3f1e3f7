"""load_object: validation, repairs, mass properties, formats."""

from __future__ import annotations

import logging
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.objects import GraspObject, load_object
from meshgrasp.tolerances import SURFACE_TOL


def _box(extents=(0.1, 0.2, 0.3), centre=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    m = trimesh.creation.box(extents)
    m.apply_translation(centre)
    return m


def _strictly_inside_box(points, extents, centre, margin):
    half = np.asarray(extents) / 2.0 - margin
    return np.all(np.abs(np.asarray(points) - centre) < half, axis=1)


# --- primitives with known answers ------------------------------------------------------

def test_box_mass_properties_are_analytic():
    obj = load_object(_box(centre=(0.01, -0.02, 0.03)))
    assert isinstance(obj, GraspObject)
    np.testing.assert_allclose(obj.center_of_mass, [0.01, -0.02, 0.03], atol=1e-12)
    assert obj.characteristic_length == pytest.approx(0.5 * np.sqrt(0.1**2 + 0.2**2 + 0.3**2))
    assert obj.watertight and obj.center_of_mass_method == "volume"
    assert obj.mesh.volume == pytest.approx(0.1 * 0.2 * 0.3)
    assert len(obj.parts) == 1 and obj.parts[0].volume == pytest.approx(obj.mesh.volume)
    assert obj.scale == 1.0 and obj.source is None and obj.name == "mesh"


def test_sphere_and_cylinder_centre_and_length():
    sphere = load_object(trimesh.creation.icosphere(subdivisions=3, radius=0.05))
    np.testing.assert_allclose(sphere.center_of_mass, 0.0, atol=1e-9)
    assert sphere.characteristic_length == pytest.approx(0.05)
    cyl = load_object(trimesh.creation.cylinder(radius=0.03, height=0.1, sections=48))
    np.testing.assert_allclose(cyl.center_of_mass, 0.0, atol=1e-9)
    assert cyl.characteristic_length == pytest.approx(np.hypot(0.03, 0.05))


def test_caller_mesh_is_not_mutated():
    mesh = _box()
    mesh.invert()
    before_v, before_f = mesh.vertices.copy(), mesh.faces.copy()
    obj = load_object(mesh, scale=2.0)
    np.testing.assert_array_equal(mesh.vertices, before_v)
    np.testing.assert_array_equal(mesh.faces, before_f)
    assert obj.mesh is not mesh


# --- repairs ----------------------------------------------------------------------------

def test_inverted_winding_is_fixed_outward():
    mesh = _box()
    mesh.invert()
    assert mesh.volume < 0
    obj = load_object(mesh)
    assert obj.mesh.volume == pytest.approx(0.1 * 0.2 * 0.3)
    # outward: each face normal points away from the centre
    d = obj.mesh.triangles_center - obj.center_of_mass
    assert np.all(np.einsum("ij,ij->i", d, obj.mesh.face_normals) > 0)


def test_partly_flipped_faces_are_made_consistent():
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    faces = mesh.faces.copy()
    faces[::3] = faces[::3, ::-1]
    obj = load_object(trimesh.Trimesh(mesh.vertices, faces, process=False))
    d = obj.mesh.triangles_center - obj.center_of_mass
    assert np.all(np.einsum("ij,ij->i", d, obj.mesh.face_normals) > 0)
    assert obj.watertight


def test_overlapping_convex_pieces_are_united_without_internal_faces():
    ext_a, cen_a = (0.1, 0.04, 0.04), np.array([0.0, 0.0, 0.0])
    ext_b, cen_b = (0.04, 0.1, 0.04), np.array([0.03, 0.03, 0.0])
    pieces = trimesh.util.concatenate([_box(ext_a, cen_a), _box(ext_b, cen_b)])
    assert pieces.body_count == 2
    obj = load_object(pieces)
    assert obj.watertight and obj.mesh.body_count == 1
    # no face lies strictly inside either original box (an internal face would)
    c = obj.mesh.triangles_center
    margin = 1e-6
    assert not _strictly_inside_box(c, ext_a, cen_a, margin).any()
    assert not _strictly_inside_box(c, ext_b, cen_b, margin).any()
    # volume of the union, by inclusion-exclusion (overlap 0.02 x 0.04 x 0.04... computed)
    lo = np.maximum(cen_a - np.divide(ext_a, 2), cen_b - np.divide(ext_b, 2))
    hi = np.minimum(cen_a + np.divide(ext_a, 2), cen_b + np.divide(ext_b, 2))
    overlap = np.prod(hi - lo)
    assert obj.mesh.volume == pytest.approx(np.prod(ext_a) + np.prod(ext_b) - overlap)


def test_touching_pieces_are_united():
    a = _box((0.05, 0.05, 0.05), (0.0, 0.0, 0.0))
    b = _box((0.05, 0.05, 0.05), (0.05, 0.0, 0.0))
    obj = load_object(trimesh.util.concatenate([a, b]))
    assert obj.mesh.body_count == 1 and obj.watertight
    # the shared square at x = 0.025 is gone
    c = obj.mesh.triangles_center
    assert not np.any(np.isclose(c[:, 0], 0.025) & (np.abs(c[:, 1]) < 0.024))
    assert obj.mesh.volume == pytest.approx(2 * 0.05**3)


def test_disjoint_bodies_are_kept_apart():
    a = _box((0.02, 0.02, 0.02), (0.0, 0.0, 0.0))
    b = _box((0.02, 0.02, 0.02), (0.1, 0.0, 0.0))
    obj = load_object(trimesh.util.concatenate([a, b]))
    assert obj.mesh.body_count == 2
    np.testing.assert_allclose(obj.center_of_mass, [0.05, 0.0, 0.0], atol=1e-12)


def test_uv_seams_are_merged_and_mesh_is_watertight(tmp_path):
    box = _box()
    box.unmerge_vertices()  # 36 vertices: every face has its own corners, as at UV seams
    uv = np.random.default_rng(0).random((len(box.vertices), 2))
    box.visual = trimesh.visual.TextureVisuals(uv=uv)
    assert not box.is_watertight
    path = tmp_path / "seams.obj"
    box.export(path)
    obj = load_object(path)
    assert obj.watertight
    assert len(obj.mesh.vertices) == 8
    assert obj.mesh.volume == pytest.approx(0.1 * 0.2 * 0.3)
    # in memory, too
    assert load_object(box).watertight


def test_open_mesh_warns_and_uses_surface_centroid(caplog):
    box = _box((0.1, 0.1, 0.1))
    keep = np.ones(len(box.faces), dtype=bool)
    top = np.flatnonzero(box.face_normals[:, 2] > 0.5)
    keep[top] = False  # remove the top (+z) face: an open box
    open_box = trimesh.Trimesh(box.vertices, box.faces[keep], process=False)
    with caplog.at_level(logging.WARNING, logger="meshgrasp"):
        obj = load_object(open_box)
    assert any("not watertight" in r.getMessage() for r in caplog.records)
    assert not obj.watertight and obj.center_of_mass_method == "surface"
    # five unit faces: the bottom at z=-0.05, four walls centred at z=0 -> z = -0.01
    np.testing.assert_allclose(obj.center_of_mass, [0.0, 0.0, -0.01], atol=1e-12)
    assert obj.collision.solid == "parts"


def test_scale_is_applied_and_recorded():
    mm = _box((100.0, 200.0, 300.0), (10.0, 0.0, 0.0))
    obj = load_object(mm, scale=0.001)
    assert obj.scale == 0.001
    np.testing.assert_allclose(obj.mesh.extents, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(obj.center_of_mass, [0.01, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="scale"):
        load_object(mm, scale=0.0)


def test_scene_is_concatenated_with_its_transforms():
    scene = trimesh.Scene()
    scene.add_geometry(_box((0.02, 0.02, 0.02)), transform=trimesh.transformations
                       .translation_matrix([0.1, 0.0, 0.0]))
    scene.add_geometry(_box((0.02, 0.02, 0.02)))
    obj = load_object(scene)
    assert obj.mesh.body_count == 2
    np.testing.assert_allclose(obj.center_of_mass, [0.05, 0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("ext", ["obj", "stl", "ply", "off", "glb"])
def test_every_format_trimesh_reads_loads(tmp_path, ext):
    path = tmp_path / f"thing.{ext}"
    _box().export(path)
    obj = load_object(path)
    assert obj.mesh.volume == pytest.approx(0.1 * 0.2 * 0.3)
    assert obj.source == str(path) and obj.name == "thing"
    assert load_object(path, name="other").name == "other"


# --- broken input -----------------------------------------------------------------------

def test_empty_mesh_raises():
    with pytest.raises(ValueError, match="empty"):
        load_object(trimesh.Trimesh())


def test_nan_vertices_raise():
    box = _box()
    v = box.vertices.copy()
    v[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        load_object(trimesh.Trimesh(v, box.faces, process=False))


def test_zero_area_mesh_raises():
    v = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]])
    f = np.array([[0, 1, 2], [1, 2, 3]])
    with pytest.raises(ValueError, match="no surface area"):
        load_object(trimesh.Trimesh(v, f, process=False))


def test_empty_and_garbage_files_raise_value_error(tmp_path):
    empty = tmp_path / "empty.obj"
    empty.write_text("")
    with pytest.raises(ValueError):
        load_object(empty)
    garbage = tmp_path / "garbage.stl"
    garbage.write_bytes(np.random.default_rng(1).bytes(1000))
    with pytest.raises(ValueError):
        load_object(garbage)
    text = tmp_path / "notes.ply"
    text.write_text("this is not a mesh\n")
    with pytest.raises(ValueError):
        load_object(text)


def test_missing_file_names_the_path(tmp_path):
    missing = tmp_path / "nope.obj"
    with pytest.raises(FileNotFoundError, match="nope.obj"):
        load_object(missing)


def test_bad_source_type_and_options_raise():
    with pytest.raises(ValueError, match="source"):
        load_object(42)
    with pytest.raises(ValueError, match="decompose_options"):
        load_object(_box(), decompose_options={"seed": 1})


def test_broken_meshes_never_reach_native_code(tmp_path):
    """With decompose=True (CoACD aborts on such input), each raises ValueError in a child
    process that then exits normally."""
    script = textwrap.dedent(f"""
        import numpy as np, trimesh
        from meshgrasp.objects import load_object
        box = trimesh.creation.box((1, 1, 1))
        v = box.vertices.copy(); v[0] = np.nan
        cases = [trimesh.Trimesh(),
                 trimesh.Trimesh(v, box.faces, process=False),
                 trimesh.Trimesh(np.zeros((3, 3)), [[0, 1, 2]], process=False)]
        for mesh in cases:
            try:
                load_object(mesh, decompose=True, cache_dir={str(tmp_path)!r})
            except ValueError:
                print("ValueError")
    """)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["ValueError"] * 3


# --- properties -------------------------------------------------------------------------

@settings(max_examples=15, deadline=None)
@given(ext=st.tuples(*[st.floats(0.01, 0.5)] * 3),
       offset=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
       scale=st.floats(0.001, 10.0))
def test_box_properties_follow_scale_and_offset(ext, offset, scale):
    obj = load_object(_box(ext, offset), scale=scale)
    np.testing.assert_allclose(obj.center_of_mass, np.multiply(offset, scale),
                               atol=1e-9 * scale)
    assert obj.characteristic_length == pytest.approx(0.5 * scale * np.linalg.norm(ext))
    # every vertex lies within the characteristic length of the centre of mass
    d = np.linalg.norm(obj.mesh.vertices - obj.center_of_mass, axis=1)
    assert d.max() <= obj.characteristic_length * (1 + SURFACE_TOL)


def test_vhacd_style_file_of_overlapping_hulls_is_united(tmp_path):
    """An OBJ with one object per convex hull (VHACD, PyBullet's random_urdfs)."""
    scene = trimesh.Scene()
    scene.add_geometry(_box((0.1, 0.04, 0.04)), geom_name="hull_0")
    scene.add_geometry(_box((0.04, 0.1, 0.04), (0.03, 0.03, 0.0)), geom_name="hull_1")
    scene.add_geometry(trimesh.creation.icosphere(radius=0.03).apply_translation(
        (-0.05, 0.0, 0.0)), geom_name="hull_2")
    path = tmp_path / "vhacd.obj"
    scene.export(path)
    obj = load_object(path)
    assert obj.watertight and obj.mesh.body_count == 1
    c = obj.mesh.triangles_center
    assert not _strictly_inside_box(c, (0.1, 0.04, 0.04), np.zeros(3), 1e-6).any()
    assert not (np.linalg.norm(c - [-0.05, 0.0, 0.0], axis=1) < 0.029).any()


def test_point_cloud_file_is_not_a_mesh(tmp_path):
    path = tmp_path / "cloud.ply"
    trimesh.PointCloud(np.random.default_rng(0).random((20, 3))).export(path)
    with pytest.raises(ValueError, match="PointCloud|empty"):
        load_object(path)


def test_nan_in_a_file_raises(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n")
    with pytest.raises(ValueError, match="NaN"):
        load_object(path)


def test_zero_area_file_raises(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")
    with pytest.raises(ValueError, match="no surface area|empty"):
        load_object(path)


@settings(max_examples=10, deadline=None)
@given(ext_a=st.tuples(*[st.floats(0.02, 0.1)] * 3), ext_b=st.tuples(*[st.floats(0.02, 0.1)] * 3),
       frac=st.tuples(*[st.floats(-0.45, 0.45)] * 3))
def test_any_two_overlapping_boxes_unite_to_their_union(ext_a, ext_b, frac):
    ext_a, ext_b = np.array(ext_a), np.array(ext_b)
    cen_b = np.array(frac) * (ext_a + ext_b)  # |offset| < half the sum: they overlap
    obj = load_object(trimesh.util.concatenate([_box(ext_a), _box(ext_b, cen_b)]))
    lo = np.maximum(-ext_a / 2, cen_b - ext_b / 2)
    hi = np.minimum(ext_a / 2, cen_b + ext_b / 2)
    union = np.prod(ext_a) + np.prod(ext_b) - np.prod(np.clip(hi - lo, 0, None))
    assert obj.watertight and obj.mesh.body_count == 1
    assert obj.mesh.volume == pytest.approx(union, rel=1e-9)
    c = obj.mesh.triangles_center
    assert not _strictly_inside_box(c, ext_a, np.zeros(3), 1e-9).any()
    assert not _strictly_inside_box(c, ext_b, cen_b, 1e-9).any()


# --- pieces that a plain union got wrong (PyBullet's random_urdfs and the like) ---------
# Each test reproduces one failure category and asserts that no face of the loaded mesh,
# and no sampled contact, lies inside the pieces' solid.

def _planes(points):
    """(m, 4) outward facet planes of the convex hull of points (n . x + d <= 0 inside)."""
    from scipy.spatial import ConvexHull

    return ConvexHull(np.asarray(points, dtype=float)).equations


def _inside_any(points, planes_list, margin=0.0):
    points = np.asarray(points, dtype=float)
    inside = np.zeros(len(points), dtype=bool)
    for planes in planes_list:
        inside |= (points @ planes[:, :3].T + planes[:, 3]).max(axis=1) < -margin
    return inside


def _internal_area(mesh, planes_list, probe):
    """Fraction of the mesh's area in faces with the pieces' solid on both sides."""
    c, n, a = mesh.triangles_center, mesh.face_normals, mesh.area_faces
    both = _inside_any(c + probe * n, planes_list) & _inside_any(c - probe * n, planes_list)
    return float(a[both].sum() / a.sum())


def _assert_no_internal_contacts(obj, planes_list):
    from meshgrasp.sampling import sample_contacts

    size = float(np.ptp(obj.mesh.vertices, axis=0).max())
    assert not _inside_any(obj.mesh.triangles_center, planes_list, 1e-6 * size).any()
    assert _internal_area(obj.mesh, planes_list, 1e-6 * size) == 0.0
    points, _ = sample_contacts(obj, 500, rng=0)
    assert not _inside_any(points, planes_list, 1e-6 * size).any()


def test_pieces_touching_along_an_edge_unite_watertight(caplog):
    """manifold keeps separate vertices where bodies touch only along an edge; merging
    them by position made that edge non-manifold (the 65 random_urdfs that warned)."""
    a = _box((0.04, 0.04, 0.04))
    b = _box((0.04, 0.04, 0.04), (0.04, 0.04, 0.0))
    c = _box((0.02, 0.06, 0.02), (-0.01, 0.0, 0.0))  # overlaps a, away from b
    with caplog.at_level(logging.WARNING, logger="meshgrasp"):
        obj = load_object(trimesh.util.concatenate([a, b, c]))
    assert not caplog.records
    assert obj.watertight and "united_pieces" in obj.repairs
    assert obj.mesh.volume == pytest.approx(2 * 0.04**3 + 2 * 0.02 * 0.01 * 0.02, rel=1e-9)
    _assert_no_internal_contacts(obj, [_planes(m.vertices) for m in (a, b, c)])


def test_slightly_open_convex_piece_is_closed_by_its_hull():
    a = _box((0.1, 0.04, 0.04))
    end = np.flatnonzero(a.face_normals[:, 0] > 0.5)[0]
    open_a = trimesh.Trimesh(a.vertices, np.delete(a.faces, end, axis=0), process=False)
    assert not open_a.is_watertight
    b = _box((0.04, 0.1, 0.04), (0.03, 0.03, 0.0))
    obj = load_object(trimesh.util.concatenate([open_a, b]))
    assert obj.watertight and obj.mesh.body_count == 1
    assert {"closed_open_pieces", "united_pieces"} <= set(obj.repairs)
    assert obj.mesh.volume == pytest.approx(2 * 0.1 * 0.04**2 - 0.04 * 0.04 * 0.04,
                                            rel=1e-9)
    _assert_no_internal_contacts(obj, [_planes(a.vertices), _planes(b.vertices)])


def test_piece_with_duplicate_and_degenerate_faces_unites():
    a = _box((0.1, 0.04, 0.04))
    faces = np.vstack([a.faces, a.faces[:2], [[0, 0, 1], [3, 3, 3]]])  # duplicates, slivers
    messy = trimesh.Trimesh(a.vertices, faces, process=False)
    b = _box((0.04, 0.1, 0.04), (0.03, 0.03, 0.0))
    obj = load_object(trimesh.util.concatenate([messy, b]))
    assert obj.watertight and obj.mesh.body_count == 1
    assert {"dropped_degenerate_faces", "united_pieces"} <= set(obj.repairs)
    _assert_no_internal_contacts(obj, [_planes(a.vertices), _planes(b.vertices)])


def test_coplanar_pieces_a_hair_apart_are_closed_into_one_body():
    """VHACD pieces meant to share a face sit a little apart; the slit's walls would be
    internal faces."""
    from meshgrasp.tolerances import INTERNAL_FACE_PROBE

    gap = 0.01 * INTERNAL_FACE_PROBE * 0.1  # relative to the 0.1 m extent
    a = _box((0.05, 0.05, 0.05))
    b = _box((0.05, 0.05, 0.05), (0.05 + gap, 0.0, 0.0))
    obj = load_object(trimesh.util.concatenate([a, b]))
    assert obj.watertight and obj.mesh.body_count == 1
    assert {"closed_gaps", "united_pieces"} <= set(obj.repairs)
    c = obj.mesh.triangles_center
    assert not np.any((np.abs(c[:, 0] - 0.025) < 0.001) & (np.abs(c[:, 1]) < 0.024)
                      & (np.abs(c[:, 2]) < 0.024))
    # grown by half the probe at most: the volume moves by well under a part in a thousand
    assert obj.mesh.volume == pytest.approx(2 * 0.05**3, rel=1e-3)
    _assert_no_internal_contacts(obj, [_planes(a.vertices), _planes(b.vertices)])


def test_pieces_far_apart_keep_their_exact_shape():
    a = _box((0.05, 0.05, 0.05))
    b = _box((0.05, 0.05, 0.05), (0.06, 0.0, 0.0))
    obj = load_object(trimesh.util.concatenate([a, b]))
    assert obj.mesh.body_count == 2 and obj.repairs == ()
    assert obj.mesh.volume == pytest.approx(2 * 0.05**3, rel=1e-12)


def _ring(r_in=0.02, r_out=0.04, height=0.02):
    ring = trimesh.creation.annulus(r_min=r_in, r_max=r_out, height=height, sections=32)
    assert ring.is_watertight
    return ring


def _inside_ring(points, r_in=0.02, r_out=0.04, height=0.02, margin=0.0):
    r = np.linalg.norm(points[:, :2], axis=1)
    # the 32-gon's inradius bounds the wall from outside
    return ((r > r_in / np.cos(np.pi / 32) + margin) & (r < r_out * np.cos(np.pi / 32) - margin)
            & (np.abs(points[:, 2]) < height / 2 - margin))


def test_closed_non_convex_piece_is_united_exactly():
    ring = _ring()
    bar = _box((0.1, 0.01, 0.01))
    obj = load_object(trimesh.util.concatenate([ring, bar]))
    assert obj.watertight and obj.mesh.body_count == 1 and "united_pieces" in obj.repairs
    c = obj.mesh.triangles_center
    assert not _inside_ring(c, margin=1e-6).any()
    assert not _strictly_inside_box(c, (0.1, 0.01, 0.01), np.zeros(3), 1e-6).any()


def test_open_non_convex_piece_falls_back_to_removing_internal_faces(caplog):
    ring = _ring()
    keep = ring.face_normals[:, 2] < 0.5  # no top: open, and not convex
    open_ring = trimesh.Trimesh(ring.vertices, ring.faces[keep], process=False)
    ext, centre = (0.03, 0.03, 0.03), np.array([0.03, 0.0, 0.0])  # straddles the wall
    with caplog.at_level(logging.WARNING, logger="meshgrasp"):
        obj = load_object(trimesh.util.concatenate([open_ring, _box(ext, centre)]))
    assert any("could not unite" in r.getMessage() for r in caplog.records)
    assert "removed_internal_faces" in obj.repairs and not obj.watertight
    c = obj.mesh.triangles_center
    assert not _strictly_inside_box(c, ext, centre, 1e-6).any()
    assert len(obj.mesh.faces) > 0.5 * len(open_ring.faces)  # the rest of the ring stays


def test_failed_union_removes_internal_faces_with_a_warning(monkeypatch, caplog):
    import meshgrasp.repair as repair

    def fail(pieces):
        raise RuntimeError("simulated manifold failure")

    monkeypatch.setattr(repair, "_manifold_union", fail)
    a = _box((0.1, 0.04, 0.04))
    b = _box((0.04, 0.1, 0.04), (0.03, 0.03, 0.0))
    with caplog.at_level(logging.WARNING, logger="meshgrasp"):
        obj = load_object(trimesh.util.concatenate([a, b]))
    assert any("simulated manifold failure" in r.getMessage() for r in caplog.records)
    assert "removed_internal_faces" in obj.repairs and "united_pieces" not in obj.repairs
    assert not obj.watertight
    _assert_no_internal_contacts(obj, [_planes(a.vertices), _planes(b.vertices)])


def test_repairs_name_what_was_changed():
    assert load_object(_box()).repairs == ()
    inverted = _box()
    inverted.invert()
    assert load_object(inverted).repairs == ("fixed_winding",)
    seams = _box()
    seams.unmerge_vertices()
    assert load_object(seams).repairs == ("merged_vertices",)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(2, 6))
def test_random_convex_pieces_leave_no_internal_face(seed, count):
    """VHACD-like input: hulls of random point clouds, overlapping, touching or apart."""
    rng = np.random.default_rng(seed)
    hulls = []
    for _ in range(count):
        centre = rng.uniform(-0.03, 0.03, 3)
        hulls.append(trimesh.convex.convex_hull(centre + rng.uniform(-0.02, 0.02, (12, 3))))
    obj = load_object(trimesh.util.concatenate(hulls))
    assert obj.watertight
    _assert_no_internal_contacts(obj, [_planes(h.vertices) for h in hulls])
