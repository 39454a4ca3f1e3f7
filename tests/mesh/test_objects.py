"""load_object: reading, validation, scale, mass properties, formats (the repair
pipeline itself is tested through load_object in tests/mesh/test_repair.py)."""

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

from meshgrasp.mesh.objects import GraspObject, load_object
from meshgrasp.tolerances import SURFACE_TOL


def _box(extents=(0.1, 0.2, 0.3), centre=(0.0, 0.0, 0.0)) -> trimesh.Trimesh:
    m = trimesh.creation.box(extents)
    m.apply_translation(centre)
    return m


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
    # 6 cm across: within the opening, no narrowest-width search (0.15 s at 10 cm)
    sphere = load_object(trimesh.creation.icosphere(subdivisions=3, radius=0.03))
    np.testing.assert_allclose(sphere.center_of_mass, 0.0, atol=1e-9)
    assert sphere.characteristic_length == pytest.approx(0.03)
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


# --- seams and open meshes ----------------------------------------------------------------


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


@pytest.mark.parametrize("ext", ["obj", "stl", "ply", "off", "glb", "gltf", "dae", "3mf"])
def test_every_format_trimesh_reads_loads(tmp_path, ext):
    from meshgrasp.dataset.objectsets import MESH_SUFFIXES

    assert f".{ext}" in MESH_SUFFIXES  # what a folder of objects picks up
    path = tmp_path / f"thing.{ext}"
    if ext == "gltf":  # a .gltf beside its buffer files (trimesh's path export leaks a handle)
        for name, data in _box().export(file_type="gltf").items():
            (tmp_path / ("thing.gltf" if name == "model.gltf" else name)).write_bytes(data)
    else:
        _box().export(path)
    obj = load_object(path)
    # COLLADA stores float32 vertices
    assert obj.mesh.volume == pytest.approx(0.1 * 0.2 * 0.3, rel=1e-6)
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


