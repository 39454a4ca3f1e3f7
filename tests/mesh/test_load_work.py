"""What load_object does for a clean mesh, and when: each expensive step once, the convex
hull and the fcl geometry only when first used, a fast path through repair that changes
nothing (behaviour, not timing: calls are counted with monkeypatched wrappers)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import meshgrasp.mesh.collision as collision
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh.collision import ObjectCollision
from meshgrasp.mesh.objects import load_object


def _counting(monkeypatch, owner, name):
    """Replace ``owner.name`` by a wrapper that counts its calls; returns the counter."""
    calls = []
    original = getattr(owner, name)

    def wrapper(*args, **kwargs):
        calls.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, wrapper)
    return calls


def _torus():
    return trimesh.creation.torus(0.05, 0.02, major_sections=32, minor_sections=16)


def test_fcl_bvh_is_built_on_the_first_collision_query_only(monkeypatch):
    bvh = _counting(monkeypatch, collision, "_bvh")
    mesh = _torus()
    geometry = ObjectCollision(mesh, (), solid="contains")
    assert bvh == []
    body = ParallelJawGripper().body()
    far = np.eye(4)
    far[:3, 3] = (1.0, 0.0, 0.0)
    geometry.in_collision(body, np.stack([np.eye(4), far]))
    geometry.in_collision(body, np.eye(4))
    assert len(bvh) == 1


def test_pickled_collision_builds_its_bvh_on_first_use(monkeypatch):
    import pickle

    geometry = ObjectCollision(_torus(), (), solid="contains")
    bvh = _counting(monkeypatch, collision, "_bvh")
    again = pickle.loads(pickle.dumps(geometry))
    assert bvh == []
    assert again.in_collision(ParallelJawGripper().body(), np.eye(4)).tolist() == [True]
    assert len(bvh) == 1


@pytest.fixture
def clean_obj():
    return load_object(_torus())


def test_convex_hull_is_computed_when_parts_are_first_asked_for(monkeypatch):
    hull = _counting(monkeypatch, trimesh.convex, "convex_hull")
    obj = load_object(_torus())
    assert hull == []
    obj.collision.in_collision(ParallelJawGripper().body(), np.eye(4))
    assert hull == []  # a watertight mesh's collision check needs no hull
    parts = obj.parts
    assert len(hull) == 1 and len(parts) == 1
    assert obj.parts is parts and len(hull) == 1
    assert parts[0].volume == pytest.approx(obj.mesh.convex_hull.volume)


def test_open_mesh_collision_uses_the_hull_computed_once(monkeypatch):
    box = trimesh.creation.box((0.05, 0.05, 0.05))
    open_box = trimesh.Trimesh(box.vertices, box.faces[2:], process=False)
    hull = _counting(monkeypatch, trimesh.convex, "convex_hull")
    obj = load_object(open_box)
    assert not obj.watertight and obj.collision.solid == "parts"
    assert obj.collision.parts == obj.parts and len(obj.parts) == 1
    assert len(hull) == 1


# --- the fast path through repair ---------------------------------------------------------

import meshgrasp.mesh.repair as repair  # noqa: E402


def _box(extents=(0.04, 0.05, 0.06), centre=(0.0, 0.0, 0.0)):
    m = trimesh.creation.box(extents)
    m.apply_translation(centre)
    return m


def _cat(*meshes):
    return trimesh.util.concatenate(list(meshes))


def _boxes(extents, centres) -> trimesh.Trimesh:
    """Boxes of ``extents`` (metres) at each of the (k, 3) ``centres``: the vertices and
    faces of ``_cat`` of k translated ``_box`` meshes (the same arrays), built in one step
    (building 600 trimesh boxes took 0.25 s)."""
    box = trimesh.creation.box(extents)
    centres = np.asarray(centres, dtype=float).reshape(-1, 3)
    vertices = (box.vertices[None] + centres[:, None]).reshape(-1, 3)
    faces = box.faces[None] + len(box.vertices) * np.arange(len(centres))[:, None, None]
    return trimesh.Trimesh(vertices, faces.reshape(-1, 3), process=False)


def _grid(count):
    """(count, 3) centres 1 cm apart in rows of 20 (metres)."""
    i = np.arange(count)
    return np.stack([0.01 * (i % 20), 0.01 * (i // 20), np.zeros(count)], axis=1)


def _sphere(radius=0.03, centre=(0.0, 0.0, 0.0), subdivisions=2):
    m = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    m.apply_translation(centre)
    return m


def _inverted(mesh):
    mesh = mesh.copy()
    mesh.invert()
    return mesh


def _with_duplicate_pair(mesh):
    """The mesh plus a separate face and its reverse: closed and consistently wound by
    edges, but a body of no volume."""
    v = np.vstack([mesh.vertices, [[0.2, 0.0, 0.0], [0.21, 0.0, 0.0], [0.2, 0.01, 0.0]]])
    n = len(mesh.vertices)
    f = np.vstack([mesh.faces, [[n, n + 1, n + 2], [n, n + 2, n + 1]]])
    return trimesh.Trimesh(v, f, process=False)


def _pinched():
    """Two tetrahedra-like boxes sharing one corner vertex index (touching at a point)."""
    a = _box((0.02, 0.02, 0.02), (0.01, 0.01, 0.01))
    b = _box((0.02, 0.02, 0.02), (-0.01, -0.01, -0.01))
    mesh = _cat(a, b)
    mesh.merge_vertices()
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)


CLEAN = {
    "box": lambda: _box(),
    "torus": _torus,
    "sphere": lambda: _sphere(subdivisions=3),
    "two spheres apart": lambda: _cat(_sphere(), _sphere(centre=(0.1, 0.0, 0.0))),
    "300 small boxes apart": lambda: _boxes((0.004,) * 3, _grid(300)),
    "far from the origin": lambda: _box(centre=(1e3, -2e3, 5e2)),
}
NOT_CLEAN = {
    "inverted box": lambda: _inverted(_box()),
    "one inverted sphere of two": lambda: _cat(_sphere(), _inverted(_sphere(centre=(0.1, 0, 0)))),
    "open box": lambda: trimesh.Trimesh(_box().vertices, _box().faces[2:], process=False),
    "overlapping boxes": lambda: _cat(_box(), _box(centre=(0.02, 0.0, 0.0))),
    "sphere in a sphere": lambda: _cat(_sphere(0.03), _sphere(0.01)),
    "boxes a hair apart": lambda: _cat(_box(), _box(centre=(0.04 + 1e-7, 0.0, 0.0))),
    "duplicate face pair": lambda: _with_duplicate_pair(_box()),
    "pinched at a vertex": _pinched,
    "seams of two bodies": lambda: _unmerged(_cat(_box(), _box(centre=(0.1, 0.0, 0.0)))),
    "flipped faces": lambda: _flip_some(_sphere(subdivisions=3)),
    "300 boxes, the last two overlapping": lambda: _boxes(
        (0.004,) * 3, np.vstack([_grid(299), [(0.18 + 0.002, 0.14, 0.0)]])),
}


def _unmerged(mesh):
    mesh = mesh.copy()
    mesh.unmerge_vertices()
    return mesh


def _flip_some(mesh):
    faces = mesh.faces.copy()
    faces[::7] = faces[::7, ::-1]
    return trimesh.Trimesh(mesh.vertices, faces, process=False)


def _full_repair(monkeypatch, mesh):
    """repair_mesh with the fast path switched off."""
    with monkeypatch.context() as m:
        m.setattr(repair, "_clean_solid", lambda *args, **kwargs: None)
        return repair.repair_mesh(np.array(mesh.vertices), np.array(mesh.faces))


@pytest.mark.parametrize("name", [  # 300 bodies: the full repair builds each one's hull
    pytest.param(name, marks=pytest.mark.slow) if name.startswith("300") else name
    for name in sorted(CLEAN)])
def test_clean_mesh_takes_the_fast_path_with_the_full_repairs_result(monkeypatch, name):
    mesh = CLEAN[name]()
    expected, expected_repairs = _full_repair(monkeypatch, mesh)
    got, repairs, clean = repair.repair_with_findings(np.array(mesh.vertices), np.array(mesh.faces))
    assert clean is not None and repairs == expected_repairs == ()
    np.testing.assert_array_equal(got.vertices, expected.vertices)
    np.testing.assert_array_equal(got.faces, expected.faces)
    size = float(np.ptp(expected.vertices, axis=0).max())
    assert clean.volume == pytest.approx(expected.volume, rel=1e-12)
    np.testing.assert_allclose(clean.center_of_mass, expected.center_mass, rtol=0,
                               atol=1e-12 * (size + np.abs(expected.center_mass).max()))
    assert clean.bodies == len(expected.split(only_watertight=False))
    # the flags seeded into trimesh's cache are what trimesh finds itself
    fresh = trimesh.Trimesh(np.array(got.vertices), np.array(got.faces), process=False)
    assert got.is_watertight == fresh.is_watertight
    assert got.is_winding_consistent == fresh.is_winding_consistent


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(NOT_CLEAN))
def test_mesh_that_needs_repair_takes_the_full_path(monkeypatch, name):
    mesh = NOT_CLEAN[name]()
    with warnings.catch_warnings():
        # the full repair of the zero-volume pair divides by its volume inside trimesh
        warnings.simplefilter("ignore", RuntimeWarning)
        expected, expected_repairs = _full_repair(monkeypatch, mesh)
        got, repairs, clean = repair.repair_with_findings(np.array(mesh.vertices),
                                                  np.array(mesh.faces))
    assert clean is None
    assert repairs == expected_repairs
    np.testing.assert_array_equal(got.faces, expected.faces)


@pytest.mark.slow
def test_expected_repairs_of_the_meshes_that_are_not_clean(monkeypatch):
    """The full path changes the NOT_CLEAN meshes (the fast path was right to step aside)
    but for those it only has to look at: an open box stays open, and two bodies sharing
    a vertex are one vertex-connected closed body to it (the fast path steps aside because
    the two bodies across edges touch)."""
    unchanged = []
    for name in sorted(NOT_CLEAN):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # as above
            _, repairs = _full_repair(monkeypatch, NOT_CLEAN[name]())
        if not repairs:
            unchanged.append(name)
    assert unchanged == ["open box", "pinched at a vertex"]


def test_clean_mesh_load_runs_no_repair_step_and_no_trimesh_mass_properties(monkeypatch):
    mesh = _torus()
    counts = {name: _counting(monkeypatch, owner, name) for owner, name in [
        (trimesh.repair, "fix_normals"), (repair, "_unite_bodies"),
        (trimesh.triangles, "mass_properties"), (trimesh.graph, "is_watertight"),
        (trimesh.grouping, "merge_vertices"), (repair, "_edge_bodies"),
        (trimesh.convex, "convex_hull"), (collision, "_bvh")]}
    obj = load_object(mesh)
    assert obj.repairs == () and obj.watertight and obj.center_of_mass_method == "volume"
    assert obj.collision.solid == "contains"  # checks is_watertight: seeded, not recomputed
    assert {k: len(v) for k, v in counts.items()} == {
        "fix_normals": 0, "_unite_bodies": 0, "mass_properties": 0, "is_watertight": 0,
        "merge_vertices": 1, "_edge_bodies": 1, "convex_hull": 0, "_bvh": 0}


def test_bodies_past_one_overlap_block_are_told_apart_by_the_fast_path():
    """300 bodies, past the 256 rows at a time that the bounding-box overlap test compares:
    boxes apart take the fast path with the boxes' own volume and centre of mass (each
    body's own box is left out of every block), and the last two overlapping do not (the
    quick sibling of the slow 300-box cases above, which also run the full repair)."""
    centres = _grid(300)
    mesh = _boxes((0.004,) * 3, centres)
    _, repairs, clean = repair.repair_with_findings(np.array(mesh.vertices), np.array(mesh.faces))
    assert clean is not None and repairs == () and clean.bodies == 300
    assert clean.volume == pytest.approx(300 * 0.004**3, rel=1e-12)
    np.testing.assert_allclose(clean.center_of_mass, centres.mean(axis=0), rtol=0, atol=1e-15)
    overlapping = NOT_CLEAN["300 boxes, the last two overlapping"]()
    assert repair._clean_solid(overlapping, several_bodies=True) is None  # no 2 s union


def test_fast_path_mass_properties_match_trimesh():
    mesh = _cat(_torus(), _sphere(centre=(0.2, 0.05, 0.0)))
    obj = load_object(mesh)
    ref = trimesh.Trimesh(obj.mesh.vertices, obj.mesh.faces, process=False)
    np.testing.assert_allclose(obj.center_of_mass, ref.center_mass, atol=1e-15)
    assert obj.characteristic_length == pytest.approx(
        np.linalg.norm(ref.vertices - ref.center_mass, axis=1).max(), rel=1e-14)



@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), scale=st.floats(1e-3, 1e3),
       count=st.integers(1, 4), spacing=st.floats(0.05, 0.3))
def test_property_fast_path_equals_full_repair(seed, scale, count, spacing):
    """Randomly rotated, moved and scaled clean bodies: the fast path's mesh and repairs are
    the full repair's, and its centre of mass is trimesh's."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    shapes = [_torus, lambda: _sphere(subdivisions=2), lambda: _box()]
    bodies = []
    for i in range(count):
        body = shapes[rng.integers(len(shapes))]()
        pose = np.eye(4)
        pose[:3, :3] = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
        pose[:3, 3] = (i * spacing, 0.0, 0.0)
        body.apply_transform(pose)
        bodies.append(body)
    mesh = _cat(*bodies)
    vertices, faces = np.array(mesh.vertices) * scale, np.array(mesh.faces)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(repair, "_clean_solid", lambda *args, **kwargs: None)
        try:
            expected, expected_repairs = repair.repair_mesh(vertices, faces)
        except ValueError as exc:  # overlapping micro bodies: the union's faces are too small
            refused = exc
        else:
            refused = None
    if refused is not None:  # then the fast path must not take them either
        assert "too small" in str(refused) and count > 1
        with pytest.raises(ValueError, match="too small"):
            repair.repair_with_findings(vertices, faces)
        return
    got, repairs, clean = repair.repair_with_findings(vertices, faces)
    assert repairs == expected_repairs
    np.testing.assert_array_equal(got.faces, expected.faces)
    np.testing.assert_array_equal(got.vertices, expected.vertices)
    if clean is not None:
        size = float(np.ptp(vertices, axis=0).max())
        np.testing.assert_allclose(clean.center_of_mass, expected.center_mass, rtol=0,
                                   atol=1e-12 * size)
    else:  # bodies closer than the spacing they need apart
        assert count > 1 and spacing < 0.15


