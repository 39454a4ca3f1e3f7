"""The load stage's shortcuts (issue 25) find what the trimesh calls they replace find.

Each shortcut skips or re-implements one step of the repair of a VHACD piece soup; the
grasp files of a run must stay byte for byte the same, so each is checked against the
step it stands in for.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import meshgrasp.mesh._union as union
from meshgrasp.mesh.repair import _wound_outward, repair_mesh


def _variants(mesh: trimesh.Trimesh, rng: np.random.Generator):
    """Faces of ``mesh`` and of broken copies: a face missing, repeated, reversed in a
    second copy, or with a collapsed corner."""
    faces = np.asarray(mesh.faces, dtype=np.int64)
    yield faces
    yield faces[rng.permutation(len(faces))[:-1]]
    yield np.vstack([faces, faces[:1]])
    yield np.vstack([faces, faces[:3, ::-1]])
    collapsed = faces.copy()
    collapsed[rng.integers(len(faces)), 1] = collapsed[rng.integers(len(faces)), 0]
    yield collapsed
    yield faces[:0]


@pytest.mark.parametrize("shape", ["box", "sphere", "two_boxes"])
def test_watertight_agrees_with_trimesh(shape):
    meshes = {"box": trimesh.creation.box(), "sphere": trimesh.creation.icosphere(1),
              "two_boxes": trimesh.util.concatenate([
                  trimesh.creation.box(), trimesh.creation.box().apply_translation([2, 0, 0])])}
    mesh = meshes[shape]
    found = []
    for faces in _variants(mesh, np.random.default_rng(3)):
        # trimesh calls a mesh without faces watertight; every caller asked for some face
        expected = len(faces) > 0 and trimesh.Trimesh(mesh.vertices, faces,
                                                      process=False).is_watertight
        assert union._watertight(faces, len(mesh.vertices)) is expected
        labels = union._closed_labels(faces, len(mesh.vertices))
        assert (labels is not None) is expected
        if expected:  # trimesh's bodies across edges, numbered as they may be
            fresh = trimesh.Trimesh(mesh.vertices, faces, process=False)
            theirs = trimesh.graph.connected_component_labels(fresh.face_adjacency,
                                                              node_count=len(faces))
            pairs = set(zip(labels.tolist(), theirs.tolist(), strict=True))
            assert len(pairs) == len(set(labels.tolist())) == len(set(theirs.tolist()))
        found.append(expected)
    assert found[0] and not all(found)  # both answers were checked


def test_closed_each_is_each_piece_watertight():
    rng = np.random.default_rng(4)
    box, sphere = trimesh.creation.box(), trimesh.creation.icosphere(1)
    pieces = [trimesh.Trimesh(m.vertices, f, process=False)
              for m in (box, sphere) for f in _variants(m, rng)]
    expected = [union._watertight(np.asarray(p.faces), len(p.vertices)) for p in pieces]
    assert union._closed_each(pieces) == expected
    assert any(expected) and not all(expected)
    assert union._closed_each([]) == []


def test_wound_outward_only_where_fix_normals_changes_nothing():
    box = trimesh.creation.box()
    inverted = box.copy()
    inverted.invert()
    two = trimesh.util.concatenate([box, inverted.copy().apply_translation([3, 0, 0])])
    flipped_one = box.copy()
    faces = np.array(flipped_one.faces)
    faces[0] = faces[0, ::-1]
    flipped_one = trimesh.Trimesh(box.vertices, faces, process=False)
    cases = {"outward": (box, True), "inverted": (inverted, False),
             "one body inverted": (two, False), "one face flipped": (flipped_one, False),
             "open": (trimesh.Trimesh(box.vertices, box.faces[:-1], process=False), False)}
    for name, (mesh, expected) in cases.items():
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
        fixed = mesh.copy()
        trimesh.repair.fix_normals(fixed, multibody=True)
        unchanged = np.array_equal(fixed.faces, mesh.faces)
        assert _wound_outward(mesh) is expected, name
        if expected:
            assert unchanged, name


def test_hull_mesh_numbers_the_used_points_in_increasing_order():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(60, 3))
    shell, planes = union._hull(points)
    from scipy.spatial import ConvexHull

    used = np.unique(ConvexHull(points).simplices)
    np.testing.assert_array_equal(shell.vertices, points[used])
    mesh = shell.to_trimesh()
    assert mesh.is_watertight and mesh.volume > 0  # outward
    # every face lies on one of the facet planes (n . x + d = 0)
    dist = np.abs(mesh.triangles_center @ planes[:, :3].T + planes[:, 3]).min(axis=1)
    assert dist.max() < 1e-12


def test_grown_solid_uses_one_icosahedron_per_process():
    union._icosahedron.cache_clear()
    box = trimesh.creation.box()
    solid = union._solid_piece(union._Shell.of_mesh(box))
    assert solid is not None and solid.planes is not None
    a = union._grown(solid, 0.01)
    b = union._grown(solid, 0.01)
    assert union._icosahedron.cache_info().misses == 1
    np.testing.assert_array_equal(a.mesh.vertices, b.mesh.vertices)
    # grown by at least the step and at most 1.26 times it in every direction
    extents = np.ptp(a.mesh.bounds, axis=0)
    assert np.all(extents >= box.extents + 0.02 - 1e-12)
    assert np.all(extents <= box.extents + 2 * 1.26 * 0.01)


def test_united_pieces_skip_the_winding_fix(monkeypatch):
    """Two overlapping boxes: the union is wound outward, fix_normals is not called, and
    the repair reports no winding fix."""
    calls = []
    monkeypatch.setattr(trimesh.repair, "fix_normals", lambda *a, **k: calls.append(a))
    pieces = trimesh.util.concatenate([trimesh.creation.box(),
                                       trimesh.creation.box().apply_translation([0.5, 0, 0])])
    mesh, repairs = repair_mesh(pieces.vertices, pieces.faces)
    assert "united_pieces" in repairs and "fixed_winding" not in repairs
    assert calls == []
    assert mesh.is_watertight and mesh.volume == pytest.approx(1.5)


def _soup_of_pieces(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of six pieces that keep their own vertices: boxes with UV-split
    corners (positions repeated), one with a repeated face, one with a sliver face, one
    without area, and the pieces' vertices interleaved in the array."""
    parts, offset = [], 0
    for k in range(6):
        box = trimesh.creation.box(extents=rng.uniform(0.5, 1.5, 3))
        v = np.vstack([box.vertices, box.vertices[:3]]) + [2.0 * k, 0, 0]
        f = np.asarray(box.faces, dtype=np.int64).copy()
        f[:2][f[:2] < 3] += 8  # two faces use the split copies of corners 0-2
        if k == 1:
            f = np.vstack([f, f[4:5, ::-1]])  # a repeated face
        if k == 2:
            v = np.vstack([v, v[0] + 1e-10])
            f = np.vstack([f, [[0, 1, len(v) - 1]]])  # a sliver thinner than tol.merge
        if k == 3:
            v = v.copy()
            v[:] = v[0]  # no area at all
        parts.append((v, f + offset))
        offset += len(v)
    vertices = np.vstack([v for v, _ in parts])
    faces = np.vstack([f for _, f in parts])
    shuffle = rng.permutation(len(vertices))  # interleave the pieces' vertices
    where = np.argsort(shuffle)
    return vertices[shuffle], where[faces[rng.permutation(len(faces))]]


