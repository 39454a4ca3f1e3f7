"""The library gives the same answers with every ray engine: embree through trimesh
(embreex), embree through pyemblite, and trimesh's numpy engine.

embreex has wheels for x86_64 and for Apple silicon on macOS 13+; elsewhere (Linux aarch64)
the library casts through pyemblite where it is installed, else through trimesh's
pure-numpy ``ray_triangle`` engine. These tests force those engines on this machine
(``force_engine``) and compare them with embreex on the same seeds. Tolerance: the
hits are recomputed in float64 on the hit face, so contacts agree to 1e-9 m; a ray through
an edge or vertex may go either way in embree's float32, so counts may differ by 1 % (they
agree exactly on these seeds). The comparisons skip where embreex is not installed; the
analytic ones run on either engine.
"""

from __future__ import annotations

import importlib.util
import json
import pathlib

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from trimesh.ray.ray_triangle import RayMeshIntersector

from meshgrasp.cli import main
from meshgrasp.evaluate.poses import evaluate_poses
from meshgrasp.gripper.jaws import close_jaws
from meshgrasp.gripper.parallel_jaw import ParallelJawGripper
from meshgrasp.mesh import surface as _surface
from meshgrasp.mesh.objects import GraspObject, load_object
from meshgrasp.sampling.antipodal import sample_antipodal_grasps

ASSETS = pathlib.Path(__file__).resolve().parents[2] / "assets"
GRIPPER = ParallelJawGripper()
HAS_EMBREE = importlib.util.find_spec("embreex") is not None
needs_embree = pytest.mark.skipif(not HAS_EMBREE, reason="embreex not installed")
HAS_EMBLITE = importlib.util.find_spec("pyemblite") is not None
# the test extra installs pyemblite on Linux x86_64, so CI runs these
needs_emblite = pytest.mark.skipif(not HAS_EMBLITE, reason="pyemblite not installed (the "
                                   "test extra installs it on Linux x86_64)")
SLOW_ENGINES = ["numpy", pytest.param("pyemblite", marks=needs_emblite)]
COUNT_TOLERANCE = 0.01  # a ray through an edge may go either way in float32
CONTACT_TOLERANCE = 1e-9  # metres: both engines' hits are recomputed in float64


def force_engine(obj_or_mesh, kind, monkeypatch):
    """Give an object or a mesh what a machine without embreex has: trimesh's numpy engine,
    with the library's rays through pyemblite (``kind="pyemblite"``) or not (``"numpy"``).
    Meshes with embreex are not affected by the switch."""
    mesh = obj_or_mesh.mesh if isinstance(obj_or_mesh, GraspObject) else obj_or_mesh
    mesh.ray = RayMeshIntersector(mesh)
    monkeypatch.setattr(_surface, "USE_PYEMBLITE", kind == "pyemblite")
    assert _surface.ray_engine_name(mesh) == ("pyemblite" if kind == "pyemblite"
                                              else "ray_triangle")
    return obj_or_mesh


@pytest.fixture(scope="module", params=["mug", "torus"])
def assets(request) -> tuple[GraspObject, GraspObject]:
    """The same asset loaded twice: one to keep embreex, one to force another engine on."""
    path = ASSETS / f"{request.param}.obj"
    return load_object(path), load_object(path)


@pytest.fixture(params=SLOW_ENGINES)
def engines(request, assets, monkeypatch) -> tuple[GraspObject, GraspObject]:
    """An asset with embreex, and the same asset on the numpy engine or pyemblite."""
    fast, slow = assets
    return fast, force_engine(slow, request.param, monkeypatch)


def assert_counts_close(a: int, b: int) -> None:
    assert abs(a - b) <= COUNT_TOLERANCE * max(a, b), (a, b)


@needs_embree
@pytest.mark.slow
def test_both_engines_sample_the_same_grasps_and_negatives(engines):
    fast, slow = engines
    assert _surface.ray_engine_name(fast.mesh) == "ray_pyembree"
    kwargs = dict(negatives=0.25, rng=3, max_samples=600, return_stats=True)
    g_fast, s_fast = sample_antipodal_grasps(fast, GRIPPER, 12, **kwargs)
    g_slow, s_slow = sample_antipodal_grasps(slow, GRIPPER, 12, **kwargs)
    assert s_slow.ray_engine in ("ray_triangle", "pyemblite")
    assert s_fast.antipodal_pairs > 0.5 * s_fast.surface_samples  # sampling did work
    for name in ("antipodal_pairs", "collision_free", "force_closure", "returned",
                 "negatives"):
        assert_counts_close(getattr(s_fast, name), getattr(s_slow, name))
    if len(g_fast) == len(g_slow):
        np.testing.assert_allclose(g_slow.contacts, g_fast.contacts, atol=CONTACT_TOLERANCE)
        np.testing.assert_array_equal(g_slow.force_closure, g_fast.force_closure)


