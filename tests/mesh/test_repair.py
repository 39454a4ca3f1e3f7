"""The repair pipeline (meshgrasp.mesh.repair): through load_object, as users meet it, and
repair_mesh directly."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

from meshgrasp.mesh.objects import load_object
from meshgrasp.mesh.repair import repair_mesh
from meshgrasp.tolerances import UNION_SLIVER_TOL


def _box(extents=(0.1, 0.2, 0.3), centre=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    m = trimesh.creation.box(extents)
    m.apply_translation(centre)
    return m


def _strictly_inside_box(points, extents, centre, margin):
    half = np.asarray(extents) / 2.0 - margin
    return np.all(np.abs(np.asarray(points) - centre) < half, axis=1)


# --- repair_mesh itself -----------------------------------------------------------------

def test_repair_mesh_returns_a_new_mesh_and_leaves_its_inputs_alone():
    box = _box()
    box.invert()
    vertices = np.array(box.vertices, dtype=np.float64)
    faces = np.array(box.faces, dtype=np.int64)
    v0, f0 = vertices.copy(), faces.copy()
    mesh, repairs = repair_mesh(vertices, faces)
    assert isinstance(mesh, trimesh.Trimesh) and repairs == ("fixed_winding",)
    assert mesh.volume == pytest.approx(0.1 * 0.2 * 0.3)
    np.testing.assert_array_equal(vertices, v0)
    np.testing.assert_array_equal(faces, f0)
    assert not np.shares_memory(mesh.faces, faces)


def test_repair_mesh_is_what_load_object_records():
    pieces = trimesh.util.concatenate([_box((0.1, 0.04, 0.04)),
                                       _box((0.04, 0.1, 0.04), (0.03, 0.03, 0.0))])
    mesh, repairs = repair_mesh(np.array(pieces.vertices), np.array(pieces.faces))
    obj = load_object(pieces)
    assert repairs == obj.repairs == ("merged_vertices", "united_pieces")
    np.testing.assert_array_equal(mesh.vertices, obj.mesh.vertices)
    np.testing.assert_array_equal(mesh.faces, obj.mesh.faces)


def test_sliver_that_merges_away_raises():
    """Positive area passes load_object's check; the sliver's height (1e-10) is below
    trimesh's merge tolerance, so no face is left."""
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 1e-10, 0.0]])
    with pytest.raises(ValueError, match="no surface area after merging"):
        repair_mesh(vertices, np.array([[0, 1, 2]]))


def test_fallback_warning_names_the_repair_logger(caplog):
    ring = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.02, sections=32)
    open_ring = trimesh.Trimesh(ring.vertices, ring.faces[ring.face_normals[:, 2] < 0.5],
                                process=False)
    both = trimesh.util.concatenate([open_ring, _box((0.03, 0.03, 0.03), (0.03, 0.0, 0.0))])
    with caplog.at_level(logging.WARNING, logger="meshgrasp.mesh.repair"):
        _, repairs = repair_mesh(np.array(both.vertices), np.array(both.faces))
    assert repairs == ("removed_internal_faces",)
    assert [r.name for r in caplog.records if "could not unite" in r.getMessage()] == [
        "meshgrasp.mesh.repair"]

# --- winding, overlapping and touching pieces -------------------------------------------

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
    # 80 faces, 6 cm across (within the opening: no narrowest-width search), a third flipped
    mesh = trimesh.creation.icosphere(subdivisions=1, radius=0.03)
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


@pytest.mark.slow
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


@pytest.mark.slow  # a union in each of its examples (quick: the two-box tests above)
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
    # a union with slivers is simplified, moving its surfaces by at most
    # UNION_SLIVER_TOL of its extent (boxes 6e-9 m out of line have such slivers)
    moved = UNION_SLIVER_TOL * float(np.ptp(obj.mesh.vertices, axis=0).max())
    assert abs(obj.mesh.volume - union) <= 1e-9 * union + moved * obj.mesh.area
    c = obj.mesh.triangles_center
    assert not _strictly_inside_box(c, ext_a, np.zeros(3), max(1e-9, moved)).any()
    assert not _strictly_inside_box(c, ext_b, cen_b, max(1e-9, moved)).any()