def test_merged_pieces_are_each_piece_merged_alone():
    from meshgrasp.mesh._seams import _merged, _merged_pieces

    vertices, faces = _soup_of_pieces(np.random.default_rng(11))
    labels = union._index_components(faces, len(vertices))
    assert labels.max() == 5
    expected = []
    for k in range(labels.max() + 1):
        f = faces[labels == k]
        tri = vertices[f]
        if np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]),
                          axis=1).sum() > 0:
            expected.append(_merged(vertices, f))
    found = _merged_pieces(vertices, faces, labels)
    assert len(found) == len(expected) == 5
    for (v, f), b in zip(found, expected, strict=True):
        assert v.dtype == b.vertices.dtype and f.dtype == b.faces.dtype
        np.testing.assert_array_equal(v, b.vertices)
        np.testing.assert_array_equal(f, b.faces)
    # the merge joined the split corners, and the odd pieces lost their odd faces
    assert sorted(len(f) for _, f in found) == [12] * 5


@pytest.mark.parametrize("shape", ["hull", "sliver"])
def test_shell_reads_what_trimesh_reads_of_the_same_arrays(shape):
    rng = np.random.default_rng(7)
    if shape == "hull":
        shell, _ = union._hull(rng.normal(size=(40, 3)))
    else:  # a face without a normal and an unused vertex
        box = trimesh.creation.box()
        vertices = np.vstack([box.vertices, [[5.0, 5.0, 5.0]]])
        faces = np.vstack([box.faces, [[0, 0, 1]]])
        shell = union._Shell.of_mesh(trimesh.Trimesh(vertices, faces, process=False))
    mesh = trimesh.Trimesh(shell.vertices, shell.faces, process=False)
    for name in ("bounds", "triangles", "face_normals"):
        expected = np.asarray(getattr(mesh, name))
        found = getattr(shell, name)
        assert found.dtype == expected.dtype and np.array_equal(found, expected), name
    assert shell.area == mesh.area
    if shape == "sliver":
        assert (shell.bounds[1] < 5.0).all()  # the unused vertex is outside the bounds


def test_has_slivers_agrees_with_trimesh():
    """Slivers by trimesh's own calls (``nondegenerate_faces(height=tol.merge)`` and
    ``triangles_cross``): a clean box, a face lower than tol.merge, a face with an edge
    shorter than it, and a face too small for a normal."""
    from trimesh.constants import tol

    box = trimesh.creation.box()
    cases = {"clean": [], "low": [[0.0, 0, 0], [1, 0, 0], [0.5, 0.3 * tol.merge, 0]],
             "short edge": [[0.0, 0, 0], [0.3 * tol.merge, 0, 0], [0, 1, 0]],
             "no normal": [[0.0, 0, 0], [2e-7, 0, 0], [0, 2e-7, 0]]}
    for name, extra in cases.items():
        vertices = np.vstack([box.vertices, np.reshape(extra, (-1, 3))])
        faces = np.vstack([box.faces, [[8, 9, 10]]] if extra else [box.faces])
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        expected = bool(not mesh.nondegenerate_faces(height=tol.merge).all()
                        or (np.linalg.norm(mesh.triangles_cross, axis=1) <= tol.zero).any())
        assert union._has_slivers(vertices, np.asarray(faces, dtype=np.int64)) is expected, name
        assert expected is (name != "clean"), name