def _scene(sites: int, spread: float) -> trimesh.Trimesh:
    """Two overlapping 0.5 m boxes at each of ``sites`` random places ``spread`` metres
    wide: a scene of ``2 * sites`` bodies that the repair would unite one by one."""
    corners = np.random.default_rng(0).uniform(0.0, spread, size=(sites, 3))
    return _boxes((0.5, 0.5, 0.5), np.stack([corners, corners + 0.3], axis=1))


def test_a_scene_far_larger_than_the_gripper_is_refused_before_the_repair(monkeypatch):
    import meshgrasp.mesh.objects as objects

    repairs = _counting(monkeypatch, objects, "repair_with_findings")
    with pytest.raises(ValueError, match=r"is 10\d\.\d m across at scale=1 \(1,2\d\d times the "
                       r"gripper's 0\.08 m opening\) and has 600 separate bodies: a scene"):
        load_object(_scene(300, 100.0))
    assert repairs == []  # answered up front: uniting 600 bodies takes minutes


def test_sample_refuses_a_scene_in_one_line(tmp_path, capsys):
    from meshgrasp.cli import main

    path = tmp_path / "scene.obj"
    _scene(300, 100.0).export(path)
    assert main(["sample", str(path), "--count", "5"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "has 600 separate bodies: a scene" in err, err


def test_one_large_body_or_many_small_bodies_in_an_object_are_no_scene(caplog):
    from meshgrasp.mesh._scene_check import check_not_a_scene

    big = trimesh.creation.box(extents=(100.0, 100.0, 100.0))  # a model in other units
    assert load_object(big).watertight
    assert "an unusual size" in caplog.text  # the size warning, as before
    many = _scene(300, 2.0)  # 600 bodies within 3 m: under 100 times a 0.08 m opening
    check_not_a_scene(many.vertices, many.faces, gripper_width=0.08, name="s", scale=1.0)
    soup = _scene(300, 100.0)  # a triangle soup (STL) is no more bodies than its pieces
    soup = trimesh.Trimesh(soup.triangles.reshape(-1, 3),
                           np.arange(3 * len(soup.faces)).reshape(-1, 3), process=False)
    with pytest.raises(ValueError, match="has 600 separate bodies"):
        check_not_a_scene(soup.vertices, soup.faces, gripper_width=0.08, name="s", scale=1.0)