def test_boxes_a_hair_out_of_line_unite_within_the_sliver_tolerance():
    """Found by hypothesis: equal boxes 5.6e-9 m apart in z leave a sliver the union
    simplification removes; the result is their union to within that tolerance."""
    ext = np.full(3, 0.0625)
    cen_b = np.array([0.0, 0.0, 5.58793545e-09])
    obj = load_object(trimesh.util.concatenate([_box(ext), _box(ext, cen_b)]))
    assert obj.watertight and obj.mesh.body_count == 1
    assert obj.mesh.volume == pytest.approx(0.0625**3, rel=1e-6)


def test_repairs_name_what_was_changed():
    assert load_object(_box()).repairs == ()
    inverted = _box()
    inverted.invert()
    assert load_object(inverted).repairs == ("fixed_winding",)
    seams = _box()
    seams.unmerge_vertices()
    assert load_object(seams).repairs == ("merged_vertices",)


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
    from meshgrasp.sampling.antipodal import sample_contacts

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
    import meshgrasp.mesh._union as union

    def fail(pieces):
        raise RuntimeError("simulated manifold failure")

    monkeypatch.setattr(union, "_manifold_union", fail)
    a = _box((0.1, 0.04, 0.04))
    b = _box((0.04, 0.1, 0.04), (0.03, 0.03, 0.0))
    with caplog.at_level(logging.WARNING, logger="meshgrasp"):
        obj = load_object(trimesh.util.concatenate([a, b]))
    assert any("simulated manifold failure" in r.getMessage() for r in caplog.records)
    assert "removed_internal_faces" in obj.repairs and "united_pieces" not in obj.repairs
    assert not obj.watertight
    _assert_no_internal_contacts(obj, [_planes(a.vertices), _planes(b.vertices)])


def _random_hulls(seed, count, spread=0.03):
    """``count`` hulls of 12 random points each, 4 cm wide, centres within ``spread`` metres
    of the origin along each axis."""
    rng = np.random.default_rng(seed)
    hulls = []
    for _ in range(count):
        centre = rng.uniform(-spread, spread, 3)
        hulls.append(trimesh.convex.convex_hull(centre + rng.uniform(-0.02, 0.02, (12, 3))))
    return hulls


@pytest.mark.slow  # a union in each of its examples (quick: the three hulls below)
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), count=st.integers(2, 6))
def test_random_convex_pieces_leave_no_internal_face(seed, count):
    """VHACD-like input: hulls of random point clouds, overlapping, touching or apart."""
    hulls = _random_hulls(seed, count)
    obj = load_object(trimesh.util.concatenate(hulls))
    assert obj.watertight
    _assert_no_internal_contacts(obj, [_planes(h.vertices) for h in hulls])


def test_three_overlapping_convex_hulls_unite_without_internal_faces():
    hulls = _random_hulls(0, 3, spread=0.01)
    obj = load_object(trimesh.util.concatenate(hulls))
    assert obj.watertight and obj.mesh.body_count == 1 and "united_pieces" in obj.repairs
    _assert_no_internal_contacts(obj, [_planes(h.vertices) for h in hulls])


# --- duplicate faces (issue 8) ------------------------------------------------------------