@needs_embree
@pytest.mark.slow
def test_both_engines_close_the_jaws_the_same(engines):
    fast, slow = engines
    grasps = sample_antipodal_grasps(fast, GRIPPER, 8, rng=0, max_samples=400)
    rng = np.random.default_rng(1)
    poses = np.repeat(grasps.poses, 3, axis=0)  # perturbed: misses, touches, collisions
    poses[:, :3, :3] = poses[:, :3, :3] @ Rotation.from_rotvec(
        rng.normal(scale=0.2, size=(len(poses), 3))).as_matrix()
    poses[:, :3, 3] += rng.normal(scale=0.1 * fast.characteristic_length,
                                  size=(len(poses), 3))
    a, b = close_jaws(fast, GRIPPER, poses), close_jaws(slow, GRIPPER, poses)
    assert a.contact.any() and not a.contact.all()
    np.testing.assert_array_equal(b.collides, a.collides)
    np.testing.assert_array_equal(b.contact, a.contact)
    np.testing.assert_allclose(b.widths[a.contact], a.widths[a.contact],
                               atol=CONTACT_TOLERANCE)
    np.testing.assert_array_equal(b.patch_sizes, a.patch_sizes)
    ea, eb = (evaluate_poses(o, GRIPPER, poses, epsilon=False) for o in (fast, slow))
    np.testing.assert_array_equal(eb.force_closure, ea.force_closure)
    np.testing.assert_array_equal(eb.min_friction, ea.min_friction)


@needs_embree
@pytest.mark.slow
@pytest.mark.parametrize("kind", SLOW_ENGINES)
def test_the_quick_start_without_embree_prints_the_same_summary(monkeypatch, capsys, kind):
    # As on Linux aarch64: every mesh trimesh makes (load, repair, rays) gets the numpy
    # engine; the library's own rays go through pyemblite where it is installed.
    args = ["sample", str(ASSETS / "mug.obj"), "--count", "40", "--json"]
    assert main(args) == 0
    fast = json.loads(capsys.readouterr().out)
    monkeypatch.setattr(trimesh.ray, "has_embree", False)
    monkeypatch.setattr(_surface, "USE_PYEMBLITE", kind == "pyemblite")
    assert main(args) == 0
    slow = json.loads(capsys.readouterr().out)
    assert fast["ray_engine"] == "ray_pyembree"
    assert slow["ray_engine"] == ("pyemblite" if kind == "pyemblite" else "ray_triangle")
    for name, count in fast["counts"].items():
        assert_counts_close(count, slow["counts"][name])
    for name, value in fast["epsilon"].items():
        assert slow["epsilon"][name] == pytest.approx(value, rel=1e-6, abs=1e-12)


# -------------------------------------------------------- either engine: analytic answers
@pytest.fixture(params=["default", *SLOW_ENGINES])
def engine(request, monkeypatch):
    """Mesh transform applied before casting: the default engine, the numpy one, or
    pyemblite."""
    if request.param == "default":
        return lambda mesh: mesh
    return lambda mesh: force_engine(mesh, request.param, monkeypatch)


def test_every_ray_from_inside_a_convex_mesh_exits_once(engine):
    # A closed convex surface: each interior ray leaves through exactly one face, so every
    # ray started just inside the surface is an exit, on the surface and beyond the start.
    mesh = engine(trimesh.creation.icosphere(subdivisions=2, radius=0.04))
    rng = np.random.default_rng(0)
    p, n, _ = _surface.sample_surface(mesh, 200, rng)
    d = _surface.cone_directions(n, np.arctan(0.5), 2, rng).reshape(-1, 3)
    ok, hits, normals = _surface.cast_exit_rays(mesh, np.repeat(p + 1e-7 * n, 2, axis=0),
                                                 d, 2e-7)
    assert ok.all()
    _, distance, _ = trimesh.proximity.closest_point(mesh, hits)
    assert distance.max() < 1e-9
    assert np.all(np.einsum("ij,ij->i", normals, d) < 0.0)  # inward normal at the exit


def test_a_first_hit_that_enters_is_no_exit(engine):
    # Two overlapping boxes, not united: a ray from inside the first meets the second's
    # entry face before the first's exit face, which lies inside solid material. The
    # numpy engine once returned that inner face as the second contact.
    a = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    b = trimesh.creation.box(extents=(0.04, 0.02, 0.02))
    b.apply_translation((0.03, 0.0, 0.0))
    mesh = engine(trimesh.util.concatenate([a, b]))
    origins = np.array([[-0.02 + 1e-7, 0.0, 0.0], [-0.02 + 1e-7, 0.015, 0.0]])
    ok, hits, _ = _surface.cast_exit_rays(mesh, origins, np.array([[1.0, 0, 0]] * 2), 2e-7)
    np.testing.assert_array_equal(ok, [False, True])  # the second ray misses box b
    np.testing.assert_allclose(hits[1], [0.02, 0.015, 0.0], atol=1e-12)