@pytest.mark.slow
def test_broken_meshes_never_reach_native_code(tmp_path):
    """With decompose=True (CoACD aborts on such input), each raises ValueError in a child
    process that then exits normally."""
    script = textwrap.dedent(f"""
        import numpy as np, trimesh
        from meshgrasp.mesh.objects import load_object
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


@pytest.mark.parametrize("name, text, why", [
    ("empty.obj", "", "the mesh is empty: 0 vertices, 0 faces"),
    ("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "NaN"),
    ("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "no surface area"),
])
def test_a_bad_mesh_file_is_named_in_the_error(tmp_path, name, text, why):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(ValueError) as caught:
        load_object(path)
    assert str(caught.value).startswith(f"mesh file {str(path)!r}: ")
    assert why in str(caught.value)


def test_a_bad_in_memory_mesh_names_no_file():
    with pytest.raises(ValueError, match="^the mesh is empty: 0 vertices, 0 faces$"):
        load_object(trimesh.Trimesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64),
                                    process=False))


def test_a_mesh_in_millimetres_warns_with_the_scale_to_use(caplog):
    cube_mm = trimesh.creation.box(extents=(50.0, 50.0, 50.0))
    with caplog.at_level("WARNING", logger="meshgrasp"):
        load_object(cube_mm)
    assert "scale=0.001" in caplog.text and "millimetres" in caplog.text


def test_a_mesh_in_metres_loads_without_a_units_warning(caplog):
    with caplog.at_level("WARNING", logger="meshgrasp"):
        load_object(trimesh.creation.box(extents=(0.05, 0.05, 0.05)))
    assert "unusual size" not in caplog.text


# --- micrometre meshes (issue 8) ----------------------------------------------------------

def _micro_gripper():
    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper

    return ParallelJawGripper(max_width=2e-5, finger_length=1e-5, finger_width=5e-6,
                              finger_thickness=2e-6, contact_depth=4e-6, palm_length=4e-5,
                              palm_width=1.5e-5, palm_depth=1e-5)


def test_a_10_micrometre_box_samples_unit_inward_normals(caplog):
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps, sample_contacts

    with caplog.at_level(logging.ERROR):  # its size draws a units warning, rightly
        obj = load_object(_box((1e-5, 1e-5, 1e-5)))
    assert obj.watertight and obj.mesh.volume == pytest.approx(1e-15, rel=1e-9)
    points, normals = sample_contacts(obj, 200, rng=0)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)
    # the inward normal of a box face is minus the axis the point lies farthest along
    axis = np.argmax(np.abs(points), axis=1)
    expected = np.zeros_like(points)
    expected[np.arange(len(points)), axis] = -np.sign(points[np.arange(len(points)), axis])
    np.testing.assert_allclose(normals, expected, atol=1e-9)
    grasps = sample_antipodal_grasps(obj, _micro_gripper(), 5, rng=0)
    assert len(grasps) == 5
    np.testing.assert_allclose(np.linalg.norm(grasps.normals, axis=2), 1.0, rtol=1e-12)
    # opposite faces 10 um apart, the axis inside both friction cones (mu = 0.5)
    assert np.all((grasps.widths > 1e-5 * (1 - 1e-6))
                  & (grasps.widths < 1e-5 * np.sqrt(1 + 0.5**2)))


def test_a_finely_tessellated_micrometre_mesh_is_refused_clearly():
    """12,288 triangles of 4.9e-14 m^2 on a 10 um box: trimesh gives every one a zero
    normal, so sample_contacts returned zero normals and every ray passed through."""
    box = _box((1e-5, 1e-5, 1e-5))
    for _ in range(5):
        box = box.subdivide()
    assert not np.linalg.norm(box.face_normals, axis=1).any()
    with pytest.raises(ValueError, match=r"triangles are too small: 12288 of its 12288 "
                       r"faces .* 1e-05 m across.*scale"):
        load_object(box)
    # in millimetres, the same file loads
    assert load_object(box, scale=1000.0).watertight


@pytest.mark.parametrize("size", [1e-9, 1e-6, 1.0, 1e6, 1e9])
def test_sampler_face_normals_are_unit_at_any_scale(size):
    from meshgrasp.mesh.surface import _face_normals

    rng = np.random.default_rng(0)
    mesh = trimesh.Trimesh(rng.normal(size=(30, 3)) * size,
                           np.arange(30).reshape(10, 3), process=False)
    normals = _face_normals(mesh, np.arange(10))
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)
    unit = trimesh.Trimesh(mesh.vertices / size, mesh.faces, process=False).face_normals
    np.testing.assert_allclose(normals, unit, atol=1e-9)


# --- unreadable files and flat meshes (issue 8) -------------------------------------------

@pytest.mark.parametrize("ext", ["obj", "stl", "off", "ply", "glb"])
def test_random_bytes_are_named_as_no_mesh_not_as_a_missing_module(tmp_path, ext):
    """Random bytes ended in "No module named 'charset_normalizer'" (trimesh looking for
    the text encoding of bytes that are no text)."""
    path = tmp_path / f"noise.{ext}"
    path.write_bytes(np.random.default_rng(7).bytes(3000))
    with pytest.raises(ValueError) as info:
        load_object(path)
    message = str(info.value)
    assert message.startswith(f"could not read {str(path)!r} as a mesh: ")
    assert "charset_normalizer" not in message and "module" not in message
    assert ext.upper() in message


def _flat_square(centre_vertex: bool) -> trimesh.Trimesh:
    v = [[0.0, 0, 0], [0.05, 0, 0], [0.05, 0.05, 0], [0, 0.05, 0]]
    f = [[0, 1, 2], [0, 2, 3]]
    if centre_vertex:
        v.append([0.02, 0.03, 0.0])
        f = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    return trimesh.Trimesh(np.array(v), np.array(f), process=False)


@pytest.mark.parametrize("centre_vertex", [False, True])
def test_flat_plane_loads_open_with_its_limits_stated_and_no_warning(centre_vertex, caplog):
    """trimesh's hull of a flat mesh divides by its zero volume: a RuntimeWarning leaked.
    Open meshes load (with a logged warning); so does a flat one, with what it lacks."""
    import warnings

    from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
    from meshgrasp.sampling.antipodal import sample_antipodal_grasps, sample_contacts

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with caplog.at_level(logging.WARNING, logger="meshgrasp"):
            obj = load_object(_flat_square(centre_vertex))
        _, normals = sample_contacts(obj, 20, rng=0)
        grasps = sample_antipodal_grasps(obj, ParallelJawGripper(), 2, rng=0,
                                         max_samples=200)
    assert not [str(w.message) for w in caught]
    assert not obj.watertight and obj.parts == () and obj.center_of_mass_method == "surface"
    messages = " ".join(r.getMessage() for r in caplog.records)
    assert "flat" in messages and "antipodal grasps" in messages
    np.testing.assert_allclose(np.abs(normals), [[0.0, 0.0, 1.0]] * 20)
    assert len(grasps) == 0


def test_an_unused_nan_vertex_is_dropped_not_passed_on():
    """An unreferenced NaN vertex passed the check and reached trimesh's vertex merge (a
    RuntimeWarning: invalid value encountered in cast)."""
    box = _box((0.05, 0.05, 0.05))
    vertices = np.vstack([box.vertices, [[np.nan, np.inf, 0.0]]])
    obj = load_object(trimesh.Trimesh(vertices, box.faces, process=False))
    assert obj.watertight and len(obj.mesh.vertices) == 8
    assert obj.mesh.volume == pytest.approx(0.05**3, rel=1e-12)


def test_coordinates_beyond_trimeshs_merge_grid_are_refused_with_the_scale():
    """trimesh merges vertices on a 1e-8 m grid of 64-bit integers: at 1e11 m the cast
    overflowed (a RuntimeWarning) instead of an answer."""
    with pytest.raises(ValueError, match=r"coordinates are too large: up to 5e\+10 m after "
                       r"scale=1e\+12.*scale"):
        load_object(_box((0.1, 0.1, 0.1)), scale=1e12)