@pytest.mark.parametrize("winding", ["same", "reversed"])
def test_repeated_faces_go_before_pieces_are_united(winding, caplog):
    """A 5 cm box with 4 of its 12 faces repeated (either winding): the repeats broke edge
    adjacency into 9 'pieces', the union fell back to cutting, and the box came out open
    with 14 faces and its centre of mass 1 mm off."""
    box = _box((0.05, 0.05, 0.05))
    extra = box.faces[:4] if winding == "same" else box.faces[:4, ::-1]
    messy = trimesh.Trimesh(box.vertices, np.vstack([box.faces, extra]), process=False)
    with caplog.at_level(logging.WARNING, logger="meshgrasp"):
        obj = load_object(messy)
    assert not caplog.records
    assert obj.watertight and len(obj.mesh.faces) == 12
    assert "dropped_duplicate_faces" in obj.repairs
    assert "removed_internal_faces" not in obj.repairs
    np.testing.assert_allclose(obj.center_of_mass, 0.0, atol=1e-15)
    assert obj.mesh.volume == pytest.approx(0.05**3, rel=1e-12)


def test_united_pieces_a_hair_out_of_line_leave_no_slivers_and_reload_closed():
    """Two overlapping bars whose vertices are jittered by 1e-7 of the extent (float
    noise of a file): the union kept up to 36 slivers (heights under 1e-8 m, no trimesh
    normal) that let rays through, and loading its own mesh again came out open."""
    from trimesh.constants import tol

    a = _box((0.06, 0.02, 0.02))
    b = _box((0.02, 0.06, 0.02), (0.02, 0.02, 0.0))
    both = trimesh.util.concatenate([a, b])
    for seed in (122, 125):
        rng = np.random.default_rng(seed)
        jittered = trimesh.Trimesh(both.vertices + rng.normal(scale=6e-9, size=(16, 3)),
                                   both.faces, process=False)
        obj = load_object(jittered)
        assert obj.watertight and "united_pieces" in obj.repairs
        assert obj.mesh.nondegenerate_faces(height=tol.merge).all()
        assert np.linalg.norm(obj.mesh.face_normals, axis=1).min() > 0.5
        union = 2 * 0.06 * 0.02**2 - 0.02**3
        assert obj.mesh.volume == pytest.approx(union, rel=1e-4)
        again = load_object(obj.mesh)
        assert again.watertight and again.mesh.volume == pytest.approx(obj.mesh.volume,
                                                                       rel=1e-9)


def test_a_sliver_whose_corners_stay_apart_is_kept_so_the_mesh_stays_closed():
    """A face thinner than trimesh's merge tolerance (1e-8 m) closing a T-junction: trimesh
    calls it degenerate, and dropping it opened the box."""
    box = _box((0.05, 0.05, 0.05))
    v, f = np.array(box.vertices), np.array(box.faces)
    edges = {}
    for i, face in enumerate(f):
        for k in range(3):
            edges[(face[k], face[(k + 1) % 3])] = (i, face[(k + 2) % 3])
    (a, b), (f1, _) = next(iter(edges.items()))
    f2, d = edges[(b, a)]
    mid = 0.5 * (v[a] + v[b]) + 5e-9 * (0.5 * (v[a] + v[b]) / np.linalg.norm(v[a] + v[b]))
    m = len(v)
    faces = np.vstack([np.delete(f, f2, axis=0), [[b, m, d], [m, a, d], [b, a, m]]])
    closed = trimesh.Trimesh(np.vstack([v, mid]), faces, process=False)
    assert closed.is_watertight and not closed.nondegenerate_faces().all()
    obj = load_object(closed)
    assert obj.watertight and len(obj.mesh.faces) == 14
    assert obj.mesh.volume == pytest.approx(0.05**3, rel=1e-6)