def test_the_face_just_behind_a_ray_origin_is_not_its_first_hit(engine):
    # trimesh's numpy engine counts faces up to 1e-6 m behind the origin as hits (and, for
    # one hit per ray, returns the nearest of them): the first hit must lie ahead.
    mesh = engine(trimesh.creation.box(extents=(0.05, 0.04, 0.03)))
    origins = np.array([[-0.025 + 5e-7, 0.001, 0.002], [0.025 - 5e-7, 0.003, -0.001]])
    directions = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    tri, ray, t, out = _surface.first_hits(mesh, origins, directions)
    np.testing.assert_array_equal(ray, [0, 1])
    np.testing.assert_allclose(t, 0.05 - 5e-7, atol=1e-12)
    np.testing.assert_allclose(out, directions, atol=1e-12)  # the far faces, seen from inside


@settings(max_examples=20, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(seed=st.integers(0, 2**32 - 1), depth=st.floats(1e-7, 1e-3))
def test_property_first_hit_in_a_box_is_the_slab_exit(engine, seed, depth):
    # From inside a box, the first face a ray meets is where it leaves the slabs:
    # t = min over axes of (bound - origin) / direction. Origins as near the faces as
    # ``depth`` metres, 50 float32 steps at 0.025 m and more (the sampler's rays start
    # 1e-5 characteristic lengths inside; nearer, embree may report the face behind).
    half = np.array([0.025, 0.02, 0.015])
    mesh = engine(trimesh.creation.box(extents=2 * half))
    rng = np.random.default_rng(seed)
    origins = rng.uniform(-half, half, size=(40, 3))
    axis = rng.integers(0, 3, size=40)
    side = rng.choice([-1.0, 1.0], size=40)
    origins[np.arange(40), axis] = side * (half[axis] - depth)  # just inside a face
    directions = rng.normal(size=(40, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    with np.errstate(divide="ignore"):
        slab = np.where(directions > 0, half - origins, -half - origins) / directions
    expected = np.nanmin(np.where(slab >= 0, slab, np.inf), axis=1)
    tri, ray, t, out = _surface.first_hits(mesh, origins, directions)
    np.testing.assert_array_equal(ray, np.arange(40))
    np.testing.assert_allclose(t, expected, rtol=0, atol=1e-9)
    assert np.all(np.einsum("ij,ij->i", out, directions) > 0)  # every first hit exits


def test_a_pad_resting_on_a_face_touches_it_on_the_numpy_engine(monkeypatch):
    # A ray whose origin lies on a face (a pad touching it): the face is its first hit at
    # t = 0, whichever sign the float64 round-off of t takes. (Embree's float32 reports it
    # or the next face, depending on the rounding of each ray; the open gripper touching
    # the object is a collision there, decided by fcl.)
    mesh = trimesh.creation.box(extents=(0.05, 0.04, 0.03))
    rng = np.random.default_rng(0)
    rot = Rotation.random(random_state=1).as_matrix()
    mesh.apply_transform(np.block([[rot, np.zeros((3, 1))], [np.zeros((1, 3)), 1.0]]))
    force_engine(mesh, "numpy", monkeypatch)
    on_face = np.column_stack([np.full(100, -0.025), rng.uniform(-0.019, 0.019, 100),
                               rng.uniform(-0.014, 0.014, 100)]) @ rot.T
    tri, ray, t, out = _surface.first_hits(mesh, on_face, np.tile(rot[:, 0], (100, 1)))
    np.testing.assert_array_equal(ray, np.arange(100))
    np.testing.assert_allclose(t, 0.0, atol=1e-15)
    np.testing.assert_allclose(out, np.tile(-rot[:, 0], (100, 1)), atol=1e-12)


@needs_emblite
def test_pyemblite_scenes_follow_their_mesh_and_stay_off_it(monkeypatch):
    import pickle

    mesh = force_engine(trimesh.creation.box(extents=(0.04, 0.04, 0.04)), "pyemblite",
                        monkeypatch)
    origin, ahead = np.zeros((1, 3)), np.array([[1.0, 0.0, 0.0]])
    assert _surface.first_hits(mesh, origin, ahead)[2] == pytest.approx([0.02])
    mesh.apply_translation((0.01, 0.0, 0.0))  # the scene is rebuilt for the moved mesh
    assert _surface.first_hits(mesh, origin, ahead)[2] == pytest.approx([0.03])
    again = pickle.loads(pickle.dumps(mesh))  # nothing unpicklable was put on the mesh
    assert len(again.faces) == len(mesh.faces)


@pytest.mark.parametrize("library", ["pyemblite", "embreex"])
def test_embree_scenes_are_built_once_per_library_and_mesh_content_and_dropped_with_it(
        library):
    import gc

    pytest.importorskip(library)
    mesh = trimesh.creation.box(extents=(0.04, 0.04, 0.04))
    first = _surface._cached_scene(library, mesh)
    assert _surface._cached_scene(library, mesh) is first
    key = (library, id(mesh))
    assert _surface._SCENES[key][2] is first
    mesh.apply_translation((0.01, 0.0, 0.0))  # new content: a new scene
    moved = _surface._cached_scene(library, mesh)
    assert moved is not first and _surface._cached_scene(library, mesh) is moved
    del mesh, first, moved
    gc.collect()
    assert key not in _surface._SCENES