def test_the_wall_two_closed_bodies_share_goes_with_both_its_copies():
    """Two cubes sharing the vertices and the two triangles of a face (as a voxel or FEM
    export writes them): the shared wall is inside their union."""
    cube = _box((0.05, 0.05, 0.05), (0.025, 0.0, 0.0))
    v = np.vstack([cube.vertices, cube.vertices - [0.05, 0.0, 0.0]])
    left = np.array(cube.faces) + len(cube.vertices)
    # the left cube's +x face is the right cube's -x face: reuse its vertices and triangles
    index = {tuple(np.round(p, 9)): i for i, p in enumerate(v[:8])}
    remap = np.array([index.get(tuple(np.round(p, 9)), i) for i, p in enumerate(v)])
    left = remap[left]
    wall = np.isclose(cube.triangles_center[:, 0], 0.0)
    left_wall = np.isclose(v[left].mean(axis=1)[:, 0], 0.0)
    assert wall.sum() == left_wall.sum() == 2
    left[left_wall] = cube.faces[wall][:, ::-1]  # the same two triangles, facing left
    faces = np.vstack([cube.faces, left])
    assert trimesh.Trimesh(v, faces, process=False).unique_faces().sum() == 22
    obj = load_object(trimesh.Trimesh(v, faces, process=False))
    assert obj.watertight and obj.mesh.body_count == 1
    assert obj.mesh.volume == pytest.approx(2 * 0.05**3, rel=1e-12)
    assert not np.isclose(obj.mesh.triangles_center[:, 0], 0.0).any()  # no wall inside


def test_an_enclosed_cavity_of_the_union_is_filled_not_turned_into_a_solid():
    """Six overlapping slabs enclose a void: manifold's union has the cavity's walls, and
    the winding fix turned them into a solid cube inside the box."""
    slabs = []
    for axis in range(3):
        ext = [0.1, 0.1, 0.1]
        ext[axis] = 0.01
        for side in (-1, 1):
            centre = [0.0, 0.0, 0.0]
            centre[axis] = side * 0.045
            slabs.append(_box(ext, centre))
    obj = load_object(trimesh.util.concatenate(slabs))
    assert obj.watertight and obj.mesh.body_count == 1 and "united_pieces" in obj.repairs
    assert obj.mesh.volume == pytest.approx(0.1**3, rel=1e-9)
    assert np.abs(obj.mesh.vertices).max(axis=1).min() == pytest.approx(0.05)  # outside only


def test_a_union_that_leaves_faces_too_small_for_trimesh_is_refused_clearly():
    """Two overlapping 20 um spheres: the union cuts their triangles into pieces under
    5e-14 m^2 where they cross, which trimesh gives no normal (rays pass through)."""
    a = trimesh.creation.icosphere(1, radius=1e-5)
    assert np.linalg.norm(a.face_normals, axis=1).min() > 0.5
    b = a.copy()
    b.apply_translation((3e-6, 2e-6, 1e-6))
    with pytest.raises(ValueError, match=r"triangles are too small: \d+ of its \d+ faces .* "
                       r"after uniting its pieces"):
        repair_mesh(np.vstack([a.vertices, b.vertices]),
                    np.vstack([a.faces, b.faces + len(a.vertices)]))
    # the same pair a hundred times larger unites
    mesh, repairs = repair_mesh(100 * np.vstack([a.vertices, b.vertices]),
                                np.vstack([a.faces, b.faces + len(a.vertices)]))
    assert mesh.is_watertight and "united_pieces" in repairs


def test_a_flat_closed_piece_beside_a_solid_loads_without_numpy_warnings():
    # a tetrahedron flattened into a plane is closed with volume 0: trimesh's mass
    # properties divide by it (found on pybullet_data's kiva pod and mini cheetah meshes);
    # the test run turns that warning into an error
    box = trimesh.creation.box((0.04, 0.04, 0.04))
    v = np.array([[0.1, 0.0, 0.0], [0.12, 0.0, 0.0], [0.11, 0.02, 0.0], [0.11, 0.007, 0.0]])
    flat = trimesh.Trimesh(v, [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]], process=False)
    assert flat.is_watertight
    obj = load_object(trimesh.util.concatenate([box, flat]))
    assert obj.mesh.volume == pytest.approx(0.04 ** 3, rel=1e-9)
    alone = load_object(flat)  # no volume: a surface centroid, no warning
    assert np.isfinite(alone.center_of_mass).all()
